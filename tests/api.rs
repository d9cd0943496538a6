//! The library API without the command line: inputs from memory give the frames their
//! files give, frames hold what was asked, and bad arrays are clear errors.

mod common;

use common::hard;

use glam::Vec3;
use lightwarp::scene::normal_image::NormalImage;
use lightwarp::scene::Mesh;
use lightwarp::settings::Size;
use lightwarp::{pipeline, Extras, Input, Settings};
use std::sync::Arc;

fn small() -> Settings {
    let mut s = Settings::default();
    s.image.size = Size(96, 72);
    s
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_mesh_from_arrays_renders_as_its_file() {
    let file = Mesh::load(&hard("cube_welded.obj")).unwrap();
    let arrays = Mesh::from_arrays(file.positions.clone(), file.faces.clone(), None, None).unwrap();
    let s = small();
    for e in common::engines() {
        let frame = |input: Input| {
            let view = s.view(&input, None, None).unwrap();
            let f =
                pipeline::render_frame(e, &s.render_job(view.clone()).unwrap(), Extras::default()).unwrap();
            f.finished(&view)
        };
        let from_file = frame(Input::Mesh(hard("cube_welded.obj")));
        let from_memory = frame(Input::MeshData(Arc::new(arrays.clone())));
        assert!(from_file.pixels().filter(|p| p[3] > 0).count() > 96 * 72 / 5, "the cube is there");
        assert!(
            from_file == from_memory,
            "{}: the same mesh from memory renders the same bits",
            common::name(e)
        );
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn frames_hold_what_was_asked() {
    let s = small();
    let view = s.view(&Input::BuiltIn, None, None).unwrap();
    for e in common::engines() {
        let all = Extras { lines: true, radiance: true, descriptor: true };
        let r = pipeline::render_frame(e, &s.render_job(view.clone()).unwrap(), all).unwrap();
        assert_eq!(r.picture.dimensions(), (96, 72));
        assert_eq!(r.radiance.as_ref().map(Vec::len), Some(96 * 72), "radiance at the output size");
        assert!(!r.lines.is_empty() && r.unwarped.is_none());
        let c = pipeline::curvature_frame(e, &s.curvature_job(view.clone()), all).unwrap();
        let (gb, _) = c.descriptor.as_ref().expect("the descriptor was asked for");
        assert_eq!((gb.width, gb.height), (96, 72), "the descriptor at the output size");
        let plain = pipeline::curvature_frame(e, &s.curvature_job(view.clone()), Extras::default()).unwrap();
        assert!(
            plain.descriptor.is_none() && plain.lines.is_empty(),
            "nothing beyond the picture unless asked"
        );
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_normal_image_from_memory_is_a_convex_sphere() {
    let (w, h) = (128u32, 128u32);
    let normals: Vec<Option<Vec3>> = (0..w * h)
        .map(|i| {
            let (x, y) = (
                ((i % w) as f32 + 0.5) / w as f32 * 2.0 - 1.0,
                1.0 - ((i / w) as f32 + 0.5) / h as f32 * 2.0,
            );
            let z2 = 0.81 - x * x - y * y;
            (z2 > 0.0).then(|| Vec3::new(x, y, z2.sqrt()))
        })
        .collect();
    let image = NormalImage::from_normals(w, h, normals).unwrap();
    let s = small();
    let view = s.view(&Input::NormalImageData(Arc::new(image)), None, None).unwrap();
    for e in common::engines() {
        let extras = Extras { descriptor: true, ..Default::default() };
        let f = pipeline::curvature_frame(e, &s.curvature_job(view.clone()), extras).unwrap();
        assert_eq!(f.picture.dimensions(), (w, h), "the image sets the size");
        let (gb, desc) = f.descriptor.unwrap();
        // Inside (away from the outline) a sphere seen from outside is convex: H < 0.
        let centre = (h / 2 * w + w / 2) as usize;
        assert!(gb.texels[centre][3] > 0.0 && desc.mean(centre) < 0.0, "H = {}", desc.mean(centre));
    }
}

#[test]
fn bad_arrays_are_clear_errors() {
    let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    let msg = |r: lightwarp::Result<Mesh>| r.unwrap_err().to_string();
    let e = msg(Mesh::from_arrays(p.clone(), vec![[0, 1, 5]], None, None));
    assert!(e.contains("<mesh from arrays>") && e.contains("vertex 6 of 3"), "{e}");
    let e = msg(Mesh::from_arrays(p.clone(), vec![[0, 1, 2]], Some(vec![Vec3::Z]), None));
    assert!(e.contains("1 normals for 3 positions"), "{e}");
    let e = NormalImage::from_normals(2, 2, vec![None; 3]).unwrap_err().to_string();
    assert!(e.contains("3 normals for a 2x2 image"), "{e}");
    let e = NormalImage::from_normals(1, 1, vec![Some(-Vec3::Z)]).unwrap_err().to_string();
    assert!(e.contains("face the camera"), "{e}");
}

/// `mesh` with every point taken to `p * scale + offset` (in f64, then rounded to f32).
fn moved(mesh: &Mesh, scale: f64, offset: f64) -> Mesh {
    let at = |p: Vec3| (p.as_dvec3() * scale + offset).as_vec3();
    Mesh { positions: mesh.positions.iter().map(|p| at(*p)).collect(), ..mesh.clone() }
}

/// Pixels (of 0..=255 per channel) that differ by more than two levels.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels().zip(b.pixels()).filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 2)).count()
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_model_frames_alike_at_any_scale_and_place() {
    let bunny = Mesh::load(&common::data("bunny.obj")).unwrap();
    let cube = Mesh::load(&hard("cube_welded.obj")).unwrap();
    let s = small();
    let extras = Extras { descriptor: true, ..Default::default() };
    for e in common::engines() {
        let frame = |mesh: Mesh, s: &Settings| {
            let view = s.view(&Input::MeshData(Arc::new(mesh)), None, None).unwrap();
            pipeline::curvature_frame(e, &s.curvature_job(view), extras).unwrap()
        };
        // f32 keeps a model's relative precision at any scale; far out, only points on its
        // coarser grid are kept (the cube's corners at 2^30 ± 2^10 are).
        let far_out = 2f64.powi(30);
        for (mesh, scale, offset) in
            [(&bunny, 1e20, 0.0), (&bunny, 1e-10, 0.0), (&bunny, 1e-30, 3e-30), (&cube, 1024.0, far_out)]
        {
            let unit = frame(mesh.clone(), &s);
            let far = frame(moved(mesh, scale, offset), &s);
            let covered = unit.picture.pixels().filter(|p| p[3] > 0).count();
            assert!(covered > 96 * 72 / 8, "the model is there");
            let bad = differing(&unit.picture, &far.picture);
            assert!(
                bad * 200 < covered,
                "{}: x{scale} +{offset}: {bad} of {covered} pixels differ",
                common::name(e)
            );
            // Depths come back in the model's units.
            let ((g1, _), (g2, _)) = (unit.descriptor.unwrap(), far.descriptor.unwrap());
            let centre = (36 * 96 + 48) as usize;
            let ratio = g2.texels[centre][3] as f64 / g1.texels[centre][3] as f64 / scale;
            assert!(
                (ratio - 1.0).abs() < 1e-3,
                "x{scale}: depth {} for {}",
                g2.texels[centre][3],
                g1.texels[centre][3]
            );
        }
        // An explicit eye and target move with the model.
        let mut looking = s.clone();
        (looking.camera.eye, looking.camera.target, looking.camera.up) =
            (Some(Vec3::new(0.3, 0.2, 0.5)), Some(Vec3::new(0.0, 0.1, 0.0)), Some(Vec3::Y));
        let unit = frame(bunny.clone(), &looking);
        let mut far_look = looking.clone();
        far_look.camera.eye = far_look.camera.eye.map(|p| p * 1e-12);
        far_look.camera.target = far_look.camera.target.map(|p| p * 1e-12);
        let far = frame(moved(&bunny, 1e-12, 0.0), &far_look);
        let covered = unit.picture.pixels().filter(|p| p[3] > 0).count();
        assert!(covered > 100 && differing(&unit.picture, &far.picture) * 200 < covered);
    }
}

#[test]
fn range_bounds_hold_at_f32_precision() {
    // 0.1 as f32 is 0.100000001: the declared bound itself must be accepted.
    let mut s = Settings::default();
    for (key, bound) in [("analysis.scale", 0.1), ("lines.width", 0.01)] {
        s.set(key, &toml::Value::Float(bound)).unwrap_or_else(|e| panic!("{key} = {bound}: {e}"));
    }
    let view = s.view(&Input::BuiltIn, None, None).unwrap();
    assert!(view.analysis.check().is_ok(), "and the library's own check agrees");
    let e = s.set("analysis.scale", &toml::Value::Float(0.1001)).unwrap_err().to_string();
    assert!(e.contains("out of range (0 to 0.1)"), "{e}");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_frame_kept_on_the_device_is_the_render() {
    for e in common::engines() {
        for (supersample, background) in [(1, "transparent"), (2, "white"), (2, "transparent")] {
            let mut s = small();
            s.image.supersample = supersample;
            s.set("image.background", &toml::Value::String(background.into())).unwrap();
            s.set("analysis.device", &toml::Value::String("gpu".into())).unwrap();
            s.set("stylize.gamma", &toml::Value::Float(0.5)).unwrap();
            let job = s.render_job(s.view(&Input::BuiltIn, None, None).unwrap()).unwrap();
            let (texture, timings) = pipeline::resident_frame(e, &job, false).unwrap();
            let stages: Vec<&str> = timings.0.iter().map(|(stage, _)| *stage).collect();
            assert_eq!(stages, ["gbuffer", "analysis", "shading", "view"]);
            let pixels =
                lightwarp::gpu::readback::read_texture::<[u8; 4]>(&e.gpu, &texture).unwrap().into_flattened();
            let on_device = image::RgbaImage::from_raw(96, 72, pixels).expect("96x72 RGBA8");
            let on_host = pipeline::render_frame(e, &job, Extras::default()).unwrap().picture;
            let worst = on_device
                .pixels()
                .zip(on_host.pixels())
                .flat_map(|(a, b)| a.0.iter().zip(b.0).map(|(x, y)| x.abs_diff(y)))
                .max();
            let covered = on_host.pixels().filter(|p| p[3] == 255).count();
            assert!(covered > 96 * 72 / 5, "the bunny is there");
            assert!(
                worst <= Some(1),
                "{} k={supersample} {background}: differs by {worst:?} levels",
                common::name(e)
            );
            // Premultiplied (for egui): levels times alpha, alpha the same.
            let (texture, _) = pipeline::resident_frame(e, &job, true).unwrap();
            let pixels =
                lightwarp::gpu::readback::read_texture::<[u8; 4]>(&e.gpu, &texture).unwrap().into_flattened();
            let times_alpha = |p: &image::Rgba<u8>, c: usize| (p[c] as f32 * p[3] as f32 / 255.0 + 0.5) as u8;
            for (q, p) in pixels.chunks_exact(4).zip(on_host.pixels()) {
                assert!(
                    (0..3).all(|c| q[c].abs_diff(times_alpha(p, c)) <= 1) && q[3].abs_diff(p[3]) <= 1,
                    "{q:?} {p:?}"
                );
            }
        }
    }
}
