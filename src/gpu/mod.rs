//! The GPU side: adapter and device selection, and buffer/texture readback.

pub mod context;
pub mod readback;

pub use context::{BackendChoice, Gpu};
