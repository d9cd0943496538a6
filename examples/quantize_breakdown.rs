//! Per-step times of the CPU quantization twin at 800x600, to find where its time goes:
//! `cargo run --release --example quantize_breakdown`. (Measured: Lab conversion ~20-25 ms and
//! soft quantization ~18 ms serial, one bilateral direction ~20-25 ms in parallel.)
use lightwarp::stylize::quantize::*;
use std::time::Instant;
fn main() {
    let (w, h) = (800u32, 600u32);
    let img: Vec<[f32; 4]> = (0..w * h)
        .map(|i| {
            let v = (i % 97) as f32 / 97.0;
            [v, v * 0.5, 0.3, 1.0]
        })
        .collect();
    for _ in 0..2 {
        let t = Instant::now();
        let lab: Vec<[f32; 3]> = img.iter().map(|c| rgb_to_lab([c[0], c[1], c[2]])).collect();
        println!("to_lab serial {:?}", t.elapsed());
        let t = Instant::now();
        let back: Vec<[f32; 3]> = lab.iter().map(|c| lab_to_rgb(*c)).collect();
        println!("to_rgb serial {:?} {}", t.elapsed(), back.len());
        let t = Instant::now();
        let q: f32 = lab.iter().map(|c| soft_quantize(c[0], 8, 5.0)).sum();
        println!("soft_quantize serial {:?} {q}", t.elapsed());
        let b = Bilateral { iterations: 3, edge_iterations: 1, sigma_d: 3.0, sigma_r: 4.25 };
        let lab4: Vec<[f32; 4]> = lab.iter().map(|c| [c[0], c[1], c[2], 1.0]).collect();
        let t = Instant::now();
        let _ = bilateral_pass(&lab4, w, h, &b, 0);
        println!("bilateral x {:?}", t.elapsed());
        let t = Instant::now();
        let _ = bilateral_pass(&lab4, w, h, &b, 1);
        println!("bilateral y {:?}", t.elapsed());
        let light = QuantizeParams { bilateral: None, ..Default::default() };
        let t = Instant::now();
        let _ = cpu(&img, w, h, &light);
        println!("cpu light {:?}", t.elapsed());
    }
}
