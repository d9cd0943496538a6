//! Procedural meshes: the built-in default model and analytic test surfaces.

use super::mesh::{IndexedMesh, Mesh};
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// The built-in default model: a sculpted sphere with features at three scales (lobes,
/// ridges, fine bumps), so a curvature view of it shows concave and convex regions of
/// every size. `n` quads per cube-face edge gives `12 n²` triangles.
pub fn sculpture(n: u32) -> Mesh {
    let mut mesh = cube_sphere(n);
    for p in &mut mesh.positions {
        let d = p.normalize();
        *p = d * sculpture_radius(d);
    }
    mesh
}

/// Radius of the sculpture in direction `d` (unit).
fn sculpture_radius(d: Vec3) -> f32 {
    // Coarse: four lobes of different sizes.
    let lobes = [
        (Vec3::new(0.0, 1.0, 0.2), 0.30, 5.0),
        (Vec3::new(0.8, -0.4, 0.4), 0.22, 7.0),
        (Vec3::new(-0.7, -0.3, 0.6), 0.18, 9.0),
        (Vec3::new(0.1, -0.9, -0.6), 0.25, 6.0),
    ];
    let coarse: f32 =
        lobes.iter().map(|&(a, h, k)| h * (-(d - a.normalize()).length_squared() * k).exp()).sum();
    // Medium: twisted ridges about the vertical axis.
    let ang = d.z.atan2(d.x) + 2.0 * d.y;
    let medium = 0.035 * (7.0 * ang).sin() * (1.0 - d.y * d.y);
    // Fine: small bumps.
    let fine = 0.010 * (23.0 * d.x).sin() * (21.0 * d.y).sin() * (25.0 * d.z).sin();
    0.8 + coarse + medium + fine
}

/// A unit sphere made of six subdivided cube faces, welded along the seams.
pub fn cube_sphere(n: u32) -> Mesh {
    let n = n.max(1);
    let mut index: HashMap<[i32; 3], u32> = HashMap::new();
    let mut mesh = Mesh::default();
    let axes = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (-Vec3::X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (-Vec3::Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (-Vec3::Z, Vec3::Y, Vec3::X),
    ];
    let ni = n as i32;
    for (normal, a, b) in axes {
        let mut vid = |i: i32, j: i32| -> u32 {
            // Integer lattice key on the cube [-n, n]^3 makes seam vertices identical.
            let p = normal * ni as f32 + a * (2 * i - ni) as f32 + b * (2 * j - ni) as f32;
            let key = [p.x.round() as i32, p.y.round() as i32, p.z.round() as i32];
            *index.entry(key).or_insert_with(|| {
                mesh.positions.push(cube_to_sphere(p / ni as f32));
                (mesh.positions.len() - 1) as u32
            })
        };
        let mut quads = Vec::new();
        for i in 0..ni {
            for j in 0..ni {
                quads.push([vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)]);
            }
        }
        for [q0, q1, q2, q3] in quads {
            mesh.faces.push([q0, q1, q2]);
            mesh.faces.push([q0, q2, q3]);
        }
    }
    orient_outwards(&mut mesh);
    mesh
}

/// Maps a point of the cube [-1, 1]^3 to the unit sphere with even spacing.
fn cube_to_sphere(p: Vec3) -> Vec3 {
    let (x2, y2, z2) = (p.x * p.x, p.y * p.y, p.z * p.z);
    Vec3::new(
        p.x * (1.0 - y2 / 2.0 - z2 / 2.0 + y2 * z2 / 3.0).sqrt(),
        p.y * (1.0 - z2 / 2.0 - x2 / 2.0 + z2 * x2 / 3.0).sqrt(),
        p.z * (1.0 - x2 / 2.0 - y2 / 2.0 + x2 * y2 / 3.0).sqrt(),
    )
}

/// Makes every face of a star-shaped mesh around the origin wind counter-clockwise outwards.
fn orient_outwards(mesh: &mut Mesh) {
    for f in &mut mesh.faces {
        let [a, b, c] = f.map(|i| mesh.positions[i as usize]);
        if (b - a).cross(c - a).dot(a + b + c) < 0.0 {
            f.swap(1, 2);
        }
    }
}

/// A grid of `nu` x `nv` quads from a parametrisation of [0, 1]² that returns each vertex's
/// position and exact normal.
pub fn grid(nu: u32, nv: u32, f: impl Fn(f32, f32) -> (Vec3, Vec3)) -> Mesh {
    let mut mesh = IndexedMesh::default();
    let mut normals = Vec::new();
    for j in 0..=nv {
        for i in 0..=nu {
            let (p, n) = f(i as f32 / nu as f32, j as f32 / nv as f32);
            mesh.positions.push(p);
            normals.push(n.normalize());
        }
    }
    let row = nu + 1;
    for j in 0..nv {
        for i in 0..nu {
            let v = j * row + i;
            mesh.faces.push([v, v + 1, v + row + 1]);
            mesh.faces.push([v, v + row + 1, v + row]);
        }
    }
    mesh.normals = Some(normals);
    mesh.into_mesh(Path::new("procedural grid")).expect("a grid of at least one quad has faces")
}

/// A height field `z = height(x, y)` over `[-half, half]²` with `n` quads a side and
/// exact vertex normals from `gradient`. Used by tests as an analytic surface.
pub fn height_field(
    n: u32,
    half: f32,
    height: impl Fn(Vec2) -> f32,
    gradient: impl Fn(Vec2) -> Vec2,
) -> Mesh {
    grid(n, n, |u, v| {
        let q = (Vec2::new(u, v) * 2.0 - Vec2::ONE) * half;
        let g = gradient(q);
        (q.extend(height(q)), Vec3::new(-g.x, -g.y, 1.0))
    })
}

/// A UV sphere of radius `r` at `center` with exact normals (for silhouette tests).
pub fn uv_sphere(center: Vec3, r: f32, rings: u32, segments: u32) -> Mesh {
    let mut mesh = IndexedMesh::default();
    let mut normals = Vec::new();
    for i in 0..=rings {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let ph = std::f32::consts::TAU * j as f32 / segments as f32;
            let d = Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
            mesh.positions.push(center + d * r);
            normals.push(d);
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let v = i * row + j;
            mesh.faces.push([v, v + row + 1, v + 1]);
            mesh.faces.push([v, v + row, v + row + 1]);
        }
    }
    mesh.normals = Some(normals);
    // Welding closes the seam and the poles; their collapsed triangles are dropped.
    mesh.into_mesh(Path::new("procedural sphere")).expect("a sphere of at least two rings has faces")
}
