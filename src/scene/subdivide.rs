//! Loop subdivision with sharp creases: coarse meshes become smooth limit surfaces, so the
//! descriptor shows the shape rather than the triangles (Section 7 of the paper names this
//! limitation; subdividing is its suggested fix). The rules of Hoppe et al. 1994 keep what a
//! designer drew: edges whose dihedral angle exceeds the crease angle, edges the file's
//! normals mark as creases, boundary and non-manifold edges stay sharp (their new vertices
//! are midpoints, and a vertex on two of them moves only along them); a vertex where sharp
//! edges turn by more than the crease angle, or where three or more meet, is a corner and
//! stays put. Inside a plane (coplanar faces) edges split at their midpoints and vertices
//! stay. So a cube stays a cube, an open square keeps its corners, and a flat-faced model
//! keeps its surface and outline exactly.

use super::mesh::{face_normal, Edges, Mesh};
use glam::Vec3;

/// How much to subdivide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Subdivide {
    /// Until one more level would pass [`AUTO_TRIANGLES`] triangles (at most 3 levels).
    Auto,
    /// Exactly this many levels (0: none).
    Levels(u32),
}

/// Auto subdivision stops before the mesh would exceed this many triangles.
pub const AUTO_TRIANGLES: usize = 100_000;

impl Subdivide {
    /// The number of levels for a mesh of `triangles`.
    pub fn levels(self, triangles: usize) -> u32 {
        match self {
            Subdivide::Levels(n) => n,
            Subdivide::Auto => {
                (0..3).take_while(|&k| triangles * 4usize.pow(k + 1) <= AUTO_TRIANGLES).count() as u32
            }
        }
    }
}

/// Faces whose unit normals agree this closely (cosine) are coplanar: inside a plane,
/// subdivision splits at midpoints and moves nothing.
const COPLANAR_COS: f32 = 1.0 - 1e-6;

/// One edge of the mesh being subdivided.
struct Edge {
    key: (u32, u32),
    /// Vertices opposite the edge, when exactly two faces share it.
    opposite: Option<[u32; 2]>,
    sharp: bool,
    /// Its two faces lie in one plane.
    flat: bool,
}

/// The edges of `mesh` in sorted order (deterministic sums), each marked sharp when it is a
/// boundary, non-manifold, a recorded crease or bent by more than `crease_angle` degrees.
fn classify_edges(mesh: &Mesh, all: &Edges, crease_angle: f32) -> Vec<Edge> {
    let unit: Vec<Vec3> =
        mesh.faces.iter().map(|f| face_normal(&mesh.positions, f).normalize_or_zero()).collect();
    let cos_limit = crease_angle.to_radians().cos();
    all.iter()
        .map(|(key, sides)| {
            let opposite = (sides.len() == 2).then(|| [0, 1].map(|s| sides[s].opposite(&mesh.faces)));
            let cos =
                if let [s, t] = sides[..] { unit[s.face as usize].dot(unit[t.face as usize]) } else { -1.0 };
            let sharp = opposite.is_none() || cos < cos_limit || mesh.is_crease(key.0, key.1);
            Edge { key, opposite, sharp, flat: !sharp && cos >= COPLANAR_COS }
        })
        .collect()
}

/// Where an old vertex moves: the smooth rule inside, the crease rule along two sharp edges
/// that continue each other, nowhere at a corner or inside a plane (`flat`: all its edges
/// are flat). Loop's rules keep a plane's points in the plane but not inside its outline: at
/// a concave corner of a planar face they would fold triangles over the edge.
fn even_vertex(mesh: &Mesh, v: usize, ring: &[u32], sharp: &[u32], flat: bool, cos_corner: f32) -> Vec3 {
    let p = mesh.positions[v];
    let at = |u: u32| mesh.positions[u as usize];
    match sharp.len() {
        0 if flat => p,
        0 | 1 if !ring.is_empty() => {
            let n = ring.len() as f32;
            let beta = if ring.len() == 3 { 3.0 / 16.0 } else { 3.0 / (8.0 * n) };
            let sum: Vec3 = ring.iter().map(|&u| at(u)).sum();
            p * (1.0 - n * beta) + sum * beta
        }
        2 => {
            let (a, b) = (at(sharp[0]), at(sharp[1]));
            // The turn between the incoming and the outgoing edge.
            let turn = (p - a).normalize_or_zero().dot((b - p).normalize_or_zero());
            if turn < cos_corner {
                p
            } else {
                p * 0.75 + (a + b) * 0.125
            }
        }
        _ => p, // three or more sharp edges, or an isolated vertex
    }
}

/// One level of Loop subdivision; edges sharper than `crease_angle` (degrees) stay creases.
pub fn loop_once(mesh: &Mesh, crease_angle: f32) -> Mesh {
    let nv = mesh.positions.len();
    let all = mesh.edges();
    let edges = classify_edges(mesh, &all, crease_angle);
    let mut positions = mesh.positions.clone();
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); nv];
    let mut sharp: Vec<Vec<u32>> = vec![Vec::new(); nv];
    let mut flat = vec![true; nv];
    let mut creases = Vec::new();
    // Odd (edge) vertices, numbered after the old ones in edge order.
    for (k, e) in edges.iter().enumerate() {
        let (a, b) = e.key;
        let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
        positions.push(match e.opposite {
            Some([c, d]) if !e.sharp && !e.flat => {
                (pa + pb) * 0.375 + (mesh.positions[c as usize] + mesh.positions[d as usize]) * 0.125
            }
            _ => (pa + pb) * 0.5,
        });
        ring[a as usize].push(b);
        ring[b as usize].push(a);
        flat[a as usize] &= e.flat;
        flat[b as usize] &= e.flat;
        if e.sharp {
            sharp[a as usize].push(b);
            sharp[b as usize].push(a);
            let m = (nv + k) as u32;
            creases.extend([(a, m), (b, m)]);
        }
    }
    let cos_corner = crease_angle.to_radians().cos();
    for v in 0..nv {
        positions[v] = even_vertex(mesh, v, &ring[v], &sharp[v], flat[v], cos_corner);
    }
    let mid = |f: usize, k: usize| nv as u32 + all.index[3 * f + k];
    let mut faces = Vec::with_capacity(mesh.faces.len() * 4);
    for (f, &[a, b, c]) in mesh.faces.iter().enumerate() {
        let (ab, bc, ca) = (mid(f, 0), mid(f, 1), mid(f, 2));
        faces.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    creases.sort_unstable();
    let colors = mesh.colors.as_ref().map(|c| c.iter().flat_map(|&corners| split_corners(corners)).collect());
    // Positions moved: the file's normals no longer fit; they are made anew, split at the
    // creases carried over.
    Mesh { positions, faces, normals: None, colors, creases }
}

/// A face's corner values for its four children, interpolated at the edge midpoints (in the
/// face order of [`loop_once`]).
fn split_corners([a, b, c]: [Vec3; 3]) -> [[Vec3; 3]; 4] {
    let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
    [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
}

/// `levels` rounds of [`loop_once`].
pub fn subdivide(mesh: &Mesh, levels: u32, crease_angle: f32) -> Mesh {
    match levels {
        0 => mesh.clone(),
        _ => (1..levels).fold(loop_once(mesh, crease_angle), |m, _| loop_once(&m, crease_angle)),
    }
}
