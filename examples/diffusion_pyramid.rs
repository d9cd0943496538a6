//! The diffusion's pyramid against the exact diffusion, on real meshes at sizes where
//! both run: curvature errors and times (the accuracy study in ARCHITECTURE.md).
//!
//! `cargo run --release --example diffusion_pyramid [SIZE] [SCALE] [MESH…]` (defaults:
//! 1200, 0.02, the repository's fandisk, bunny and cow). For each mesh it prints the exact
//! step count, the pyramid's levels and coarse steps, both times, and over the surface
//! pixels: the rms of the exact mean curvature H, the rms and 99th percentile of the
//! difference in H as a fraction of that rms, and the ratio of mean |H| (the blur's bias).
use lightwarp::analysis::{cpu, AnalysisParams, DiffusionMode};
use lightwarp::scene::{CameraSpec, Mesh, NormalMode};
use lightwarp::{BackendChoice, Engine};
use std::path::PathBuf;
use std::time::Instant;

fn main() -> lightwarp::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let size: u32 = args.first().and_then(|s| s.parse().ok()).unwrap_or(1200);
    let scale: f32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.02);
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let meshes: Vec<PathBuf> = if args.len() > 2 {
        args[2..].iter().map(PathBuf::from).collect()
    } else {
        ["fandisk.obj", "bunny.obj", "cow.obj"].iter().map(|m| data.join(m)).collect()
    };
    let engine = Engine::new(BackendChoice::Auto)?;
    println!("adapter: {}; {size}x{size}, scale {scale}", engine.gpu.describe());
    for path in meshes {
        let mesh = Mesh::load(&path)?;
        let cam = CameraSpec::default().frame(&mesh.positions, size, size)?;
        let uploaded = engine.upload_mesh(&mesh, NormalMode::default(), None)?;
        let gb = engine.gbuffer(&uploaded, &cam)?.download(&engine.gpu)?;
        let params = |diffusion| AnalysisParams { scale, diffusion, ..Default::default() };
        let (exact, pyramid) = (params(DiffusionMode::Exact), params(DiffusionMode::Auto));
        let t = Instant::now();
        let a = cpu::descriptor(&gb, &exact)?;
        let t_exact = t.elapsed();
        let t = Instant::now();
        let b = cpu::descriptor(&gb, &pyramid)?;
        let t_pyramid = t.elapsed();
        if let Ok(dir) = std::env::var("LIGHTWARP_PYRAMID_DIFF") {
            let rms = (a.curv.iter().map(|c| (0.5 * (c[0] + c[1])).powi(2) as f64).sum::<f64>()
                / a.curv.len() as f64)
                .sqrt() as f32;
            let img = image::RgbImage::from_fn(a.width, a.height, |x, y| {
                let i = (y * a.width + x) as usize;
                let d = ((b.mean(i) - a.mean(i)) / rms * 255.0).clamp(-255.0, 255.0);
                let bg = if gb.texels[i][3] > 0.0 { 255.0 } else { 200.0 };
                image::Rgb([(bg - (-d).max(0.0)) as u8, (bg - d.abs()) as u8, (bg - d.max(0.0)) as u8])
            });
            let name = path.file_stem().map_or("mesh".into(), |n| n.to_string_lossy().into_owned());
            img.save(PathBuf::from(dir).join(format!("{name}-hdiff.png"))).expect("write");
        }
        let near = near_barriers(&a, (2.0 * exact.blur_radius(size)).ceil() as usize);
        for interior in [false, true] {
            let surface: Vec<usize> =
                (0..a.curv.len()).filter(|&i| gb.texels[i][3] > 0.0 && !(interior && near[i])).collect();
            report(&path, interior, &surface, &a, &b, &exact, &pyramid, size, (t_exact, t_pyramid));
        }
    }
    Ok(())
}

/// Pixels within `r` (square) of a pixel whose conductance is below 1.
fn near_barriers(d: &lightwarp::analysis::Descriptor, r: usize) -> Vec<bool> {
    let (w, h) = (d.width as usize, d.height as usize);
    let mut rows = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            rows[y * w + x] =
                (x.saturating_sub(r)..(x + r + 1).min(w)).any(|k| d.conductance(y * w + k) < 1.0);
        }
    }
    (0..w * h)
        .map(|i| (i / w).saturating_sub(r)..(i / w + r + 1).min(h))
        .enumerate()
        .map(|(i, ys)| ys.into_iter().any(|y| rows[y * w + i % w]))
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn report(
    path: &std::path::Path,
    interior: bool,
    surface: &[usize],
    a: &lightwarp::analysis::Descriptor,
    b: &lightwarp::analysis::Descriptor,
    exact: &AnalysisParams,
    pyramid: &AnalysisParams,
    size: u32,
    (t_exact, t_pyramid): (std::time::Duration, std::time::Duration),
) {
    {
        let h = |d: &lightwarp::analysis::Descriptor, i: usize| d.mean(i);
        let rms = |f: &dyn Fn(usize) -> f32| {
            (surface.iter().map(|&i| (f(i) as f64).powi(2)).sum::<f64>() / surface.len() as f64).sqrt()
        };
        let scale_h = rms(&|i| h(a, i));
        let mut diffs: Vec<f64> =
            surface.iter().map(|&i| ((h(b, i) - h(a, i)).abs() as f64) / scale_h).collect();
        diffs.sort_by(f64::total_cmp);
        let mean_abs =
            |d: &lightwarp::analysis::Descriptor| surface.iter().map(|&i| h(d, i).abs() as f64).sum::<f64>();
        let steps = exact.iterations_for(size);
        let p = pyramid.pyramid_for(size);
        println!(
            "{}{}: N = {steps}, pyramid {p:?}; exact {:.0} ms, pyramid {:.0} ms; rms H {scale_h:.3}; \
             difference rms {:.3}, p99 {:.3}, max {:.3}; mean |H| ratio {:.3}",
            path.file_name().map_or("?".into(), |n| n.to_string_lossy()),
            if interior { " (2σ from barriers)" } else { "" },
            t_exact.as_secs_f64() * 1e3,
            t_pyramid.as_secs_f64() * 1e3,
            rms(&|i| h(b, i) - h(a, i)) / scale_h,
            diffs[diffs.len() * 99 / 100],
            diffs.last().copied().unwrap_or(0.0),
            mean_abs(b) / mean_abs(a),
        );
    }
}
