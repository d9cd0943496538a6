//! **lines**: silhouettes and creases ([`mod@extract`]), ridges, valleys and suggestive
//! contours from the descriptor ([`features`]) as vector polylines, stroked with
//! tiny-skia ([`stroke`]) and written as SVG ([`svg`]).
//!
//! Coordinates are in pixels of the picture: x right, y down, (0, 0) the top-left corner
//! of the top-left pixel.

pub mod extract;
pub mod features;
pub mod stitch;
pub mod stroke;
pub mod svg;

pub use extract::{extract, LineKind, LineKinds, LineParams, Polyline};
pub use features::FeatureParams;
pub use stroke::LineStyle;
