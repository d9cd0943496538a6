//! Triangle meshes and the OBJ loader.

use crate::error::{Error, Result};
use glam::Vec3;
use std::path::Path;

/// An indexed triangle mesh. Positions are in model units; faces index into `positions`.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles, counter-clockwise when seen from outside.
    pub faces: Vec<[u32; 3]>,
    /// Optional per-vertex normals from the file (same indexing as `positions`).
    pub normals: Option<Vec<Vec3>>,
    /// Optional per-vertex linear RGB base colours (OBJ vertex colours, or MTL Kd).
    pub colors: Option<Vec<Vec3>>,
}

impl Mesh {
    /// Loads a Wavefront OBJ: triangulated, all objects merged into one mesh.
    pub fn load_obj(path: &Path) -> Result<Mesh> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::parse_obj(&bytes, path)
    }

    /// Parses OBJ text; `path` only names the source in errors.
    pub fn parse_obj(bytes: &[u8], path: &Path) -> Result<Mesh> {
        if std::str::from_utf8(bytes).is_err() {
            return Err(Error::input(path, "not a text OBJ file (invalid UTF-8)"));
        }
        let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
        let mut reader = std::io::BufReader::new(bytes);
        // MTL files next to the OBJ give base colours (Kd); a missing one is no error.
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let (models, materials) = tobj::load_obj_buf(&mut reader, &opts, |p| tobj::load_mtl(dir.join(p)))
            .map_err(|e| {
                let text = String::from_utf8_lossy(bytes);
                let at = first_bad_line(&text).map(|n| format!(" at line {n}")).unwrap_or_default();
                Error::input(path, format!("malformed OBJ{at}: {e}"))
            })?;
        let materials = materials.unwrap_or_default();
        let mut mesh = Mesh::default();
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
        mesh.validate(path)?;
        Ok(mesh)
    }

    /// Checks what the renderer relies on: finite coordinates, in-range indices and at
    /// least one face with a non-zero area. Degenerate faces are dropped.
    pub fn validate(&mut self, path: &Path) -> Result<()> {
        if self.faces.is_empty() {
            return Err(Error::input(path, "the mesh has no faces (is it an OBJ file?)"));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::input(path, format!("vertex {} has a NaN or infinite coordinate", i + 1)));
        }
        let n = self.positions.len() as u32;
        if let Some(f) = self.faces.iter().find(|f| f.iter().any(|&i| i >= n)) {
            return Err(Error::input(
                path,
                format!("a face references vertex {} of {n}", f.iter().max().unwrap_or(&0) + 1),
            ));
        }
        let positions = &self.positions;
        self.faces.retain(|f| face_normal(positions, f).length_squared() > 0.0);
        if self.faces.is_empty() {
            return Err(Error::input(path, "every face is degenerate (zero area)"));
        }
        if let Some(c) = &mut self.colors {
            // Parts without a colour (NaN) and out-of-range values: clamp; see GpuMesh.
            c.iter_mut().filter(|c| c.is_finite()).for_each(|c| *c = c.clamp(Vec3::ZERO, Vec3::ONE));
        }
        if let Some(nrm) = &self.normals {
            if nrm.iter().any(|v| !v.is_finite() || v.length_squared() == 0.0) {
                self.normals = None; // unusable file normals: recompute them
            }
        }
        Ok(())
    }

    /// The positions that some face uses (stray vertices do not count for framing).
    pub fn referenced_positions(&self) -> Vec<Vec3> {
        let mut used = vec![false; self.positions.len()];
        self.faces.iter().flatten().for_each(|&i| used[i as usize] = true);
        self.positions.iter().zip(used).filter_map(|(p, u)| u.then_some(*p)).collect()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.faces.len()
    }
}

fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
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

/// Area-weighted (unnormalised, twice the area) normal of a face.
pub fn face_normal(positions: &[Vec3], f: &[u32; 3]) -> Vec3 {
    let [a, b, c] = f.map(|i| positions[i as usize]);
    (b - a).cross(c - a)
}
