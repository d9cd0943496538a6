//! The descriptor on rasterized tessellations of analytic surfaces (gbuffer pass included),
//! GPU and CPU twin, against closed forms; resolution independence; a cube's creases.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use lightwarp::analysis::cpu;
use lightwarp::scene::{procedural, CameraSpec, Mesh, NormalMode};
use lightwarp::{AnalysisParams, Descriptor, Engine, GBuffer};
use std::f32::consts::PI;

const N: u32 = 512;

/// GPU descriptor of the rasterized G-buffer, then the CPU twin on the same G-buffer.
fn both(e: &Engine, gb: &GBuffer, params: &AnalysisParams) -> [(String, Descriptor); 2] {
    [
        (format!("{} gpu", name(e)), gpu_descriptor(e, gb, params)),
        (format!("{} cpu", name(e)), cpu::descriptor(gb, params).unwrap()),
    ]
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn rasterized_plane_is_flat() {
    let mesh = procedural::grid(8, 8, |u, v| {
        (Vec3::new(u * 3.0 - 1.5, v * 3.0 - 1.5, 0.3 * u - 0.2 * v), Vec3::new(-0.1, 0.0667, 1.0).normalize())
    });
    for e in engines() {
        let gb = rasterize(e, &mesh, &ortho_front(N, N, 2.0));
        let idx = select(N, N, |p| p.abs().max_element() < 240.0);
        for (dev, d) in both(e, &gb, &AnalysisParams::default()) {
            let worst = idx.iter().map(|&i| d.ku(i).abs().max(d.kv(i).abs())).fold(0.0, f32::max);
            assert!(worst < 1e-2, "{dev}: plane |κ| up to {worst}");
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn rasterized_paraboloid_matches_closed_form() {
    let (a, b, h) = (0.5f32, 0.15f32, 2.0f32);
    for theta_deg in [20.0f32, 105.0] {
        let theta = theta_deg.to_radians();
        let rot = |p: Vec2| Vec2::from_angle(-theta).rotate(p);
        let mesh = procedural::height_field(
            300,
            1.5,
            |p| {
                let q = rot(p);
                a * q.x * q.x + b * q.y * q.y
            },
            |p| {
                let q = rot(p);
                Vec2::from_angle(theta).rotate(Vec2::new(2.0 * a * q.x, 2.0 * b * q.y))
            },
        );
        for e in engines() {
            let gb = rasterize(e, &mesh, &ortho_front(N, N, h));
            let idx = select(N, N, |p| p.abs().max_element() < 230.0);
            for (dev, d) in both(e, &gb, &AnalysisParams::default()) {
                check_paraboloid(&dev, &d, &idx, (2.0 * a * h, 2.0 * b * h), theta);
            }
        }
    }
}

fn sphere_mesh() -> Mesh {
    procedural::uv_sphere(Vec3::ZERO, 0.8, 200, 400)
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn rasterized_sphere_matches_closed_form() {
    let r_px = 0.8 * N as f32 / 2.0;
    for e in engines() {
        let gb = rasterize(e, &sphere_mesh(), &ortho_front(N, N, 2.0));
        let idx = select(N, N, |p| p.length() < 0.8 * r_px);
        for (dev, d) in both(e, &gb, &AnalysisParams::default()) {
            let want = |i: usize| sphere_kappa(pixel_pos(N, N, i), r_px, N);
            let eu = max_err(&idx, |i| d.ku(i), |i| want(i).0, |i| want(i).0.abs());
            let ev = max_err(&idx, |i| d.kv(i), |i| want(i).1, |i| want(i).1.abs());
            assert!(eu < 0.03 && ev < 0.03, "{dev}: sphere κu error {eu}, κv error {ev}");
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn rasterized_cylinder_matches_closed_form() {
    let r = 0.7f32;
    let mesh = procedural::grid(400, 8, |u, v| {
        let phi = u * PI;
        let n = Vec3::new(phi.cos(), 0.0, phi.sin());
        (Vec3::new(r * n.x, v * 3.0 - 1.5, r * n.z), n)
    });
    let r_px = r * N as f32 / 2.0;
    for e in engines() {
        let gb = rasterize(e, &mesh, &ortho_front(N, N, 2.0));
        let idx = select(N, N, |p| p.x.abs() < 0.8 * r_px && p.y.abs() < 200.0);
        for (dev, d) in both(e, &gb, &AnalysisParams::default()) {
            let want_v = |i: usize| cylinder_kv(pixel_pos(N, N, i).x, r_px, N);
            let eu = max_err(&idx, |i| d.ku(i), |_| 0.0, |i| want_v(i).abs());
            let ev = max_err(&idx, |i| d.kv(i), want_v, |i| want_v(i).abs());
            assert!(eu < 0.03 && ev < 0.03, "{dev}: cylinder κu error {eu}, κv error {ev}");
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn curvature_is_resolution_independent() {
    for e in engines() {
        let small = rasterize(e, &sphere_mesh(), &ortho_front(256, 256, 2.0));
        let large = rasterize(e, &sphere_mesh(), &ortho_front(512, 512, 2.0));
        let params = AnalysisParams::default();
        let (ds, dl) = (gpu_descriptor(e, &small, &params), gpu_descriptor(e, &large, &params));
        let r_px = 0.8 * 128.0;
        let idx = select(256, 256, |p| p.length() < 0.75 * r_px);
        let mut worst = 0.0f32;
        for &i in &idx {
            let (c, r) = (i % 256, i / 256);
            let block = [(2 * c, 2 * r), (2 * c + 1, 2 * r), (2 * c, 2 * r + 1), (2 * c + 1, 2 * r + 1)];
            let avg =
                |f: &dyn Fn(usize) -> f32| block.iter().map(|&(x, y)| f(y * 512 + x)).sum::<f32>() / 4.0;
            let (ku, kv) = (avg(&|j| dl.ku(j)), avg(&|j| dl.kv(j)));
            worst = worst.max((ds.ku(i) - ku).abs() / ku.abs()).max((ds.kv(i) - kv).abs() / kv.abs());
        }
        assert!(worst < 0.05, "{}: 256 vs 512 differ by {worst}", name(e));
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn cube_has_creases_at_edges_and_flat_faces() {
    let spec = CameraSpec { azimuth: 35.0, elevation: 25.0, ortho: Some(None), ..Default::default() };
    let mesh = cube();
    let cam = spec.frame(&mesh.positions, 256, 256).unwrap();
    for e in engines() {
        let m = e.upload_mesh(&mesh, NormalMode::default(), None).unwrap();
        let gb = e.gbuffer(&m, &cam).unwrap().download(&e.gpu).unwrap();
        let d = gpu_descriptor(e, &gb, &AnalysisParams::default());
        let at = |p: Vec3| {
            let q = cam.project(p);
            q.y as usize * 256 + q.x as usize
        };
        // Visible faces: +x, +y, +z. Their centres are flat and far from edges.
        for centre in [Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.0, 0.0, 0.5)] {
            let i = at(centre);
            assert!(gb.covered(i) && d.wc(i) == 0.0 && d.ws(i) == 0.0, "{}: face centre has edges", name(e));
            assert!(d.mean(i).abs() < 1e-3, "{}: face centre curved: {}", name(e), d.mean(i));
        }
        // The three inner edges meeting at the front corner are creases.
        for mid in [Vec3::new(0.5, 0.5, 0.0), Vec3::new(0.0, 0.5, 0.5), Vec3::new(0.5, 0.0, 0.5)] {
            let q = cam.project(mid);
            let near = select(256, 256, |p| (Vec2::new(p.x + 128.0, 128.0 - p.y) - q).length() < 2.0);
            let best = near.iter().map(|&i| d.wc(i)).fold(0.0, f32::max);
            assert!(best > 0.99, "{}: crease at {mid} has wc {best}", name(e));
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn gpu_twin_matches_cpu_twin_on_a_real_view() {
    let mesh = procedural::sculpture(48);
    let cam = CameraSpec { azimuth: 30.0, elevation: 15.0, ..Default::default() }
        .frame(&mesh.positions, 320, 240)
        .unwrap();
    for e in engines() {
        let m = e.upload_mesh(&mesh, NormalMode::default(), None).unwrap();
        let gb = e.gbuffer(&m, &cam).unwrap().download(&e.gpu).unwrap();
        // 20 steps run exactly; 2000 in a pyramid of two levels.
        for steps in [20, 2000] {
            let params = AnalysisParams { iterations: Some(steps), ..Default::default() };
            assert_eq!(params.pyramid(steps).map(|p| p.levels), (steps > 64).then_some(2));
            let (g, c) = (gpu_descriptor(e, &gb, &params), cpu::descriptor(&gb, &params).unwrap());
            let kmax = c.curv.iter().map(|v| v[0].abs().max(v[1].abs())).fold(0.0, f32::max);
            let mut worst_edges = 0.0f32;
            let mut worst_k = 0.0f32;
            for i in 0..g.curv.len() {
                for k in 0..3 {
                    worst_edges = worst_edges.max((g.edges[i][k] - c.edges[i][k]).abs());
                }
                worst_k = worst_k.max((g.ku(i) - c.ku(i)).abs()).max((g.kv(i) - c.kv(i)).abs());
            }
            // Tolerances: f32 rounding, FMA and acos differ between shader compilers and Rust.
            assert!(worst_edges < 1e-3, "{} ({steps} steps): edges differ by {worst_edges}", name(e));
            assert!(
                worst_k < 1e-3 * kmax,
                "{} ({steps} steps): κ differs by {worst_k} (max |κ| {kmax})",
                name(e)
            );
        }
    }
}

/// Pixels within `r` (a square) of a pixel whose conductance is below 1.
fn near_barriers(d: &Descriptor, r: usize) -> Vec<bool> {
    let (w, h) = (d.width as usize, d.height as usize);
    let window = |i: usize, n: usize| i.saturating_sub(r)..(i + r + 1).min(n);
    let rows: Vec<bool> =
        (0..w * h).map(|i| window(i % w, w).any(|x| d.conductance(i / w * w + x) < 1.0)).collect();
    (0..w * h).map(|i| window(i / w, h).any(|y| rows[y * w + i % w])).collect()
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn the_pyramid_follows_the_exact_diffusion_on_real_meshes() {
    // σ = 24 pixels (1152 exact steps; the pyramid: 70 steps on 4x4 cells). Over the whole
    // surface the mean curvature differs by a few percent of its rms, near barriers where
    // a split cell's pixels take their neighbours' values; two σ away from any barrier by
    // under 1 %, and the blur is the same (mean |H| within 2 %). ARCHITECTURE.md has the
    // study at more sizes.
    let e = &engines()[0];
    let (size, scale) = (480, 0.05);
    for mesh in ["fandisk.obj", "bunny.obj", "cow.obj"] {
        let m = Mesh::load(&data(mesh)).unwrap();
        let cam = CameraSpec::default().frame(&m.positions, size, size).unwrap();
        let gb = rasterize(e, &m, &cam);
        let [exact, pyramid] =
            [lightwarp::analysis::DiffusionMode::Exact, Default::default()].map(|diffusion| {
                cpu::descriptor(&gb, &AnalysisParams { scale, diffusion, ..Default::default() }).unwrap()
            });
        assert_eq!(
            AnalysisParams { scale, ..Default::default() }.pyramid_for(size).map(|p| p.levels),
            Some(2)
        );
        let near = near_barriers(&exact, 48);
        for interior in [false, true] {
            let idx: Vec<usize> =
                (0..gb.texels.len()).filter(|&i| gb.texels[i][3] > 0.0 && !(interior && near[i])).collect();
            let rms = |f: &dyn Fn(usize) -> f32| {
                (idx.iter().map(|&i| (f(i) as f64).powi(2)).sum::<f64>() / idx.len() as f64).sqrt()
            };
            let scale_h = rms(&|i| exact.mean(i));
            let err = rms(&|i| pyramid.mean(i) - exact.mean(i)) / scale_h;
            let abs = |d: &Descriptor| idx.iter().map(|&i| d.mean(i).abs() as f64).sum::<f64>();
            let ratio = abs(&pyramid) / abs(&exact);
            let (most, part) = if interior { (0.01, "two σ from barriers") } else { (0.06, "the surface") };
            assert!(idx.len() > 1000, "{mesh}: {} pixels in {part}", idx.len());
            assert!(err < most, "{mesh}: H differs by {err:.4} of its rms over {part}");
            assert!((ratio - 1.0).abs() < 0.02, "{mesh}: mean |H| ratio {ratio:.4} over {part}");
        }
    }
}
