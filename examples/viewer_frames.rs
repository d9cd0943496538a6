//! The viewer's frame times: a preview (what a drag shows) and a full frame, through the
//! worker's own `run`, for a few styles at a few picture-area sizes; median of 5 after a
//! warm-up, and for renders the frame kept on the device (its time includes one read-back
//! to wait for the device): `cargo run --release --example viewer_frames [MESH]`
//! (default: the fandisk).
use lightwarp::pipeline::Input;
use lightwarp::settings::{Settings, Size};
use lightwarp::viewer::worker::{self, Request};
use lightwarp::{style, BackendChoice, Engine};
use std::time::Instant;

fn main() -> lightwarp::Result<()> {
    let mesh = std::env::args().nth(1).unwrap_or_else(|| "tests/data/fandisk.obj".into());
    let engine = Engine::new(BackendChoice::Auto)?;
    println!("{}; {mesh}", engine.gpu.describe());
    for name in ["glossy", "cartoon", "curvature"] {
        let preset = style::load(name)?;
        for (w, h) in [(800, 600), (1920, 1080)] {
            let mut settings = Settings::default();
            preset.apply(&mut settings, preset.verb)?;
            settings.image.size = Size(w, h);
            let median = |settings: &Settings, preview: bool, resident: bool| -> f64 {
                let request = Request {
                    generation: 0,
                    verb: preset.verb,
                    settings: settings.clone(),
                    input: Input::Mesh(mesh.clone().into()),
                    preview,
                    export: None,
                    resident,
                };
                let mut times: Vec<f64> = (0..6)
                    .map(|_| {
                        let t = Instant::now();
                        if let worker::Picture::Device(t) =
                            worker::run(&engine, &request).picture.expect("a frame").0
                        {
                            // Wait for the device: read one texel.
                            let _ = lightwarp::gpu::readback::read_texture::<[u8; 4]>(&engine.gpu, &t);
                        }
                        t.elapsed().as_secs_f64() * 1e3
                    })
                    .skip(1)
                    .collect();
                times.sort_by(f64::total_cmp);
                times[times.len() / 2]
            };
            let line = format!(
                "  {name} {w}x{h}: preview {:.0} ms, full {:.0} ms",
                median(&settings, true, false),
                median(&settings, false, false)
            );
            // Kept on the device (a render with the GPU analysis): wall time until the
            // texture is ready, as the window would wait for it.
            let resident = if preset.verb == lightwarp::Verb::Render && !settings.stylize.quantize {
                let mut on_gpu = settings.clone();
                on_gpu.analysis.device = lightwarp::pipeline::AnalysisDevice::Gpu;
                format!(", on the device (GPU analysis) {:.0} ms", median(&on_gpu, false, true))
            } else {
                String::new()
            };
            println!("{line}{resident}");
        }
    }
    Ok(())
}
