//! The warp's oracles (ARCHITECTURE.md, Facts: testing): W⁻¹(W(ℓ)) = ℓ, |W(ℓ)| = 1, α = 0 is the identity,
//! λ stays within (tan 30°, tan 60°), J is W⁻¹'s area ratio and integrates to 4π.

mod common;

use common::fibonacci;
use glam::{Vec2, Vec3};
use lightwarp::warping::{jacobian, lambda, lambdas, stereo, stereo_inv, warp, warp_inv, Frame};
use std::f64::consts::PI;

const LAMBDAS: [Vec2; 4] =
    [Vec2::new(1.6, 0.7), Vec2::new(0.6, 0.6), Vec2::new(1.7, 1.2), Vec2::new(0.9, 1.5)];

#[test]
fn stereographic_projection_round_trips() {
    for l in fibonacci(500).into_iter().filter(|l| l.z > -0.99) {
        assert!((stereo_inv(stereo(l)) - l).length() < 1e-4, "{l}");
    }
}

#[test]
fn inverse_warp_undoes_the_warp_and_stays_on_the_sphere() {
    for lam in LAMBDAS {
        for l in fibonacci(2000).into_iter().filter(|l| l.z > -0.995) {
            let w = warp(l, lam);
            assert!((w.length() - 1.0).abs() < 1e-5, "|W(ℓ)| = {}", w.length());
            let back = warp_inv(w, lam);
            assert!((back - l).length() < 1e-3, "W⁻¹(W({l})) = {back} for λ = {lam}");
        }
    }
}

#[test]
fn zero_alpha_is_exactly_the_identity() {
    for k in [-50.0f32, -1.0, 0.0, 3.0, 1e4] {
        assert_eq!(lambda(0.0, k), 1.0);
    }
    for l in fibonacci(100) {
        assert_eq!(warp(l, lambdas(0.0, 5.0, -2.0)), l);
        assert_eq!(jacobian(l, lambdas(0.0, 5.0, -2.0)), 1.0);
    }
}

#[test]
fn lambda_stays_between_tan30_and_tan60_and_grows_with_curvature() {
    let (lo, hi) = (30f32.to_radians().tan(), 60f32.to_radians().tan());
    let mut last = 0.0;
    for i in -200..=200 {
        let k = i as f32 * 0.5;
        let l = lambda(2.0, k);
        assert!(l > lo - 1e-6 && l < hi + 1e-6, "λ({k}) = {l}");
        assert!(l >= last, "λ is monotone in κ");
        last = l;
    }
    assert!(lambda(1.0, 1.0) > 1.0 && lambda(1.0, -1.0) < 1.0, "concave expands, convex compresses");
}

/// Area of a small spherical triangle.
fn tri_area(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

#[test]
fn jacobian_is_the_area_ratio_of_the_inverse_warp() {
    for lam in LAMBDAS {
        for l in fibonacci(400).into_iter().filter(|l| l.z > -0.9) {
            // A small triangle around ℓ', its image under W⁻¹, and their area ratio.
            let t = l.any_orthonormal_vector();
            let b = l.cross(t);
            let h = 1e-3;
            let p = [l, (l + t * h).normalize(), (l + b * h).normalize()];
            let q = p.map(|d| warp_inv(d, lam));
            let ratio = tri_area(q[0], q[1], q[2]) / tri_area(p[0], p[1], p[2]);
            let j = jacobian(l, lam) as f64;
            assert!((ratio - j).abs() < 0.01 * j.max(0.05), "λ {lam} ℓ' {l}: area ratio {ratio}, J {j}");
        }
    }
}

#[test]
fn jacobian_integrates_to_four_pi() {
    // Midpoint rule on a fine (θ, φ) grid.
    let (nt, np) = (1200, 2400);
    for lam in LAMBDAS {
        let mut sum = 0.0f64;
        for i in 0..nt {
            let th = PI * (i as f64 + 0.5) / nt as f64;
            for j in 0..np {
                let ph = 2.0 * PI * (j as f64 + 0.5) / np as f64;
                let l =
                    Vec3::new((th.sin() * ph.cos()) as f32, (th.sin() * ph.sin()) as f32, th.cos() as f32);
                sum += jacobian(l, lam) as f64 * th.sin();
            }
        }
        let integral = sum * (PI / nt as f64) * (2.0 * PI / np as f64);
        let err = (integral - 4.0 * PI).abs() / (4.0 * PI);
        assert!(err < 0.005, "∫J = {integral} for λ {lam} ({:.3}% off 4π)", err * 100.0);
    }
}

#[test]
fn frame_round_trips_and_keeps_z() {
    let f = Frame { u: Vec2::from_angle(0.7) };
    for l in fibonacci(50) {
        let local = f.to_local(l);
        assert!((f.to_view(local) - l).length() < 1e-6);
        assert_eq!(local.z, l.z);
    }
    let f = Frame { u: Vec2::new(0.0, 1.0) };
    assert!((f.to_local(Vec3::Y) - Vec3::X).length() < 1e-6, "u maps to the first axis");
}
