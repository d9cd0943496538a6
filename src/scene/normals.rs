//! Per-corner normals: angle-weighted smooth normals split at creases, the file's own, or
//! flat normals.

use super::mesh::{face_normal, Mesh};
use glam::Vec3;

/// How normals are made for rendering.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NormalMode {
    /// Use the file's normals when it has them, else compute smooth ones.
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
    let face_n: Vec<Vec3> = mesh.faces.iter().map(|f| face_normal(&mesh.positions, f).normalize()).collect();
    match (mode, &mesh.normals) {
        (NormalMode::Flat, _) => face_n.iter().flat_map(|n| [*n; 3]).collect(),
        (NormalMode::Auto { .. }, Some(file)) => file.iter().flatten().map(|n| n.normalize()).collect(),
        (NormalMode::Auto { crease_angle }, None) => smooth(mesh, &face_n, crease_angle),
    }
}

/// Angle-weighted vertex normals (Thürmer and Wüthrich), averaged over the fan of faces
/// around a vertex that no sharp edge cuts: the corners on either side of a crease (bent by
/// more than `crease_angle`, or recorded in [`Mesh::creases`]), a boundary or a
/// non-manifold edge get their own normals, so the descriptor's crease weight wc finds it.
fn smooth(mesh: &Mesh, unit: &[Vec3], crease_angle: f32) -> Vec<Vec3> {
    let cos_limit = crease_angle.to_radians().cos();
    // Corners (3 f + k) joined across every smooth manifold edge share a normal.
    let mut fans = UnionFind::new(mesh.faces.len() * 3);
    for ((a, b), sides) in mesh.edges() {
        let [s, t] = sides[..] else { continue };
        let bent = crease_angle < 180.0 && unit[s.face as usize].dot(unit[t.face as usize]) < cos_limit;
        if bent || mesh.is_crease(a, b) {
            continue;
        }
        for v in [a, b] {
            let corner = |e: super::mesh::EdgeSide| 3 * e.face as usize + e.corner_of(v, &mesh.faces);
            fans.join(corner(s), corner(t));
        }
    }
    let weights = corner_angle_weights(mesh, unit);
    let mut sum = vec![Vec3::ZERO; weights.len()];
    // Face order, whatever the edge map's order was: the sums are deterministic.
    for (c, w) in weights.iter().enumerate() {
        sum[fans.root(c)] += *w;
    }
    (0..weights.len()).map(|c| sum[fans.root(c)].try_normalize().unwrap_or(unit[c / 3])).collect()
}

/// For every face corner, the face's unit normal times the corner's angle.
fn corner_angle_weights(mesh: &Mesh, unit: &[Vec3]) -> Vec<Vec3> {
    mesh.faces
        .iter()
        .zip(unit)
        .flat_map(|(f, n)| {
            let p = f.map(|i| mesh.positions[i as usize]);
            (0..3).map(move |k| {
                let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                *n * a.dot(b).clamp(-1.0, 1.0).acos()
            })
        })
        .collect()
}

/// Disjoint sets of indices with path halving.
struct UnionFind(Vec<usize>);

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }

    fn root(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }

    fn join(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.root(a), self.root(b));
        // The smaller index is the root, so roots do not depend on the join order.
        self.0[ra.max(rb)] = ra.min(rb);
    }
}
