//! **view**: pictures made from the descriptor.

pub mod curvature;

pub use curvature::{Background, CurvatureStyle};
