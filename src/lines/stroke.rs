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
    /// How far the width of a line with a strength `s` ([`Polyline::strength`]) follows it,
    /// 0 to 1: the width is scaled by `1 − strength_width / s`.
    pub strength_width: f32,
    /// How far its opacity follows it, the same way.
    pub strength_opacity: f32,
}

impl Default for LineStyle {
    fn default() -> Self {
        // The declared defaults (crate::settings), so each is stated once.
        let l = crate::settings::LinesSettings::default();
        LineStyle {
            width: l.width,
            crease_width: 0.7,
            color: l.color.0,
            opacity: l.opacity,
            taper: l.taper,
            strength_width: l.strength_width,
            strength_opacity: l.strength_opacity,
        }
    }
}

impl LineStyle {
    /// Checks ranges.
    pub fn check(&self) -> Result<()> {
        crate::settings::check_range("lines.width", self.width)?;
        crate::settings::check_range("lines.taper", self.taper)?;
        crate::settings::check_range("lines.strength_width", self.strength_width)?;
        crate::settings::check_range("lines.strength_opacity", self.strength_opacity)?;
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

    /// Whether `line`'s pen varies along it (with depth or strength).
    fn varies(&self, line: &Polyline) -> bool {
        let follows = self.strength_width > 0.0 || self.strength_opacity > 0.0;
        self.taper > 0.0 || (follows && !line.strength.is_empty())
    }
}

/// The width and opacity a stretch of line is drawn with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pen {
    /// Stroke width, output pixels.
    pub width: f32,
    /// 0 to 1.
    pub opacity: f32,
}

impl Pen {
    /// The opacity as tiny-skia's 8-bit alpha.
    fn alpha(&self) -> u8 {
        (self.opacity * 255.0).round() as u8
    }

    /// Whether the pen leaves any ink (a pen of no width would be tiny-skia's hairline).
    pub fn draws(&self) -> bool {
        self.width > 0.0 && self.alpha() > 0
    }
}

/// A stretch of a line drawn with one pen: the segments from vertex `from` to vertex `to`
/// (for a closed line `to` may be its vertex count, standing for vertex 0 again).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    /// The first vertex.
    pub from: usize,
    /// The last vertex.
    pub to: usize,
    /// How it is drawn.
    pub pen: Pen,
}

/// Steps a strength's effect on the pen is rounded to, so neighbouring segments share a
/// pen and are drawn as one run (1/32 of the width or opacity).
const STRENGTH_STEPS: f32 = 32.0;

/// How each line is drawn: `None` where one pen draws the whole line (its closed loops
/// stay closed paths), otherwise its runs, in order along it.
pub fn runs(lines: &[Polyline], style: &LineStyle) -> Vec<Option<Vec<Run>>> {
    // Taper maps the nearest to the farthest depth of all the lines' points.
    let all = lines.iter().flat_map(|l| l.depth.iter().copied()).filter(|d| *d > 0.0);
    let (near, far) = all.fold((f32::INFINITY, 0.0f32), |(a, b), d| (a.min(d), b.max(d)));
    let span = (far - near).max(1e-6);
    let follow = |weight: f32, s: f32| {
        let f = 1.0 - weight / s.max(1.0);
        (f * STRENGTH_STEPS).round() / STRENGTH_STEPS
    };
    let line_runs = |l: &Polyline| {
        let n = l.points.len();
        let segs = if l.closed { n } else { n.saturating_sub(1) };
        let pen = |i: usize| {
            let j = (i + 1) % n;
            let t = ((0.5 * (l.depth[i] + l.depth[j]) - near) / span).clamp(0.0, 1.0);
            let mut pen =
                Pen { width: style.width_of(l.kind) * (1.0 - style.taper * t), opacity: style.opacity };
            if let (Some(a), Some(b)) = (l.strength.get(i), l.strength.get(j)) {
                let s = 0.5 * (a + b);
                pen.width *= follow(style.strength_width, s);
                pen.opacity *= follow(style.strength_opacity, s);
            }
            pen
        };
        let mut runs: Vec<Run> = vec![];
        for i in 0..segs {
            let pen = pen(i);
            match runs.last_mut() {
                Some(r) if r.pen == pen => r.to = i + 1,
                _ => runs.push(Run { from: i, to: i + 1, pen }),
            }
        }
        runs
    };
    lines.iter().map(|l| style.varies(l).then(|| line_runs(l))).collect()
}

/// The vertices of `run` along `line`.
pub fn run_points(line: &Polyline, run: &Run) -> Vec<glam::Vec2> {
    (run.from..=run.to).map(|k| line.points[k % line.points.len()]).collect()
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

/// Rows of a picture that one pixmap holds while strokes are drawn onto it: a picture
/// taller than this is composed band by band, in place, so no second copy of it is made
/// (a 16384² picture is 1 GiB; its bands are 128 MiB). Pictures up to this height are one
/// band. A stroke that leaves a band is clipped by tiny-skia, whose clipped edges may
/// cover one anti-aliasing subsample more or less along their length (ARCHITECTURE.md).
pub const BAND_ROWS: u32 = 2048;

/// Rows drawn above and below a band and thrown away: they keep tiny-skia's clip edge off
/// the rows a band keeps.
const BAND_MARGIN: u32 = 32;

/// Where a band's pixmap lies in the picture: strokes are drawn with `transform`, and those
/// outside rows `top..bottom` can be skipped.
#[derive(Clone, Copy, Debug)]
pub struct Band {
    /// Picture coordinates to the pixmap's.
    pub transform: Transform,
    /// The first picture row the pixmap holds.
    pub top: f32,
    /// The row after its last.
    pub bottom: f32,
}

impl Band {
    /// Whether a stroke through `points`, `width` wide, may touch the band.
    pub fn touches(&self, points: &[glam::Vec2], width: f32) -> bool {
        let pad = 0.5 * width + 2.0;
        let (lo, hi) =
            points.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| (a.min(p.y), b.max(p.y)));
        hi + pad >= self.top && lo - pad <= self.bottom
    }
}

/// Draws on `img` in place with tiny-skia (which works premultiplied; `img` is
/// straight-alpha sRGB), [`BAND_ROWS`] rows at a time: `draw` gets each band's pixmap.
pub fn compose(img: &mut RgbaImage, draw: impl Fn(&mut Pixmap, Band)) {
    let (w, h) = img.dimensions();
    for y0 in (0..h).step_by(BAND_ROWS as usize) {
        let y1 = (y0 + BAND_ROWS).min(h);
        let (p0, p1) = (y0.saturating_sub(BAND_MARGIN), (y1 + BAND_MARGIN).min(h));
        let Some(mut pixmap) = Pixmap::new(w, p1 - p0) else { return };
        let row_bytes = 4 * w as usize;
        let rows = &img.as_raw()[p0 as usize * row_bytes..p1 as usize * row_bytes];
        for (dst, src) in pixmap.data_mut().chunks_exact_mut(4).zip(rows.chunks_exact(4)) {
            dst.copy_from_slice(&premultiplied(src));
        }
        draw(
            &mut pixmap,
            Band {
                transform: Transform::from_translate(0.0, -(p0 as f32)),
                top: p0 as f32,
                bottom: p1 as f32,
            },
        );
        let kept = &pixmap.data()[(y0 - p0) as usize * row_bytes..(y1 - p0) as usize * row_bytes];
        let out = &mut img.as_mut()[y0 as usize * row_bytes..y1 as usize * row_bytes];
        for (dst, src) in out.chunks_exact_mut(4).zip(kept.chunks_exact(4)) {
            dst.copy_from_slice(&unpremultiplied(src));
        }
    }
}

/// A round-capped, round-joined stroke of `width`.
pub fn round_stroke(width: f32) -> Stroke {
    Stroke { width, line_cap: LineCap::Round, line_join: LineJoin::Round, ..Default::default() }
}

/// Draws `lines` over `img` (straight-alpha sRGB), in place.
pub fn draw_over(img: &mut RgbaImage, lines: &[Polyline], style: &LineStyle) {
    let runs = runs(lines, style);
    compose(img, |pixmap, band| {
        for (line, runs) in lines.iter().zip(&runs) {
            match runs {
                Some(runs) => draw_runs(pixmap, band, line, runs, style.color),
                None => {
                    let pen = Pen { width: style.width_of(line.kind), opacity: style.opacity };
                    if let Some(p) = band.touches(&line.points, pen.width).then(|| path(line)).flatten() {
                        pixmap.stroke_path(
                            &p,
                            &paint(style.color, &pen),
                            &round_stroke(pen.width),
                            band.transform,
                            None,
                        );
                    }
                }
            }
        }
    })
}

/// An anti-aliased paint of `color` at the pen's opacity.
fn paint(color: [u8; 3], pen: &Pen) -> Paint<'static> {
    let mut paint = Paint { anti_alias: true, ..Default::default() };
    paint.set_color_rgba8(color[0], color[1], color[2], pen.alpha());
    paint
}

/// The most pixels a layer of runs holds (16 MiB); a line larger than that is drawn in
/// several layers.
const LAYER_PIXELS: u64 = 1 << 22;

/// Draws one line's runs onto a band. Round caps overlap where runs meet, and a
/// semi-transparent stroke drawn over another there would darken a bead at every join: so
/// the runs are drawn into a transparent layer, each replacing what lies under it (source
/// blending), and the layer is laid over the band.
fn draw_runs(pixmap: &mut Pixmap, band: Band, line: &Polyline, runs: &[Run], color: [u8; 3]) {
    let (w, h) = (pixmap.width() as f32, pixmap.height() as f32);
    // A run's box in the band's pixels, clipped to it: (x0, y0, x1, y1).
    let bounds = |run: &Run| {
        let pad = 0.5 * run.pen.width + 2.0;
        let pts = run_points(line, run);
        let (lo, hi) = pts
            .iter()
            .fold((glam::Vec2::INFINITY, glam::Vec2::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)));
        let top = band.top;
        [(lo.x - pad).max(0.0), (lo.y - top - pad).max(0.0), (hi.x + pad).min(w), (hi.y - top + pad).min(h)]
    };
    let area = |b: &[f32; 4]| ((b[2] - b[0]).max(0.0) as u64 + 1) * ((b[3] - b[1]).max(0.0) as u64 + 1);
    let union = |a: [f32; 4], b: [f32; 4]| [a[0].min(b[0]), a[1].min(b[1]), a[2].max(b[2]), a[3].max(b[3])];
    // Runs in order, gathered into layers while their box stays under LAYER_PIXELS.
    let (mut members, mut bound): (Vec<&Run>, [f32; 4]) = (vec![], [0.0; 4]);
    for run in runs.iter().filter(|r| r.pen.draws()) {
        let b = bounds(run);
        if b[2] <= b[0] || b[3] <= b[1] {
            continue;
        }
        if !members.is_empty() && area(&union(bound, b)) > LAYER_PIXELS {
            draw_layer(pixmap, band, line, (bound, &members), color);
            members.clear();
        }
        bound = if members.is_empty() { b } else { union(bound, b) };
        members.push(run);
    }
    if !members.is_empty() {
        draw_layer(pixmap, band, line, (bound, &members), color);
    }
}

/// Draws `runs` of `line` into a layer covering `bounds` (band pixels) and lays it over
/// the band.
fn draw_layer(
    pixmap: &mut Pixmap,
    band: Band,
    line: &Polyline,
    (bounds, runs): ([f32; 4], &[&Run]),
    color: [u8; 3],
) {
    let (x0, y0) = (bounds[0].floor() as i32, bounds[1].floor() as i32);
    let (x1, y1) = (bounds[2].ceil() as i32, bounds[3].ceil() as i32);
    let Some(mut layer) = Pixmap::new((x1 - x0).max(1) as u32, (y1 - y0).max(1) as u32) else { return };
    let transform = band.transform.post_translate(-x0 as f32, -y0 as f32);
    for run in runs {
        let mut paint = paint(color, &run.pen);
        paint.blend_mode = tiny_skia::BlendMode::Source;
        if let Some(p) = path_of(&run_points(line, run), false) {
            layer.stroke_path(&p, &paint, &round_stroke(run.pen.width), transform, None);
        }
    }
    pixmap.draw_pixmap(
        x0,
        y0,
        layer.as_ref(),
        &tiny_skia::PixmapPaint::default(),
        Transform::identity(),
        None,
    );
}

/// Straight-alpha RGBA8 to tiny-skia's premultiplied.
fn premultiplied(p: &[u8]) -> [u8; 4] {
    let a = p[3] as u32;
    let pre = |c: u8| ((c as u32 * a + 127) / 255) as u8;
    [pre(p[0]), pre(p[1]), pre(p[2]), p[3]]
}

/// Premultiplied RGBA8 back to straight alpha.
fn unpremultiplied(p: &[u8]) -> [u8; 4] {
    let a = p[3] as u32;
    let un = |c: u8| (c as u32 * 255 + a / 2).checked_div(a).map_or(0, |v| v.min(255) as u8);
    [un(p[0]), un(p[1]), un(p[2]), p[3]]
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    /// `lines` stroked on one pixmap holding the whole picture.
    fn in_one_piece(img: &RgbaImage, lines: &[Polyline], style: &LineStyle) -> RgbaImage {
        let (w, h) = img.dimensions();
        let mut pixmap = Pixmap::new(w, h).unwrap();
        for (dst, src) in pixmap.data_mut().chunks_exact_mut(4).zip(img.pixels()) {
            dst.copy_from_slice(&premultiplied(&src.0));
        }
        let mut paint = Paint { anti_alias: true, ..Default::default() };
        paint.set_color_rgba8(
            style.color[0],
            style.color[1],
            style.color[2],
            (style.opacity * 255.0).round() as u8,
        );
        for line in lines {
            let stroke = round_stroke(style.width_of(line.kind));
            pixmap.stroke_path(&path(line).unwrap(), &paint, &stroke, Transform::identity(), None);
        }
        let mut out = img.clone();
        for (dst, src) in out.pixels_mut().zip(pixmap.data().chunks_exact(4)) {
            dst.0 = unpremultiplied(src);
        }
        out
    }

    #[test]
    fn a_tall_picture_composed_in_bands_draws_the_strokes_of_the_picture_in_one_piece() {
        // A spiral and slanted lines crossing both band seams, over a half-transparent
        // gradient (alpha makes the premultiplied round trip show). tiny-skia clips the
        // strokes that leave a band, which may move a clipped edge's coverage by one
        // anti-aliasing subsample (1/16, 16 levels of alpha) along its length.
        let (w, h) = (300, 2 * BAND_ROWS + 300);
        let img = RgbaImage::from_fn(w, h, |x, y| {
            image::Rgba([(x % 256) as u8, (y % 256) as u8, 90, (y % 200 + 40) as u8])
        });
        let mid = BAND_ROWS as f32;
        let spiral: Vec<Vec2> = (0..400)
            .map(|i| i as f32 * 0.05)
            .map(|t| Vec2::new(150.0 + 8.0 * t * t.cos(), mid + 60.0 * t * t.sin()))
            .collect();
        let line = |points: Vec<Vec2>, closed| Polyline {
            depth: vec![1.0; points.len()],
            points,
            closed,
            kind: LineKind::Silhouette,
            strength: vec![],
        };
        let lines = vec![
            line(spiral, false),
            line(
                vec![
                    Vec2::new(10.3, mid - 120.7),
                    Vec2::new(290.1, mid + 130.2),
                    Vec2::new(40.5, 2.0 * mid + 90.9),
                ],
                false,
            ),
            line(
                vec![Vec2::new(50.0, mid - 4.0), Vec2::new(250.0, mid + 3.5), Vec2::new(150.0, mid + 6.25)],
                true,
            ),
        ];
        let style = LineStyle { width: 3.5, ..Default::default() };
        let mut banded = img.clone();
        draw_over(&mut banded, &lines, &style);
        let whole = in_one_piece(&img, &lines, &style);
        let alpha = |p: &image::Rgba<u8>| p.0[3] as i64;
        let most =
            banded.pixels().zip(whole.pixels()).map(|(a, b)| (alpha(a) - alpha(b)).abs()).max().unwrap();
        let differ = banded.pixels().zip(whole.pixels()).filter(|(a, b)| a != b).count();
        let inked = whole.pixels().zip(img.pixels()).filter(|(a, b)| a != b).count();
        let ink = |p: &RgbaImage| {
            p.pixels().zip(img.pixels()).map(|(a, b)| (alpha(a) - alpha(b)).abs()).sum::<i64>()
        };
        let (ours, theirs) = (ink(&banded), ink(&whole));
        assert!(inked > 2000, "the lines were drawn ({inked} pixels)");
        assert!(most <= 17, "coverage differs by {most} levels of alpha");
        assert!(differ * 50 < inked, "{differ} of {inked} stroked pixels differ");
        assert!((ours - theirs).abs() * 1000 < theirs, "ink {ours} against {theirs}");
    }

    #[test]
    fn a_picture_of_one_band_is_drawn_as_before() {
        let img = RgbaImage::from_fn(200, 150, |x, y| image::Rgba([x as u8, y as u8, 90, (y + 40) as u8]));
        let points = vec![Vec2::new(10.3, 140.7), Vec2::new(190.1, 20.2), Vec2::new(40.5, 80.9)];
        let lines = [Polyline {
            depth: vec![1.0; 3],
            points,
            closed: true,
            kind: LineKind::Crease,
            strength: vec![],
        }];
        let style = LineStyle::default();
        let mut banded = img.clone();
        draw_over(&mut banded, &lines, &style);
        assert_eq!(banded, in_one_piece(&img, &lines, &style));
    }
}
