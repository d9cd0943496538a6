//! # lightwarp
//!
//! Non-photorealistic rendering that makes the shape of 3D objects easier to see: an
//! implementation of *Light Warping for Enhanced Surface Depiction* (Vergne et al. 2009).
//!
//! The pipeline, one module per stage (ARCHITECTURE.md has the details):
//! 1. [`scene`]: a mesh (OBJ) and a camera framed on it;
//! 2. [`gbuffer`]: view-space normals, linear depth and coverage, rasterized on the GPU;
//! 3. [`analysis`]: the view-centred multi-scale shape descriptor (Section 4): silhouette
//!    and crease weights, anisotropic diffusion of the depth gradient, Hessian, principal
//!    curvatures κu ≥ κv and directions, on the GPU with a CPU twin;
//! 4. [`view`]: pictures of the descriptor (the curvature view);
//! 5. [`export`]: PNG and float EXR, written atomically.
//!
//! [`Engine`] holds a device and its compiled pipelines, so a batch reuses both.

#![warn(missing_docs)]

pub mod analysis;
pub mod batch;
pub mod bench;
pub mod engine;
pub mod error;
pub mod export;
pub mod gbuffer;
pub mod gpu;
pub mod lines;
pub mod pipeline;
pub mod scene;
pub mod shading;
pub mod style;
pub mod stylize;
pub mod view;
pub mod warping;

pub use analysis::{AnalysisParams, Descriptor, Importance};
pub use engine::Engine;
pub use error::{Error, Result};
pub use gbuffer::GBuffer;
pub use gpu::{BackendChoice, Gpu};
