//! SVG export of the polylines: one `<path>` per polyline (closed loops end in `Z`), strokes
//! styled as in the raster, optionally over an embedded PNG of the picture. Pen plotters
//! take the paths as they are.

use super::{LineKind, LineStyle, Polyline};
use base64::Engine as _;
use std::fmt::Write as _;

/// The SVG document for `lines` on a `width` x `height` canvas, with an optional PNG
/// background embedded as a data URI, and `more` (SVG elements: hatching, a legend) between
/// the background and the lines.
pub fn document(
    lines: &[Polyline],
    style: &LineStyle,
    width: u32,
    height: u32,
    background_png: Option<&[u8]>,
    more: &str,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="{width}" height="{height}" viewBox="0 0 {width} {height}">"#
    );
    if let Some(png) = background_png {
        let data = base64::engine::general_purpose::STANDARD.encode(png);
        let _ = writeln!(
            s,
            r#"  <image id="background" x="0" y="0" width="{width}" height="{height}" xlink:href="data:image/png;base64,{data}"/>"#
        );
    }
    s.push_str(more);
    let [r, g, b] = style.color;
    let runs = super::stroke::runs(lines, style);
    for kind in LineKind::ALL {
        if !lines.iter().any(|l| l.kind == kind) && !matches!(kind, LineKind::Silhouette | LineKind::Crease) {
            continue;
        }
        let id = kind.name();
        let _ = writeln!(
            s,
            r##"  <g id="{id}" fill="none" stroke="#{r:02x}{g:02x}{b:02x}" stroke-opacity="{}" stroke-width="{}" stroke-linecap="round" stroke-linejoin="round">"##,
            style.opacity,
            style.width_of(kind)
        );
        for (line, runs) in lines.iter().zip(&runs).filter(|(l, _)| l.kind == kind) {
            match runs {
                // A pen that varies along the line: one path per run with its own width and
                // opacity, as in the raster.
                Some(runs) => {
                    for run in runs.iter().filter(|r| r.pen.draws()) {
                        let d = points_data(&super::stroke::run_points(line, run), false);
                        let _ = write!(s, r#"    <path d="{d}" stroke-width="{:.2}""#, run.pen.width);
                        if run.pen.opacity != style.opacity {
                            let _ = write!(s, r#" stroke-opacity="{:.3}""#, run.pen.opacity);
                        }
                        let _ = writeln!(s, "/>");
                    }
                }
                None => {
                    let _ = writeln!(s, r#"    <path d="{}"/>"#, path_data(line));
                }
            }
        }
        let _ = writeln!(s, "  </g>");
    }
    s.push_str("</svg>\n");
    s
}

/// `M x y L x y … [Z]` with 2 decimals.
pub fn path_data(line: &Polyline) -> String {
    points_data(&line.points, line.closed)
}

/// Path data through `points`, closed with `Z` if asked.
pub fn points_data(points: &[glam::Vec2], closed: bool) -> String {
    let mut d = String::new();
    for (i, p) in points.iter().enumerate() {
        let _ = write!(d, "{}{:.2} {:.2} ", if i == 0 { "M" } else { "L" }, p.x, p.y);
    }
    if closed {
        d.push('Z');
    }
    d.trim_end().to_string()
}
