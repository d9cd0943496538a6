//! The Rust side of the Python package's speed figure: `runs` renders of one mesh through
//! the library API (settings made once; each frame is `render_frame` and its finished
//! picture, nothing written), as `python/benchmarks/render_loop.py` does through Python:
//! `cargo run --release --example render_loop [MESH] [RUNS] [STYLE] [WxH]`
//! (defaults: tests/data/bunny.obj, 100, the default render, 320x240).
use lightwarp::settings::Size;
use lightwarp::{pipeline, style, BackendChoice, Engine, Extras, Input, Settings, Verb};
use std::path::PathBuf;
use std::time::Instant;

fn main() -> lightwarp::Result<()> {
    let mut args = std::env::args().skip(1);
    let mesh = PathBuf::from(args.next().unwrap_or_else(|| "tests/data/bunny.obj".into()));
    let runs: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let style_name = args.next().filter(|s| s != "-");
    let size = args.next().unwrap_or_else(|| "320x240".into());
    let engine = Engine::new(BackendChoice::Auto)?;
    let mut settings = Settings::default();
    if let Some(name) = &style_name {
        style::load(name)?.apply(&mut settings, Verb::Render)?;
    }
    settings.set("image.size", &toml::Value::String(size.clone()))?;
    let Size(w, h) = settings.image.size;
    let view = settings.view(&Input::Mesh(mesh.clone()), None, None)?;
    let job = settings.render_job(view.clone())?;
    let frame = || -> lightwarp::Result<image::RgbaImage> {
        Ok(pipeline::render_frame(&engine, &job, Extras::default())?.finished(&view))
    };
    frame()?; // warm-up: shaders compiled, mesh and environment prepared
    let t = Instant::now();
    for _ in 0..runs {
        std::hint::black_box(frame()?);
    }
    let total = t.elapsed().as_secs_f64();
    println!(
        "rust: {runs} renders of {} at {w}x{h} ({}): {total:.2} s, {:.1} ms each ({})",
        mesh.display(),
        style_name.as_deref().unwrap_or("default"),
        total / runs as f64 * 1e3,
        engine.gpu.describe()
    );
    Ok(())
}
