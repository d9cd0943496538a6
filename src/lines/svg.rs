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
    let widths = super::stroke::segment_widths(lines, style);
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
        for (k, line) in lines.iter().enumerate().filter(|(_, l)| l.kind == kind) {
            match &widths {
                // Tapered strokes: one path per segment with its own width, as in the raster.
                Some(widths) => {
                    let n = line.points.len();
                    for (i, w) in widths[k].iter().enumerate() {
                        let (a, b) = (line.points[i], line.points[(i + 1) % n]);
                        let _ = writeln!(
                            s,
                            r#"    <path d="M{:.2} {:.2} L{:.2} {:.2}" stroke-width="{w:.2}"/>"#,
                            a.x, a.y, b.x, b.y
                        );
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
