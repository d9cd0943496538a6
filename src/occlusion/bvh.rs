//! Rays against the mesh: a binary bounding volume hierarchy from obvhs (PLOC with
//! reinsertion; ARCHITECTURE.md says why), built once per prepared mesh. The CPU traverses it
//! collapsed to four children a node (`occlusion/wide.rs`), or with obvhs itself; the GPU
//! traverses the binary tree flattened for `occlusion.wgsl`.

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::bvh2::Bvh2;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use std::sync::OnceLock;
use std::time::Duration;

/// The deepest binary tree the GPU's traversal stack holds (`STACK` in occlusion.wgsl, less
/// the two slots a visit pushes).
pub const GPU_DEPTH: usize = 62;

/// A triangle as the ray test reads it: a corner and the two edges from it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Edges {
    pub(super) v0: Vec3A,
    pub(super) e1: Vec3A,
    pub(super) e2: Vec3A,
}

impl Edges {
    fn new(t: &Triangle) -> Edges {
        Edges { v0: t.v0, e1: t.v1 - t.v0, e2: t.v2 - t.v0 }
    }

    /// Möller–Trumbore from either side: whether the ray hits in (0, reach). The same
    /// arithmetic as `hits` in occlusion.wgsl.
    #[inline(always)]
    pub(super) fn hits(&self, o: Vec3A, d: Vec3A, reach: f32) -> bool {
        self.meets(o, d).is_some_and(|(t, _)| t > 0.0 && t < reach)
    }

    /// Where the line o + t d meets the triangle: t and the barycentrics of v1 and v2.
    #[inline(always)]
    fn meets(&self, o: Vec3A, d: Vec3A) -> Option<(f32, [f32; 2])> {
        let p = d.cross(self.e2);
        let det = self.e1.dot(p);
        if det.abs() < 1e-20 {
            return None;
        }
        let f = 1.0 / det;
        let s = o - self.v0;
        let u = f * s.dot(p);
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let q = s.cross(self.e1);
        let v = f * d.dot(q);
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        Some((f * self.e2.dot(q), [u, v]))
    }
}

/// 1/d with components of d nearer zero than 1e-20 (±0 included) taken as ±1e-20, so that
/// a slab test meets no 0 · ∞ (a NaN that SSE's min and max would turn into a missed box).
/// `safe_recip` in occlusion.wgsl is the same.
pub(super) fn safe_recip(d: Vec3A) -> Vec3A {
    let tiny = |x: f32| if x.abs() < 1e-20 { 1e-20f32.copysign(x) } else { x };
    Vec3A::new(tiny(d.x), tiny(d.y), tiny(d.z)).recip()
}

/// How much each triangle's box grows on every side, as a fraction of the bounding radius:
/// a triangle in an axis-aligned plane (every CAD model has them) has a box of zero
/// thickness, which a slab test meets only where its rounding allows.
pub const BOX_PADDING: f32 = 1e-6;

/// The boxes the trees are built on: each triangle's, grown by [`BOX_PADDING`].
fn boxes(tris: &[Triangle], radius: f32) -> Vec<Aabb> {
    let pad = Vec3A::splat(BOX_PADDING * radius.max(f32::MIN_POSITIVE));
    tris.iter()
        .map(|t| {
            let b = obvhs::Boundable::aabb(t);
            Aabb { min: b.min - pad, max: b.max + pad }
        })
        .collect()
}

/// Where a ray met the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray.
    pub t: f32,
    /// The face (index into the mesh's faces).
    pub face: u32,
    /// Barycentric weights of the face's second and third corners.
    pub bary: [f32; 2],
}

/// The triangles of a mesh in a BVH.
pub struct Bvh {
    tree: Bvh2,
    wide: super::wide::Wide,
    /// The triangles in the order of the tree's leaves.
    tris: Vec<Edges>,
    gpu: OnceLock<GpuLayout>,
    /// Half the diagonal of the mesh's bounding box.
    pub radius: f32,
}

/// The binary tree as occlusion.wgsl reads it: two `vec4` a node ((min, count), (max, index),
/// count and index as bits; count 0 an inner node whose children are index and index + 1),
/// three a triangle (v0, e1, e2) in leaf order.
pub struct GpuLayout {
    /// The nodes, root first.
    pub nodes: Vec<[f32; 4]>,
    /// The triangles.
    pub tris: Vec<[f32; 4]>,
    /// The tree's depth (a leaf under the root: 2).
    pub depth: usize,
}

impl Bvh {
    /// The BVH of the triangles `faces` of `positions` (obvhs's fast preset: for occlusion
    /// rays it traverses as fast as the medium one, BENCHMARKS.md).
    pub fn build(positions: &[Vec3], faces: &[[u32; 3]]) -> Bvh {
        let source: Vec<Triangle> = faces
            .iter()
            .map(|f| {
                let p = f.map(|i| Vec3A::from(positions[i as usize]));
                Triangle { v0: p[0], v1: p[1], v2: p[2] }
            })
            .collect();
        // The points faces use (as the camera and the placement see the model).
        let used: Vec<Vec3> = faces.iter().flatten().map(|&i| positions[i as usize]).collect();
        let radius = super::bounding_radius(&used);
        let tree = match source.is_empty() {
            true => Bvh2::default(),
            false => {
                build_bvh2(&boxes(&source, radius), BvhBuildParams::fast_build(), &mut Duration::default())
            }
        };
        let tris: Vec<Edges> =
            tree.primitive_indices.iter().map(|&i| Edges::new(&source[i as usize])).collect();
        Bvh { wide: super::wide::Wide::new(&tree), tree, tris, gpu: OnceLock::new(), radius }
    }

    /// Whether the ray from `o` along unit `d` meets a triangle before `reach` (which may be
    /// infinite).
    pub fn occluded(&self, o: Vec3, d: Vec3, reach: f32) -> bool {
        if self.tris.is_empty() {
            return false;
        }
        let (o, d) = (Vec3A::from(o), Vec3A::from(d));
        // The four-wide tree where its SSE test exists and its stack holds it (15–20 %
        // faster, BENCHMARKS.md); else obvhs's own traversal of the binary tree.
        if cfg!(target_arch = "x86_64") && self.wide.fits() {
            return self.wide.occluded(&self.tris, o, d, reach);
        }
        let ray = Ray::new(o, d, 0.0, reach);
        let hit = |_: &Ray, id: usize| if self.tris[id].hits(o, d, reach) { 0.0 } else { f32::INFINITY };
        !self.tree.ray_traverse_miss(ray, hit)
    }

    /// The first triangle the ray from `o` along unit `d` meets before `reach`.
    pub fn closest(&self, o: Vec3, d: Vec3, reach: f32) -> Option<Hit> {
        if self.tris.is_empty() {
            return None;
        }
        let (o, d) = (Vec3A::from(o), Vec3A::from(d));
        let mut hit = RayHit::none();
        let test = |_: &Ray, id: usize| match self.tris[id].meets(o, d) {
            Some((t, _)) if t > 0.0 && t < reach => t,
            _ => f32::INFINITY,
        };
        // The winner's barycentrics are computed again: cheaper than keeping every
        // candidate's.
        if !self.tree.ray_traverse(Ray::new(o, d, 0.0, reach), &mut hit, test) {
            return None;
        }
        let id = hit.primitive_id as usize;
        let (t, bary) = self.tris[id].meets(o, d)?;
        Some(Hit { t, face: self.tree.primitive_indices[id], bary })
    }

    /// The tree as the GPU reads it, laid out on first use.
    pub fn gpu_layout(&self) -> &GpuLayout {
        self.gpu.get_or_init(|| {
            let word = |x: u32| f32::from_bits(x);
            let nodes = self
                .tree
                .nodes
                .iter()
                .flat_map(|n| {
                    let (lo, hi) = (n.aabb.min, n.aabb.max);
                    [[lo.x, lo.y, lo.z, word(n.prim_count)], [hi.x, hi.y, hi.z, word(n.first_index)]]
                })
                .collect();
            let tris =
                self.tris.iter().flat_map(|e| [e.v0, e.e1, e.e2].map(|v| v.extend(0.0).to_array())).collect();
            let depth = if self.tree.nodes.is_empty() { 0 } else { self.tree.depth(0) };
            GpuLayout { nodes, tris, depth }
        })
    }

    /// Triangles in the tree.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// Whether it holds no triangle.
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_traversals_find_what_brute_force_finds() {
        // A lumpy sphere and a floor in an axis-aligned plane touching it: rays from points
        // just off both surfaces (as occlusion casts them), in every direction.
        let mut mesh = crate::scene::procedural::sculpture(24);
        let n = mesh.positions.len() as u32;
        let s = 3.0;
        mesh.positions.extend([
            Vec3::new(-s, -1.0, -s),
            Vec3::new(s, -1.0, -s),
            Vec3::new(s, -1.0, s),
            Vec3::new(-s, -1.0, s),
        ]);
        mesh.faces.extend([[n, n + 1, n + 2], [n, n + 2, n + 3]]);
        let bvh = Bvh::build(&mesh.positions, &mesh.faces);
        assert!(bvh.wide.fits());
        let (mut hits, mut rays) = (0, 0);
        for i in 0..4000u32 {
            let u = super::super::sample(super::super::pixel_start(i, 7, 3), i);
            let dir = super::super::cosine_dir(Vec3::new(0.3, 0.9, -0.3).normalize(), u);
            let o = if i % 2 == 0 {
                let t = mesh.faces[(i as usize * 7919) % (mesh.faces.len() - 2)];
                let [a, b, c] = t.map(|k| mesh.positions[k as usize]);
                (a + b + c) / 3.0 + (b - a).cross(c - a).normalize_or_zero() * 1e-4
            } else {
                Vec3::new(u.x * 4.0 - 2.0, -1.0 + 1e-5, u.y * 4.0 - 2.0)
            };
            for reach in [f32::INFINITY, 0.3] {
                let (o3, d3) = (Vec3A::from(o), Vec3A::from(dir));
                let brute = bvh.tris.iter().any(|t| t.hits(o3, d3, reach));
                let wide = bvh.wide.occluded(&bvh.tris, o3, d3, reach);
                let ray = Ray::new(o3, d3, 0.0, reach);
                let narrow = !bvh.tree.ray_traverse_miss(ray, |_, id| {
                    if bvh.tris[id].hits(o3, d3, reach) {
                        0.0
                    } else {
                        f32::INFINITY
                    }
                });
                assert_eq!((wide, narrow), (brute, brute), "ray {i} from {o} along {dir}, reach {reach}");
                // The nearest hit, against the nearest of all triangles.
                let nearest = (0..mesh.faces.len())
                    .filter_map(|f| {
                        let [a, b, c] = mesh.faces[f].map(|k| mesh.positions[k as usize].into());
                        let e = Edges::new(&Triangle { v0: a, v1: b, v2: c });
                        e.meets(o3, d3).filter(|&(t, _)| t > 0.0 && t < reach).map(|(t, _)| (t, f))
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                let closest = bvh.closest(o, dir, reach);
                assert_eq!(closest.is_some(), brute, "ray {i}: closest hit against any hit");
                if let (Some(h), Some((t, f))) = (closest, nearest) {
                    assert!((h.t - t).abs() <= 1e-6 * t.max(1.0), "ray {i}: t {} against {t}", h.t);
                    let [a, b, c] = mesh.faces[h.face as usize].map(|k| mesh.positions[k as usize]);
                    let p = a + (b - a) * h.bary[0] + (c - a) * h.bary[1];
                    assert!((p - (o + dir * h.t)).length() < 1e-4, "ray {i}: face {} (nearest {f})", h.face);
                }
                hits += brute as u32;
                rays += 1;
            }
        }
        assert!(hits > rays / 10 && hits < rays * 9 / 10, "{hits} of {rays} rays hit");
        // Directions with components of exactly ±0, from points off every axis plane.
        for (o, d) in [
            (Vec3::new(-0.3, 2.0, 0.2), Vec3::new(0.0, -1.0, 0.0)),
            (Vec3::new(0.25, 2.0, -0.1), Vec3::new(-0.0, -1.0, -0.0)),
            (Vec3::new(-2.5, -0.2, 0.05), Vec3::new(1.0, 0.0, -0.0)),
        ] {
            let (o, d) = (Vec3A::from(o), Vec3A::from(d.normalize()));
            let brute = bvh.tris.iter().any(|t| t.hits(o, d, f32::INFINITY));
            assert!(brute, "the test ray from {o} along {d} meets the model");
            assert!(bvh.wide.occluded(&bvh.tris, o, d, f32::INFINITY), "missed from {o} along {d}");
        }
    }
}
