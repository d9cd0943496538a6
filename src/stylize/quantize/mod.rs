//! Winnemöller, Olsen and Gooch 2006 ("Real-time video abstraction"): work in CIELab; an
//! iterated separable bilateral filter abstracts the image; DoG edges come from the
//! abstraction after `edge_iterations`; soft quantization of L into `levels` bins with a
//! sharpness adapted to the luminance gradient; back to RGB. GPU passes in
//! `shaders/quantize.wgsl` ([`mod@gpu`]); [`mod@cpu`] is their twin. This file holds what both
//! share: the parameters, the uniform block and the filter taps.

pub mod cpu;
pub mod gpu;

pub use cpu::{cpu, cpu_image, soft_quantize};
pub use gpu::QuantizePass;

use crate::error::{Error, Result};
use bytemuck::{Pod, Zeroable};

/// The bilateral abstraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bilateral {
    /// Total x-then-y iterations (n_a, 3 to 4 in the paper).
    pub iterations: u32,
    /// Iterations before the DoG edges are taken (n_e).
    pub edge_iterations: u32,
    /// Spatial sigma, pixels.
    pub sigma_d: f32,
    /// Range sigma, Lab units.
    pub sigma_r: f32,
}

/// Difference-of-Gaussians edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dog {
    /// Inner sigma σe, pixels (the outer one is √1.6 σe).
    pub sigma_e: f32,
    /// τ, the weight of the outer blur.
    pub tau: f32,
    /// Edge sharpness φe.
    pub phi_e: f32,
}

/// Quantization settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuantizeParams {
    /// Luminance bins over L ∈ [0, 100].
    pub levels: u32,
    /// Sharpness φq in flat regions and at luminance edges (equal: no adaptation).
    pub sharpness: (f32, f32),
    /// |∇L| per pixel at which φq reaches its edge value.
    pub grad_scale: f32,
    /// Optional abstraction.
    pub bilateral: Option<Bilateral>,
    /// Optional DoG edges.
    pub dog: Option<Dog>,
}

impl Default for QuantizeParams {
    fn default() -> Self {
        let s = crate::settings::StylizeSettings::default();
        QuantizeParams {
            levels: s.levels,
            sharpness: (s.sharpness.0, s.sharpness.1),
            grad_scale: 2.0,
            bilateral: Some(Bilateral {
                iterations: s.bilateral,
                edge_iterations: 1,
                sigma_d: 3.0,
                sigma_r: 4.25,
            }),
            dog: Some(Dog { sigma_e: 1.0, tau: 0.98, phi_e: 1.0 }),
        }
    }
}

impl QuantizeParams {
    /// Checks ranges.
    pub fn check(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::Invalid(format!("quantize: {what}")));
        crate::settings::check_range("stylize.levels", self.levels)?;
        if !(self.sharpness.0 > 0.0 && self.sharpness.1 >= self.sharpness.0 && self.sharpness.1 <= 1000.0) {
            return bad("sharpness must satisfy 0 < flat <= edge <= 1000");
        }
        if let Some(b) = self.bilateral {
            if b.iterations > 16
                || b.edge_iterations > b.iterations
                || !(b.sigma_d > 0.0 && b.sigma_d <= 20.0 && b.sigma_r > 0.0)
            {
                return bad("bilateral needs 0 <= edge iterations <= iterations <= 16, 0 < sigma_d <= 20, sigma_r > 0");
            }
        }
        if let Some(d) = self.dog {
            if !(d.sigma_e > 0.0 && d.sigma_e <= 10.0 && d.tau > 0.0 && d.phi_e > 0.0) {
                return bad("DoG needs 0 < sigma_e <= 10, tau > 0, phi_e > 0");
            }
        }
        Ok(())
    }

    /// How far (in pixels) a quantized pixel reaches back into the picture: each bilateral
    /// iteration by its radius, the DoG by its radius, the luminance gradient that adapts
    /// the sharpness by one pixel.
    pub fn reach(&self) -> u32 {
        let bilateral = self.bilateral.map_or(0, |b| b.iterations as i32 * bilateral_radius(&b));
        (bilateral + self.dog.as_ref().map_or(0, dog_radius) + 1) as u32
    }

    /// The shader's uniforms for a `w` x `h` picture; each pass sets `axis` and `radius`.
    pub(crate) fn uniforms(&self, w: u32, h: u32) -> Uniforms {
        let d = self.dog.unwrap_or(Dog { sigma_e: 1.0, tau: 1.0, phi_e: 1.0 });
        Uniforms {
            size: [w, h],
            axis: 0,
            radius: 0,
            sigma_r: self.bilateral.map_or(1.0, |b| b.sigma_r),
            levels: self.levels as f32,
            phi_lo: self.sharpness.0,
            phi_hi: self.sharpness.1,
            grad_scale: self.grad_scale,
            tau: d.tau,
            phi_e: d.phi_e,
            dog: self.dog.is_some() as u32,
            dog_radius: self.dog.as_ref().map_or(0, dog_radius),
            pad: [0; 3],
            taps: self.taps(),
        }
    }

    /// The shader's tap table (see `taps` in quantize.wgsl).
    fn taps(&self) -> [[f32; 4]; TAPS] {
        let mut taps = [[0.0; 4]; 2 * MAX_RADIUS + 1];
        let k_of = |i: usize| i as i32 - MAX_RADIUS as i32;
        if let Some(d) = &self.dog {
            let r = dog_radius(d);
            let w = dog_weights(d);
            for (i, t) in taps.iter_mut().enumerate().filter(|(i, _)| k_of(*i).abs() <= r) {
                [t[0], t[1]] = w[(k_of(i) + r) as usize];
            }
        }
        if let Some(b) = &self.bilateral {
            for (i, t) in taps.iter_mut().enumerate() {
                t[2] = (-((k_of(i) * k_of(i)) as f32) / (2.0 * b.sigma_d * b.sigma_d)).exp();
            }
        }
        taps
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct Uniforms {
    size: [u32; 2],
    axis: u32,
    radius: i32,
    sigma_r: f32,
    levels: f32,
    phi_lo: f32,
    phi_hi: f32,
    grad_scale: f32,
    tau: f32,
    phi_e: f32,
    dog: u32,
    dog_radius: i32,
    pad: [u32; 3],
    taps: [[f32; 4]; TAPS],
}

crate::mirrors_wgsl!(
    MIRROR,
    Uniforms,
    1360,
    "Q",
    "quantize.wgsl",
    include_str!("../../../shaders/quantize.wgsl")
);

impl Uniforms {
    /// These uniforms for a pass along `axis` with filter `radius`.
    pub(crate) fn at(&self, axis: u32, radius: i32) -> Uniforms {
        Uniforms { axis, radius, ..*self }
    }
}

/// The largest filter radius, bilateral or DoG (σd ≤ 20, σe ≤ 10; see `check`).
pub(crate) const MAX_RADIUS: usize = 40;
/// Entries of the tap table: offsets −MAX_RADIUS..=MAX_RADIUS.
pub(crate) const TAPS: usize = 2 * MAX_RADIUS + 1;

pub(crate) fn bilateral_radius(b: &Bilateral) -> i32 {
    (2.0 * b.sigma_d).ceil() as i32
}

pub(crate) fn dog_radius(d: &Dog) -> i32 {
    (2.0 * 1.6f32.sqrt() * d.sigma_e).ceil() as i32
}

/// The DoG's two Gaussian weights per offset −r..=r, each set normalised to sum 1.
pub(crate) fn dog_weights(d: &Dog) -> Vec<[f32; 2]> {
    let r = dog_radius(d);
    let (se, sr) = (d.sigma_e, 1.6f32.sqrt() * d.sigma_e);
    let raw: Vec<[f32; 2]> = (-r..=r)
        .map(|k| {
            let k2 = (k * k) as f32;
            [(-k2 / (2.0 * se * se)).exp(), (-k2 / (2.0 * sr * sr)).exp()]
        })
        .collect();
    let sum = raw.iter().fold([0.0f32; 2], |a, w| [a[0] + w[0], a[1] + w[1]]);
    raw.iter().map(|w| [w[0] / sum[0], w[1] / sum[1]]).collect()
}
