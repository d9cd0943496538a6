//! Ambient occlusion (`--ao`): analytic oracles (an open plane, the inner corner of two
//! planes with and without a distance), warped against plain, the GPU pass against the CPU
//! path, and determinism.

mod common;

use glam::Vec3;
use lightwarp::pipeline::{self, Input};
use lightwarp::scene::Mesh;
use lightwarp::settings::{Settings, Size, Verb};
use lightwarp::{Engine, Extras};
use std::sync::Arc;

/// A quad of two triangles: corner `o`, edges `a` and `b`.
fn quad(o: Vec3, a: Vec3, b: Vec3, into: &mut (Vec<Vec3>, Vec<[u32; 3]>)) {
    let n = into.0.len() as u32;
    into.0.extend([o, o + a, o + a + b, o + b]);
    into.1.extend([[n, n + 1, n + 2], [n, n + 2, n + 3]]);
}

fn mesh(parts: (Vec<Vec3>, Vec<[u32; 3]>)) -> Input {
    Input::MeshData(Arc::new(Mesh::from_arrays(parts.0, parts.1, None, None).unwrap()))
}

/// Settings for an occlusion frame of `size` pixels, no supersampling or subdivision, from
/// `eye` to `target` (model units) with an orthographic height (or perspective).
fn settings(size: u32, (eye, target, up): (Vec3, Vec3, Vec3), ortho: Option<f32>, samples: u32) -> Settings {
    let mut s = Settings::default();
    s.image.size = Size(size, size);
    s.image.supersample = 1;
    s.scene.subdivide = lightwarp::scene::Subdivide::Levels(0);
    s.camera.eye = Some(eye);
    s.camera.target = Some(target);
    s.camera.up = Some(up);
    s.camera.ortho_height = ortho;
    s.occlusion.mode = lightwarp::occlusion::Occlusion::Plain;
    s.occlusion.samples = samples;
    s
}

/// The frame's occlusion per output pixel, over its coverage (NaN off the surface).
fn occlusion(e: &Engine, s: &Settings, input: &Input) -> Vec<f32> {
    let view = s.view(input, None, None).unwrap();
    let frame = pipeline::frame(e, Verb::Render, s, &view, Extras { radiance: true, ..Default::default() })
        .unwrap_or_else(|err| panic!("{}: {err}", common::name(e)));
    let (ao, rgba) = (frame.occlusion.expect("asked for"), frame.radiance.expect("asked for"));
    ao.iter().zip(&rgba).map(|(a, p)| if p[3] >= 1.0 { a / p[3] } else { f32::NAN }).collect()
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn an_open_plane_has_occlusion_one_everywhere() {
    let mut parts = (vec![], vec![]);
    quad(Vec3::new(-1.0, -1.0, 0.0), Vec3::X * 2.0, Vec3::Y * 2.0, &mut parts);
    let plane = mesh(parts);
    for e in common::engines() {
        // Facing the camera, and seen at 60° from its normal in perspective (depths vary,
        // so reconstructed points carry the rasterizer's rounding).
        for (eye, ortho) in [(Vec3::new(0.0, 0.0, 3.0), Some(1.5)), (Vec3::new(0.0, -2.6, 1.5), None)] {
            for device in ["cpu", "gpu"] {
                let mut s = settings(48, (eye, Vec3::ZERO, Vec3::Y), ortho, 64);
                s.set("analysis.device", &toml::Value::String(device.into())).unwrap();
                let ao = occlusion(e, &s, &plane);
                let covered: Vec<f32> = ao.iter().copied().filter(|a| !a.is_nan()).collect();
                assert!(covered.len() > 500, "the plane is in the picture");
                let worst = covered.iter().copied().fold(1.0, f32::min);
                assert_eq!(
                    worst,
                    1.0,
                    "{} {device} {eye}: a ray of the open plane was occluded",
                    common::name(e)
                );
            }
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_curved_closed_surface_does_not_occlude_itself() {
    // A sphere of 48 x 96 facets, subdivided: the shading normals differ from the facets'
    // planes, so rays leave at grazing angles through neighbouring facets unless the origin
    // is off the surface. Only rays within a degree or so of the horizon may still be lost
    // (a cosine weight of 3e-4 a degree squared).
    let sphere = lightwarp::scene::procedural::uv_sphere(Vec3::ZERO, 1.0, 48, 96);
    let input = Input::MeshData(Arc::new(sphere));
    for e in common::engines() {
        for device in ["cpu", "gpu"] {
            let mut s = settings(64, (Vec3::new(0.0, 0.4, 3.0), Vec3::ZERO, Vec3::Y), None, 64);
            s.scene.subdivide = lightwarp::scene::Subdivide::Levels(1);
            s.set("analysis.device", &toml::Value::String(device.into())).unwrap();
            let ao = occlusion(e, &s, &input);
            let covered: Vec<f32> = ao.iter().copied().filter(|a| !a.is_nan()).collect();
            let mean = covered.iter().sum::<f32>() / covered.len() as f32;
            let worst = covered.iter().copied().fold(1.0, f32::min);
            assert!(covered.len() > 1500, "the sphere is in the picture");
            assert!(
                mean > 0.999 && worst >= 1.0 - 2.0 / 64.0,
                "{} {device}: mean {mean}, worst {worst}",
                common::name(e)
            );
        }
    }
}

/// A floor (y = 0, x > 0) and a wall (x = 0) `l` units long, seen from above over x in
/// [0, 1]; returns each image column's mean occlusion and its x.
fn corner_columns(e: &Engine, l: f32, distance: Option<f32>, device: &str) -> Vec<(f32, f32)> {
    let mut parts = (vec![], vec![]);
    quad(Vec3::new(0.0, 0.0, -l), Vec3::Z * 2.0 * l, Vec3::X * l, &mut parts);
    quad(Vec3::new(0.0, 0.0, -l), Vec3::Y * l, Vec3::Z * 2.0 * l, &mut parts);
    let size = 64;
    let view = (Vec3::new(0.5, 2.0, 0.0), Vec3::new(0.5, 0.0, 0.0), Vec3::NEG_Z);
    let mut s = settings(size, view, Some(1.0), 1024);
    s.set("analysis.device", &toml::Value::String(device.into())).unwrap();
    if let Some(d) = distance {
        // --ao-distance is a fraction of the bounding radius: half the box's diagonal.
        let radius = 0.5 * Vec3::new(l, l, 2.0 * l).length();
        s.occlusion.distance = lightwarp::occlusion::Distance::Radius(d / radius);
    }
    let ao = occlusion(e, &s, &mesh(parts));
    (0..size as usize)
        .filter_map(|c| {
            // Rows away from the picture's edges; columns whose pixels all see the floor.
            let column: Vec<f32> = (8..size as usize - 8).map(|r| ao[r * size as usize + c]).collect();
            let x = (c as f32 + 0.5) / size as f32;
            (x > 0.03 && column.iter().all(|a| !a.is_nan()))
                .then(|| (x, column.iter().sum::<f32>() / column.len() as f32))
        })
        .collect()
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_floor_in_the_corner_of_a_wall_sees_half_its_sky_at_any_distance() {
    let e = &common::engines()[0];
    for device in ["cpu", "gpu"] {
        let columns = corner_columns(e, 400.0, None, device);
        assert!(columns.len() > 50, "the floor is in the picture");
        for (x, ao) in columns {
            // The wall's far edge hides about x / l of the sky's weight.
            assert!((ao - 0.5).abs() < 0.01, "{device}: at {x:.3} from the wall, occlusion {ao:.4}, not 1/2");
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_floor_near_a_wall_within_a_distance_matches_the_closed_form() {
    let e = &common::engines()[0];
    let d = 0.5;
    for device in ["cpu", "gpu"] {
        let columns = corner_columns(e, 400.0, Some(d), device);
        let mut near = 0;
        for (x, ao) in columns {
            // A cosine-weighted direction is a uniform point of the unit disc below it; the
            // wall is reached within d where its component towards the wall exceeds a = x/d:
            // a circular segment of the disc.
            let a = (x / d).min(1.0);
            let want = 1.0 - (a.acos() - a * (1.0 - a * a).sqrt()) / std::f32::consts::PI;
            assert!(
                (ao - want).abs() < 0.012,
                "{device}: at {x:.3}, occlusion {ao:.4}, closed form {want:.4}"
            );
            near += (x < d) as u32;
        }
        assert!(near > 20, "columns within the distance");
    }
}

/// Plain and warped occlusion of the bunny at `alpha`.
fn plain_and_warped(e: &Engine, alpha: f32, device: &str) -> [(Vec<f32>, image::RgbaImage); 2] {
    let input = Input::BuiltIn;
    [lightwarp::occlusion::Occlusion::Plain, lightwarp::occlusion::Occlusion::Warped].map(|mode| {
        let mut s = Settings::default();
        s.image.size = Size(120, 90);
        s.occlusion.mode = mode;
        s.occlusion.samples = 16;
        s.warping.alpha = alpha;
        s.set("analysis.device", &toml::Value::String(device.into())).unwrap();
        let view = s.view(&input, None, None).unwrap();
        let frame =
            pipeline::frame(e, Verb::Render, &s, &view, Extras { radiance: true, ..Default::default() })
                .unwrap();
        (frame.occlusion.unwrap(), frame.picture)
    })
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn warped_occlusion_at_alpha_zero_is_plain_occlusion_bit_for_bit() {
    for e in common::engines() {
        for device in ["cpu", "gpu"] {
            let [plain, warped] = plain_and_warped(e, 0.0, device);
            assert!(plain.0 == warped.0, "{} {device}: the occlusion differs", common::name(e));
            assert!(plain.1 == warped.1, "{} {device}: the picture differs", common::name(e));
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn the_warp_only_darkens_rays_and_does_so_where_the_surface_curves() {
    let e = &common::engines()[0];
    let [plain, warped] = plain_and_warped(e, 0.5, "cpu");
    let darker = plain.0.iter().zip(&warped.0).filter(|(p, w)| w < p).count();
    assert!(plain.0.iter().zip(&warped.0).all(|(p, w)| w <= p), "a warped ray came out brighter");
    let covered = plain.0.iter().filter(|p| **p > 0.0).count();
    assert!(darker * 10 > covered, "only {darker} of {covered} pixels darkened by the warp");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn the_gpu_traversal_matches_the_cpu_path() {
    for e in common::engines() {
        let [gpu, cpu] = ["gpu", "cpu"].map(|device| plain_and_warped(e, 0.5, device));
        for (which, g, c) in [("plain", &gpu[0].0, &cpu[0].0), ("warped", &gpu[1].0, &cpu[1].0)] {
            let mean = g.iter().zip(c).map(|(a, b)| (a - b).abs()).sum::<f32>() / g.len() as f32;
            // 16 rays an output pixel: one ray is 1/16; grazing rays may fall either way.
            let apart = g.iter().zip(c).filter(|(a, b)| (*a - *b).abs() > 1.5 / 16.0).count();
            assert!(mean < 2e-3, "{} {which}: mean difference {mean}", common::name(e));
            assert!(apart * 200 < g.len(), "{} {which}: {apart} pixels apart", common::name(e));
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_seed_gives_the_same_occlusion_and_another_seed_other_noise() {
    let e = &common::engines()[0];
    let input = Input::BuiltIn;
    let run = |seed: u32| {
        let mut s = Settings::default();
        s.image.size = Size(80, 60);
        s.occlusion.mode = lightwarp::occlusion::Occlusion::Plain;
        s.occlusion.samples = 8;
        s.occlusion.seed = seed;
        let view = s.view(&input, None, None).unwrap();
        pipeline::frame(e, Verb::Render, &s, &view, Extras { radiance: true, ..Default::default() })
            .unwrap()
            .occlusion
            .unwrap()
    };
    let (a, b, c) = (run(1), run(1), run(2));
    assert!(a == b, "the same seed gave other values");
    assert!(a != c, "another seed gave the same values");
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!((mean(&a) - mean(&c)).abs() < 0.01, "two seeds disagree on the mean");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_render_exr_carries_the_occlusion_as_a_channel() {
    let dir = tempfile::tempdir().unwrap();
    let exr = dir.path().join("ao.exr");
    for ao in ["off", "plain"] {
        let out = common::lightwarp(&[
            "render",
            "--size",
            "48x36",
            "--ao",
            ao,
            "--ao-samples",
            "8",
            "-o",
            exr.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let (channels, size) = common::read_exr(&exr);
        assert_eq!(size, (48, 36));
        let Some(values) = channels.get("ao") else {
            assert_eq!(ao, "off", "--ao plain wrote no ao channel");
            continue;
        };
        assert_eq!(ao, "plain", "--ao off wrote an ao channel");
        // Premultiplied like the radiance: within [0, A], open convex parts near A.
        let alpha = &channels["A"];
        assert!(values.iter().zip(alpha).all(|(o, a)| *o >= 0.0 && *o <= a + 1e-6));
        let inside: Vec<f32> =
            values.iter().zip(alpha).filter(|(_, a)| **a == 1.0).map(|(o, _)| *o).collect();
        let mean = inside.iter().sum::<f32>() / inside.len() as f32;
        assert!(
            inside.len() > 200 && mean > 0.5 && mean < 1.0,
            "mean occlusion {mean} over {} pixels",
            inside.len()
        );
    }
}

#[test]
fn occlusion_of_a_normal_image_is_refused_by_name() {
    let out = tempfile::tempdir().unwrap();
    let png = out.path().join("ao.png");
    let normals = common::data_arg("normalmaps/tile_0000.webp");
    common::refuses(
        &["render", "--normals", &normals, "-o", png.to_str().unwrap()],
        &[
            (vec!["--ao", "plain"], "a normal image has no geometry"),
            (vec!["--ao", "sometimes"], "--ao sometimes: expected off, plain or warped"),
            (vec!["--ao", "plain", "--ao-samples", "0"], "--ao-samples 0 is out of range"),
            (vec!["--ao", "plain", "--ao-distance", "-1"], "--ao-distance -1 is out of range"),
            (
                vec!["--ao", "plain", "--ao-distance", "far"],
                "--ao-distance far: expected unbounded or a number",
            ),
        ],
        &png,
    );
}
