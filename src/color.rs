//! Colour: the sRGB transfer curve (exact, and a vectorizable 8-bit encoder), CIELab (D65)
//! and luminance. Linear RGB is the working space everywhere; sRGB appears once, where a
//! picture is made or read.

use crate::math::cbrt_fast;

/// Linear [0, 1] to the sRGB transfer curve (a display value in [0, 1]).
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.0031308 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The sRGB transfer curve's inverse: a display value in [0, 1] to linear.
pub fn srgb_to_linear(s: f32) -> f32 {
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear to sRGB, 8 bits.
pub fn to_srgb8(v: f32) -> u8 {
    (linear_to_srgb(v) * 255.0 + 0.5) as u8
}

/// sRGB 8-bit to linear.
pub fn from_srgb8(v: u8) -> f32 {
    srgb_to_linear(v as f32 / 255.0)
}

/// Linear [0, 1] → sRGB8 without a table or libm, so it vectorizes: v^(1/2.4) = c·√√c with
/// c = ∛v, and the rounding by the 2²³ trick.
#[inline(always)]
pub fn to_srgb8_fast(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let c = cbrt_fast(v);
    let s = if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * c * c.sqrt().sqrt() - 0.055 };
    ((s * 255.0 + 8_388_608.0).to_bits() & 0xFF) as u8
}

const D: f32 = 6.0 / 29.0;

fn lab_finv(t: f32) -> f32 {
    if t > D {
        t * t * t
    } else {
        3.0 * D * D * (t - 4.0 / 29.0)
    }
}

/// Linear RGB → CIELab (D65), with [`cbrt_fast`] so that pixel loops calling it vectorize.
#[inline(always)]
pub fn rgb_to_lab(c: [f32; 3]) -> [f32; 3] {
    let x = (0.4124564 * c[0] + 0.3575761 * c[1] + 0.1804375 * c[2]) / 0.95047;
    let y = 0.2126729 * c[0] + 0.7151522 * c[1] + 0.0721750 * c[2];
    let z = (0.0193339 * c[0] + 0.119_192 * c[1] + 0.9503041 * c[2]) / 1.08883;
    let fy = lab_f(y);
    [116.0 * fy - 16.0, 500.0 * (lab_f(x) - fy), 200.0 * (fy - lab_f(z))]
}

/// CIELab → linear RGB (D65).
pub fn lab_to_rgb(l: [f32; 3]) -> [f32; 3] {
    let fy = (l[0] + 16.0) / 116.0;
    let x = lab_finv(fy + l[1] / 500.0) * 0.95047;
    let y = lab_finv(fy);
    let z = lab_finv(fy - l[2] / 200.0) * 1.08883;
    [
        3.2404542 * x - 1.5371385 * y - 0.4985314 * z,
        -0.969_266 * x + 1.8760108 * y + 0.0415560 * z,
        0.0556434 * x - 0.2040259 * y + 1.0572252 * z,
    ]
}

/// Lab's f: the cube root above (6/29)³, linear below.
#[inline(always)]
fn lab_f(t: f32) -> f32 {
    if t > D * D * D {
        cbrt_fast(t)
    } else {
        t / (3.0 * D * D) + 4.0 / 29.0
    }
}

/// Rec. 709 luminance of linear RGB.
pub fn luminance(c: glam::Vec3) -> f32 {
    c.dot(glam::Vec3::new(0.2126, 0.7152, 0.0722))
}
