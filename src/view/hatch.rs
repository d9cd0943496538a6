//! Principal-direction hatching: evenly spaced streamlines of the descriptor's principal
//! directions (Jobard and Lefer 1997), as an illustrator draws cross-contours. `u` strokes
//! follow the direction of the principal curvature of largest magnitude (around a
//! cylinder), `v` strokes the other one (along it). Strokes stop at silhouettes, creases
//! and the outline, and where the directions are undefined (flat or umbilic surface);
//! their width follows the shading tone and the curvedness.
//!
//! Directions are axial (u and −u are one direction), so the field is interpolated in the
//! doubled-angle form (cos 2θ, sin 2θ) and each step keeps the heading of the last.

use crate::analysis::Descriptor;
use crate::gbuffer::GBuffer;
use crate::tiles::Rect;
use crate::view::quantity::curvedness;
use glam::Vec2;

/// Which strokes to draw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Hatch {
    /// No hatching.
    #[default]
    None,
    /// Along the direction of largest |κ| (around a cylinder).
    U,
    /// Along the other principal direction (along a cylinder).
    V,
    /// Both: cross-hatching.
    Both,
}

/// One hatching stroke in output pixels (x right, y down).
#[derive(Clone, Debug, PartialEq)]
pub struct HatchStroke {
    /// Vertices.
    pub points: Vec<Vec2>,
    /// Stroke width, output pixels.
    pub width: f32,
}

/// Hatching settings.
#[derive(Clone, Copy, Debug)]
pub struct HatchParams {
    /// Which strokes.
    pub which: Hatch,
    /// Distance between neighbouring strokes, output pixels.
    pub spacing: f32,
    /// Curvature (per image height) at which strokes reach their full width.
    pub range: f32,
}

/// The light of the tone that sets stroke widths: upper left, towards the viewer.
const LIGHT: glam::Vec3 = glam::Vec3::new(-0.45, 0.55, 0.70);

/// Traces the strokes on a descriptor `k` times the output size.
pub fn trace(desc: &Descriptor, gb: &GBuffer, params: &HatchParams, k: u32) -> Vec<HatchStroke> {
    let mut parts = HatchParts::new((gb.width, gb.height));
    let whole = Rect::whole(gb.width, gb.height);
    parts.add((desc, gb), (whole, whole), params.range);
    parts.trace(params, k)
}

/// Host bytes per frame pixel of hatching gathered from tiles: its values, their planes and
/// the smoothing's two passes.
pub const BYTES_PER_PIXEL: u64 = 56;

/// The per-pixel values hatching follows, gathered tile by tile: each is a pixel's own,
/// while the smoothing and the streamlines need the whole frame.
pub struct HatchParts {
    size: (u32, u32),
    values: Vec<(Vec2, bool, f32, f32)>,
}

impl HatchParts {
    /// None gathered yet, for a frame of `size` pixels.
    pub fn new(size: (u32, u32)) -> HatchParts {
        HatchParts { size, values: vec![] }
    }

    /// Adds the pixels of `core` (frame pixels) from `desc` and `gb`, the `window` of the
    /// frame; `range` as in [`HatchParams`].
    pub fn add(&mut self, (desc, gb): (&Descriptor, &GBuffer), (window, core): (Rect, Rect), range: f32) {
        let values = Field::values(desc, gb, range);
        if core == Rect::whole(self.size.0, self.size.1) {
            self.values = values; // the whole frame at once: nothing to stitch
            return;
        }
        if self.values.is_empty() {
            self.values = vec![(Vec2::ZERO, false, 0.0, 0.0); self.size.0 as usize * self.size.1 as usize];
        }
        crate::tiles::paste(&mut self.values, self.size.0, &core, &window.crop(&values, &core));
    }

    /// Traces the strokes of the frame, `k` times the output size.
    pub fn trace(self, params: &HatchParams, k: u32) -> Vec<HatchStroke> {
        let radius = (0.5 * params.spacing * k as f32) as usize;
        let field = Field::from_values(self.values, self.size, radius);
        let mut out = Vec::new();
        for (on, across) in [(Hatch::U, false), (Hatch::V, true)] {
            if params.which == on || params.which == Hatch::Both {
                let lines = Tracer::new(&field, across, params.spacing * k as f32).run();
                out.extend(lines.into_iter().map(|l| field.stroke(l, k)));
            }
        }
        out
    }
}

/// Per pixel: the doubled-angle direction of largest |κ| (zero where undefined), whether a
/// stroke may pass, and the tone.
pub(crate) struct Field {
    width: usize,
    height: usize,
    doubled: Vec<Vec2>,
    open: Vec<bool>,
    tone: Vec<f32>,
    strength: Vec<f32>,
}

impl Field {
    /// Each pixel's (doubled direction, open, tone, strength).
    pub(crate) fn values(desc: &Descriptor, gb: &GBuffer, range: f32) -> Vec<(Vec2, bool, f32, f32)> {
        use rayon::prelude::*;
        let light = LIGHT.normalize();
        let texel = |i: usize| {
            let (ku, kv) = (desc.ku(i), desc.kv(i));
            let c = curvedness(ku, kv);
            // Image axes (y down); the direction of largest |κ| is u or u turned.
            let u = desc.u(i);
            let d = if ku.abs() >= kv.abs() { Vec2::new(u.x, -u.y) } else { Vec2::new(u.y, u.x) };
            let anisotropy = (ku.abs() - kv.abs()).abs() / (ku.abs() + kv.abs()).max(1e-6);
            let open = gb.covered(i) && desc.ws(i).max(desc.wc(i)) < 0.5;
            // Nearly flat surface (C under a tenth of the range) has no direction worth drawing.
            let doubled = if open && c > 0.1 * range {
                Vec2::new(d.x * d.x - d.y * d.y, 2.0 * d.x * d.y) * anisotropy.min(1.0)
            } else {
                Vec2::ZERO
            };
            let t = gb.texels[i];
            let tone = 1.0 - glam::Vec3::new(t[0], t[1], t[2]).dot(light).max(0.0);
            (doubled, open, tone, crate::view::quantity::direction_strength(ku, kv, range))
        };
        (0..gb.texels.len()).into_par_iter().map(texel).collect()
    }

    /// The field of a frame of `size` from its pixels' values, directions smoothed over
    /// `radius` pixels.
    fn from_values(all: Vec<(Vec2, bool, f32, f32)>, (w, h): (u32, u32), radius: usize) -> Field {
        let doubled: Vec<Vec2> = all.iter().map(|a| a.0).collect();
        let open = all.iter().map(|a| a.1).collect();
        let tone = all.iter().map(|a| a.2).collect();
        let strength = all.iter().map(|a| a.3).collect();
        let (w, h) = (w as usize, h as usize);
        // Smoothed over about one stroke spacing, as strokes sample it.
        let doubled = blur(&blur(&doubled, w, h, radius, false), w, h, radius, true);
        Field { width: w, height: h, doubled, open, tone, strength }
    }

    fn index(&self, p: Vec2) -> Option<usize> {
        pixel_at(p, (self.width, self.height))
    }

    fn open_at(&self, p: Vec2) -> bool {
        self.index(p).is_some_and(|i| self.open[i])
    }

    /// The direction at `p` (bilinear in doubled angles), turned by 90° if `across`, with
    /// the sign nearest `heading`; `None` where the field is too weak to follow.
    fn direction(&self, p: Vec2, across: bool, heading: Vec2) -> Option<Vec2> {
        let q = p - 0.5;
        let (x0, y0) = (q.x.floor(), q.y.floor());
        let (fx, fy) = (q.x - x0, q.y - y0);
        let mut sum = Vec2::ZERO;
        for (dx, dy, w) in [
            (0., 0., (1. - fx) * (1. - fy)),
            (1., 0., fx * (1. - fy)),
            (0., 1., (1. - fx) * fy),
            (1., 1., fx * fy),
        ] {
            let (x, y) = (
                (x0 + dx).clamp(0.0, self.width as f32 - 1.0),
                (y0 + dy).clamp(0.0, self.height as f32 - 1.0),
            );
            sum += self.doubled[y as usize * self.width + x as usize] * w;
        }
        let d = axial(sum, Vec2::X)?;
        let d = if across { d.perp() } else { d };
        Some(if d.dot(heading) < 0.0 { -d } else { d })
    }

    /// A traced line as a stroke in output pixels, its width from the mean tone and strength.
    fn stroke(&self, line: Vec<Vec2>, k: u32) -> HatchStroke {
        let samples: Vec<usize> = line.iter().filter_map(|p| self.index(*p)).collect();
        let mean = |v: &[f32]| samples.iter().map(|&i| v[i]).sum::<f32>() / samples.len().max(1) as f32;
        let width = 0.35 + 1.1 * mean(&self.tone) * (0.5 + 0.5 * mean(&self.strength));
        // A tenth of an output pixel: invisible, and far fewer segments to stroke and store.
        let points: Vec<Vec2> = line.into_iter().map(|p| p / k as f32).collect();
        HatchStroke { points: crate::lines::extract::simplify(&points, false, 0.1), width }
    }
}

/// The index of the pixel of a `w` x `h` row-major image that holds point `p` (pixel
/// units, 0,0 the top-left corner), if any.
pub(crate) fn pixel_at(p: Vec2, (w, h): (usize, usize)) -> Option<usize> {
    let (x, y) = (p.x.floor(), p.y.floor());
    (x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h).then(|| y as usize * w + x as usize)
}

/// The unit direction of the doubled angle `doubled` (cos 2θ, sin 2θ, scaled by how
/// defined it is), with the sign nearest `heading`; `None` where it is too weak to follow
/// (under 0.05).
pub(crate) fn axial(doubled: Vec2, heading: Vec2) -> Option<Vec2> {
    let len = doubled.length();
    if len < 0.05 {
        return None;
    }
    // The half angle: cos θ = √((1 + cos 2θ)/2), sin θ with sin 2θ's sign.
    let c = doubled.x / len;
    let d =
        Vec2::new((0.5 * (1.0 + c)).max(0.0).sqrt(), (0.5 * (1.0 - c)).max(0.0).sqrt().copysign(doubled.y));
    Some(if d.dot(heading) < 0.0 { -d } else { d })
}

/// A box blur of `radius` along rows (or columns, `vertical`), by running sums; columns
/// are summed a whole row at a time, so memory is read in order.
fn blur(v: &[Vec2], w: usize, h: usize, radius: usize, vertical: bool) -> Vec<Vec2> {
    use rayon::prelude::*;
    let norm = 1.0 / (2 * radius + 1) as f32;
    let mut out = vec![Vec2::ZERO; v.len()];
    if !vertical {
        out.par_chunks_mut(w).zip(v.par_chunks(w)).for_each(|(o, row)| {
            let mut sum: Vec2 = row[..radius.min(w)].iter().copied().sum();
            for k in 0..w {
                if k + radius < w {
                    sum += row[k + radius];
                }
                if k > radius {
                    sum -= row[k - radius - 1];
                }
                o[k] = sum * norm;
            }
        });
        return out;
    }
    let row = |y: usize| &v[y * w..(y + 1) * w];
    let mut sum = vec![Vec2::ZERO; w];
    for y in 0..radius.min(h) {
        sum.iter_mut().zip(row(y)).for_each(|(s, x)| *s += *x);
    }
    for y in 0..h {
        if y + radius < h {
            sum.iter_mut().zip(row(y + radius)).for_each(|(s, x)| *s += *x);
        }
        if y > radius {
            sum.iter_mut().zip(row(y - radius - 1)).for_each(|(s, x)| *s -= *x);
        }
        out[y * w..(y + 1) * w].iter_mut().zip(&sum).for_each(|(o, s)| *o = *s * norm);
    }
    out
}

/// Jobard–Lefer: a stroke ends where it comes within `test` of another; new strokes start
/// `sep` to either side of finished ones, then at any point of a grid still farther than
/// `sep` from every stroke.
struct Tracer<'a> {
    field: &'a Field,
    across: bool,
    sep: f32,
    test: f32,
    step: f32,
    /// Points of finished strokes by cell of side `sep`, row-major.
    cells: Vec<Vec<Vec2>>,
    columns: i32,
    rows: i32,
    lines: Vec<Vec<Vec2>>,
}

impl<'a> Tracer<'a> {
    fn new(field: &'a Field, across: bool, sep: f32) -> Tracer<'a> {
        let columns = (field.width as f32 / sep).ceil() as i32 + 1;
        let rows = (field.height as f32 / sep).ceil() as i32 + 1;
        let cells = vec![Vec::new(); (columns * rows) as usize];
        Tracer {
            field,
            across,
            sep,
            test: 0.5 * sep,
            step: 1.0_f32.max(sep / 12.0),
            cells,
            columns,
            rows,
            lines: vec![],
        }
    }

    fn cell(&self, p: Vec2) -> (i32, i32) {
        ((p.x / self.sep).floor() as i32, (p.y / self.sep).floor() as i32)
    }

    fn cell_points(&self, (x, y): (i32, i32)) -> &[Vec2] {
        if x < 0 || y < 0 || x >= self.columns || y >= self.rows {
            return &[];
        }
        &self.cells[(y * self.columns + x) as usize]
    }

    /// Whether a finished stroke passes within `d` of `p`.
    fn near(&self, p: Vec2, d: f32) -> bool {
        let (cx, cy) = self.cell(p);
        (-1..=1).any(|dy| {
            (-1..=1)
                .any(|dx| self.cell_points((cx + dx, cy + dy)).iter().any(|q| q.distance_squared(p) < d * d))
        })
    }

    fn run(mut self) -> Vec<Vec<Vec2>> {
        let (w, h) = (self.field.width as f32, self.field.height as f32);
        let grid: Vec<Vec2> = (0..(h / self.sep).ceil() as i32)
            .flat_map(|j| (0..(w / self.sep).ceil() as i32).map(move |i| (i, j)))
            .map(|(i, j)| Vec2::new((i as f32 + 0.5) * self.sep, (j as f32 + 0.5) * self.sep))
            .collect();
        let mut queue: Vec<Vec2> = Vec::new();
        let mut next_grid = grid.into_iter();
        loop {
            let seed = match queue.pop() {
                Some(s) => s,
                None => match next_grid.next() {
                    Some(s) => s,
                    None => break,
                },
            };
            if !self.field.open_at(seed) || self.near(seed, self.sep * 0.99) {
                continue;
            }
            let line = self.streamline(seed);
            if line.len() as f32 * self.step < 2.0 * self.sep {
                continue;
            }
            // Seeds `sep` to either side, every few steps along the new stroke.
            let every = ((self.sep / self.step) as usize / 2).max(1);
            for pair in line.windows(2).step_by(every) {
                let side = (pair[1] - pair[0]).normalize_or_zero().perp() * self.sep;
                queue.extend([pair[0] + side, pair[0] - side]);
            }
            for p in &line {
                let (x, y) = self.cell(*p);
                if x >= 0 && y >= 0 && x < self.columns && y < self.rows {
                    self.cells[(y * self.columns + x) as usize].push(*p);
                }
            }
            self.lines.push(line);
        }
        self.lines
    }

    /// Both halves from `seed`, joined.
    fn streamline(&self, seed: Vec2) -> Vec<Vec2> {
        let Some(d0) = self.field.direction(seed, self.across, Vec2::X) else { return vec![] };
        let mut back = self.half(seed, -d0);
        back.reverse();
        back.push(seed);
        back.extend(self.half(seed, d0));
        back
    }

    /// Midpoint (RK2) steps from `p` heading `heading`, until a stop.
    fn half(&self, mut p: Vec2, mut heading: Vec2) -> Vec<Vec2> {
        let mut out = Vec::new();
        let max_steps = (4 * (self.field.width + self.field.height)) as f32 / self.step;
        while (out.len() as f32) < max_steps {
            let Some(d1) = self.field.direction(p, self.across, heading) else { break };
            let mid = p + d1 * (0.5 * self.step);
            let Some(d2) = self.field.direction(mid, self.across, d1) else { break };
            let q = p + d2 * self.step;
            if !self.field.open_at(q) || self.near(q, self.test) {
                break;
            }
            // A stroke that turns back on itself (a spiral round an umbilic) ends too.
            if out.len() > 8
                && out[..out.len() - 8].iter().any(|o: &Vec2| o.distance_squared(q) < self.test * self.test)
            {
                break;
            }
            out.push(q);
            (p, heading) = (q, d2);
        }
        out
    }
}

/// Strokes `strokes` in black over `img`, in place.
pub fn paint(img: &mut image::RgbaImage, strokes: &[HatchStroke]) {
    use crate::lines::stroke::{compose, path_of, round_stroke};
    let mut paint = tiny_skia::Paint { anti_alias: true, ..Default::default() };
    paint.set_color_rgba8(0, 0, 0, 255);
    compose(img, |pixmap, band| {
        for s in strokes {
            if let Some(p) = band.touches(&s.points, s.width).then(|| path_of(&s.points, false)).flatten() {
                pixmap.stroke_path(&p, &paint, &round_stroke(s.width), band.transform, None);
            }
        }
    })
}

/// The strokes as an SVG group, one path each.
pub fn svg(strokes: &[HatchStroke]) -> String {
    use std::fmt::Write as _;
    let mut out = String::from("  <g id=\"hatching\" fill=\"none\" stroke=\"#000\" stroke-linecap=\"round\" stroke-linejoin=\"round\">\n");
    for s in strokes {
        let d = crate::lines::svg::points_data(&s.points, false);
        let _ = writeln!(out, "    <path d=\"{d}\" stroke-width=\"{:.2}\"/>", s.width);
    }
    out.push_str("  </g>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axial_directions_keep_their_heading() {
        // A uniform field at 30°: both signs read as one direction, heading kept.
        let d = Vec2::from_angle(30f32.to_radians());
        let f = Field {
            width: 4,
            height: 4,
            doubled: vec![Vec2::new(d.x * d.x - d.y * d.y, 2.0 * d.x * d.y); 16],
            open: vec![true; 16],
            tone: vec![0.5; 16],
            strength: vec![1.0; 16],
        };
        let fwd = f.direction(Vec2::new(2.0, 2.0), false, d).unwrap();
        let back = f.direction(Vec2::new(2.0, 2.0), false, -d).unwrap();
        assert!(fwd.distance(d) < 1e-5 && back.distance(-d) < 1e-5, "{fwd} {back}");
        assert!(f.direction(Vec2::new(2.0, 2.0), true, d.perp()).unwrap().distance(d.perp()) < 1e-5);
    }
}
