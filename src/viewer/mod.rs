//! `lightwarp view`: the paper's real-time system as a window, steered by α, γ and s and
//! every other setting. A front end on the library like the CLI: `controls` makes the panel
//! from the settings model, `worker` renders frames through `pipeline` off the UI thread,
//! `app` is the window (winit, egui through egui-wgpu on the pipeline's own device).

mod app;
pub mod controls;
pub mod worker;

pub use app::{run, ViewerOptions};
