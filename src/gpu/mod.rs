//! The GPU side: adapter and device selection, and buffer/texture readback.

pub mod compute;
pub mod context;
pub mod mirror;
pub mod readback;
pub mod timer;

pub use context::{BackendChoice, Gpu};
