//! **occlusion** (Section 6.1, the off-line renderer): ambient occlusion by rays against the
//! mesh, plain or warped, on the CPU ([`mod@cpu`], rayon over a [`bvh::Bvh`]) and on the GPU
//! ([`gpu`], the same BVH traversed in `shaders/occlusion.wgsl`).
//!
//! Plain AO at a surface point p with normal n is A = (1/π) ∫ V(ω) ⟨n·ω⟩ dω, V = 1 where the
//! ray from p along ω leaves the mesh (within the distance asked). Warped AO is Eq. 2 under a
//! uniform white sky with that visibility: each sky direction ℓ' lights p from W⁻¹(ℓ'),
//! weighted by J(ℓ'), and counts only where both ℓ' and W⁻¹(ℓ') lie above the surface:
//! A' = (1/π) ∫ V(W⁻¹ℓ') ⟨n·W⁻¹ℓ'⟩ J(ℓ') dℓ'. With ω = W⁻¹(ℓ'), dω = J dℓ' (J is the
//! Jacobian of W⁻¹), so A' = (1/π) ∫ V(ω) ⟨n·ω⟩ [n·W(ω) > 0] dω: the cosine-weighted rays of
//! plain AO, where a ray whose warped light direction W(ω) falls below the horizon is dark.
//! Sampling that form has bounded weights (the direct form's J ⟨n·W⁻¹ℓ'⟩ / ⟨n·ℓ'⟩ grows
//! without bound at the horizon), and at α = 0 (W the identity) it casts the same rays as
//! plain AO and gives its bits. Concave regions seen head on lose their grazing rays (up to a
//! quarter of the cosine weight at λ = tan 60°): the warp deepens AO's own cue.
//!
//! Samples follow a per-pixel R2 sequence (Roberts 2018, additive recurrences in 32-bit
//! integers, so the CPU and the GPU make the same numbers) with a random start from a hash of
//! the output pixel and the seed: the supersamples of one output pixel share its sequence,
//! and a tile computes what the whole frame does.

pub mod bvh;
pub mod cpu;
pub mod gpu;
mod wide;

use crate::error::{Error, Result};
use crate::scene::{Camera, Projection};
use crate::warping::{self, Frame};
use glam::{Mat3, Vec2, Vec3};

/// What the occlusion stage computes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Occlusion {
    /// No rays: every point is open to the sky.
    #[default]
    Off,
    /// Ambient occlusion (cosine-weighted visibility).
    Plain,
    /// Ambient occlusion under the warp of Eq. 2 (Figure 9).
    Warped,
}

/// How far an occluder counts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Distance {
    /// Any distance.
    #[default]
    Unbounded,
    /// Up to this fraction of the model's bounding radius.
    Radius(f32),
}

/// The occlusion of a render.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OcclusionParams {
    /// Off, plain or warped.
    pub mode: Occlusion,
    /// Rays per output pixel, spread over its supersamples (at least one each).
    pub samples: u32,
    /// How far occluders count.
    pub distance: Distance,
    /// Seed of the sample sequence.
    pub seed: u32,
}

impl OcclusionParams {
    /// Checks the numbers against their declared ranges.
    pub fn check(&self) -> Result<()> {
        if self.mode == Occlusion::Off {
            return Ok(());
        }
        crate::settings::check_range("occlusion.samples", self.samples)?;
        if let Distance::Radius(d) = self.distance {
            crate::settings::check_range("occlusion.distance", d)?;
        }
        Ok(())
    }

    /// Rays each pixel of a frame supersampled `k` times casts.
    pub fn rays_per_sample(&self, k: u32) -> u32 {
        self.samples.div_ceil(k * k).max(1)
    }
}

/// Golden-ratio steps of the R2 sequence in 32-bit fixed point: 2³²/φ₂ and 2³²/φ₂², φ₂ the
/// plastic number (the real root of x³ = x + 1).
pub const R2_STEPS: [u32; 2] = [3242174889, 2447445414];

/// PCG's output hash (O'Neill 2014, as in Jarzynski and Olano 2020): one 32-bit word to
/// another, well mixed; `occlusion.wgsl` has the same function.
pub fn hash(x: u32) -> u32 {
    let state = x.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// The two random starts of output pixel (x, y)'s sequence.
pub fn pixel_start(x: u32, y: u32, seed: u32) -> [u32; 2] {
    let a = hash(x ^ hash(y ^ hash(seed)));
    [a, hash(a)]
}

/// Sample `i` of a sequence that starts at `start`, in [0, 1)² (24 bits each).
pub fn sample(start: [u32; 2], i: u32) -> Vec2 {
    let at = |c: usize| (start[c].wrapping_add(i.wrapping_mul(R2_STEPS[c])) >> 8) as f32 * (1.0 / 16777216.0);
    Vec2::new(at(0), at(1))
}

/// An orthonormal basis (t, b) with n (Duff et al. 2017: no branch but the sign).
pub fn basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), Vec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// A cosine-weighted direction about n from a sample u ∈ [0, 1)² (Malley's method: a
/// uniform point of the disc lifted to the hemisphere).
pub fn cosine_dir(n: Vec3, u: Vec2) -> Vec3 {
    let r = u.x.sqrt();
    let phi = std::f32::consts::TAU * u.y;
    let (t, b) = basis(n);
    let z = (1.0 - u.x).max(0.0).sqrt();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * z).normalize()
}

/// Whether the light direction of ray `l` lies above the surface under the warp (λ, frame):
/// W(l) in the frame {u, v, z}, back to view space, against n. Always true without warp.
pub fn lit_after_warp(n: Vec3, l: Vec3, frame: Frame, lam: Vec2) -> bool {
    lam == Vec2::ONE || n.dot(frame.to_view(warping::warp(frame.to_local(l), lam))) > 0.0
}

/// What a frame's rays need from its camera: view space to the mesh's (placed) world
/// space, and where each pixel's surface point lies.
#[derive(Clone, Copy, Debug)]
pub struct RayFrame {
    /// View to world rotation.
    pub world_from_view: Mat3,
    /// The eye in world space.
    pub eye: Vec3,
    /// Orthographic height of the image, or 0 for a perspective camera.
    pub ortho_height: f32,
    /// tan(fov_y / 2) of a perspective camera.
    pub tan_half: f32,
    /// The whole frame's size in pixels.
    pub frame: (u32, u32),
    /// Supersampling: frame pixels per output pixel along each axis.
    pub k: u32,
    /// World size of a pixel at depth d: d · footprint.0 + footprint.1.
    pub footprint: (f32, f32),
    /// How far occluders count, world units (infinite: any distance).
    pub reach: f32,
    /// Warp magnitude α (0 for plain AO).
    pub alpha: f32,
    /// Rays per frame pixel.
    pub rays: u32,
    /// Seed of the sequences.
    pub seed: u32,
}

/// The offset of ray origins along the normal, in pixels at the point's depth: the
/// rasterizer places a sample within 1/256 pixel (its subpixel grid), so a depth read back
/// lies within that of the surface along the normal; 1/16 pixel is sixteen times more, and
/// far too little to lose a contact shadow (tests/occlusion.rs: a plane and a sphere see no
/// occlusion of their own, a floor meets its wall).
pub const OFFSET_PIXELS: f32 = 1.0 / 16.0;

impl RayFrame {
    /// The rays of `camera`'s frame (supersampled `k` times) against a mesh of bounding
    /// `radius` (what `--ao-distance` is a fraction of), for `params` and warp magnitude
    /// `alpha` (0 for plain AO).
    pub fn new(camera: &Camera, k: u32, radius: f32, params: &OcclusionParams, alpha: f32) -> RayFrame {
        let world_from_view = Mat3::from_mat4(camera.view).transpose();
        let eye = camera.view.inverse().transform_point3(Vec3::ZERO);
        let (ortho_height, tan_half) = match camera.projection {
            Projection::Ortho { height } => (height, 0.0),
            Projection::Perspective { fov_y } => (0.0, (fov_y.to_radians() * 0.5).tan()),
        };
        let reach = match params.distance {
            Distance::Unbounded => f32::INFINITY,
            Distance::Radius(d) => d * radius,
        };
        RayFrame {
            world_from_view,
            eye,
            ortho_height,
            tan_half,
            frame: (camera.width, camera.height),
            k,
            footprint: camera.pixel_footprint(),
            reach,
            alpha: if params.mode == Occlusion::Warped { alpha } else { 0.0 },
            rays: params.rays_per_sample(k),
            seed: params.seed,
        }
    }

    /// The camera's rays for path tracing (`samples` and `reach` are the tracer's own):
    /// `camera`'s frame supersampled `k` times, warp magnitude `alpha`, sequences from `seed`.
    pub fn for_paths(camera: &Camera, k: u32, alpha: f32, seed: u32) -> RayFrame {
        RayFrame { alpha, seed, ..RayFrame::new(camera, k, 1.0, &OcclusionParams::default(), 0.0) }
    }

    /// The view-space point at linear depth `depth` through the centre of frame pixel (x, y).
    pub fn view_point(&self, x: u32, y: u32, depth: f32) -> Vec3 {
        let (w, h) = (self.frame.0 as f32, self.frame.1 as f32);
        let ndc = Vec2::new((x as f32 + 0.5) / w * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / h * 2.0);
        if self.ortho_height > 0.0 {
            let half = 0.5 * self.ortho_height;
            return Vec3::new(ndc.x * half * w / h, ndc.y * half, -depth);
        }
        Vec3::new(ndc.x * self.tan_half * w / h, ndc.y * self.tan_half, -1.0) * depth
    }

    /// The ray origin of frame pixel (x, y) in world space: its surface point moved off the
    /// surface along the (view-space) normal n, by [`OFFSET_PIXELS`] and the depth's own
    /// rounding.
    pub fn origin(&self, x: u32, y: u32, depth: f32, n: Vec3) -> Vec3 {
        let p = self.view_point(x, y, depth);
        let pixel = depth * self.footprint.0 + self.footprint.1;
        let offset = OFFSET_PIXELS * pixel + 4.0 * f32::EPSILON * depth;
        self.eye + self.world_from_view * (p + n * offset)
    }

    /// The sequence start and first index of frame pixel (x, y): its output pixel's
    /// sequence, interleaved over the supersamples.
    pub fn sequence(&self, x: u32, y: u32) -> ([u32; 2], u32, u32) {
        let k = self.k;
        let start = pixel_start(x / k, y / k, self.seed);
        (start, (y % k) * k + x % k, k * k)
    }

    /// The occlusion of one frame pixel with view-space normal n, depth and descriptor
    /// texel `curv` (κu, κv, ux, uy): the share of its cosine-weighted rays that leave the
    /// mesh (and, warped, whose light lies above the surface). `occluded(origin, dir, reach)`
    /// traces one world-space ray.
    pub fn pixel(
        &self,
        (x, y): (u32, u32),
        (n, depth): (Vec3, f32),
        curv: [f32; 4],
        mut occluded: impl FnMut(Vec3, Vec3, f32) -> bool,
    ) -> f32 {
        let origin = self.origin(x, y, depth, n);
        let (start, first, step) = self.sequence(x, y);
        let lam = warping::lambdas(self.alpha, curv[0], curv[1]);
        let frame = Frame { u: Vec2::new(curv[2], curv[3]) };
        let mut open = 0u32;
        for i in 0..self.rays {
            let l = cosine_dir(n, sample(start, first + i * step));
            if lit_after_warp(n, l, frame, lam) && !occluded(origin, self.world_from_view * l, self.reach) {
                open += 1;
            }
        }
        open as f32 / self.rays as f32
    }
}

/// The bounding radius of `points`: half the diagonal of their box (how `--ao-distance` is
/// measured).
pub fn bounding_radius(points: &[Vec3]) -> f32 {
    let (lo, hi) =
        points.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)));
    0.5 * (hi - lo).length()
}

/// The refusal for a subject without geometry.
pub fn needs_mesh() -> Error {
    Error::Invalid("--ao casts rays against a mesh: a normal image has no geometry to occlude".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_directions_have_the_cosine_law() {
        // Mean of n·ω over cosine-weighted ω is 2/3; the sequence covers the hemisphere.
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let start = pixel_start(3, 7, 1);
        let m = 4096;
        let (mut mean, mut below) = (0.0, 0);
        for i in 0..m {
            let d = cosine_dir(n, sample(start, i));
            assert!((d.length() - 1.0).abs() < 1e-5);
            below += (n.dot(d) <= 0.0) as u32;
            mean += n.dot(d) as f64 / m as f64;
        }
        assert_eq!(below, 0);
        assert!((mean - 2.0 / 3.0).abs() < 2e-3, "mean cosine {mean}");
    }

    #[test]
    fn the_sampled_form_is_eq_2_with_the_jacobian() {
        // Module doc: (1/π) ∫ V(W⁻¹ℓ') ⟨n·W⁻¹ℓ'⟩ J(ℓ') dℓ' over ℓ' above the surface equals
        // the cosine-weighted mean of V(ω) [n·W(ω) > 0]. Both estimated, for a tilted normal,
        // anisotropic λ and an occluder that hides the directions with x > 0.2 (without J
        // the direct form is 0.56 where both are 0.45).
        let n = Vec3::new(0.3, 0.2, 0.93).normalize();
        let frame = Frame { u: Vec2::from_angle(0.4) };
        let visible = |d: Vec3| d.x <= 0.2;
        let m = 400_000;
        for lam in [Vec2::new(1.6, 0.8), Vec2::new(0.7, 0.6), Vec2::new(1.7, 1.5)] {
            let (mut sampled, mut direct) = (0.0f64, 0.0f64);
            for i in 0..m {
                let u = sample([12345, 678], i);
                let w = cosine_dir(n, u);
                sampled += (visible(w) && lit_after_warp(n, w, frame, lam)) as u32 as f64;
                let local = frame.to_local(w);
                let l = frame.to_view(warping::warp_inv(local, lam));
                if n.dot(l) > 0.0 && visible(l) {
                    direct += (warping::jacobian(local, lam) * n.dot(l) / n.dot(w)) as f64;
                }
            }
            let (sampled, direct) = (sampled / m as f64, direct / m as f64);
            assert!((sampled - direct).abs() < 0.01, "λ {lam}: sampled {sampled:.4}, direct {direct:.4}");
        }
    }

    #[test]
    fn basis_is_orthonormal_even_at_the_pole() {
        for n in
            [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(1e-8, 0.0, -1.0).normalize(), Vec3::new(0.6, 0.0, 0.8)]
        {
            let (t, b) = basis(n);
            for (a, c) in [(t, b), (t, n), (b, n)] {
                assert!(a.dot(c).abs() < 1e-6);
            }
            assert!((t.length() - 1.0).abs() < 1e-6 && (b.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn view_points_land_back_on_their_pixels() {
        let spec = crate::scene::CameraSpec { azimuth: 20.0, elevation: 10.0, ..Default::default() };
        let points = [Vec3::splat(-0.5), Vec3::splat(0.5)];
        for ortho in [None, Some(None)] {
            let camera = crate::scene::CameraSpec { ortho, ..spec.clone() }.frame(&points, 64, 48).unwrap();
            let rays = RayFrame::new(&camera, 1, 1.0, &OcclusionParams::default(), 0.0);
            let p = rays.eye + rays.world_from_view * rays.view_point(40, 9, 2.5);
            let back = camera.project(p);
            assert!((back - Vec2::new(40.5, 9.5)).length() < 1e-3, "{ortho:?}: {back}");
        }
    }
}
