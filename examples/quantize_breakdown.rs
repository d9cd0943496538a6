//! Wall times of the CPU quantization (the twin) at 800x600, full and light, beside the GPU
//! pass on the default adapter: `cargo run --release --example quantize_breakdown`.
use lightwarp::stylize::quantize::{cpu_image, QuantizeParams};
use std::time::Instant;

fn main() {
    let (w, h) = (800u32, 600u32);
    let picture = image::RgbaImage::from_fn(w, h, |x, y| {
        let (x, y) = (x as f32 / w as f32, y as f32 / h as f32);
        let q = |v: f32| (v * 255.0) as u8;
        image::Rgba([q(x), q((x * 7.0 + y * 5.0).sin() * 0.5 + 0.5), q(y), 255])
    });
    let full = QuantizeParams::default();
    let light = QuantizeParams { bilateral: None, ..full };
    let only = std::env::args().nth(1);
    for (name, p) in [("full", &full), ("light", &light)] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let mut times: Vec<f64> = (0..8)
            .map(|_| {
                let t = Instant::now();
                let _ = cpu_image(&picture, p);
                t.elapsed().as_secs_f64() * 1e3
            })
            .skip(1)
            .collect();
        times.sort_by(f64::total_cmp);
        println!("cpu {w}x{h} {name}: median {:.1} ms (min {:.1})", times[times.len() / 2], times[0]);
    }
}
