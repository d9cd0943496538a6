//! Mesh file formats: OBJ, PLY (ASCII and binary), OFF and glTF 2.0 (.gltf, .glb).
//!
//! The extension chooses the reader; the first bytes must agree with it, so a PLY saved as
//! `.obj` is named for what it is instead of failing with a parser's riddle. Every reader
//! ends in [`crate::scene::mesh::IndexedMesh::into_mesh`], so all formats share one set of
//! checks and the welding.

pub mod gltf;
pub mod obj;
pub mod off;
pub mod ply;

use crate::error::{Error, Result};
use crate::scene::Mesh;
use std::path::Path;

/// A mesh file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY, ASCII or binary.
    Ply,
    /// Object File Format.
    Off,
    /// glTF 2.0, JSON (.gltf) or binary (.glb).
    Gltf,
}

/// The extensions the loaders accept, for messages.
pub const EXTENSIONS: &str = ".obj, .ply, .off, .gltf or .glb";

impl Format {
    /// The format an extension names (lower case, without the dot).
    pub fn from_extension(ext: &str) -> Option<Format> {
        Some(match ext {
            "obj" => Format::Obj,
            "ply" => Format::Ply,
            "off" => Format::Off,
            "gltf" | "glb" => Format::Gltf,
            _ => return None,
        })
    }

    /// The format the first bytes show, where they show one (OBJ has no signature).
    pub fn sniff(bytes: &[u8]) -> Option<Format> {
        let head = &bytes[..bytes.len().min(64)];
        let text = String::from_utf8_lossy(head);
        let first = text.split_whitespace().next().unwrap_or("");
        if head.starts_with(b"glTF") || text.trim_start().starts_with('{') {
            Some(Format::Gltf)
        } else if first == "ply" {
            Some(Format::Ply)
        } else if matches!(first, "OFF" | "COFF" | "NOFF" | "CNOFF" | "STOFF" | "4OFF") {
            Some(Format::Off)
        } else {
            None
        }
    }

    /// The format's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Off => "OFF",
            Format::Gltf => "glTF",
        }
    }
}

/// Loads a mesh file by extension, checking that the content is of that format.
pub fn load(path: &Path) -> Result<Mesh> {
    // What the path is comes first: a directory or a FIFO is named as such, whatever its name.
    crate::files::check_regular(path)?;
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let Some(format) = Format::from_extension(&ext) else {
        return Err(Error::input(path, format!("unsupported mesh format '.{ext}' (expected {EXTENSIONS})")));
    };
    let bytes = crate::files::read(path)?;
    parse(&bytes, format, path)
}

/// Parses `bytes` as `format`; `path` names the source in errors and locates side files
/// (MTL, glTF buffers).
pub fn parse(bytes: &[u8], format: Format, path: &Path) -> Result<Mesh> {
    if bytes.is_empty() {
        return Err(Error::input(path, format!("the file is empty (expected {})", format.name())));
    }
    match Format::sniff(bytes) {
        Some(found) if found != format => {
            return Err(Error::input(
                path,
                format!("the content is {}, not {} as the extension says", found.name(), format.name()),
            ));
        }
        None if format != Format::Obj => {
            return Err(Error::input(path, format!("not a {} file (its header is missing)", format.name())));
        }
        _ => {}
    }
    match format {
        Format::Obj => obj::parse(bytes, path),
        Format::Ply => ply::parse(bytes, path),
        Format::Off => off::parse(bytes, path),
        Format::Gltf => gltf::parse(bytes, path),
    }
}

/// Splits a polygon into a fan of triangles (`first, i, i+1`), the convention of OBJ, PLY
/// and OFF readers alike; fewer than three corners give nothing.
pub fn fan(poly: &[u32], mut out: impl FnMut([u32; 3])) {
    for i in 1..poly.len().saturating_sub(1) {
        out([poly[0], poly[i], poly[i + 1]]);
    }
}
