//! Per-corner normals: angle-weighted smooth normals split at creases, the file's own, or
//! flat normals.

use super::mesh::{face_normal, Mesh};
use glam::Vec3;
use rayon::prelude::*;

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
        NormalMode::Auto { crease_angle: crate::settings::SceneSettings::default().crease_angle }
    }
}

/// One normal per face corner, `3 * faces.len()` entries, unit length.
pub fn corner_normals(mesh: &Mesh, mode: NormalMode) -> Vec<Vec3> {
    let face_n: Vec<Vec3> =
        mesh.faces.par_iter().map(|f| face_normal(&mesh.positions, f).normalize()).collect();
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
/// Vertex by vertex on all cores, each vertex's corners matched by their other ends, so
/// the work stays in cache (no global edge map: 3.3M triangles in about half a second).
fn smooth(mesh: &Mesh, unit: &[Vec3], crease_angle: f32) -> Vec<Vec3> {
    let weights = corner_angle_weights(mesh, unit);
    let (start, around) = corners_around(mesh);
    let fan = |v: usize| {
        let corners = &around[start[v] as usize..start[v + 1] as usize];
        vertex_fans(mesh, unit, &weights, v as u32, corners, crease_angle)
    };
    let by_slot: Vec<Vec3> = (0..mesh.positions.len()).into_par_iter().flat_map_iter(fan).collect();
    let mut out = vec![Vec3::ZERO; weights.len()];
    around.iter().zip(by_slot).for_each(|(&c, n)| out[c as usize] = n);
    out
}

/// The normals of `corners` (all at vertex `v`, in corner order): two corners are in one
/// fan when their faces share an edge from `v` that only they share, bent by no more than
/// `crease_angle` and not a recorded crease. Sums run in corner order: deterministic.
fn vertex_fans(
    mesh: &Mesh,
    unit: &[Vec3],
    weights: &[Vec3],
    v: u32,
    corners: &[u32],
    crease_angle: f32,
) -> smallvec::SmallVec<[Vec3; 8]> {
    let cos_limit = crease_angle.to_radians().cos();
    // (the edge's other end, which corner) for both edges of each corner from v.
    let mut ends: smallvec::SmallVec<[(u32, usize); 16]> = smallvec::SmallVec::new();
    for (i, &c) in corners.iter().enumerate() {
        let (f, k) = (mesh.faces[c as usize / 3], c as usize % 3);
        ends.extend([(f[(k + 1) % 3], i), (f[(k + 2) % 3], i)]);
    }
    ends.sort_unstable();
    let mut fans = UnionFind::new(corners.len());
    for edge in ends.chunk_by(|a, b| a.0 == b.0) {
        let &[(w, i), (_, j)] = edge else { continue }; // a boundary or non-manifold edge
        let (fi, fj) = (corners[i] as usize / 3, corners[j] as usize / 3);
        let bent = crease_angle < 180.0 && unit[fi].dot(unit[fj]) < cos_limit;
        if !bent && !mesh.is_crease(v, w) {
            fans.join(i, j);
        }
    }
    let mut sum: smallvec::SmallVec<[Vec3; 8]> = smallvec::smallvec![Vec3::ZERO; corners.len()];
    for (i, &c) in corners.iter().enumerate() {
        sum[fans.root(i)] += weights[c as usize];
    }
    (0..corners.len())
        .map(|i| sum[fans.root(i)].try_normalize().unwrap_or(unit[corners[i] as usize / 3]))
        .collect()
}

/// The corners at each vertex (`around[start[v]..start[v + 1]]`), in corner order.
fn corners_around(mesh: &Mesh) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; mesh.positions.len() + 1];
    mesh.faces.iter().flatten().for_each(|&v| start[v as usize + 1] += 1);
    (0..mesh.positions.len()).for_each(|v| start[v + 1] += start[v]);
    let mut fill = start.clone();
    let mut around = vec![0u32; mesh.faces.len() * 3];
    for (c, &v) in mesh.faces.iter().flatten().enumerate() {
        around[fill[v as usize] as usize] = c as u32;
        fill[v as usize] += 1;
    }
    (start, around)
}

/// For every face corner, the face's unit normal times the corner's angle.
fn corner_angle_weights(mesh: &Mesh, unit: &[Vec3]) -> Vec<Vec3> {
    mesh.faces
        .par_iter()
        .zip(unit)
        .flat_map_iter(|(f, n)| {
            let p = f.map(|i| mesh.positions[i as usize]);
            (0..3).map(move |k| {
                let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                *n * a.dot(b).clamp(-1.0, 1.0).acos()
            })
        })
        .collect()
}

/// Disjoint sets of the corners at one vertex, with path halving.
struct UnionFind(smallvec::SmallVec<[usize; 16]>);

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
