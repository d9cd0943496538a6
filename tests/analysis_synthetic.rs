//! The descriptor on synthetic G-buffers with closed-form answers (ARCHITECTURE.md, Facts: testing), on the CPU
//! twin and on every GPU backend, at 512x512.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use lightwarp::analysis::{cpu, DiffusionMode};
use lightwarp::{AnalysisParams, Descriptor, GBuffer};

const N: u32 = 512;

/// The CPU twin, then every GPU backend, on the same input.
fn each_device(gb: &GBuffer, params: &AnalysisParams, check: impl Fn(&str, &Descriptor)) {
    check("cpu", &cpu::descriptor(gb, params).expect("cpu descriptor"));
    for e in engines() {
        check(&name(e), &gpu_descriptor(e, gb, params));
    }
}

#[test]
fn plane_has_zero_curvature() {
    let n = Vec3::new(0.3, -0.2, 1.0).normalize();
    let gb = GBuffer::from_fn(N, N, PIXEL_UNITS, |p| Some((n, 500.0 + (n.x * p.x + n.y * p.y) / n.z)));
    let idx = select(N, N, |p| p.abs().max_element() < 240.0);
    each_device(&gb, &AnalysisParams::default(), |dev, d| {
        let worst = idx.iter().map(|&i| d.ku(i).abs().max(d.kv(i).abs())).fold(0.0, f32::max);
        assert!(worst < 1e-3, "{dev}: plane |κ| up to {worst}");
        assert!(idx.iter().all(|&i| d.ws(i) == 0.0 && d.wc(i) == 0.0), "{dev}: plane has edges");
    });
}

#[test]
fn sphere_matches_closed_form() {
    let r = 200.0;
    let gb = sphere(N, N, r);
    let idx = select(N, N, |p| p.length() < 0.8 * r);
    each_device(&gb, &AnalysisParams::default(), |dev, d| {
        let want = |i: usize| sphere_kappa(pixel_pos(N, N, i), r, N);
        let eu = max_err(&idx, |i| d.ku(i), |i| want(i).0, |i| want(i).0.abs());
        let ev = max_err(&idx, |i| d.kv(i), |i| want(i).1, |i| want(i).1.abs());
        assert!(eu < 0.03 && ev < 0.03, "{dev}: sphere κu error {eu}, κv error {ev}");
        assert!(idx.iter().all(|&i| d.mean(i) < 0.0), "{dev}: a sphere seen from outside is convex");
    });
}

#[test]
fn cylinder_has_one_zero_curvature() {
    let r = 180.0;
    let gb = GBuffer::from_fn(N, N, PIXEL_UNITS, |p| {
        let z2 = r * r - p.x * p.x;
        (z2 > 0.0).then(|| (Vec3::new(p.x, 0.0, z2.sqrt()), 2.0 * r - z2.sqrt()))
    });
    let idx = select(N, N, |p| p.x.abs() < 0.8 * r && p.y.abs() < 200.0);
    each_device(&gb, &AnalysisParams::default(), |dev, d| {
        let want_v = |i: usize| cylinder_kv(pixel_pos(N, N, i).x, r, N);
        // κu = 0: its error is measured against the other curvature.
        let eu = max_err(&idx, |i| d.ku(i), |_| 0.0, |i| want_v(i).abs());
        let ev = max_err(&idx, |i| d.kv(i), want_v, |i| want_v(i).abs());
        assert!(eu < 0.03 && ev < 0.03, "{dev}: cylinder κu error {eu}, κv error {ev}");
        // The curved direction is x: v = u turned by 90°, so u is the axis (y).
        let worst = idx.iter().map(|&i| axis_angle_deg(d.u(i), Vec2::Y)).fold(0.0, f32::max);
        assert!(worst < 3.0, "{dev}: cylinder u off its axis by {worst}°");
    });
}

#[test]
fn rotated_paraboloid_gives_its_curvatures_and_directions() {
    let (a, b) = (0.0015, 0.0004);
    for theta_deg in [0.0f32, 30.0, 75.0, 120.0] {
        let theta = theta_deg.to_radians();
        let gb = paraboloid(N, N, a, b, theta);
        let idx = select(N, N, |p| p.abs().max_element() < 230.0);
        each_device(&gb, &AnalysisParams::default(), |dev, d| {
            check_paraboloid(dev, d, &idx, (2.0 * a * N as f32, 2.0 * b * N as f32), theta);
        });
    }
}

#[test]
fn diffusion_keeps_a_constant_gradient() {
    let n = Vec3::new(-0.4, 0.25, 1.0).normalize();
    let gb =
        GBuffer::from_fn(N / 2, N / 2, PIXEL_UNITS, |p| Some((n, 300.0 + (n.x * p.x + n.y * p.y) / n.z)));
    let want = [-n.x / n.z, -n.y / n.z];
    // 40 steps run exactly; 5000 in a pyramid of three levels.
    for steps in [40, 5000] {
        let params = AnalysisParams { iterations: Some(steps), ..Default::default() };
        assert_eq!(params.pyramid(steps).map(|p| p.levels), (steps > 64).then_some(3));
        each_device(&gb, &params, |dev, d| {
            let worst =
                d.g.iter().map(|g| (g[0] - want[0]).abs().max((g[1] - want[1]).abs())).fold(0.0, f32::max);
            assert!(worst < 1e-5, "{dev} ({steps} steps): constant g drifted by {worst}");
        });
    }
}

/// Two planes side by side, at very different depths and with opposite slopes.
fn two_planes(w: u32, h: u32) -> (GBuffer, [f32; 2], [f32; 2]) {
    let (nl, nr) = (Vec3::new(0.3, 0.1, 1.0).normalize(), Vec3::new(-0.3, -0.2, 1.0).normalize());
    let gb = GBuffer::from_fn(w, h, PIXEL_UNITS, |p| {
        let (n, d0) = if p.x < 0.0 { (nl, 200.0) } else { (nr, 900.0) };
        Some((n, d0 + (n.x * p.x + n.y * p.y) / n.z))
    });
    (gb, [-nl.x / nl.z, -nl.y / nl.z], [-nr.x / nr.z, -nr.y / nr.z])
}

#[test]
fn diffusion_never_crosses_a_silhouette() {
    let (w, h) = (128, 64);
    let (gb, gl, gr) = two_planes(w, h);
    for diffusion in [DiffusionMode::Exact, DiffusionMode::Auto] {
        let params = AnalysisParams { iterations: Some(200), diffusion, ..Default::default() };
        each_device(&gb, &params, |dev, d| {
            for (i, g) in d.g.iter().enumerate() {
                let want = if pixel_pos(w, h, i).x < 0.0 { gl } else { gr };
                let err = (g[0] - want[0]).abs().max((g[1] - want[1]).abs());
                assert!(err < 1e-5, "{dev} {diffusion:?}: pixel {i} leaked across the silhouette by {err}");
            }
            // The boundary is marked as a silhouette on both sides.
            let row = (h / 2 * w) as usize;
            let (l, r) = (row + w as usize / 2 - 1, row + w as usize / 2);
            assert!(
                d.ws(l) == 1.0 && d.ws(r) == 1.0,
                "{dev}: depth jump not a silhouette: {} {}",
                d.ws(l),
                d.ws(r)
            );
        });
    }
}

#[test]
fn the_pyramid_never_crosses_a_slanted_silhouette() {
    // Two planes meeting along a slanted line cut the pyramid's cells every way; each side
    // keeps its own constant gradient, at every level.
    let (w, h) = (200, 150);
    let (nl, nr) = (Vec3::new(0.3, 0.1, 1.0).normalize(), Vec3::new(-0.3, -0.2, 1.0).normalize());
    let left = |p: Vec2| p.x + 0.37 * p.y < 3.3;
    let gb = GBuffer::from_fn(w, h, PIXEL_UNITS, |p| {
        let (n, d0) = if left(p) { (nl, 200.0) } else { (nr, 900.0) };
        Some((n, d0 + (n.x * p.x + n.y * p.y) / n.z))
    });
    let (gl, gr) = ([-nl.x / nl.z, -nl.y / nl.z], [-nr.x / nr.z, -nr.y / nr.z]);
    let params = AnalysisParams { iterations: Some(5000), ..Default::default() };
    assert_eq!(params.pyramid(5000).map(|p| p.levels), Some(3));
    each_device(&gb, &params, |dev, d| {
        for (i, g) in d.g.iter().enumerate() {
            let want = if left(pixel_pos(w, h, i)) { gl } else { gr };
            let err = (g[0] - want[0]).abs().max((g[1] - want[1]).abs());
            assert!(err < 1e-5, "{dev}: pixel {i} leaked across the silhouette by {err}");
        }
    });
}

#[test]
fn the_pyramid_keeps_a_paraboloids_curvatures() {
    // g is linear, which the restriction, the steps and the interpolation all keep: the
    // curvatures are the closed form's away from the image's sides (7σ = 270 pixels).
    let (a, b, n) = (0.0008, 0.0002, 768);
    let params = AnalysisParams { iterations: Some(3000), ..Default::default() };
    assert_eq!(params.pyramid(3000).map(|p| p.levels), Some(2));
    for theta_deg in [0.0f32, 30.0] {
        let theta = theta_deg.to_radians();
        let gb = paraboloid(n, n, a, b, theta);
        let idx = select(n, n, |p| p.abs().max_element() < 100.0);
        each_device(&gb, &params, |dev, d| {
            check_paraboloid(dev, d, &idx, (2.0 * a * n as f32, 2.0 * b * n as f32), theta);
        });
    }
}

#[test]
fn diffusion_reduces_noise() {
    // A plane with normals jittered by a deterministic hash.
    let hash = |p: Vec2| ((p.x * 12.9898 + p.y * 78.233).sin() * 43758.547).fract();
    let gb = GBuffer::from_fn(N / 2, N / 2, PIXEL_UNITS, |p| {
        let j = Vec3::new(hash(p) - 0.5, hash(p + 17.0) - 0.5, 0.0) * 0.05;
        Some((Vec3::Z + j, 400.0))
    });
    let idx = select(N / 2, N / 2, |p| p.abs().max_element() < 100.0);
    let noise = |d: &Descriptor| mean_std(&idx.iter().map(|&i| d.g[i][0]).collect::<Vec<_>>()).1;
    let before =
        noise(&cpu::descriptor(&gb, &AnalysisParams { iterations: Some(0), ..Default::default() }).unwrap());
    each_device(&gb, &AnalysisParams { iterations: Some(30), ..Default::default() }, |dev, d| {
        let after = noise(d);
        assert!(after < 0.2 * before, "{dev}: noise {before} -> {after}");
    });
}

#[test]
fn importance_keeps_detail_at_the_focus() {
    let gb = sphere(N / 2, N / 2, 100.0);
    let params = AnalysisParams {
        iterations: Some(40),
        importance: lightwarp::Importance::Focus { center: Vec2::new(0.25, 0.5), radius: 0.2 },
        ..Default::default()
    };
    each_device(&gb, &params, |dev, d| {
        let w = (N / 2) as usize;
        let at = |col: usize| d.edges[w * w / 2 + col][3];
        assert_eq!(at(w / 4), 0.0, "{dev}: focus centre should not diffuse");
        assert_eq!(at(3 * w / 4), 40.0, "{dev}: far from the focus, full scale");
    });
}

#[test]
fn importance_map_image_sets_iterations() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("importance.png");
    // White (important: finest detail) on the left, black on the right.
    image::GrayImage::from_fn(64, 32, |x, _| image::Luma([if x < 32 { 255 } else { 0 }]))
        .save(&path)
        .unwrap();
    let gb = sphere(N / 2, N / 2, 120.0);
    let params = AnalysisParams {
        iterations: Some(30),
        importance: lightwarp::Importance::Map(path),
        ..Default::default()
    };
    each_device(&gb, &params, |dev, d| {
        let w = (N / 2) as usize;
        let row = w * w / 2;
        assert_eq!(d.edges[row + w / 4][3], 0.0, "{dev}: white keeps every detail");
        assert_eq!(d.edges[row + 3 * w / 4][3], 30.0, "{dev}: black gets the full scale");
    });
    let missing = AnalysisParams { importance: lightwarp::Importance::Map("nope.png".into()), ..params };
    let err = cpu::descriptor(&gb, &missing).unwrap_err().to_string();
    assert!(err.contains("nope.png"), "{err}");
}
