//! Path tracing (`--trace`): the white furnace, convergence to the real-time Eq. 2 without
//! shadows or bounce, noise falling as 1/√N, determinism across seeds and tiles, mirror and
//! glass paths, and the refusals. The tracer runs on the CPU; the G-buffer it starts from
//! needs an adapter, so these are GPU tests (one backend: the paths do not depend on it).

mod common;

use glam::Vec3;
use lightwarp::pipeline::{self, Input};
use lightwarp::settings::{Settings, Size, Verb};
use lightwarp::{Engine, Extras};
use std::sync::Arc;

/// Settings for a `size` x `size` frame without supersampling, of `material` under `env`.
fn settings(size: u32, env: &str, material: &str, alpha: f32) -> Settings {
    let mut s = Settings::default();
    s.image.size = Size(size, size);
    s.image.supersample = 1;
    s.set("shading.env", &toml::Value::String(env.into())).unwrap();
    s.set("shading.material", &toml::Value::String(material.into())).unwrap();
    s.warping.alpha = alpha;
    s
}

/// The same settings, traced with `spp` paths a pixel and `seed`.
fn traced(s: &Settings, spp: u32, seed: u32) -> Settings {
    let mut t = s.clone();
    t.trace.enabled = true;
    t.trace.samples = spp;
    t.occlusion.seed = seed;
    t
}

/// Linear radiance per output pixel, over its coverage (None off the surface).
fn radiance(e: &Engine, s: &Settings, input: &Input) -> Vec<Option<Vec3>> {
    let view = s.view(input, None, None).unwrap();
    let frame = pipeline::frame(e, Verb::Render, s, &view, Extras { radiance: true, ..Default::default() })
        .unwrap_or_else(|err| panic!("{}: {err}", common::name(e)));
    let rgba = frame.radiance.expect("asked for");
    rgba.iter().map(|p| (p[3] >= 1.0).then(|| Vec3::new(p[0], p[1], p[2]) / p[3])).collect()
}

fn sphere() -> Input {
    Input::MeshData(Arc::new(lightwarp::scene::procedural::uv_sphere(Vec3::ZERO, 1.0, 48, 96)))
}

fn cow() -> Input {
    Input::Mesh(common::data("cow.obj"))
}

/// Mean luminance-like sum over the pixels both cover, and the root-mean-square difference.
fn compare(a: &[Option<Vec3>], b: &[Option<Vec3>]) -> (f32, f32, usize) {
    let pairs: Vec<(Vec3, Vec3)> = a.iter().zip(b).filter_map(|(x, y)| Some(((*x)?, (*y)?))).collect();
    let n = pairs.len() as f32;
    let mean = pairs.iter().map(|(x, _)| x.element_sum() / 3.0).sum::<f32>() / n;
    let rms = (pairs.iter().map(|(x, y)| (*x - *y).length_squared() / 3.0).sum::<f32>() / n).sqrt();
    (mean, rms, pairs.len())
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_white_sphere_in_a_white_furnace_reflects_what_its_brdf_says() {
    // A closed convex mesh under a uniform sky of radiance one: no path meets the mesh
    // again, so what comes back is the sky through the BRDF's directional albedo. For
    // Ashikhmin–Shirley's diffuse lobe that is 1 − (1 − n·e/2)⁵ (0.97 head on, less at the
    // rim), which the real-time shading gives in closed form; mirror and glass (white) send
    // every path to the sky with weight one, so they return the sky itself.
    let e = &common::engines()[0];
    let mut s = settings(64, "uniform", "diffuse", 0.0);
    s.set("shading.color", &toml::Value::String("#ffffff".into())).unwrap();
    s.shading.tonemap = lightwarp::view::Tonemap::Clamp;
    let closed = radiance(e, &s, &sphere());
    let paths = radiance(e, &traced(&s, 256, 1), &sphere());
    let (mean, rms, n) = compare(&paths, &closed);
    let (closed_mean, _, _) = compare(&closed, &paths);
    assert!(n > 2000, "the sphere is in the picture ({n} pixels)");
    assert!(closed_mean > 0.8 && closed_mean < 0.97, "the closed form's mean {closed_mean}");
    assert!((mean / closed_mean - 1.0).abs() < 0.01, "traced mean {mean} against {closed_mean}");
    // One cosine-weighted ray a path: the lobe's own spread over 256 paths.
    assert!(rms < 0.03, "pixels {rms} from the closed form");
    for material in ["mirror", "glass"] {
        s.set("shading.material", &toml::Value::String(material.into())).unwrap();
        let paths = radiance(e, &traced(&s, 16, 1), &sphere());
        let worst =
            paths.iter().flatten().map(|l| (l.max_element() - 1.0).abs().max((l.min_element() - 1.0).abs()));
        let worst = worst.fold(0.0, f32::max);
        assert!(worst < 1e-3, "{material}: a pixel {worst} from the sky's radiance");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn without_shadows_or_bounce_the_paths_give_the_real_time_image() {
    // The cow's concavities, the studio's coloured lights, warping and a glossy lobe: with
    // no shadow ray and no bounce, a path is Eq. 2 itself, as the shading pass computes it.
    let e = &common::engines()[0];
    let s = settings(96, "studio", "glossy", 0.4);
    let real_time = radiance(e, &s, &cow());
    let mut t = traced(&s, 4, 1);
    t.trace.no_shadows = true;
    t.trace.no_indirect = true;
    let paths = radiance(e, &t, &cow());
    let (mean, rms, n) = compare(&paths, &real_time);
    assert!(n > 2000, "the cow is in the picture ({n} pixels)");
    assert!(rms < 2e-3 * mean.max(1e-3), "{rms} apart (mean {mean})");
    // With shadows, the cow is darker where its own body hides the lights (its legs, under
    // its belly), and nowhere brighter.
    t.trace.no_shadows = false;
    let shadowed = radiance(e, &t, &cow());
    let (dark, _, _) = compare(&shadowed, &real_time);
    let pairs = || shadowed.iter().zip(&real_time).filter_map(|(a, b)| Some(((*a)?, (*b)?)));
    // Each path's light is the unshadowed sum's luminance or none (the light a path takes
    // is picked by luminance), so no pixel's luminance grows.
    let lum = lightwarp::color::luminance;
    let darker = pairs().filter(|(a, b)| lum(*a) < 0.7 * lum(*b)).count();
    let brighter = pairs().filter(|(a, b)| lum(*a) > 1.001 * lum(*b) + 1e-6).count();
    assert!(dark < mean && darker * 50 > n, "shadows keep {dark} of {mean}; {darker} of {n} pixels lose 30%");
    assert_eq!(brighter, 0, "pixels brighter with shadows");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn the_noise_falls_as_one_over_the_root_of_the_paths() {
    // Two seeds give independent estimates: their difference has a spread of √2 σ/√N for
    // plain Monte Carlo, so sixteen times the paths make it four times smaller. The first
    // bounce's light picks are stratified and its rays follow the pixel's R2 sequence, which
    // can only make it fall faster; the bounce's own light picks are plain. Without shadow
    // rays the direct light is exact and the noise is the bounce's alone.
    let e = &common::engines()[0];
    let s = settings(64, "studio", "diffuse", 0.4);
    let spread = |spp, shadows: bool| {
        let run = |seed| {
            let mut t = traced(&s, spp, seed);
            t.trace.no_shadows = !shadows;
            radiance(e, &t, &cow())
        };
        compare(&run(1), &run(2)).1
    };
    for shadows in [false, true] {
        let (few, many) = (spread(4, shadows), spread(64, shadows));
        let ratio = few / many;
        eprintln!("shadows {shadows}: 4 paths {few}, 64 paths {many}, ratio {ratio}");
        let expected = 3.2..16.0;
        assert!(many > 0.0, "shadows {shadows}: paths without noise");
        assert!(
            expected.contains(&ratio),
            "shadows {shadows}: 4 paths {few}, 64 paths {many}, ratio {ratio}"
        );
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_seed_gives_the_same_bits_in_tiles_and_another_seed_other_noise() {
    let e = &common::engines()[0];
    let s = traced(&settings(80, "studio", "diffuse", 0.4), 8, 3);
    let once = radiance(e, &s, &cow());
    assert_eq!(once, radiance(e, &s, &cow()), "the same seed twice");
    let mut tiled = s.clone();
    tiled.image.tile = Some(32);
    assert_eq!(once, radiance(e, &tiled, &cow()), "32-pixel tiles");
    let other = radiance(e, &traced(&s, 8, 4), &cow());
    assert_ne!(once, other, "another seed");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_mirror_sphere_traced_is_the_real_time_mirror() {
    // A convex mirror never sees itself: every path leaves along the warped reflection, as
    // the shading pass looks it up (the host's bilinear lookup against the GPU's sampler of
    // the half-float map).
    let e = &common::engines()[0];
    let s = settings(64, "sky", "mirror", 0.4);
    let real_time = radiance(e, &s, &sphere());
    let paths = radiance(e, &traced(&s, 1, 1), &sphere());
    let (mean, rms, _) = compare(&paths, &real_time);
    assert!(rms < 0.02 * mean, "{rms} apart (mean {mean})");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn glass_traces_alike_whichever_way_its_triangles_wind() {
    // Inside and outside are the path's state, not the winding: a sphere whose faces are
    // all turned (as careless exporters write them) refracts the same.
    let e = &common::engines()[0];
    let s = traced(&settings(64, "sky", "glass", 0.3), 8, 1);
    let mut turned = lightwarp::scene::procedural::uv_sphere(Vec3::ZERO, 1.0, 48, 96);
    turned.faces.iter_mut().for_each(|f| f.swap(1, 2));
    let (a, b) = (radiance(e, &s, &sphere()), radiance(e, &s, &Input::MeshData(Arc::new(turned))));
    let (mean, rms, n) = compare(&a, &b);
    assert!(n > 2000, "the sphere is in the picture ({n} pixels)");
    assert!(rms < 1e-3 * mean.max(1e-3), "{rms} apart (mean {mean})");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn tracing_is_refused_by_name_where_it_cannot_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.png");
    let out_arg = out.to_str().unwrap();
    let normals = common::data_arg("normalmaps/tile_0000.webp");
    let cow = common::data_arg("cow.obj");
    common::refuses(
        &["render", "--size", "32x32", "-o", out_arg],
        &[
            (vec!["--normals", &normals, "--trace"], "--trace"),
            (vec![&cow, "--trace", "--ao", "warped"], "--ao off"),
            (vec![&cow, "--trace", "--spp", "0"], "spp"),
        ],
        &out,
    );
    let ok = common::lightwarp(&["render", &cow, "--size", "32x32", "--trace", "--spp", "2", "-o", out_arg]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(out.exists());
}
