//! The shaded view: exposure, tone mapping and the sRGB transfer, once, at the end.

pub mod gpu;

use super::Background;
use crate::color::to_srgb8;
use crate::gbuffer::GBuffer;
use image::RgbaImage;

/// How radiance above 1 is brought into the picture.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tonemap {
    /// A filmic curve (Narkowicz's ACES fit): soft highlights, no clipping.
    #[default]
    Filmic,
    /// Clip at 1 (for exact, linear pictures).
    Clamp,
}

impl Tonemap {
    /// Maps one linear channel to [0, 1].
    pub fn apply(self, x: f32) -> f32 {
        let x = x.max(0.0);
        match self {
            Tonemap::Clamp => x.min(1.0),
            Tonemap::Filmic => (x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0),
        }
    }
}

/// Radiance ((r, g, b, ·) per pixel, linear) to an sRGB picture; background where `gb` has
/// no surface.
pub fn render(radiance: &[[f32; 4]], gb: &GBuffer, tonemap: Tonemap, background: Background) -> RgbaImage {
    let mut img = RgbaImage::new(gb.width, gb.height);
    for (i, px) in img.pixels_mut().enumerate() {
        px.0 = if gb.covered(i) {
            let c = radiance[i];
            [to_srgb8(tonemap.apply(c[0])), to_srgb8(tonemap.apply(c[1])), to_srgb8(tonemap.apply(c[2])), 255]
        } else {
            background.rgba()
        };
    }
    img
}

/// Two pictures of the same height side by side (Figure 9's unwarped | warped).
pub fn side_by_side(left: &RgbaImage, right: &RgbaImage) -> RgbaImage {
    let mut out = RgbaImage::new(left.width() + right.width(), left.height().max(right.height()));
    image::imageops::replace(&mut out, left, 0, 0);
    image::imageops::replace(&mut out, right, left.width() as i64, 0);
    out
}

/// One value a sample at `k` x `k` samples per pixel averaged down, premultiplied by
/// coverage like [`downsample_radiance`] (ambient occlusion for EXR output).
pub fn downsample_covered(values: &[f32], gb: &GBuffer, k: u32) -> Vec<f32> {
    let wide: Vec<[f32; 4]> = values.iter().map(|&v| [v, 0.0, 0.0, 0.0]).collect();
    downsample_radiance(&wide, gb, k).into_iter().map(|p| p[0]).collect()
}

/// Radiance at `k` x `k` samples per pixel averaged down to linear, premultiplied RGBA
/// (alpha = the covered fraction), for EXR output.
pub fn downsample_radiance(radiance: &[[f32; 4]], gb: &GBuffer, k: u32) -> Vec<[f32; 4]> {
    let (w, h) = (gb.width / k, gb.height / k);
    let n = (k * k) as f32;
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let mut sum = [0.0f32; 4];
            for dy in 0..k {
                for dx in 0..k {
                    let j = ((y * k + dy) * gb.width + x * k + dx) as usize;
                    if gb.covered(j) {
                        (0..3).for_each(|c| sum[c] += radiance[j][c]);
                        sum[3] += 1.0;
                    }
                }
            }
            sum.map(|v| v / n)
        })
        .collect()
}
