//! Winnemöller quantization: plateaus on a ramp, edge-preserving abstraction, GPU = CPU twin.

mod common;

use common::*;
use lightwarp::color::{lab_to_rgb, rgb_to_lab};
use lightwarp::stylize::quantize::{self, Bilateral, QuantizeParams};

/// A luminance ramp L = 0..100 across `w` columns, as linear RGB (grey).
fn ramp(w: u32, h: u32) -> Vec<[f32; 4]> {
    (0..w * h)
        .map(|i| {
            let l = (i % w) as f32 / (w - 1) as f32 * 100.0;
            let c = lab_to_rgb([l, 0.0, 0.0]);
            [c[0], c[1], c[2], 1.0]
        })
        .collect()
}

fn lightness(px: &[[f32; 4]]) -> Vec<f32> {
    px.iter().map(|c| rgb_to_lab([c[0], c[1], c[2]])[0]).collect()
}

/// Linear RGBA as the sRGB8 picture the GPU pass takes, and back.
fn to8(px: &[[f32; 4]], w: u32, h: u32) -> image::RgbaImage {
    use lightwarp::color::to_srgb8;
    image::RgbaImage::from_fn(w, h, |x, y| {
        let c = px[(y * w + x) as usize];
        image::Rgba([to_srgb8(c[0]), to_srgb8(c[1]), to_srgb8(c[2]), (c[3] * 255.0).round() as u8])
    })
}

fn from8(img: &image::RgbaImage) -> Vec<[f32; 4]> {
    use lightwarp::color::from_srgb8;
    img.pixels()
        .map(|p| [from_srgb8(p[0]), from_srgb8(p[1]), from_srgb8(p[2]), p[3] as f32 / 255.0])
        .collect()
}

/// The largest difference in 8-bit levels between two pictures.
fn level_diff(a: &image::RgbaImage, b: &image::RgbaImage) -> u8 {
    a.as_raw().iter().zip(b.as_raw()).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0)
}

/// The CPU twin on linear floats, then the twin and every GPU backend on the same picture in
/// sRGB8 (the GPU pass's format), which must agree within one level; returns every output
/// as linear floats with the plateau tolerance its precision allows.
fn all_outputs(img: &[[f32; 4]], w: u32, h: u32, q: &QuantizeParams) -> Vec<(String, Vec<[f32; 4]>, f32)> {
    let mut out = vec![("cpu".to_string(), quantize::cpu(img, w, h, q), 0.02)];
    let pic = to8(img, w, h);
    let twin = quantize::cpu_image(&pic, q);
    for e in engines() {
        let gpu = e.quantize.run(&e.gpu, &pic, q, None).unwrap();
        let d = level_diff(&gpu, &twin);
        assert!(d <= 1, "{}: GPU and CPU twin differ by {d} levels", name(e));
        out.push((name(e), from8(&gpu), 0.05));
    }
    out.push(("cpu sRGB8".to_string(), from8(&twin), 0.05));
    out
}

#[test]
fn lab_round_trips() {
    for c in [[0.2f32, 0.5, 0.9], [1.0, 0.0, 0.0], [0.01, 0.01, 0.01], [0.7, 0.7, 0.7]] {
        let back = lab_to_rgb(rgb_to_lab(c));
        assert!((0..3).all(|k| (back[k] - c[k]).abs() < 1e-4), "{c:?} -> {back:?}");
    }
    assert!((rgb_to_lab([1.0, 1.0, 1.0])[0] - 100.0).abs() < 1e-3);
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn hard_quantization_of_a_ramp_gives_monotone_plateaus() {
    let (w, h) = (400, 4);
    let q = QuantizeParams {
        levels: 8,
        sharpness: (200.0, 200.0),
        bilateral: None,
        dog: None,
        ..Default::default()
    };
    for (dev, out, tol) in all_outputs(&ramp(w, h), w, h, &q) {
        let l = lightness(&out[..w as usize]);
        assert!(l.windows(2).all(|p| p[1] >= p[0] - 0.05), "{dev}: not monotone");
        // Plateaus: Q = q + Δq/2 tanh(φ (L − q)) with a large φ is flat at the 8 bin centres
        // 6.25, 18.75, …, 93.75 (Δq = 12.5), stepping at the multiples of Δq.
        let bin = |v: f32| (v - 6.25) / 12.5;
        let on: Vec<f32> = l.iter().copied().filter(|v| (bin(*v) - bin(*v).round()).abs() < tol).collect();
        assert!(on.len() as f32 > 0.95 * w as f32, "{dev}: only {} of {w} on a plateau", on.len());
        let mut levels: Vec<i32> = on.iter().map(|v| bin(*v).round() as i32).collect();
        levels.dedup();
        assert_eq!(levels, (0..8).collect::<Vec<_>>(), "{dev}");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn bilateral_keeps_a_step_and_flattens_noise() {
    let (w, h) = (64, 32);
    let hash = |i: u32| ((i as f32 * 12.9898).sin() * 43758.547).fract() - 0.5;
    let img: Vec<[f32; 4]> = (0..w * h)
        .map(|i| {
            let l = if i % w < w / 2 { 30.0 } else { 70.0 } + 4.0 * hash(i);
            let c = lab_to_rgb([l, 0.0, 0.0]);
            [c[0], c[1], c[2], 1.0]
        })
        .collect();
    let b = Bilateral { iterations: 3, edge_iterations: 1, sigma_d: 3.0, sigma_r: 10.0 };
    // Quantization made transparent: many levels, soft steps; no DoG.
    let q = QuantizeParams {
        levels: 64,
        sharpness: (0.001, 0.001),
        bilateral: Some(b),
        dog: None,
        ..Default::default()
    };
    let outputs = all_outputs(&img, w, h, &q);
    let before = lightness(&img);
    let stats = |l: &[f32], x0: u32, x1: u32| {
        let v: Vec<f32> =
            (8..h - 8).flat_map(|y| (x0..x1).map(move |x| (y * w + x) as usize)).map(|i| l[i]).collect();
        mean_std(&v)
    };
    for (dev, out, _) in outputs {
        let l = lightness(&out);
        let ((m0, s0), (m1, s1)) = (stats(&l, 4, 24), stats(&l, 40, 60));
        let (_, s_before) = stats(&before, 4, 24);
        assert!(s0 < 0.4 * s_before && s1 < 0.4 * s_before, "{dev}: noise {s_before} -> {s0}, {s1}");
        assert!((m1 - m0) > 0.9 * 40.0, "{dev}: the step shrank to {}", m1 - m0);
        // The edge stays sharp: the columns next to it keep most of the step.
        let row = (h / 2 * w) as usize;
        assert!(l[row + w as usize / 2] - l[row + w as usize / 2 - 1] > 25.0, "{dev}: the edge blurred");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn gpu_quantization_matches_the_cpu_twin() {
    let (w, h) = (96, 64);
    let img: Vec<[f32; 4]> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            let r = ((x - 48.0).powi(2) + (y - 32.0).powi(2)).sqrt();
            let v = (0.5 + 0.5 * (r / 6.0).sin()) * 0.8;
            [v, v * 0.7, 0.3, if x < 8.0 { 0.5 } else { 1.0 }]
        })
        .collect();
    for q in [QuantizeParams::default(), QuantizeParams { bilateral: None, ..Default::default() }] {
        // all_outputs checks every backend against the twin, one level at most.
        let outputs = all_outputs(&img, w, h, &q);
        // The sRGB8 twin is the float twin on the decoded picture, up to rounding.
        let pic = to8(&img, w, h);
        let float = to8(&quantize::cpu(&from8(&pic), w, h, &q), w, h);
        let d = level_diff(&quantize::cpu_image(&pic, &q), &float);
        assert!(d <= 1, "the twin's sRGB8 and float paths differ by {d} levels");
        // Alpha passes through.
        for (dev, out, _) in &outputs {
            assert!(out.iter().zip(&img).all(|(a, b)| (a[3] - b[3]).abs() < 3e-3), "{dev}: alpha changed");
        }
    }
}
