//! Loop subdivision with sharp creases: coarse meshes become smooth limit surfaces, so the
//! descriptor shows the shape rather than the triangles (Section 7 of the paper names this
//! limitation; subdividing is its suggested fix). Edges whose dihedral angle exceeds the
//! crease angle, boundary edges and non-manifold edges stay sharp (Hoppe et al. 1994 rules).

use super::mesh::{face_normal, Mesh};
use glam::Vec3;
use std::collections::HashMap;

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

#[derive(Clone, Copy)]
struct Edge {
    faces: u32,
    /// Vertices opposite the edge in its first two faces.
    opposite: [u32; 2],
    first_face: u32,
    sharp: bool,
    new_vertex: u32,
}

/// One level of Loop subdivision; edges sharper than `crease_angle` (degrees) stay creases.
pub fn loop_once(mesh: &Mesh, crease_angle: f32) -> Mesh {
    let nv = mesh.positions.len();
    let normals: Vec<Vec3> =
        mesh.faces.iter().map(|f| face_normal(&mesh.positions, f).normalize_or_zero()).collect();
    let mut edges: HashMap<(u32, u32), Edge> = HashMap::with_capacity(mesh.faces.len() * 3 / 2);
    for (fi, f) in mesh.faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b, c) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert(Edge {
                faces: 0,
                opposite: [c, c],
                first_face: fi as u32,
                sharp: false,
                new_vertex: 0,
            });
            if e.faces == 1 {
                e.opposite[1] = c;
                let cos = normals[e.first_face as usize].dot(normals[fi]);
                e.sharp = cos < crease_angle.to_radians().cos();
            }
            e.faces += 1;
        }
    }
    let mut positions = mesh.positions.clone();
    let mut colors = mesh.colors.clone();
    // Odd (edge) vertices.
    let mut keys: Vec<(u32, u32)> = edges.keys().copied().collect();
    keys.sort_unstable(); // deterministic vertex order
    for key in &keys {
        let e = edges.get_mut(key).expect("key from the map");
        e.sharp |= e.faces != 2;
        let (a, b) = (mesh.positions[key.0 as usize], mesh.positions[key.1 as usize]);
        let p = if e.sharp {
            (a + b) * 0.5
        } else {
            let (c, d) = (mesh.positions[e.opposite[0] as usize], mesh.positions[e.opposite[1] as usize]);
            (a + b) * 0.375 + (c + d) * 0.125
        };
        e.new_vertex = positions.len() as u32;
        positions.push(p);
        if let Some(c) = &mut colors {
            let m = (c[key.0 as usize] + c[key.1 as usize]) * 0.5;
            c.push(m);
        }
    }
    // Even (old) vertices.
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); nv];
    let mut crease: Vec<Vec<u32>> = vec![Vec::new(); nv];
    // Sorted keys, not the map's random order: the sums below must not depend on it.
    for &(a, b) in &keys {
        let e = &edges[&(a, b)];
        ring[a as usize].push(b);
        ring[b as usize].push(a);
        if e.sharp {
            crease[a as usize].push(b);
            crease[b as usize].push(a);
        }
    }
    for v in 0..nv {
        let p = mesh.positions[v];
        positions[v] = match crease[v].len() {
            2 => {
                p * 0.75
                    + (mesh.positions[crease[v][0] as usize] + mesh.positions[crease[v][1] as usize]) * 0.125
            }
            0 | 1 if !ring[v].is_empty() => {
                let n = ring[v].len() as f32;
                let beta = if ring[v].len() == 3 { 3.0 / 16.0 } else { 3.0 / (8.0 * n) };
                let sum: Vec3 = ring[v].iter().map(|&u| mesh.positions[u as usize]).sum();
                p * (1.0 - n * beta) + sum * beta
            }
            _ => p, // a corner (three or more creases) or an isolated vertex stays put
        };
    }
    let mid = |a: u32, b: u32| edges[&(a.min(b), a.max(b))].new_vertex;
    let mut faces = Vec::with_capacity(mesh.faces.len() * 4);
    for &[a, b, c] in &mesh.faces {
        let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
        faces.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    Mesh { positions, faces, normals: None, colors }
}

/// `levels` rounds of [`loop_once`].
pub fn subdivide(mesh: &Mesh, levels: u32, crease_angle: f32) -> Mesh {
    let mut out = mesh.clone();
    for _ in 0..levels {
        out = loop_once(&out, crease_angle);
    }
    out
}
