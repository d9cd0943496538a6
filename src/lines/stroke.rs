//! Stroking polylines with tiny-skia: anti-aliased, round caps and joins, composited over a
//! picture with premultiplied alpha (a transparent background stays transparent).

use super::{LineKind, Polyline};
use crate::error::Result;
use image::RgbaImage;
use tiny_skia::{LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform};

/// How lines are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineStyle {
    /// Silhouette width in output pixels.
    pub width: f32,
    /// Crease width as a fraction of `width`.
    pub crease_width: f32,
    /// sRGB colour.
    pub color: [u8; 3],
    /// 0 to 1.
    pub opacity: f32,
    /// Width taper with depth, 0 to 1: the farthest line point is drawn `1 − taper` as wide
    /// as the nearest.
    pub taper: f32,
}

impl Default for LineStyle {
    fn default() -> Self {
        // The declared defaults (crate::settings), so each is stated once.
        let l = crate::settings::LinesSettings::default();
        LineStyle { width: l.width, crease_width: 0.7, color: l.color.0, opacity: l.opacity, taper: l.taper }
    }
}

impl LineStyle {
    /// Checks ranges.
    pub fn check(&self) -> Result<()> {
        crate::settings::check_range("lines.width", self.width)?;
        crate::settings::check_range("lines.taper", self.taper)?;
        crate::settings::check_range("lines.opacity", self.opacity)
    }

    /// Stroke width of a line of `kind`.
    pub fn width_of(&self, kind: LineKind) -> f32 {
        match kind {
            LineKind::Silhouette => self.width,
            LineKind::Crease => self.width * self.crease_width,
            // Interior features are lighter than the outline: valleys, then ridges.
            LineKind::Valley => self.width * 0.6,
            LineKind::Ridge | LineKind::Suggestive => self.width * 0.45,
        }
    }
}

/// Per-segment widths of every line when tapering (None: one width per line).
pub fn segment_widths(lines: &[Polyline], style: &LineStyle) -> Option<Vec<Vec<f32>>> {
    if style.taper <= 0.0 {
        return None;
    }
    let all = lines.iter().flat_map(|l| l.depth.iter().copied()).filter(|d| *d > 0.0);
    let (near, far) = all.fold((f32::INFINITY, 0.0f32), |(a, b), d| (a.min(d), b.max(d)));
    let span = (far - near).max(1e-6);
    Some(
        lines
            .iter()
            .map(|l| {
                let n = l.points.len();
                let segs = if l.closed { n } else { n.saturating_sub(1) };
                (0..segs)
                    .map(|i| {
                        let d = 0.5 * (l.depth[i] + l.depth[(i + 1) % n]);
                        let t = ((d - near) / span).clamp(0.0, 1.0);
                        style.width_of(l.kind) * (1.0 - style.taper * t)
                    })
                    .collect()
            })
            .collect(),
    )
}

/// A tiny-skia path of one polyline.
pub fn path(line: &Polyline) -> Option<tiny_skia::Path> {
    path_of(&line.points, line.closed)
}

/// The tiny-skia path through `points`, closed if asked.
pub fn path_of(points: &[glam::Vec2], closed: bool) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    let (first, rest) = points.split_first()?;
    pb.move_to(first.x, first.y);
    for p in rest {
        pb.line_to(p.x, p.y);
    }
    if closed {
        pb.close();
    }
    pb.finish()
}

/// `draw` on a tiny-skia pixmap holding `img` (straight-alpha sRGB; tiny-skia works
/// premultiplied), and the result.
pub fn on_pixmap(img: &RgbaImage, draw: impl FnOnce(&mut Pixmap)) -> RgbaImage {
    let (w, h) = img.dimensions();
    let Some(mut pixmap) = Pixmap::new(w, h) else { return img.clone() };
    for (dst, src) in pixmap.data_mut().chunks_exact_mut(4).zip(img.pixels()) {
        let a = src.0[3] as u32;
        dst.copy_from_slice(&[premul(src.0[0], a), premul(src.0[1], a), premul(src.0[2], a), a as u8]);
    }
    draw(&mut pixmap);
    let mut out = RgbaImage::new(w, h);
    for (dst, src) in out.pixels_mut().zip(pixmap.data().chunks_exact(4)) {
        let a = src[3] as u32;
        let un = |c: u8| (c as u32 * 255 + a / 2).checked_div(a).map_or(0, |v| v.min(255) as u8);
        dst.0 = [un(src[0]), un(src[1]), un(src[2]), src[3]];
    }
    out
}

/// A round-capped, round-joined stroke of `width`.
pub fn round_stroke(width: f32) -> Stroke {
    Stroke { width, line_cap: LineCap::Round, line_join: LineJoin::Round, ..Default::default() }
}

/// Draws `lines` over `img` (straight-alpha sRGB) and returns the result.
pub fn draw_over(img: &RgbaImage, lines: &[Polyline], style: &LineStyle) -> RgbaImage {
    let mut paint = Paint { anti_alias: true, ..Default::default() };
    let [r, g, b] = style.color;
    paint.set_color_rgba8(r, g, b, (style.opacity * 255.0).round() as u8);
    let widths = segment_widths(lines, style);
    on_pixmap(img, |pixmap| {
        for (k, line) in lines.iter().enumerate() {
            match &widths {
                // Tapered: every segment on its own; round caps hide the joins.
                Some(widths) => {
                    let n = line.points.len();
                    for (i, w) in widths[k].iter().enumerate() {
                        let seg = [line.points[i], line.points[(i + 1) % n]];
                        if let Some(p) = path_of(&seg, false) {
                            pixmap.stroke_path(&p, &paint, &round_stroke(*w), Transform::identity(), None);
                        }
                    }
                }
                None => {
                    if let Some(p) = path(line) {
                        let stroke = round_stroke(style.width_of(line.kind));
                        pixmap.stroke_path(&p, &paint, &stroke, Transform::identity(), None);
                    }
                }
            }
        }
    })
}

fn premul(c: u8, a: u32) -> u8 {
    ((c as u32 * a + 127) / 255) as u8
}

/// Scales every point by `s` (lines found at a supersampled resolution, drawn at 1x).
pub fn scaled(lines: Vec<Polyline>, s: f32) -> Vec<Polyline> {
    lines
        .into_iter()
        .map(|mut l| {
            l.points.iter_mut().for_each(|p| *p *= s);
            l
        })
        .collect()
}
