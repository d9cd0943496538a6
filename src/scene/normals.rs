//! Per-corner normals: angle-weighted smooth normals split at creases, or flat normals.

use super::mesh::{face_normal, Mesh};
use glam::Vec3;

/// How normals are made for rendering.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NormalMode {
    /// Use the file's vertex normals when it has them, else compute smooth ones.
    Auto {
        /// Edges whose dihedral angle exceeds this (degrees) stay sharp. 180 smooths all.
        crease_angle: f32,
    },
    /// One normal per face.
    Flat,
}

impl Default for NormalMode {
    fn default() -> Self {
        NormalMode::Auto { crease_angle: 60.0 }
    }
}

/// One normal per face corner, `3 * faces.len()` entries, unit length.
pub fn corner_normals(mesh: &Mesh, mode: NormalMode) -> Vec<Vec3> {
    let face_n: Vec<Vec3> = mesh.faces.iter().map(|f| face_normal(&mesh.positions, f)).collect();
    match mode {
        NormalMode::Flat => face_n.iter().flat_map(|n| [n.normalize(); 3]).collect(),
        NormalMode::Auto { .. } if mesh.normals.is_some() => {
            let vn = mesh.normals.as_ref().expect("checked above");
            mesh.faces.iter().flat_map(|f| f.map(|i| vn[i as usize].normalize())).collect()
        }
        NormalMode::Auto { crease_angle } => smooth(mesh, &face_n, crease_angle),
    }
}

/// Angle-weighted vertex normals (Thürmer and Wüthrich), where each corner only averages the
/// faces around its vertex whose normal lies within `crease_angle` of its own face: creases
/// stay sharp, so the descriptor's crease weight wc can find them.
fn smooth(mesh: &Mesh, face_n: &[Vec3], crease_angle: f32) -> Vec<Vec3> {
    let unit: Vec<Vec3> = face_n.iter().map(|n| n.normalize()).collect();
    let incident = incident_faces(mesh, &unit);
    let cos_limit = crease_angle.to_radians().cos();
    let mut out = Vec::with_capacity(mesh.faces.len() * 3);
    for (fi, f) in mesh.faces.iter().enumerate() {
        for &v in f {
            let mut sum = Vec3::ZERO;
            for &(g, w) in &incident[v as usize] {
                if crease_angle >= 180.0 || unit[g as usize].dot(unit[fi]) >= cos_limit {
                    sum += w;
                }
            }
            out.push(sum.try_normalize().unwrap_or(unit[fi]));
        }
    }
    out
}

/// For every face corner, the face's unit normal times the corner's angle.
fn corner_angle_weights(mesh: &Mesh, unit: &[Vec3]) -> Vec<[Vec3; 3]> {
    mesh.faces
        .iter()
        .zip(unit)
        .map(|(f, n)| {
            let p = f.map(|i| mesh.positions[i as usize]);
            std::array::from_fn(|k| {
                let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                *n * a.dot(b).clamp(-1.0, 1.0).acos()
            })
        })
        .collect()
}

/// For every vertex, the faces around it with that corner's angle-weighted normal.
fn incident_faces(mesh: &Mesh, unit: &[Vec3]) -> Vec<Vec<(u32, Vec3)>> {
    let weights = corner_angle_weights(mesh, unit);
    let mut incident = vec![Vec::new(); mesh.positions.len()];
    for (fi, f) in mesh.faces.iter().enumerate() {
        for (k, &v) in f.iter().enumerate() {
            incident[v as usize].push((fi as u32, weights[fi][k]));
        }
    }
    incident
}
