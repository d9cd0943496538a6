//! Triangle meshes: what every loader in [`super::formats`] produces.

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
    /// Loads a mesh file, its format chosen by extension (.obj, .ply, .off, .gltf, .glb)
    /// and checked against its content.
    pub fn load(path: &Path) -> Result<Mesh> {
        super::formats::load(path)
    }

    /// Parses OBJ text; `path` only names the source in errors.
    pub fn parse_obj(bytes: &[u8], path: &Path) -> Result<Mesh> {
        super::formats::obj::parse(bytes, path)
    }

    /// Checks what the renderer relies on: finite coordinates, in-range indices and at
    /// least one face with a non-zero area. Degenerate faces are dropped.
    pub fn validate(&mut self, path: &Path) -> Result<()> {
        if self.faces.is_empty() {
            return Err(Error::input(path, "the mesh has no faces"));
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
        self.renumber_by_first_use();
        Ok(())
    }

    /// Puts vertices in the order faces first use them and drops unused ones, so that the
    /// same surface saved in any format (OBJ readers already work this way) becomes the same
    /// mesh, and renders to the same bits.
    fn renumber_by_first_use(&mut self) {
        let mut new_index = vec![u32::MAX; self.positions.len()];
        let mut order = Vec::with_capacity(self.positions.len());
        for i in self.faces.iter_mut().flatten() {
            if new_index[*i as usize] == u32::MAX {
                new_index[*i as usize] = order.len() as u32;
                order.push(*i as usize);
            }
            *i = new_index[*i as usize];
        }
        let pick = |v: &[Vec3]| order.iter().map(|&i| v[i]).collect::<Vec<_>>();
        self.normals = self.normals.as_deref().map(pick);
        self.colors = self.colors.as_deref().map(pick);
        self.positions = pick(&self.positions);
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

/// Area-weighted (unnormalised, twice the area) normal of a face.
pub fn face_normal(positions: &[Vec3], f: &[u32; 3]) -> Vec3 {
    let [a, b, c] = f.map(|i| positions[i as usize]);
    (b - a).cross(c - a)
}
