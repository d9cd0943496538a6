//! Wall times of the GPU quantization (upload and readback included), full and light, at
//! 800x600 and 1920x1080 on the default adapter: `cargo run --release --example quantize_gpu`.
use lightwarp::stylize::quantize::QuantizeParams;
use lightwarp::{BackendChoice, Engine};
use std::time::Instant;

fn main() -> lightwarp::Result<()> {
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
        for (name, p) in [("full", &full), ("light", &light)] {
            let mut times: Vec<f64> = (0..8)
                .map(|_| {
                    let t = Instant::now();
                    engine.quantize.run(&engine.gpu, &picture, p).unwrap();
                    t.elapsed().as_secs_f64() * 1e3
                })
                .skip(1)
                .collect();
            times.sort_by(f64::total_cmp);
            if let Some(timer) = lightwarp::gpu::timer::Timer::new(&engine.gpu, 40) {
                let (_, names) = engine.quantize.run_timed(&engine.gpu, &picture, p, Some(&timer))?;
                let t = timer.read(&engine.gpu, names.len() as u32)?;
                let parts: Vec<String> =
                    names.iter().zip(&t).map(|(n, d)| format!("{n} {:.1}", d.as_secs_f64() * 1e3)).collect();
                println!("  passes (ms): {}", parts.join(", "));
            }
            println!("{w}x{h} {name}: median {:.1} ms (min {:.1})", times[times.len() / 2], times[0]);
        }
    }
    Ok(())
}
