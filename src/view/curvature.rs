//! The curvature view (Section 4.2, Figure 6): mean curvature H on a diverging map, warm
//! for concave (H > 0), cold for convex (H < 0), neutral where flat; silhouettes and
//! creases black by max(ws, wc).

use crate::analysis::Descriptor;
use crate::color::to_srgb8;
use crate::gbuffer::GBuffer;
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
    /// |H| (per image height) that reaches about 76% of the colour scale (tanh(1)).
    pub range: f32,
    /// Background.
    pub background: Background,
    /// Draw silhouettes and creases in black.
    pub lines: bool,
}

impl Default for CurvatureStyle {
    fn default() -> Self {
        let c = crate::settings::CurvatureSettings::default();
        CurvatureStyle { range: c.range, background: Background::Transparent, lines: !c.no_lines }
    }
}

/// Diverging map stops in linear RGB, from convex (t = -1) to concave (t = +1): deep blue,
/// light blue, neutral grey, orange, deep red.
const STOPS: [[f32; 3]; 5] =
    [[0.02, 0.08, 0.45], [0.30, 0.55, 0.90], [0.80, 0.80, 0.78], [0.95, 0.45, 0.10], [0.55, 0.04, 0.02]];

/// Colour (linear RGB) for t in [-1, 1].
pub fn diverging(t: f32) -> [f32; 3] {
    let x = (t.clamp(-1.0, 1.0) + 1.0) * 0.5 * (STOPS.len() - 1) as f32;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - k as f32;
    std::array::from_fn(|c| STOPS[k][c] * (1.0 - f) + STOPS[k + 1][c] * f)
}

/// Renders the curvature view. `supersample` is how many pixels of `desc` make one output
/// pixel along each axis: lines are widened to match, so they keep their width on output.
pub fn render(desc: &Descriptor, gb: &GBuffer, style: &CurvatureStyle, supersample: u32) -> RgbaImage {
    let ink = if style.lines { Some(ink(desc, supersample as i32 / 2)) } else { None };
    let mut img = RgbaImage::new(desc.width, desc.height);
    for (i, px) in img.pixels_mut().enumerate() {
        if !gb.covered(i) {
            px.0 = style.background.rgba();
            continue;
        }
        let mut c = diverging((desc.mean(i) / style.range).tanh());
        if let Some(ink) = &ink {
            c = c.map(|v| v * (1.0 - ink[i]));
        }
        px.0 = [to_srgb8(c[0]), to_srgb8(c[1]), to_srgb8(c[2]), 255];
    }
    img
}

/// max(ws, wc), dilated by a square of `radius` pixels.
fn ink(desc: &Descriptor, radius: i32) -> Vec<f32> {
    let (w, h) = (desc.width as i32, desc.height as i32);
    let weight = |i: usize| desc.ws(i).max(desc.wc(i));
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let mut m = 0.0f32;
            for dy in -radius..=radius {
                for dx in -radius..=radius {
                    let (xx, yy) = (x + dx, y + dy);
                    if xx >= 0 && yy >= 0 && xx < w && yy < h {
                        m = m.max(weight((yy * w + xx) as usize));
                    }
                }
            }
            m
        })
        .collect()
}
