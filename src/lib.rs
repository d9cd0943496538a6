//! # lightwarp
//!
//! Non-photorealistic rendering that makes the shape of 3D objects easier to see: an
//! implementation of *Light Warping for Enhanced Surface Depiction* (Vergne et al. 2009).
//!
//! The pipeline, one module per stage (ARCHITECTURE.md has the details):
//! 1. [`scene`]: a mesh (OBJ, PLY, OFF, glTF) and a camera framed on it, or a normal image
//!    taken as the camera sees it;
//! 2. [`gbuffer`]: view-space normals, linear depth, coverage and base colour, rasterized on
//!    the GPU (or decoded from the normal image);
//! 3. [`analysis`]: the view-centred multi-scale shape descriptor (Section 4): silhouette
//!    and crease weights, anisotropic diffusion of the depth gradient, Hessian, principal
//!    curvatures κu ≥ κv and directions, on the GPU with a CPU twin;
//! 4. [`shading`] with [`warping`]: an HDR environment pre-sampled into lights, warped by
//!    the curvature and shaded with Ashikhmin–Shirley (Section 5, Eq. 2);
//! 5. [`stylize`]: Eq. 3 contrast exaggeration and Winnemöller quantization;
//! 6. [`lines`]: silhouette and crease polylines, stroked with tiny-skia or written as SVG;
//! 7. [`view`]: pictures of the descriptor (the curvature view) and of the radiance;
//! 8. [`export`]: PNG, SVG and float EXR, written atomically.
//!
//! Front ends: the `lightwarp` CLI, `viewer` (a window, feature `viewer`), and the Python
//! package in `python/`.
//!
//! [`settings`] declares every option once; [`style`] reads presets into settings;
//! [`pipeline`] runs whole jobs; [`batch`] runs many.
//!
//! [`Engine`] holds a device and its compiled pipelines, so a batch reuses both.

#![warn(missing_docs)]

pub mod analysis;
pub mod batch;
pub mod bench;
pub mod color;
pub mod engine;
pub mod error;
pub mod export;
pub mod files;
pub mod gbuffer;
pub mod gpu;
pub mod lines;
pub mod math;
pub mod occlusion;
pub mod picture;
pub mod pipeline;
pub mod scene;
pub mod settings;
pub mod shading;
pub mod style;
pub mod stylize;
pub mod tiles;
pub mod trace;
pub mod view;
#[cfg(feature = "viewer")]
pub mod viewer;
pub mod warping;

pub use analysis::{AnalysisParams, Descriptor, Importance};
pub use engine::Engine;
pub use error::{Error, Result};
pub use gbuffer::GBuffer;
pub use gpu::{BackendChoice, Gpu};
pub use pipeline::{Extras, Frame, Input};
pub use settings::{Settings, Verb};
