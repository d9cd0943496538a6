//! **lines**: silhouettes and creases as vector polylines ([`mod@extract`]), stroked with
//! tiny-skia ([`stroke`]) and written as SVG ([`svg`]).
//!
//! Coordinates are in pixels of the picture: x right, y down, (0, 0) the top-left corner
//! of the top-left pixel.

pub mod extract;
pub mod stroke;
pub mod svg;

pub use extract::{extract, LineKind, LineParams, Polyline};
pub use stroke::LineStyle;
