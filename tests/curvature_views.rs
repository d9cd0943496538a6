//! The curvature views against closed forms of the depth Hessian (the descriptor's own
//! quantity): shape index and Gaussian curvature of a cylinder, a sphere and a saddle; the
//! hatching's direction and spacing on a cylinder; the legend's colours read back.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use lightwarp::analysis::cpu;
use lightwarp::view::colormap::{Colormap, MapKind, MAPS};
use lightwarp::view::hatch::{self, Hatch, HatchParams};
use lightwarp::view::{curvature, Legend, Quantity};
use lightwarp::{AnalysisParams, Descriptor, GBuffer};

const N: u32 = 512;

fn cylinder(r: f32) -> GBuffer {
    GBuffer::from_fn(N, N, PIXEL_UNITS, |p| {
        let z2 = r * r - p.x * p.x;
        (z2 > 0.0).then(|| (Vec3::new(p.x, 0.0, z2.sqrt()), 2.0 * r - z2.sqrt()))
    })
}

fn descriptor(gb: &GBuffer) -> Descriptor {
    cpu::descriptor(gb, &AnalysisParams::default()).expect("cpu descriptor")
}

#[test]
fn a_cylinder_has_shape_index_minus_a_half_and_no_gaussian_curvature() {
    let r = 180.0;
    let d = descriptor(&cylinder(r));
    let idx = select(N, N, |p| p.x.abs() < 0.8 * r && p.y.abs() < 200.0);
    let worst_s = idx.iter().map(|&i| (Quantity::ShapeIndex.value(&d, i) + 0.5).abs()).fold(0.0, f32::max);
    assert!(worst_s < 0.02, "S off −1/2 by {worst_s}");
    // K = κu κv with κu = 0: measured against κv², the size of K were the cylinder curved twice.
    let worst_k =
        idx.iter().map(|&i| Quantity::Gaussian.value(&d, i).abs() / (d.kv(i) * d.kv(i))).fold(0.0, f32::max);
    assert!(worst_k < 0.03, "K/κv² up to {worst_k}");
}

#[test]
fn a_sphere_follows_the_shape_index_of_its_depth_hessian() {
    let r = 220.0;
    let d = descriptor(&sphere(N, N, r));
    let want =
        |rho: f32| -std::f32::consts::FRAC_2_PI * ((2.0 * r * r - rho * rho) / (rho * rho).max(1e-6)).atan();
    let idx = select(N, N, |p| p.length() < 0.85 * r);
    let worst = idx
        .iter()
        .map(|&i| (Quantity::ShapeIndex.value(&d, i) - want(pixel_pos(N, N, i).length())).abs())
        .fold(0.0, f32::max);
    assert!(worst < 0.02, "sphere S off the closed form by {worst}");
    // From −1 at the centre towards −1/2 at the rim.
    let centre = (N / 2 * N + N / 2) as usize;
    assert!(Quantity::ShapeIndex.value(&d, centre) < -0.98);
    let rim = select(N, N, |p| (p.length() - 0.85 * r).abs() < 1.0);
    let s_rim = rim.iter().map(|&i| Quantity::ShapeIndex.value(&d, i)).sum::<f32>() / rim.len() as f32;
    assert!((s_rim - want(0.85 * r)).abs() < 0.02 && s_rim > -0.8, "rim S {s_rim}");
}

#[test]
fn a_saddle_seen_from_above_has_shape_index_zero() {
    let a = 0.001;
    let gb = GBuffer::from_fn(N, N, PIXEL_UNITS, |p| {
        let g = Vec2::new(2.0 * a * p.x, -2.0 * a * p.y);
        Some((Vec3::new(-g.x, -g.y, 1.0).normalize(), 1000.0 - a * (p.x * p.x - p.y * p.y)))
    });
    let d = descriptor(&gb);
    let idx = select(N, N, |p| p.length() < 20.0);
    let worst = idx.iter().map(|&i| Quantity::ShapeIndex.value(&d, i).abs()).fold(0.0, f32::max);
    assert!(worst < 0.02, "saddle S up to {worst} at its centre");
    assert!(idx.iter().all(|&i| Quantity::Gaussian.value(&d, i) < 0.0), "a saddle has K < 0");
}

#[test]
fn streaks_run_around_a_cylinder_and_tiles_draw_the_same_noise() {
    // Line integral convolution along u, which runs around the axis (x): neighbours along
    // a streak are alike, neighbours across it are not.
    let r = 180.0;
    let gb = cylinder(r);
    let d = descriptor(&gb);
    let style =
        curvature::CurvatureStyle { quantity: Quantity::None, lines: false, lic: true, ..Default::default() };
    let img = curvature::render(&d, &gb, &style, (1, (0, 0)));
    let lum = |x: u32, y: u32| img.get_pixel(x, y).0[1] as f32;
    let (mut along, mut across) = (0.0, 0.0);
    let c = N / 2;
    for y in c - 150..c + 150 {
        for x in c - 100..c + 100 {
            along += (lum(x + 1, y) - lum(x, y)).abs();
            across += (lum(x, y + 1) - lum(x, y)).abs();
        }
    }
    assert!(across > 1000.0 * 20.0, "no streaks: {across} across");
    assert!(along < 0.25 * across, "differences along the streaks {along}, across {across}");
    // Without the option the same surface is plain white: the streaks are the option's.
    let plain = curvature::render(&d, &gb, &curvature::CurvatureStyle { lic: false, ..style }, (1, (0, 0)));
    assert!(plain.pixels().filter(|p| p.0[3] == 255).all(|p| p.0 == [255; 4]));
    // The noise is the frame's: a window's pixels are the frame's.
    let (x0, y0) = (200, 180);
    let window = GBuffer::from_fn(N, N, PIXEL_UNITS, |p| {
        let q = p + Vec2::new(x0 as f32, -(y0 as f32));
        let z2 = r * r - q.x * q.x;
        (z2 > 0.0).then(|| (Vec3::new(q.x, 0.0, z2.sqrt()), 2.0 * r - z2.sqrt()))
    });
    let shifted = curvature::render(&descriptor(&window), &window, &style, (1, (x0, y0)));
    let inner = |x: u32, y: u32| (shifted.get_pixel(x - x0, y - y0).0, img.get_pixel(x, y).0);
    let same = (c..c + 40).flat_map(|y| (c..c + 40).map(move |x| (x, y))).filter(|&(x, y)| {
        let (a, b) = inner(x, y);
        a == b
    });
    assert!(same.count() > 1500, "a window's streaks differ from the frame's");
}

#[test]
fn hatching_runs_around_a_cylinder_at_the_asked_spacing() {
    let r = 180.0;
    let gb = cylinder(r);
    let d = descriptor(&gb);
    for (which, along) in [(Hatch::U, Vec2::X), (Hatch::V, Vec2::Y)] {
        let params = HatchParams { which, spacing: 10.0, range: 8.0 };
        let strokes = hatch::trace(&d, &gb, &params, 1);
        assert!(strokes.len() > 10, "{which:?}: {} strokes", strokes.len());
        // Every segment inside the outline (a seam's width from it) runs `along`.
        let mut worst = 0.0f32;
        for s in &strokes {
            for w in s.points.windows(2) {
                let mid = (w[0] + w[1]) * 0.5 - Vec2::splat(N as f32 / 2.0);
                if mid.x.abs() < 0.9 * r && w[0].distance(w[1]) > 0.1 {
                    worst = worst.max(axis_angle_deg(w[1] - w[0], along));
                }
            }
        }
        assert!(worst < 3.0, "{which:?}: a segment {worst}° off");
        // Spacing: where the strokes cross the centre line across them.
        let mut crossings: Vec<f32> = strokes
            .iter()
            .flat_map(|s| s.points.windows(2).map(|w| (w[0], w[1])).collect::<Vec<_>>())
            .filter_map(|(p, q)| {
                let c = N as f32 / 2.0 + 40.0;
                let (a, b) = if along == Vec2::X { (p.x, q.x) } else { (p.y, q.y) };
                let (pa, qa) = if along == Vec2::X { (p.y, q.y) } else { (p.x, q.x) };
                ((a - c) * (b - c) <= 0.0 && a != b).then(|| pa + (qa - pa) * (c - a) / (b - a))
            })
            .collect();
        crossings.sort_by(f32::total_cmp);
        crossings.dedup_by(|x, y| (*x - *y).abs() < 1.0);
        let gaps: Vec<f32> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
        let (mean, _) = mean_std(&gaps);
        assert!(gaps.len() > 5 && (mean - 10.0).abs() < 2.0, "{which:?}: mean spacing {mean} over {gaps:?}");
        assert!(
            gaps.iter().all(|g| *g > 0.5 * 10.0 * 0.99),
            "{which:?}: strokes closer than half the spacing"
        );
    }
}

#[test]
fn legend_ticks_show_the_map_at_their_values() {
    let gb = cylinder(180.0);
    let d = descriptor(&gb);
    for quantity in
        [Quantity::Mean, Quantity::Gaussian, Quantity::ShapeIndex, Quantity::Curvedness, Quantity::Directions]
    {
        let map = Colormap::default_for(quantity.map_kind());
        let mut style = curvature::CurvatureStyle { quantity, legend: true, ..Default::default() };
        style.map = Some(map);
        let picture = curvature::render(&d, &gb, &style, (1, (0, 0)));
        let decor = curvature::decor(&d, &gb, &style, 1);
        let legend: &Legend = decor.legend.as_ref().expect("a legend");
        let painted = decor.over(picture);
        let [left, _, w, _] = legend.bar;
        assert!(legend.ticks.len() >= 4, "{quantity:?}: ticks");
        for tick in &legend.ticks {
            // The bar's left quarter at the tick's row (the tick mark covers its right half).
            let got = painted.get_pixel(left + w / 4, tick.y).0;
            let want = map.sample(quantity.position(tick.value, style.range)).map(lightwarp::color::to_srgb8);
            let off = (0..3).map(|c| got[c].abs_diff(want[c])).max().unwrap();
            assert!(off <= 6, "{quantity:?} tick {}: {got:?} vs {want:?}", tick.label);
            // The number printed is the value.
            assert!(
                (tick.label.parse::<f32>().unwrap() - tick.value).abs() <= 0.01 * tick.value.abs().max(1.0)
            );
        }
    }
}

#[test]
fn every_quantity_has_a_map_of_its_kind() {
    for kind in [MapKind::Diverging, MapKind::Sequential, MapKind::Cyclic] {
        assert!(MAPS.iter().filter(|m| m.kind == kind).count() >= 2, "{kind:?}");
        assert_eq!(Colormap::default_for(kind).kind, kind);
    }
}
