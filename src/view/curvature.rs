//! The curvature view (Section 4.2, Figure 6): a quantity of the descriptor (by default the
//! mean curvature H: warm for concave, cold for convex, neutral where flat) on its colour
//! map; silhouettes and creases black by max(ws, wc); optionally hatching along the
//! principal directions and a legend.

use crate::analysis::Descriptor;
use crate::color::to_srgb8_fast;
use crate::gbuffer::GBuffer;
use crate::view::colormap::{Colormap, Lut};
use crate::view::hatch::{self, Hatch, HatchParams};
use crate::view::{Decor, Legend, Quantity};
use image::RgbaImage;

/// What lies behind the object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Background {
    /// Alpha 0.
    Transparent,
    /// An opaque sRGB colour.
    Color([u8; 3]),
}

impl Background {
    /// The background as one sRGB pixel with alpha.
    pub fn rgba(self) -> [u8; 4] {
        match self {
            Background::Transparent => [0; 4],
            Background::Color([r, g, b]) => [r, g, b, 255],
        }
    }
}

/// Settings of the curvature view.
#[derive(Clone, Copy, Debug)]
pub struct CurvatureStyle {
    /// What the colours show.
    pub quantity: Quantity,
    /// The colour map; `None` takes the first of the kind the quantity needs.
    pub map: Option<Colormap>,
    /// Curvature (per image height) that reaches about 76% of the colour scale (tanh(1));
    /// the Gaussian curvature is compared with its square ([`Quantity::position`]).
    pub range: f32,
    /// Background.
    pub background: Background,
    /// Draw silhouettes and creases in black.
    pub lines: bool,
    /// Draw a colour bar.
    pub legend: bool,
    /// Principal-direction hatching.
    pub hatch: Hatch,
    /// Distance between hatching strokes, output pixels.
    pub hatch_spacing: f32,
    /// Streaks of line integral convolution along u over the colours ([`crate::view::lic`]).
    pub lic: bool,
}

impl Default for CurvatureStyle {
    fn default() -> Self {
        crate::settings::Settings::default().curvature_style(Background::Transparent)
    }
}

impl CurvatureStyle {
    /// The map in use.
    pub fn colormap(&self) -> Colormap {
        self.map.unwrap_or_else(|| Colormap::default_for(self.quantity.map_kind()))
    }
}

/// Linear RGB of the surface at pixel `i`.
fn surface(desc: &Descriptor, i: usize, style: &CurvatureStyle, lut: &Lut) -> [f32; 3] {
    let q = style.quantity;
    if q == Quantity::None {
        return [1.0; 3];
    }
    // Fading goes to a grey of the map's own lightness, so a cyclic map stays isoluminant.
    lut.get(q.position(q.value(desc, i), style.range), q.strength(desc, i, style.range))
}

/// The sRGB8 colour of pixel `i` (column `x`) from the tables, for a pixel that neither ink
/// nor streaks scale: full strength, or (directions, whose positions and strengths the row
/// has made) faded with the curvedness.
fn tabled(
    desc: &Descriptor,
    (i, x): (usize, usize),
    style: &CurvatureStyle,
    lut: &Lut,
    row: &Row,
) -> [u8; 3] {
    let q = style.quantity;
    match q {
        Quantity::Directions => lut.faded_srgb8()[row.cells[x] as usize],
        _ => lut.get_srgb8(q.position(q.value(desc, i), style.range)),
    }
}

/// A row's working space: linear colours to encode and which pixels have one, encoded
/// colours, and the directions' positions, strengths and cells of the faded table.
struct Row {
    linear: Vec<f32>,
    encoded: Vec<u8>,
    pending: Vec<bool>,
    t: Vec<f32>,
    strength: Vec<f32>,
    cells: Vec<u32>,
}

impl Row {
    fn new(w: usize) -> Row {
        Row {
            linear: vec![0.0; 3 * w],
            encoded: vec![0; 3 * w],
            pending: vec![false; w],
            t: vec![0.0; w],
            strength: vec![0.0; w],
            cells: vec![0; w],
        }
    }
}

/// Renders the curvature view. `supersample` is how many pixels of `desc` make one output
/// pixel along each axis: lines are widened to match, so they keep their width on output;
/// `origin` is where `desc`'s window starts in the frame (the streaks' noise is the frame's).
pub fn render(
    desc: &Descriptor,
    gb: &GBuffer,
    style: &CurvatureStyle,
    (supersample, origin): (u32, (u32, u32)),
) -> RgbaImage {
    use rayon::prelude::*;
    let ink = if style.lines { Some(ink(desc, supersample as i32 / 2)) } else { None };
    let streaks = style.lic.then(|| crate::view::lic::factors(desc, gb, style.range, (supersample, origin)));
    let lut = Lut::shared(&style.colormap());
    let mut img = RgbaImage::new(desc.width, desc.height);
    let row = desc.width as usize * 4;
    let w = desc.width as usize;
    // Per row: the pixels a table gives whole, then the rest's linear colours encoded in one
    // tight loop (which vectorizes, unlike a conversion inside the branches).
    img.par_chunks_mut(row).enumerate().for_each_init(
        || Row::new(w),
        |r, (y, pixels)| {
            r.pending.fill(false);
            if style.quantity == Quantity::Directions {
                crate::view::quantity::directions_row(
                    &desc.curv[y * w..(y + 1) * w],
                    style.range,
                    (&mut r.t, &mut r.strength),
                );
                lut.faded_cells(&r.t, &r.strength, &mut r.cells);
            }
            for (x, px) in pixels.chunks_exact_mut(4).enumerate() {
                let i = y * w + x;
                // Ink and streaks scale the colour: such a pixel takes the exact path below.
                let scaled = ink.as_ref().is_some_and(|ink| ink[i] > 0.0) || streaks.is_some();
                let rgba = if !gb.covered(i) {
                    style.background.rgba()
                } else if style.quantity == Quantity::None && !scaled {
                    [255; 4] // paper white
                } else if !scaled {
                    let [red, green, blue] = tabled(desc, (i, x), style, lut, r);
                    [red, green, blue, 255]
                } else {
                    let fade = 1.0 - ink.as_ref().map_or(0.0, |ink| ink[i]);
                    let streak = streaks.as_ref().map_or(1.0, |s| s[i]);
                    let c = surface(desc, i, style, lut).map(|v| (v * streak).min(1.0) * fade);
                    r.linear[3 * x..3 * x + 3].copy_from_slice(&c);
                    r.pending[x] = true;
                    continue;
                };
                px.copy_from_slice(&rgba);
            }
            if !r.pending.contains(&true) {
                return;
            }
            r.encoded.iter_mut().zip(r.linear.iter()).for_each(|(e, v)| *e = to_srgb8_fast(*v));
            for (x, px) in pixels.chunks_exact_mut(4).enumerate().filter(|(x, _)| r.pending[*x]) {
                px[..3].copy_from_slice(&r.encoded[3 * x..3 * x + 3]);
                px[3] = 255;
            }
        },
    );
    img
}

/// How far beyond a window's pixels the view reads, frame pixels of a view supersampled
/// `k` times: the ink's dilation, and the streaks' streamlines.
pub fn reach(style: &CurvatureStyle, k: u32) -> u32 {
    // The streamlines (8k + 2) always reach beyond the ink (k/2).
    if style.lic {
        crate::view::lic::reach(k)
    } else {
        k / 2
    }
}

/// The hatching and legend the style asks for, at the output size (`desc` is `supersample`
/// times larger).
pub fn decor(desc: &Descriptor, gb: &GBuffer, style: &CurvatureStyle, supersample: u32) -> Decor {
    let hatching = match hatching(style) {
        None => vec![],
        Some(params) => hatch::trace(desc, gb, &params, supersample),
    };
    let size = (desc.width / supersample, desc.height / supersample);
    Decor { hatching, legend: legend(style, size) }
}

/// The hatching the style asks for, if any.
pub fn hatching(style: &CurvatureStyle) -> Option<HatchParams> {
    (style.hatch != Hatch::None).then_some(HatchParams {
        which: style.hatch,
        spacing: style.hatch_spacing,
        range: style.range,
    })
}

/// The legend the style asks for on a picture of `size`.
pub fn legend(style: &CurvatureStyle, (w, h): (u32, u32)) -> Option<Legend> {
    (style.legend && style.quantity != Quantity::None)
        .then(|| Legend::layout(w, h, style.quantity, style.colormap(), style.range))
}

/// max(ws, wc), dilated by a square of `radius` pixels: a running maximum along rows, then
/// along columns (a square's maximum is separable), rows in parallel.
fn ink(desc: &Descriptor, radius: i32) -> Vec<f32> {
    use rayon::prelude::*;
    let (w, h) = (desc.width as usize, desc.height as usize);
    let r = radius.max(0) as usize;
    let mut rows = vec![0.0f32; w * h];
    rows.par_chunks_mut(w.max(1)).enumerate().for_each(|(y, row)| {
        for (x, m) in row.iter_mut().enumerate() {
            let span = x.saturating_sub(r)..(x + r + 1).min(w);
            *m = span.map(|xx| desc.ws(y * w + xx).max(desc.wc(y * w + xx))).fold(0.0, f32::max);
        }
    });
    if r == 0 {
        return rows;
    }
    let mut out = vec![0.0f32; w * h];
    out.par_chunks_mut(w.max(1)).enumerate().for_each(|(y, row)| {
        let span = y.saturating_sub(r)..(y + r + 1).min(h);
        for yy in span {
            for (m, v) in row.iter_mut().zip(&rows[yy * w..(yy + 1) * w]) {
                *m = m.max(*v);
            }
        }
    });
    out
}
