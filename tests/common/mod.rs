//! Shared test helpers: one engine per backend (Vulkan and GL), analytic G-buffers, stats.
#![allow(dead_code)]

use glam::{Vec2, Vec3};
use lightwarp::{BackendChoice, Descriptor, Engine, GBuffer};
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::OnceLock;

/// A file of the repository's test data, `tests/data/NAME`.
pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// [`data`] as text, for command lines.
pub fn data_arg(name: &str) -> String {
    data(name).to_string_lossy().into_owned()
}

/// A hard-surface fixture, `tests/data/hard/NAME`.
pub fn hard(name: &str) -> PathBuf {
    data("hard").join(name)
}

/// The channels of a lightwarp EXR by name, and its size.
pub fn read_exr(path: &std::path::Path) -> (std::collections::HashMap<String, Vec<f32>>, (usize, usize)) {
    let image = exr::prelude::read_all_flat_layers_from_file(path).unwrap();
    let layer = &image.layer_data[0];
    let channels = layer
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect();
    (channels, (layer.size.0, layer.size.1))
}

/// Runs the `lightwarp` binary with `args`.
pub fn lightwarp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lightwarp")).args(args).output().expect("run lightwarp")
}

/// Runs `base` followed by each case's arguments and checks the refusal: exit code 2, one
/// error line that says the case's words, and `output` not written.
pub fn refuses(base: &[&str], cases: &[(Vec<&str>, &str)], output: &std::path::Path) {
    for (args, says) in cases {
        let mut all = base.to_vec();
        all.extend(args.iter().copied());
        let out = lightwarp(&all);
        assert_eq!(out.status.code(), Some(2), "{all:?}: {}", String::from_utf8_lossy(&out.stderr));
        let line = error_line(&out);
        assert!(line.contains(says), "{all:?}: '{line}' should say '{says}'");
        assert!(!output.exists(), "{all:?} left {}", output.display());
    }
}

/// The one error line lightwarp printed (drivers may print their own noise on stderr).
pub fn error_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("lightwarp:")).collect();
    assert_eq!(lines.len(), 1, "expected one error line, got: {err}");
    lines[0].to_string()
}

/// Engines for every backend the tests must cover. With LIGHTWARP_REQUIRE_GPU set (CI), a
/// missing backend is a failure; otherwise it is skipped with a message. Tests that need an
/// adapter are ignored by name where the build found no driver (build.rs); where it found
/// one, no adapter at all is a failure, so no GPU test passes without running.
pub fn engines() -> &'static [Engine] {
    static ENGINES: OnceLock<Vec<Engine>> = OnceLock::new();
    ENGINES.get_or_init(|| {
        let require = std::env::var_os("LIGHTWARP_REQUIRE_GPU").is_some_and(|v| v != "0");
        let mut out = Vec::new();
        for choice in [BackendChoice::Vulkan, BackendChoice::Gl] {
            match Engine::new(choice) {
                Ok(e) => out.push(e),
                Err(e) if require => {
                    panic!("LIGHTWARP_REQUIRE_GPU is set but {choice:?} has no adapter: {e}")
                }
                Err(e) => eprintln!("note: skipping GPU backend {choice:?}: {e}"),
            }
        }
        if out.is_empty() && !cfg!(lightwarp_no_gpu) {
            panic!("a GPU driver is installed but no adapter answered (see `lightwarp info`)");
        }
        out
    })
}

/// The `--backend` names of the backends that have an adapter here; each missing one is
/// named as skipped for `test` (with LIGHTWARP_REQUIRE_GPU, [`engines`] fails instead).
pub fn backends(test: &str) -> Vec<&'static str> {
    let have: Vec<String> = engines().iter().map(name).collect();
    [("Vulkan", "vulkan"), ("Gl", "gl")]
        .into_iter()
        .filter(|(found, flag)| {
            let ok = have.iter().any(|h| h == found);
            if !ok {
                eprintln!("note: no {found} adapter, {test} skipped on {flag}");
            }
            ok
        })
        .map(|(_, flag)| flag)
        .collect()
}

/// Name of an engine's backend for assertion messages.
pub fn name(e: &Engine) -> String {
    format!("{:?}", e.gpu.info.backend)
}

/// Pixel centre (view-plane units, y up) of pixel index `i`.
pub fn pixel_pos(w: u32, h: u32, i: usize) -> Vec2 {
    let (c, r) = ((i as u32 % w) as f32, (i as u32 / w) as f32);
    Vec2::new(c + 0.5 - w as f32 * 0.5, h as f32 * 0.5 - r - 0.5)
}

/// Orthographic, one world unit per pixel.
pub const PIXEL_UNITS: (f32, f32) = (0.0, 1.0);

/// A sphere of radius `r` pixels at the image centre, seen from outside.
pub fn sphere(w: u32, h: u32, r: f32) -> GBuffer {
    GBuffer::from_fn(w, h, PIXEL_UNITS, |p| {
        let z2 = r * r - p.length_squared();
        (z2 > 0.0).then(|| (Vec3::new(p.x, p.y, z2.sqrt()), 3.0 * r - z2.sqrt()))
    })
}

/// Analytic (κu, κv) of that sphere at `p`, per image height `h`.
pub fn sphere_kappa(p: Vec2, r: f32, h: u32) -> (f32, f32) {
    let z = (r * r - p.length_squared()).sqrt();
    // Tangential -1/z and radial -r²/z³; the tangential one is the larger.
    (-1.0 / z * h as f32, -r * r / (z * z * z) * h as f32)
}

/// The height field z = a x'² + b y'² with (x', y') = p rotated by -theta (pixel units),
/// so its principal direction of 2a lies at angle theta.
pub fn paraboloid(w: u32, h: u32, a: f32, b: f32, theta: f32) -> GBuffer {
    GBuffer::from_fn(w, h, PIXEL_UNITS, |p| {
        let q = Vec2::from_angle(-theta).rotate(p);
        let gq = Vec2::new(2.0 * a * q.x, 2.0 * b * q.y);
        let g = Vec2::from_angle(theta).rotate(gq);
        let z = a * q.x * q.x + b * q.y * q.y;
        Some((Vec3::new(-g.x, -g.y, 1.0), 1000.0 - z))
    })
}

/// Indices of pixels whose centre satisfies `keep`.
pub fn select(w: u32, h: u32, keep: impl Fn(Vec2) -> bool) -> Vec<usize> {
    (0..(w * h) as usize).filter(|&i| keep(pixel_pos(w, h, i))).collect()
}

/// Largest error of `got` against `want` over `idx`, relative to `scale` at each pixel.
pub fn max_err(
    idx: &[usize],
    got: impl Fn(usize) -> f32,
    want: impl Fn(usize) -> f32,
    scale: impl Fn(usize) -> f32,
) -> f32 {
    idx.iter().map(|&i| (got(i) - want(i)).abs() / scale(i)).fold(0.0, f32::max)
}

/// Angle in degrees between two axes (directions modulo 180°).
pub fn axis_angle_deg(a: Vec2, b: Vec2) -> f32 {
    a.normalize().dot(b.normalize()).abs().min(1.0).acos().to_degrees()
}

/// GPU descriptor of a CPU G-buffer on `e`.
pub fn gpu_descriptor(e: &Engine, gb: &GBuffer, params: &lightwarp::AnalysisParams) -> Descriptor {
    let up = lightwarp::gbuffer::GpuGBuffer::upload(&e.gpu, gb);
    e.descriptor(&up, params).expect("GPU descriptor")
}

/// Mean and standard deviation.
pub fn mean_std(v: &[f32]) -> (f32, f32) {
    let n = v.len() as f32;
    let m = v.iter().sum::<f32>() / n;
    (m, (v.iter().map(|x| (x - m) * (x - m)).sum::<f32>() / n).sqrt())
}

/// Analytic κv of a cylinder of radius `r` pixels along y at column offset `x`, per image
/// height `h` (its κu is 0).
pub fn cylinder_kv(x: f32, r: f32, h: u32) -> f32 {
    let z = (r * r - x * x).sqrt();
    -r * r / (z * z * z) * h as f32
}

/// An orthographic camera looking down -z at the origin, `h` world units tall.
pub fn ortho_front(w: u32, h_px: u32, h: f32) -> lightwarp::scene::Camera {
    let spec = lightwarp::scene::CameraSpec {
        ortho: Some(Some(h)),
        look_at: Some((Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y)),
        ..Default::default()
    };
    spec.frame(&[Vec3::splat(-2.0), Vec3::splat(2.0)], w, h_px).expect("camera")
}

/// Rasterizes `mesh` on `e` and returns the G-buffer read back.
pub fn rasterize(e: &Engine, mesh: &lightwarp::scene::Mesh, cam: &lightwarp::scene::Camera) -> GBuffer {
    let m = e.upload_mesh(mesh, lightwarp::scene::NormalMode::default(), None).expect("upload");
    e.gbuffer(&m, cam).expect("gbuffer").download(&e.gpu).expect("download")
}

/// Asserts constant principal curvatures (ku, kv) within 3% and u within 3° of `theta` over
/// `idx`: the rotated paraboloid's oracle.
pub fn check_paraboloid(dev: &str, d: &Descriptor, idx: &[usize], (ku, kv): (f32, f32), theta: f32) {
    let eu = max_err(idx, |i| d.ku(i), |_| ku, |_| ku);
    let ev = max_err(idx, |i| d.kv(i), |_| kv, |_| kv);
    let deg = theta.to_degrees();
    assert!(eu < 0.03 && ev < 0.03, "{dev} θ={deg}: κu error {eu}, κv error {ev}");
    let dir = Vec2::from_angle(theta);
    let worst = idx.iter().map(|&i| axis_angle_deg(d.u(i), dir)).fold(0.0, f32::max);
    assert!(worst < 3.0, "{dev} θ={deg}: u off by {worst}°");
    assert!(idx.iter().all(|&i| d.mean(i) > 0.0), "{dev}: a bowl facing the viewer is concave");
}

/// A unit cube centred at the origin (12 triangles, no normals: the loader makes them).
pub fn cube() -> lightwarp::scene::Mesh {
    let p: Vec<Vec3> =
        (0..8).map(|i| Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32) - 0.5).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let faces = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    lightwarp::scene::Mesh { positions: p, faces, ..Default::default() }
}

/// `n` directions spread evenly over the sphere (Fibonacci lattice).
pub fn fibonacci(n: usize) -> Vec<Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
            let r = (1.0 - z * z).sqrt();
            Vec3::new(r * (golden * i as f32).cos(), r * (golden * i as f32).sin(), z)
        })
        .collect()
}
