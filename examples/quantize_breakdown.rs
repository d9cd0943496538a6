//! Wall times of the quantization, full and light, on the CPU twin and the GPU pass (with
//! per-pass timestamps where the adapter has them), at 800x600 and 1920x1080:
//! `cargo run --release --example quantize_breakdown [full|full4|light]` (full4: 4 bilateral
//! iterations, as the OpenCV peer in BENCHMARKS.md). Median of 7 after a
//! warm-up; run alone, each size's first calls also pay for first-touch memory.
use lightwarp::stylize::quantize::{cpu_image, QuantizeParams};
use lightwarp::{BackendChoice, Engine};
use std::time::Instant;

fn median_ms(mut f: impl FnMut()) -> (f64, f64) {
    let mut times: Vec<f64> = (0..8)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .skip(1)
        .collect();
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times[0])
}

fn main() -> lightwarp::Result<()> {
    let only = std::env::args().nth(1);
    let engine = Engine::new(BackendChoice::Auto)?;
    println!("{}", engine.gpu.describe());
    for (w, h) in [(800u32, 600u32), (1920, 1080)] {
        let picture = image::RgbaImage::from_fn(w, h, |x, y| {
            let (x, y) = (x as f32 / w as f32, y as f32 / h as f32);
            let q = |v: f32| (v * 255.0) as u8;
            image::Rgba([q(x), q((x * 7.0 + y * 5.0).sin() * 0.5 + 0.5), q(y), 255])
        });
        let full = QuantizeParams::default();
        let light = QuantizeParams { bilateral: None, ..full };
        // The OpenCV peer's configuration: 4 bilateral iterations.
        let bilateral4 =
            full.bilateral.map(|b| lightwarp::stylize::quantize::Bilateral { iterations: 4, ..b });
        let full4 = QuantizeParams { bilateral: bilateral4, ..full };
        for (name, p) in [("full", &full), ("full4", &full4), ("light", &light)] {
            if only.as_deref().is_some_and(|o| o != name) {
                continue;
            }
            let (cpu, cpu_min) = median_ms(|| drop(cpu_image(&picture, p)));
            let (gpu, gpu_min) = median_ms(|| drop(engine.quantize.run(&engine.gpu, &picture, p, None)));
            println!(
                "{w}x{h} {name}: cpu {cpu:.1} ms (min {cpu_min:.1}), gpu {gpu:.1} ms (min {gpu_min:.1})"
            );
            let timing = lightwarp::gpu::timer::Timing::new(&engine.gpu, 40, false);
            engine.quantize.run(&engine.gpu, &picture, p, Some(&timing))?;
            let parts: Vec<String> = timing
                .read(&engine.gpu)?
                .iter()
                .filter_map(|t| {
                    Some(format!("{} {:.1}", t.name.rsplit('.').next()?, t.gpu?.as_secs_f64() * 1e3))
                })
                .collect();
            if !parts.is_empty() {
                println!("  gpu passes (ms): {}", parts.join(", "));
            }
        }
    }
    Ok(())
}
