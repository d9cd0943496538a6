//! **view**: buffers turned into pictures: the curvature view of the descriptor, and the
//! shaded view (tone mapping) of the radiance.

pub mod colormap;
pub mod curvature;
pub mod hatch;
pub mod legend;
pub mod lic;
pub mod quantity;
pub mod shaded;

pub use colormap::Colormap;
pub use curvature::{Background, CurvatureStyle};
pub use hatch::{Hatch, HatchStroke};
pub use legend::Legend;
pub use quantity::Quantity;
pub use shaded::Tonemap;

/// What a view draws over its picture in output pixels, kept apart so that an SVG gets it
/// as vectors: hatching strokes (under the lines) and a legend (over them).
#[derive(Clone, Debug, Default)]
pub struct Decor {
    /// Principal-direction hatching.
    pub hatching: Vec<HatchStroke>,
    /// The colour bar.
    pub legend: Option<Legend>,
}

impl Decor {
    /// The picture with the hatching stroked in.
    pub fn under(&self, mut img: RgbaImage) -> RgbaImage {
        if !self.hatching.is_empty() {
            hatch::paint(&mut img, &self.hatching);
        }
        img
    }

    /// The picture with the legend painted on.
    pub fn over(&self, mut img: RgbaImage) -> RgbaImage {
        if let Some(l) = &self.legend {
            l.paint(&mut img);
        }
        img
    }

    /// Both as SVG elements.
    pub fn svg(&self) -> String {
        let mut s = if self.hatching.is_empty() { String::new() } else { hatch::svg(&self.hatching) };
        if let Some(l) = &self.legend {
            s.push_str(&l.svg());
        }
        s
    }
}

use image::RgbaImage;

/// Box-filters an sRGB image rendered at `k`x resolution down to 1x, averaging in linear
/// light with premultiplied alpha (so edges against transparency keep their colour).
pub fn downsample(img: &RgbaImage, k: u32) -> RgbaImage {
    if k <= 1 {
        return img.clone();
    }
    let lut: Vec<f32> = (0..256).map(|v| crate::color::from_srgb8(v as u8)).collect();
    let (w, h) = (img.width() / k, img.height() / k);
    RgbaImage::from_fn(w, h, |x, y| {
        let mut sum = [0.0f32; 4];
        for dy in 0..k {
            for dx in 0..k {
                let p = img.get_pixel(x * k + dx, y * k + dy).0;
                let a = p[3] as f32 / 255.0;
                for c in 0..3 {
                    sum[c] += lut[p[c] as usize] * a;
                }
                sum[3] += a;
            }
        }
        let n = (k * k) as f32;
        let a = sum[3] / n;
        let rgb = |c: usize| if a > 0.0 { crate::color::to_srgb8(sum[c] / n / a) } else { 0 };
        image::Rgba([rgb(0), rgb(1), rgb(2), (a * 255.0 + 0.5) as u8])
    })
}
