//! **trace** (Section 6.1, the off-line renderer): paths from each pixel's surface point,
//! on the CPU ([`mod@cpu`], rayon over the occlusion stage's [`crate::occlusion::bvh::Bvh`]).
//! The paper's path tracer "computes full global illumination, with Equation 1 for indirect
//! lighting and Equation 2 for direct lighting, applying light warping only to the first ray
//! bounce". Here, at the surface point p the camera sees:
//!
//! - **Direct light** is Eq. 2 over the pre-sampled lights with visibility: light j at ℓ'
//!   lights p from ω = W⁻¹(ℓ') with weight J(ℓ') (as the real-time shading does) and counts
//!   where the ray from p along ω leaves the mesh (the light, moved by the warp, is shadowed
//!   where it now comes from: the same visibility as `--ao warped`). A light with an eighth
//!   or more of the point's light takes its own shadow ray (a sun's shadow is exact); one of
//!   the rest, picked by its share, takes one ray for them all, the picks stratified over each
//!   sample's paths. The estimate is unbiased, and without shadows it is Eq. 2's sum
//!   (to rounding). A uniform sky's diffuse lobe, which the
//!   real-time shading integrates in closed form, is sampled by one cosine-weighted ray, dark
//!   where the mesh or the warp (W(ω) below the horizon) stops it.
//! - **One indirect bounce** by Eq. 1: ω cosine-weighted about n, the BRDF at ω, and the
//!   radiance arriving along W(ω), where a ray meets the mesh at q. q is lit by the lights
//!   unwarped, with a shadow ray (the warp belongs to the first bounce only: the descriptor
//!   exists only where the camera looks). A ray that leaves the mesh adds nothing: the
//!   environment's light is the direct term's.
//! - **Mirror and glass** follow their paths: the first reflected (or refracted) direction
//!   warped as the real-time shading warps it, then reflections and refractions (IOR 1.5,
//!   Schlick's Fresnel choosing the branch, total internal reflection) through the mesh with
//!   its own shading normals, until the path leaves for the environment.
//!
//! Random numbers come from a hash of the output pixel, the sample's index and `--seed`: a
//! path is the same whichever thread, pass or tile traces it.

pub mod cpu;

use crate::error::Result;
use crate::occlusion::hash;

/// The tracer's settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceParams {
    /// Paths per output pixel, spread over its supersamples (at least one each).
    pub samples: u32,
    /// Shadow rays (off: every light reaches every point, as in the real-time shading).
    pub shadows: bool,
    /// The indirect bounce of BRDF materials.
    pub indirect: bool,
    /// Seed of the random numbers.
    pub seed: u32,
}

impl TraceParams {
    /// Checks the numbers against their declared ranges.
    pub fn check(&self) -> Result<()> {
        crate::settings::check_range("trace.samples", self.samples)
    }

    /// Paths each pixel of a frame supersampled `k` times traces.
    pub fn per_texel(&self, k: u32) -> u32 {
        self.samples.div_ceil(k * k).max(1)
    }
}

/// The error for a trace without a mesh (a normal image has no surface to trace).
pub fn needs_mesh() -> crate::error::Error {
    crate::error::Error::Invalid(
        "--trace traces rays against a mesh: a normal image has none (give a mesh, or leave --trace out)"
            .into(),
    )
}

/// The random numbers of one path: PCG's hash stepped through a Weyl sequence.
pub struct Rng(u32);

impl Rng {
    /// The stream of path `index` of output pixel `pixel`, for `seed`.
    pub fn new(pixel: (u32, u32), index: u32, seed: u32) -> Rng {
        Rng(hash(index ^ hash(pixel.0 ^ hash(pixel.1 ^ hash(seed)))))
    }

    /// A number in [0, 1) (24 bits).
    pub fn uniform(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9);
        (hash(self.0) >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// A point of [0, 1)².
    pub fn uniform2(&mut self) -> glam::Vec2 {
        glam::Vec2::new(self.uniform(), self.uniform())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_numbers_are_uniform_and_differ_between_paths() {
        let mut r = Rng::new((3, 4), 0, 0);
        let n = 100_000;
        let xs: Vec<f32> = (0..n).map(|_| r.uniform()).collect();
        let mean = xs.iter().sum::<f32>() / n as f32;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / n as f32;
        assert!((mean - 0.5).abs() < 0.005 && (var - 1.0 / 12.0).abs() < 0.002, "{mean} {var}");
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        let first = |p, i, s| Rng::new(p, i, s).uniform();
        assert_ne!(first((3, 4), 0, 0), first((3, 4), 1, 0));
        assert_ne!(first((3, 4), 0, 0), first((4, 3), 0, 0));
        assert_ne!(first((3, 4), 0, 0), first((3, 4), 0, 1));
        assert_eq!(first((3, 4), 5, 6), first((3, 4), 5, 6));
    }
}
