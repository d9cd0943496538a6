//! Eq. 3: L'γ = (λu λv)^γ L', the curvature-dependent contrast exaggeration (Section 6.2).
//! γ ∈ [−1, 1]; where κu = κv = 0 (or α = 0) λu λv = 1 and nothing changes.
//! `shaders/contrast.wgsl` is the GPU pass ([`mod@gpu`]); [`mod@cpu`] its twin.

pub mod cpu;
pub mod gpu;

pub use cpu::cpu;
pub use gpu::ContrastPass;

use crate::error::Result;

/// Checks γ's range.
pub fn check_gamma(gamma: f32) -> Result<()> {
    crate::settings::check_range("stylize.gamma", gamma)
}
