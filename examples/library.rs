//! lightwarp as a library, without the command line: one engine (device and compiled
//! pipelines) reused across frames, inputs from memory, frames returned in memory, and
//! writing files as a separate step.
//!
//! `cargo run --release --example library [OUT_DIR]` writes `torus-render.png`,
//! `torus-curvature.png` and `sphere-normals.png` into OUT_DIR (default: the temp folder).
use glam::Vec3;
use lightwarp::scene::normal_image::NormalImage;
use lightwarp::scene::Mesh;
use lightwarp::settings::Size;
use lightwarp::{pipeline, BackendChoice, Engine, Extras, Input, Settings};
use std::sync::Arc;

/// A torus as arrays, the way a numpy pipeline holds a mesh.
fn torus(major: f32, minor: f32, n: u32, m: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let tau = std::f32::consts::TAU;
    let positions = (0..n)
        .flat_map(|i| (0..m).map(move |j| (i as f32 / n as f32 * tau, j as f32 / m as f32 * tau)))
        .map(|(u, v)| {
            Vec3::new(
                (major + minor * v.cos()) * u.cos(),
                minor * v.sin(),
                (major + minor * v.cos()) * u.sin(),
            )
        })
        .collect();
    let at = |i: u32, j: u32| (i % n) * m + (j % m);
    let faces = (0..n)
        .flat_map(|i| {
            (0..m).flat_map(move |j| {
                [[at(i, j), at(i, j + 1), at(i + 1, j)], [at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)]]
            })
        })
        .collect();
    (positions, faces)
}

fn main() -> lightwarp::Result<()> {
    let out = std::env::args().nth(1).map(std::path::PathBuf::from).unwrap_or_else(std::env::temp_dir);
    let engine = Engine::new(BackendChoice::Auto)?;
    println!("adapter: {}", engine.gpu.describe());

    // Settings: the same model the CLI and presets fill, here set in code.
    let mut settings = Settings::default();
    settings.image.size = Size(480, 360);
    settings.warping.alpha = 0.4;
    settings.shading.material = lightwarp::settings::MaterialName("glossy".into());
    settings.lines.enabled = lightwarp::lines::LineKinds::OUTLINE;

    let (positions, faces) = torus(1.0, 0.35, 48, 24);
    let input = Input::MeshData(Arc::new(Mesh::from_arrays(positions, faces, None, None)?));
    let view = settings.view(&input, None, None)?;

    // A render in memory: the picture, the linear radiance and the lines.
    let extras = Extras { radiance: true, lines: true, ..Default::default() };
    let frame = pipeline::render_frame(&engine, &settings.render_job(view.clone())?, extras)?;
    let radiance = frame.radiance.as_ref().map_or(0, Vec::len);
    println!(
        "render: {}x{} picture, {radiance} radiance texels, {} lines",
        frame.picture.width(),
        frame.picture.height(),
        frame.lines.len()
    );
    save(&frame.finished(&view), &out.join("torus-render.png"))?;

    // The curvature view of the same mesh: the engine keeps it prepared, nothing reloads.
    let frame = pipeline::curvature_frame(
        &engine,
        &settings.curvature_job(view.clone()),
        Extras { descriptor: true, ..Default::default() },
    )?;
    if let Some((gb, desc)) = &frame.descriptor {
        let covered: Vec<usize> = (0..gb.texels.len()).filter(|&i| gb.texels[i][3] > 0.0).collect();
        let mean = covered.iter().map(|&i| desc.mean(i)).sum::<f32>() / covered.len() as f32;
        println!("curvature: mean H over {} surface pixels = {mean:.2} per image height", covered.len());
    }
    save(&frame.finished(&view), &out.join("torus-curvature.png"))?;

    // A normal image from memory: a sphere seen from the front.
    let (w, h) = (256u32, 256u32);
    let normals = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32 * 2.0 - 1.0, 1.0 - (i / w) as f32 / h as f32 * 2.0);
            let z2 = 1.0 - x * x - y * y;
            (z2 > 0.0).then(|| Vec3::new(x, y, z2.sqrt()))
        })
        .collect();
    let input = Input::NormalImageData(Arc::new(NormalImage::from_normals(w, h, normals)?));
    let view = settings.view(&input, None, None)?;
    let frame = pipeline::render_frame(&engine, &settings.render_job(view.clone())?, Extras::default())?;
    save(&frame.finished(&view), &out.join("sphere-normals.png"))?;
    println!("wrote 3 pictures into {}", out.display());
    Ok(())
}

/// Writing is a separate step: here through lightwarp's atomic PNG writer.
fn save(picture: &image::RgbaImage, path: &std::path::Path) -> lightwarp::Result<()> {
    lightwarp::export::write_files(&[(path, lightwarp::export::FileData::Png(picture.clone()))])
}
