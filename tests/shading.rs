//! Environments, light pre-sampling, Eq. 2 on the GPU against its CPU twin, Eq. 3, and the
//! paper's claim: warping raises local contrast while appearance (mean luminance, hue) stays.

mod common;

use common::data;

use common::*;
use glam::{Mat3, Vec3};
use lightwarp::analysis::{cpu, GpuDescriptor};
use lightwarp::gbuffer::GpuGBuffer;
use lightwarp::gpu::readback;
use lightwarp::scene::{procedural, CameraSpec, Mesh, NormalMode};
use lightwarp::shading::env::{luminance, Environment};
use lightwarp::shading::Material;
use lightwarp::shading::{self as shade, GpuEnv, ShadeParams};
use lightwarp::stylize::contrast;
use lightwarp::{AnalysisParams, Descriptor, Engine, GBuffer};

#[test]
fn hdr_and_dwab_exr_load() {
    let (hdr, bad) = Environment::load(&data("courtyard_small.hdr")).unwrap();
    assert_eq!((hdr.width, hdr.height, bad), (128, 64, 0));
    let (exr, bad) = Environment::load(&data("studio_dwab.exr")).unwrap();
    // DWAB is lossy: the real file holds a few slightly negative texels, which are clamped.
    assert_eq!((exr.width, exr.height), (1024, 512));
    assert!(bad < 10, "{bad} invalid texels");
    let mean = |e: &Environment| e.texels.iter().map(|t| luminance(*t)).sum::<f32>() / e.texels.len() as f32;
    assert!(mean(&hdr) > 0.05 && mean(&exr) > 0.05, "maps are not black: {} {}", mean(&hdr), mean(&exr));
    assert!(exr.texels.iter().all(|t| t.is_finite() && t.min_element() >= 0.0));
}

#[test]
fn bad_environment_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.hdr");
    std::fs::write(&garbage, b"#?RADIANCE\nnot really\n").unwrap();
    let truncated = dir.path().join("cut.exr");
    std::fs::write(&truncated, &std::fs::read(data("studio_dwab.exr")).unwrap()[..5000]).unwrap();
    let wrong = dir.path().join("env.png");
    std::fs::write(&wrong, b"png?").unwrap();
    for (path, problem) in [
        (dir.path().join("missing.hdr"), "No such file"),
        (garbage, "Radiance HDR"),
        (truncated, "OpenEXR"),
        (wrong, "unsupported environment format"),
    ] {
        let err = Environment::load(&path).unwrap_err().to_string();
        let name = path.file_name().unwrap().to_str().unwrap();
        assert!(err.contains(name) && err.contains(problem), "{err}");
    }
}

#[test]
fn invalid_texels_are_clamped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.hdr");
    // RGBE cannot store NaN; write through the EXR encoder instead.
    let path_exr = dir.path().join("bad.exr");
    let mut r = vec![0.5f32; 16 * 8];
    r[3] = f32::NAN;
    r[5] = -2.0;
    r[7] = f32::INFINITY;
    let bytes = lightwarp::export::encode_exr(
        &path_exr,
        16,
        8,
        vec![("R", r), ("G", vec![0.5; 128]), ("B", vec![0.5; 128]), ("A", vec![1.0; 128])],
    )
    .unwrap();
    std::fs::write(&path_exr, bytes).unwrap();
    let (env, bad) = Environment::load(&path_exr).unwrap();
    assert_eq!(bad, 3);
    assert!(env.texels.iter().all(|t| t.is_finite() && t.min_element() >= 0.0));
    let _ = path;
}

#[test]
fn median_cut_keeps_power_and_is_deterministic() {
    for env in [
        Environment::studio(),
        Environment::sky(),
        Environment::load(&data("courtyard_small.hdr")).unwrap().0,
    ] {
        let lights = env.median_cut(54);
        assert_eq!(lights.len(), 54);
        let total: Vec3 = lights.iter().map(|l| l.power).sum();
        let want = env.integral().as_vec3();
        let err = ((total - want).abs() / want).max_element();
        assert!(err < 0.01, "lights carry {total}, the map {want}");
        assert_eq!(lights, env.median_cut(54), "same input, same lights");
        assert!(lights.iter().all(|l| (l.dir.length() - 1.0).abs() < 1e-4));
    }
}

#[test]
fn a_constant_map_gives_evenly_spread_lights() {
    let env = Environment::from_fn(256, 128, |_| Vec3::ONE);
    let lights = env.median_cut(64);
    // Equal power, centroid near the centre of the sphere, no large gap between lights.
    // Splits fall on texel boundaries, so powers match only to a texel row or column.
    let p0 = lights.iter().map(|l| l.power.x).sum::<f32>() / lights.len() as f32;
    assert!(lights.iter().all(|l| (l.power.x - p0).abs() < 0.3 * p0), "unequal powers");
    let mean: Vec3 = lights.iter().map(|l| l.dir).sum::<Vec3>() / lights.len() as f32;
    assert!(mean.length() < 0.05, "lights lean towards {mean}");
    for probe in fibonacci(500) {
        let nearest =
            lights.iter().map(|l| l.dir.dot(probe).clamp(-1.0, 1.0).acos()).fold(f32::MAX, f32::min);
        assert!(nearest.to_degrees() < 32.0, "no light within {}° of {probe}", nearest.to_degrees());
    }
}

/// A sphere with bumps at two scales (the test object of the warping claims).
fn bumpy_sphere() -> Mesh {
    let mut mesh = procedural::cube_sphere(60);
    for p in &mut mesh.positions {
        let d = p.normalize();
        let bumps =
            0.04 * (9.0 * d.x).sin() * (9.0 * d.y).sin() * (9.0 * d.z).sin() + 0.015 * (23.0 * d.y).sin();
        *p = d * (1.0 + bumps);
    }
    mesh
}

struct Scene {
    gpu_gb: GpuGBuffer,
    gb: GBuffer,
    desc: Descriptor,
    curv: wgpu::Buffer,
    camera: lightwarp::scene::Camera,
}

fn scene(e: &Engine, mesh: &Mesh, size: u32) -> Scene {
    let camera = CameraSpec { azimuth: 20.0, elevation: 10.0, ..Default::default() }
        .frame(&mesh.positions, size, size)
        .unwrap();
    let m = e.upload_mesh(mesh, NormalMode::default(), Some(Vec3::new(0.7, 0.45, 0.3))).unwrap();
    let gpu_gb = e.gbuffer(&m, &camera).unwrap();
    let gb = gpu_gb.download(&e.gpu).unwrap();
    let desc = cpu::descriptor(&gb, &AnalysisParams::default()).unwrap();
    let curv = GpuDescriptor::upload_curv(&e.gpu, &desc);
    Scene { gpu_gb, gb, desc, curv, camera }
}

fn gpu_shade(e: &Engine, s: &Scene, env: &GpuEnv, p: &ShadeParams, gamma: f32) -> Vec<[f32; 4]> {
    let buf = e.shading.run(&e.gpu, &s.gpu_gb, (&s.curv, None), env, p, None).unwrap();
    if gamma != 0.0 {
        e.contrast.run(&e.gpu, &buf, gamma, None);
    }
    readback::read_buffer(&e.gpu, &buf).unwrap()
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn gpu_shading_matches_the_cpu_twin() {
    // The studio through its lights; a uniform sky in closed form (its lights keep only the
    // specular lobe), where the two agree within 1e-4.
    let cases = [
        (Environment::studio(), ["diffuse", "plastic", "brushed"].as_slice()),
        (Environment::uniform(), ["diffuse", "glossy"].as_slice()),
    ];
    for (env, names) in cases {
        let lights = env.median_cut(54);
        for e in engines() {
            let s = scene(e, &bumpy_sphere(), 96);
            let genv = GpuEnv::upload(&e.gpu, &env, &lights);
            assert_eq!(genv.sky, env.constant());
            for name in names {
                let p = ShadeParams {
                    sky: genv.sky,
                    ..ShadeParams::new(0.8, Material::named(name).unwrap(), &s.camera, Mat3::IDENTITY)
                };
                let (g, c) =
                    (gpu_shade(e, &s, &genv, &p, 0.0), shade::cpu::cpu(&s.gb, (&s.desc, None), &p, &lights));
                let peak = c.iter().map(|v| v[0].max(v[1]).max(v[2])).fold(0.0, f32::max);
                let worst = g
                    .iter()
                    .zip(&c)
                    .map(|(a, b)| (0..4).map(|k| (a[k] - b[k]).abs()).fold(0.0, f32::max))
                    .fold(0.0, f32::max);
                let tolerance = if genv.sky.is_some() { 1e-4 } else { 2e-3 * peak.max(1.0) };
                assert!(
                    worst < tolerance,
                    "{} {name}: GPU and CPU differ by {worst} (peak {peak})",
                    name_of(e)
                );
            }
        }
    }
}

#[test]
fn a_uniform_sky_in_closed_form_is_eq_2_over_many_lights() {
    let env = Environment::uniform();
    let lights = env.median_cut(4096);
    let camera = CameraSpec::default().frame(&[Vec3::splat(-1.0), Vec3::ONE], 64, 64).unwrap();
    let e = Vec3::new(0.2, 0.1, 1.0).normalize();
    for name in ["diffuse", "plastic"] {
        let p = ShadeParams::new(0.0, Material::named(name).unwrap(), &camera, Mat3::IDENTITY);
        let closed = ShadeParams { sky: env.constant(), ..p };
        for n in [Vec3::Z, Vec3::new(0.5, 0.3, 0.8), Vec3::new(-0.9, 0.0, 0.45)] {
            let (n, base) = (n.normalize(), Vec3::new(0.8, 0.5, 0.2));
            let sum = shade::cpu::shade_brdf(&p, n, e, (base, 1.0), [0.0, 0.0, 1.0, 0.0], &lights);
            let exact = shade::cpu::shade_brdf(&closed, n, e, (base, 1.0), [0.0, 0.0, 1.0, 0.0], &lights);
            // The diffuse lobe in closed form; plastic's specular one from the same lights.
            let err = ((sum - exact).abs() / exact.max(Vec3::splat(1e-3))).max_element();
            assert!(err < 0.01, "{name} n {n}: lights {sum}, closed form {exact}");
        }
    }
}

fn name_of(e: &Engine) -> String {
    common::name(e)
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn zero_alpha_is_exactly_the_unwarped_render() {
    let env = Environment::studio();
    let lights = env.median_cut(54);
    for e in engines() {
        let s = scene(e, &bumpy_sphere(), 64);
        let genv = GpuEnv::upload(&e.gpu, &env, &lights);
        let p = ShadeParams::new(0.0, Material::named("glossy").unwrap(), &s.camera, Mat3::IDENTITY);
        let warped = gpu_shade(e, &s, &genv, &p, 0.0);
        // The same with no curvature at all (same directions): nothing to warp.
        let curv = s.desc.curv.iter().map(|c| [0.0, 0.0, c[2], c[3]]).collect();
        let flat =
            Scene { curv: GpuDescriptor::upload_curv(&e.gpu, &Descriptor { curv, ..s.desc.clone() }), ..s };
        assert!(warped == gpu_shade(e, &flat, &genv, &p, 0.0), "{}: α = 0 must not warp", name_of(e));
    }
}

/// Mean luminance, mean hue (degrees) and mean gradient magnitude of luminance over the
/// interior of the object (pixels whose 5x5 neighbourhood is covered).
fn stats(gb: &GBuffer, rad: &[[f32; 4]]) -> (f32, f32, f32) {
    let (w, h) = (gb.width as i32, gb.height as i32);
    let lum = |i: usize| luminance(Vec3::from_slice(&rad[i][..3]));
    let interior =
        |x: i32, y: i32| (-2..=2).all(|dy| (-2..=2).all(|dx| gb.covered(((y + dy) * w + x + dx) as usize)));
    let (mut sum, mut rgb, mut grad, mut n) = (0.0, Vec3::ZERO, 0.0, 0.0);
    for y in 2..h - 2 {
        for x in 2..w - 2 {
            if !interior(x, y) {
                continue;
            }
            let i = (y * w + x) as usize;
            sum += lum(i);
            rgb += Vec3::from_slice(&rad[i][..3]);
            grad += ((lum(i + 1) - lum(i - 1)).powi(2) + (lum(i + w as usize) - lum(i - w as usize)).powi(2))
                .sqrt()
                * 0.5;
            n += 1.0;
        }
    }
    let c = rgb / n;
    // Hue angle in an opponent space (a perceptual proxy, on linear light).
    let hue = (3f32.sqrt() * (c.y - c.z)).atan2(2.0 * c.x - c.y - c.z).to_degrees();
    (sum / n, hue, grad / n)
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn warping_raises_local_contrast_and_keeps_appearance() {
    let env = Environment::studio();
    let lights = env.median_cut(54);
    for e in engines() {
        let s = scene(e, &bumpy_sphere(), 256);
        let genv = GpuEnv::upload(&e.gpu, &env, &lights);
        for name in ["diffuse", "glossy"] {
            let shade = |alpha| {
                let p = ShadeParams::new(alpha, Material::named(name).unwrap(), &s.camera, Mat3::IDENTITY);
                stats(&s.gb, &gpu_shade(e, &s, &genv, &p, 0.0))
            };
            let (l0, h0, g0) = shade(0.0);
            let mut last_grad = g0;
            // The whole sphere is convex, so its light is drawn towards the view direction
            // too; past α ≈ 0.15 that moves the mean more than 5% under the studio map.
            for alpha in [0.05, 0.1] {
                let (l, h, g) = shade(alpha);
                assert!(g > last_grad * 1.02, "{} {name} α={alpha}: contrast {last_grad} -> {g}", name_of(e));
                assert!(
                    (l - l0).abs() <= 0.05 * l0,
                    "{} {name} α={alpha}: mean luminance {l0} -> {l}",
                    name_of(e)
                );
                assert!((h - h0).abs() <= 2.0, "{} {name} α={alpha}: hue {h0}° -> {h}°", name_of(e));
                last_grad = g;
            }
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn gamma_zero_is_the_identity_and_positive_gamma_raises_contrast() {
    let env = Environment::studio();
    let lights = env.median_cut(54);
    for e in engines() {
        let s = scene(e, &bumpy_sphere(), 128);
        let genv = GpuEnv::upload(&e.gpu, &env, &lights);
        let p = ShadeParams::new(0.5, Material::named("diffuse").unwrap(), &s.camera, Mat3::IDENTITY);
        let base = gpu_shade(e, &s, &genv, &p, 0.0);
        let mut twin = base.clone();
        contrast::cpu(&mut twin, 0.0);
        assert!(twin == base, "γ = 0 on the CPU");
        let raised = gpu_shade(e, &s, &genv, &p, 0.7);
        let mut twin = base.clone();
        contrast::cpu(&mut twin, 0.7);
        for (i, (r, b)) in raised.iter().zip(&base).enumerate() {
            assert!(
                (r[0] - twin[i][0]).abs() <= 1e-4 * (1.0 + b[0]),
                "{}: GPU Eq. 3 differs from its twin",
                name_of(e)
            );
            let lam = b[3];
            if lam > 1.001 {
                assert!(r[0] >= b[0], "concave pixels brighten");
            } else if lam < 0.999 {
                assert!(r[0] <= b[0], "convex pixels darken");
            } else {
                assert!((r[0] - b[0]).abs() <= 1e-3 * b[0].max(1e-3));
            }
        }
        assert!(
            stats(&s.gb, &raised).2 > stats(&s.gb, &base).2,
            "{}: γ > 0 raises local contrast",
            name_of(e)
        );
    }
    assert!(contrast::check_gamma(1.5).is_err() && contrast::check_gamma(-1.0).is_ok());
}
