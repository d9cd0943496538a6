//! Wavefront OBJ (through tobj): triangulated, all objects merged, MTL Kd and vertex
//! colours as base colours.

use crate::color::srgb_to_linear;
use crate::error::{Error, Result};
use crate::scene::mesh::IndexedMesh;
use crate::scene::Mesh;
use glam::Vec3;
use std::path::Path;

/// Parses OBJ text; `path` only names the source in errors (and locates MTL files).
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Err(Error::input(path, "not a text OBJ file (invalid UTF-8)"));
    };
    check_face_indices(text)
        .map_err(|(line, e)| Error::input(path, format!("malformed OBJ at line {line}: {e}")))?;
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let mut reader = std::io::BufReader::new(bytes);
    // MTL files next to the OBJ give base colours (Kd); a missing one is no error.
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let (models, materials) =
        tobj::load_obj_buf(&mut reader, &opts, |p| load_mtl(&dir.join(p))).map_err(|e| {
            let text = String::from_utf8_lossy(bytes);
            let at = first_bad_line(&text).map(|n| format!(" at line {n}")).unwrap_or_default();
            Error::input(path, format!("malformed OBJ{at}: {e}"))
        })?;
    let materials = materials.unwrap_or_default();
    let mut mesh = IndexedMesh::default();
    let mut normals = Vec::new();
    let mut colors = Vec::new();
    let mut any_color = false;
    let mut all_have_normals = true;
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let count = m.positions.len() / 3;
        let kd = m.material_id.and_then(|k| materials.get(k)).and_then(|mat| mat.diffuse);
        if m.vertex_color.len() == m.positions.len() {
            // OBJ vertex colours are written in sRGB like any other picture colour.
            colors.extend(
                m.vertex_color.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2]).map(srgb_to_linear)),
            );
            any_color = true;
        } else {
            any_color |= kd.is_some();
            colors.resize(colors.len() + count, kd.map(Vec3::from).unwrap_or(Vec3::NAN));
        }
        mesh.positions.extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if m.normals.len() == m.positions.len() && count > 0 {
            normals.extend(m.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
        } else {
            all_have_normals &= count == 0;
            normals.resize(mesh.positions.len(), Vec3::ZERO);
        }
        for f in m.indices.chunks_exact(3) {
            mesh.faces.push([base + f[0], base + f[1], base + f[2]]);
        }
    }
    if all_have_normals && !mesh.positions.is_empty() {
        mesh.normals = Some(normals);
    }
    if any_color {
        mesh.colors = Some(colors);
    }
    mesh.into_mesh(path)
}

/// Every face index must name a vertex, texture coordinate or normal defined before it
/// (negative ones count back from the last): tobj computes offsets from them unchecked,
/// and an index beyond the file overflowed there (found by tests/fuzz.rs).
fn check_face_indices(text: &str) -> std::result::Result<(), (usize, String)> {
    let mut count = [0i64; 3]; // v, vt, vn so far
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => count[0] += 1,
            Some("vt") => count[1] += 1,
            Some("vn") => count[2] += 1,
            Some("f" | "l" | "p") => {
                for corner in words {
                    for (k, part) in corner.split('/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        let kind = ["vertices", "texture coordinates", "normals"][k];
                        let i: i64 =
                            part.parse().map_err(|_| (n + 1, format!("'{part}' is not an index")))?;
                        if i == 0 || i.unsigned_abs() > count[k] as u64 {
                            return Err((
                                n + 1,
                                format!("index {i} is out of range ({} {kind} so far)", count[k]),
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// An MTL file through our reader (a regular file within the budget: `mtllib /dev/zero`
/// would be one endless line); a missing or unreadable one is no error, just no colours.
fn load_mtl(path: &Path) -> tobj::MTLLoadResult {
    let bytes = crate::files::read(path).map_err(|e| {
        log::warn!("{e}: materials ignored");
        tobj::LoadError::OpenFileFailed
    })?;
    tobj::load_mtl_buf(&mut std::io::BufReader::new(bytes.as_slice()))
}

/// The first `v`/`vn`/`vt`/`f` line whose fields are not numbers (1-based), to point the
/// user at the problem tobj reports without a position.
fn first_bad_line(text: &str) -> Option<usize> {
    text.lines()
        .position(|line| {
            let mut it = line.split_whitespace();
            let fields: Vec<&str> = it.by_ref().skip(1).collect();
            match line.split_whitespace().next() {
                Some("v" | "vn" | "vt") => fields.iter().any(|f| f.parse::<f32>().is_err()),
                Some("f") => {
                    fields.len() < 3
                        || fields
                            .iter()
                            .any(|f| f.split('/').next().is_none_or(|i| i.parse::<i64>().is_err()))
                }
                _ => false,
            }
        })
        .map(|n| n + 1)
}
