//! **shading** (Section 6.1): environment maps and their pre-sampled lights ([`env`]), the
//! Ashikhmin–Shirley BRDF and materials ([`brdf`]), and Eq. 2, the warped reflected
//! radiance per pixel ([`shade`]).

pub mod brdf;
pub mod env;
pub mod shade;

pub use brdf::Material;
pub use env::{Environment, Light};
