//! glTF 2.0, JSON (.gltf: embedded data URIs or side files) and binary (.glb), through the
//! `gltf` crate. Every mesh of the default scene is placed by its node's transform;
//! positions, normals, `COLOR_0` (linear) times the material's base colour factor.
//! Triangle lists, strips and fans are read; points and lines are skipped. Textures are
//! not read (the descriptor needs only the shape).

use crate::error::{Error, Result};
use crate::scene::Mesh;
use base64::Engine as _;
use glam::{Mat3, Mat4, Vec3};
use gltf::mesh::Mode;
use std::path::Path;

/// Parses a .gltf or .glb file; `path` names it in errors and locates side buffers.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let bad = |msg: String| Error::input(path, format!("malformed glTF: {msg}"));
    if let Some(declared) = glb_length(bytes) {
        if declared > bytes.len() {
            return Err(bad(format!(
                "truncated GLB: its header says {declared} bytes, the file has {}",
                bytes.len()
            )));
        }
    }
    let file = gltf::Gltf::from_slice(bytes).map_err(|e| bad(e.to_string()))?;
    let buffers = load_buffers(&file, path)?;
    let doc = &file.document;
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            // No scene: every node that is nobody's child.
            let children: Vec<usize> = doc.nodes().flat_map(|n| n.children().map(|c| c.index())).collect();
            doc.nodes().filter(|n| !children.contains(&n.index())).collect()
        }
    };
    let mut out = Builder::default();
    let mut stack: Vec<(gltf::Node, Mat4, usize)> =
        roots.into_iter().map(|n| (n, Mat4::IDENTITY, 0)).collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 256 {
            return Err(bad("the node hierarchy is deeper than 256 (a cycle?)".into()));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                out.primitive(&prim, world, &buffers)
                    .map_err(|e| bad(format!("mesh {} primitive {}: {e}", mesh.index(), prim.index())))?;
            }
        }
        stack.extend(node.children().map(|c| (c, world, depth + 1)));
    }
    if out.skipped > 0 {
        log::warn!("{}: {} point or line primitives skipped", path.display(), out.skipped);
    }
    let mut mesh = out.finish();
    mesh.validate(path)?;
    Ok(mesh)
}

/// The total length a GLB header declares (bytes 8..12, little-endian).
fn glb_length(bytes: &[u8]) -> Option<usize> {
    let len = bytes.strip_prefix(b"glTF")?.get(4..8)?;
    Some(u32::from_le_bytes(len.try_into().ok()?) as usize)
}

/// The bytes of every buffer: the GLB's binary chunk, a base64 data URI, or a file beside
/// the .gltf.
fn load_buffers(file: &gltf::Gltf, path: &Path) -> Result<Vec<Vec<u8>>> {
    let bad = |msg: String| Error::input(path, format!("malformed glTF: {msg}"));
    file.buffers()
        .map(|b| {
            let data = match b.source() {
                gltf::buffer::Source::Bin => file
                    .blob
                    .clone()
                    .ok_or_else(|| bad(format!("buffer {} needs the GLB binary chunk", b.index())))?,
                gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    let (_, payload) = uri
                        .split_once(";base64,")
                        .ok_or_else(|| bad(format!("buffer {}: a data URI that is not base64", b.index())))?;
                    base64::engine::general_purpose::STANDARD
                        .decode(payload)
                        .map_err(|e| bad(format!("buffer {}: bad base64 ({e})", b.index())))?
                }
                gltf::buffer::Source::Uri(uri) => {
                    let side = path.parent().unwrap_or(Path::new("")).join(percent_decode(uri));
                    std::fs::read(&side).map_err(|e| Error::io(&side, e))?
                }
            };
            if data.len() < b.length() {
                return Err(bad(format!(
                    "buffer {} holds {} bytes but declares {} (truncated?)",
                    b.index(),
                    data.len(),
                    b.length()
                )));
            }
            Ok(data)
        })
        .collect()
}

/// `%20` and friends in a relative URI.
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex =
            bytes.get(i + 1..i + 3).and_then(|h| u8::from_str_radix(std::str::from_utf8(h).ok()?, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(v)) => {
                out.push(v);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The merged mesh as primitives are added.
#[derive(Default)]
struct Builder {
    mesh: Mesh,
    normals: Vec<Vec3>,
    colors: Vec<Vec3>,
    /// Some primitive came without normals (then all are computed).
    missing_normals: bool,
    any_color: bool,
    skipped: usize,
}

impl Builder {
    fn primitive(
        &mut self,
        prim: &gltf::Primitive,
        world: Mat4,
        buffers: &[Vec<u8>],
    ) -> std::result::Result<(), String> {
        if !matches!(prim.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            self.skipped += 1;
            return Ok(());
        }
        if prim.attributes().any(|(_, a)| a.count() == 0) {
            return Err("an accessor with no elements".into());
        }
        let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let out_of_range = || "accessor data lies outside its buffer".to_string();
        let positions: Vec<Vec3> = reader
            .read_positions()
            .ok_or("no POSITION data")?
            .map(|p| world.transform_point3(p.into()))
            .collect();
        let count = positions.len();
        if positions.is_empty() {
            return Err(out_of_range());
        }
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        let normals: Option<Vec<Vec3>> = reader
            .read_normals()
            .map(|it| it.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero()).collect());
        let factor = prim.material().pbr_metallic_roughness().base_color_factor();
        let factor = Vec3::new(factor[0], factor[1], factor[2]);
        let has_material = prim.material().index().is_some();
        let colors: Option<Vec<Vec3>> =
            reader.read_colors(0).map(|it| it.into_rgb_f32().map(|c| Vec3::from(c) * factor).collect());
        let indices: Vec<u32> = match reader.read_indices() {
            Some(it) => it.into_u32().collect(),
            None => (0..count as u32).collect(),
        };
        if normals.as_ref().is_some_and(|n| n.len() != count)
            || colors.as_ref().is_some_and(|c| c.len() != count)
        {
            return Err(out_of_range());
        }
        let base = self.mesh.positions.len() as u32;
        // A mirroring transform turns the winding; keep faces counter-clockwise.
        let flip = world.determinant() < 0.0;
        for f in triangles(prim.mode(), &indices) {
            if f.iter().any(|&i| i as usize >= count) {
                return Err(format!("an index {} beyond its {count} vertices", f.iter().max().unwrap_or(&0)));
            }
            let f = f.map(|i| base + i);
            self.mesh.faces.push(if flip { [f[0], f[2], f[1]] } else { f });
        }
        self.missing_normals |= normals.is_none();
        self.normals.extend(normals.unwrap_or_else(|| vec![Vec3::ZERO; count]));
        self.any_color |= colors.is_some() || has_material;
        let uniform = if has_material { factor } else { Vec3::NAN };
        self.colors.extend(colors.unwrap_or_else(|| vec![uniform; count]));
        self.mesh.positions.extend(positions);
        Ok(())
    }

    fn finish(mut self) -> Mesh {
        if !self.missing_normals && !self.mesh.positions.is_empty() {
            self.mesh.normals = Some(self.normals);
        }
        if self.any_color {
            self.mesh.colors = Some(self.colors);
        }
        self.mesh
    }
}

/// Triangles of a list, strip or fan (strips alternate their winding back).
fn triangles(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => {
            (2..idx.len())
                .map(|i| {
                    if i % 2 == 0 {
                        [idx[i - 2], idx[i - 1], idx[i]]
                    } else {
                        [idx[i - 1], idx[i - 2], idx[i]]
                    }
                })
                .collect()
        }
        Mode::TriangleFan => (2..idx.len()).map(|i| [idx[0], idx[i - 1], idx[i]]).collect(),
        _ => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    }
}
