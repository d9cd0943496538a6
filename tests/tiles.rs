//! Tiled frames ([`lightwarp::tiles`]): every stage of a tile's window gives the whole
//! frame's pixels, and a frame cut into small tiles is the frame in one piece.

mod common;

use glam::Vec3;
use lightwarp::analysis::DiffusionMode;
use lightwarp::scene::{procedural, CameraSpec, NormalMode};
use lightwarp::settings::{Settings, Size, Verb};
use lightwarp::tiles::Rect;
use lightwarp::{pipeline, Extras, Input};

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_window_of_the_gbuffer_is_the_frames_pixels() {
    let (mesh, _) = lightwarp::pipeline::default_model().unwrap().placed();
    for e in common::engines() {
        let gpu_mesh = e.upload_mesh(&mesh, NormalMode::Auto { crease_angle: 60.0 }, None).unwrap();
        // One raster block, two side by side (RASTER_BLOCK = 2048), and the first again on
        // the scratch block the second left behind: a draw clears only its scissor of it.
        for (w, h) in [(300, 200), (2300, 300), (300, 200)] {
            let camera = CameraSpec::default().frame(&mesh.positions, w, h).unwrap();
            let whole = e.gbuffer(&gpu_mesh, &camera).unwrap().download(&e.gpu).unwrap();
            assert!(
                whole.texels.iter().filter(|t| t[3] > 0.0).count() > (w * h / 40) as usize,
                "the bunny is in the frame"
            );
            for window in [
                Rect { x: 64, y: 32, w: 100, h: 90 },
                Rect { x: 0, y: 130, w, h: 70 },
                Rect { x: w / 2 - 50, y: 10, w: 120, h: 150 },
            ] {
                let part = e.gbuffer_window(&gpu_mesh, &camera, window).unwrap().download(&e.gpu).unwrap();
                let expected = Rect::whole(w, h).crop(&whole.texels, &window);
                let differ = part.texels.iter().zip(&expected).filter(|(a, b)| a != b).count();
                assert_eq!(
                    differ,
                    0,
                    "{}: {differ} texels of {window:?} differ from the frame's",
                    common::name(e)
                );
                let albedo = Rect::whole(w, h).crop(&whole.albedo, &window);
                assert!(part.albedo == albedo, "{}: the albedo of {window:?}", common::name(e));
            }
        }
    }
}

/// The frame of `verb` with `settings`, whole and cut into tiles of `tile` output pixels:
/// (picture as written, SVG) of each.
fn whole_and_tiled(
    e: &lightwarp::Engine,
    verb: Verb,
    settings: &Settings,
    input: &Input,
    tile: u32,
) -> [(image::RgbaImage, String); 2] {
    [None, Some(tile)].map(|tile| {
        let mut s = settings.clone();
        s.image.tile = tile;
        let view = s.view(input, None, None).unwrap();
        let frame = pipeline::frame(e, verb, &s, &view, Extras { lines: true, ..Default::default() })
            .unwrap_or_else(|err| panic!("{verb:?} tiles {tile:?}: {err}"));
        (frame.finished(&view), frame.svg(&view).unwrap())
    })
}

fn preset(name: &str, verb: Verb) -> Settings {
    let mut s = Settings::default();
    lightwarp::style::load(name).unwrap().apply(&mut s, verb).unwrap();
    s.image.size = Size(300, 200);
    s
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn every_preset_in_64_pixel_tiles_is_the_frame_in_one_piece() {
    let fandisk = Input::Mesh(common::data("fandisk.obj"));
    for e in common::engines() {
        for (name, _) in lightwarp::style::BUILTIN {
            for input in [&Input::BuiltIn, &fandisk] {
                let [whole, tiled] = whole_and_tiled(e, Verb::Render, &preset(name, Verb::Render), input, 64);
                let covered = whole.0.pixels().filter(|p| p[3] > 0).count();
                assert!(covered > 300 * 200 / 10, "{name}: the model is in the picture");
                assert!(
                    whole.0 == tiled.0,
                    "{} {name} {input:?}: the tiled picture differs",
                    common::name(e)
                );
                assert!(whole.1 == tiled.1, "{} {name} {input:?}: the tiled lines differ", common::name(e));
            }
        }
        // The other verbs, and the analysis on the device as well as its twin.
        let mut gpu = preset("glossy", Verb::Render);
        gpu.set("analysis.device", &toml::Value::String("gpu".into())).unwrap();
        // Occlusion traced on the device (its pass takes the window's origin).
        let mut gpu_rays = preset("occlusion", Verb::Render);
        gpu_rays.set("analysis.device", &toml::Value::String("gpu".into())).unwrap();
        gpu_rays.occlusion.samples = 4;
        let cases = [
            (Verb::Curvature, preset("curvature", Verb::Curvature)),
            (Verb::Curvature, preset("hatch", Verb::Curvature)),
            // The streaks read 8k + 2 pixels around the core: the view's region is grown so.
            (Verb::Curvature, preset("directions", Verb::Curvature)),
            (Verb::Lines, preset("technical", Verb::Lines)),
            (Verb::Render, gpu),
            (Verb::Render, gpu_rays),
        ];
        for (verb, s) in cases {
            let [whole, tiled] = whole_and_tiled(e, verb, &s, &fandisk, 64);
            assert!(whole == tiled, "{} {verb:?}: the tiled frame differs", common::name(e));
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_normal_image_in_tiles_is_the_image_in_one_piece() {
    let input = Input::from_path(&common::data("normalmaps/tile_0000.webp"));
    let mut s = preset("glossy", Verb::Render);
    s.image.supersample = 1;
    for e in common::engines() {
        let [whole, tiled] = whole_and_tiled(e, Verb::Render, &s, &input, 100);
        assert_eq!(whole.0.dimensions(), (512, 512), "a normal image keeps its size");
        assert!(whole == tiled, "{}: the tiled normal image differs", common::name(e));
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_normal_images_albedo_and_depth_in_tiles_are_the_image_in_one_piece() {
    // The DirectX webp with a colour gradient for albedo and a depth image whose raised
    // disc makes silhouettes inside the mask: both companions go through each tile's
    // window of the G-buffer, at supersample 1 and 2.
    let dir = tempfile::tempdir().unwrap();
    let (albedo, depth) = (dir.path().join("albedo.png"), dir.path().join("depth.exr"));
    image::RgbImage::from_fn(512, 512, |x, y| image::Rgb([(x / 2) as u8, (y / 2) as u8, 160]))
        .save(&albedo)
        .unwrap();
    let disc = |x: u32, y: u32| (x as f32 - 300.0).hypot(y as f32 - 220.0) < 120.0;
    image::Rgb32FImage::from_fn(512, 512, |x, y| {
        image::Rgb([if disc(x, y) { 1.0 } else { 1.4 } + x as f32 * 1e-4; 3])
    })
    .save(&depth)
    .unwrap();
    let normals = common::data("normalmaps/tile_0000.webp");
    let with = |albedo: Option<&std::path::Path>, depth: Option<&std::path::Path>| Input::NormalImage {
        normals: normals.clone(),
        mask: None,
        albedo: albedo.map(Into::into),
        depth: depth.map(Into::into),
    };
    let input = with(Some(&albedo), Some(&depth));
    for supersample in [1, 2] {
        let mut s = preset("glossy", Verb::Render);
        s.image.supersample = supersample;
        s.lines.enabled = lightwarp::lines::LineKinds::OUTLINE;
        for e in common::engines() {
            let [whole, tiled] = whole_and_tiled(e, Verb::Render, &s, &input, 100);
            assert!(
                whole == tiled,
                "{} at supersample {supersample}: the tiled image differs",
                common::name(e)
            );
            // The companions are used: without them the picture and its lines differ.
            let [plain, _] = whole_and_tiled(e, Verb::Render, &s, &with(None, None), 100);
            assert!(
                plain.0 != whole.0 && plain.1 != whole.1,
                "{}: albedo and depth made no difference",
                common::name(e)
            );
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_spheres_outline_cut_by_four_tiles_is_one_closed_path_of_two_pi_r() {
    let sphere = procedural::uv_sphere(Vec3::ZERO, 0.8, 200, 400);
    let input = Input::MeshData(std::sync::Arc::new(sphere));
    let mut s = Settings::default();
    s.image.size = Size(400, 400);
    s.image.tile = Some(200); // four tiles, meeting at the sphere's centre
    s.camera.ortho = true;
    s.camera.ortho_height = Some(2.0);
    s.camera.azimuth = 0.0;
    s.camera.elevation = 0.0;
    let view = s.view(&input, None, None).unwrap();
    for e in common::engines() {
        let lines = pipeline::frame(e, Verb::Lines, &s, &view, Extras::default()).unwrap().lines;
        assert_eq!(lines.len(), 1, "{}: {} paths", common::name(e), lines.len());
        let want = 2.0 * std::f32::consts::PI * 0.8 * 200.0;
        let err = (lines[0].length() - want).abs() / want;
        assert!(lines[0].closed, "{}: the outline is closed", common::name(e));
        assert!(
            err < 0.02,
            "{}: {} px against 2πr = {want} ({:.2} %)",
            common::name(e),
            lines[0].length(),
            err * 100.0
        );
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_halo_shorter_than_the_diffusion_is_within_one_level_exact_or_in_a_pyramid() {
    // At scale 0.03 a 200-pixel-tall frame (supersampled twice) runs 288 iterations, and the
    // halo stops at 7 standard deviations (84 pixels): the kernel beyond weighs 2e-11. The
    // pyramid (the default beyond 64 steps) runs 71 steps on 2x2 cells, and its windows
    // start on even pixels of the frame; at scale 0.06 it runs 4x4 cells, on windows that
    // start on multiples of 4. On the device its halo stops at 5 of the coarse steps'
    // standard deviations; on the host the frame's coarsest level is made and diffused
    // first, and the tiles, coming back down from it, are the frame bit for bit.
    let cases = [
        (DiffusionMode::Exact, 0.03, None),
        (DiffusionMode::Auto, 0.03, Some(1)),
        (DiffusionMode::Auto, 0.06, Some(2)),
    ];
    for (mode, scale, levels) in cases {
        let mut s = preset("glossy", Verb::Render);
        s.analysis.scale = scale;
        s.analysis.diffusion = mode;
        s.lines.enabled = lightwarp::lines::LineKinds::NONE;
        let view = s.view(&Input::BuiltIn, None, None).unwrap();
        assert!(view.analysis.reach(400) < view.analysis.iterations_for(400), "the halo is truncated");
        assert_eq!(view.analysis.pyramid_for(400).map(|p| p.levels), levels);
        for e in common::engines() {
            let [whole, tiled] = whole_and_tiled(e, Verb::Render, &s, &Input::BuiltIn, 128);
            let most = whole
                .0
                .pixels()
                .zip(tiled.0.pixels())
                .map(|(a, b)| (0..4).map(|c| a[c].abs_diff(b[c])).max().unwrap())
                .max()
                .unwrap();
            assert!(most <= 1, "{} {mode:?} at {scale}: tiles differ by {most} levels", common::name(e));
            if levels.is_some() && view.device.resolve(e) == lightwarp::pipeline::AnalysisDevice::Cpu {
                assert!(whole == tiled, "{} at {scale}: the pyramid's tiles differ", common::name(e));
            }
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn tiles_that_cannot_be_made_are_refused_in_the_users_terms() {
    let e = &common::engines()[0];
    let frame_err = |s: &Settings| {
        let view = s.view(&Input::BuiltIn, None, None).unwrap();
        pipeline::frame(e, Verb::Render, s, &view, Extras::default()).unwrap_err().to_string()
    };
    // A frame too wide for the adapter's largest image, in the size the user asked for.
    let mut wide = preset("glossy", Verb::Render);
    wide.image.size = Size(10000, 100);
    let err = frame_err(&wide);
    assert!(err.contains("--size 10000x100 at --supersample 2"), "{err}");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn the_raw_channels_of_a_tiled_view_are_the_frames() {
    // Supersampled twice: the raw channels come from a second, unsupersampled set of tiles.
    let s = preset("curvature", Verb::Curvature);
    let input = Input::Mesh(common::data("fandisk.obj"));
    for e in common::engines() {
        let [whole, tiled] = [None, Some(64)].map(|tile| {
            let mut s = s.clone();
            s.image.tile = tile;
            let view = s.view(&input, None, None).unwrap();
            let extras = Extras { descriptor: true, ..Default::default() };
            pipeline::frame(e, Verb::Curvature, &s, &view, extras).unwrap().descriptor.expect("asked for")
        });
        let ((gw, dw), (gt, dt)) = (&whole, &tiled);
        assert!(gw.texels.iter().filter(|t| t[3] > 0.0).count() > 300 * 200 / 10, "fandisk is there");
        assert!(gw.texels == gt.texels && gw.albedo == gt.albedo, "{}: the G-buffer", common::name(e));
        assert!(
            dw.edges == dt.edges && dw.g == dt.g && dw.curv == dt.curv,
            "{}: the descriptor",
            common::name(e)
        );
        // The raw EXR, written a row of tiles at a time, holds those channels: the same
        // file whole or in tiles.
        let dir = tempfile::tempdir().unwrap();
        let files = [None, Some(64)].map(|tile| {
            let mut s = s.clone();
            s.image.tile = tile;
            let view = s.view(&input, None, None).unwrap();
            let (png, raw) =
                (dir.path().join(format!("{tile:?}.png")), dir.path().join(format!("{tile:?}.exr")));
            pipeline::write(e, Verb::Curvature, &s, view, &png, Some(&raw)).unwrap();
            std::fs::read(&raw).unwrap()
        });
        assert!(files[0] == files[1], "{}: the raw files differ", common::name(e));
        let path = dir.path().join("None.exr");
        let (channels, size) = common::read_exr(&path);
        assert_eq!(size, (300, 200));
        for (name, want) in lightwarp::export::raw_channels(gw, dw) {
            assert!(channels[name] == want, "{}: channel {name} of the file", common::name(e));
        }
        assert!(std::fs::read_dir(dir.path()).unwrap().all(|f| !f
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains("tmp")));
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_renders_exr_written_a_row_of_tiles_at_a_time_is_the_frames_radiance() {
    let fandisk = Input::Mesh(common::data("fandisk.obj"));
    let mut s = preset("occlusion", Verb::Render);
    s.occlusion.samples = 4;
    for e in common::engines() {
        let view = s.view(&fandisk, None, None).unwrap();
        let extras = Extras { radiance: true, ..Default::default() };
        let frame = pipeline::frame(e, Verb::Render, &s, &view, extras).unwrap();
        let (rgba, ao) = (frame.radiance.expect("asked for"), frame.occlusion.expect("occlusion is on"));
        assert!(rgba.iter().filter(|p| p[3] > 0.0).count() > 300 * 200 / 10, "fandisk is there");
        let dir = tempfile::tempdir().unwrap();
        for tile in [None, Some(64)] {
            let mut s = s.clone();
            s.image.tile = tile;
            let exr = dir.path().join(format!("{tile:?}.exr"));
            pipeline::write(e, Verb::Render, &s, s.view(&fandisk, None, None).unwrap(), &exr, None).unwrap();
            let (channels, size) = common::read_exr(&exr);
            assert_eq!(size, (300, 200));
            for (c, name) in ["R", "G", "B", "A"].iter().enumerate() {
                let want: Vec<f32> = rgba.iter().map(|p| p[c]).collect();
                assert!(channels[*name] == want, "{} tiles {tile:?}: channel {name}", common::name(e));
            }
            assert!(channels["ao"] == ao, "{} tiles {tile:?}: the occlusion", common::name(e));
        }
        let names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|f| f.unwrap().file_name().to_string_lossy().into())
            .collect();
        assert!(names.iter().all(|n| n.ends_with(".exr") && !n.contains("tmp")), "{names:?}");
    }
}
