//! Ridges, valleys and suggestive contours from the descriptor against closed forms: a
//! Gaussian groove, Gaussian bumps, a sphere; the same lines at twice the size.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use lightwarp::analysis::cpu;
use lightwarp::lines::{features, FeatureParams, LineKind, LineParams, Polyline};
use lightwarp::{AnalysisParams, GBuffer};

/// The height field z(p) seen from above (depth 1000 − z), with its gradient.
fn height_field(n: u32, z: impl Fn(Vec2) -> (f32, Vec2)) -> GBuffer {
    GBuffer::from_fn(n, n, PIXEL_UNITS, |p| {
        let (h, g) = z(p);
        Some((Vec3::new(-g.x, -g.y, 1.0).normalize(), 1000.0 - h))
    })
}

fn feature_lines(gb: &GBuffer, scale: f32) -> Vec<Polyline> {
    let d = cpu::descriptor(gb, &AnalysisParams { scale, ..Default::default() }).unwrap();
    let p = FeatureParams { ridges: true, valleys: true, ..Default::default() };
    features::extract(gb, &d, &p, &LineParams::default())
}

/// A groove along y: z = −A exp(−x²/2σ²), in pixels.
fn groove(n: u32, a: f32, sigma: f32) -> GBuffer {
    height_field(n, |p| {
        let e = (-p.x * p.x / (2.0 * sigma * sigma)).exp();
        (-a * e, Vec2::new(a * e * p.x / (sigma * sigma), 0.0))
    })
}

/// Image x of a point (the picture's centre at 0).
fn x_of(p: Vec2, n: u32) -> f32 {
    p.x - n as f32 / 2.0
}

#[test]
fn a_gaussian_groove_has_one_valley_along_its_axis_and_ridges_on_its_shoulders() {
    let (n, sigma) = (384, 30.0);
    let lines = feature_lines(&groove(n, 40.0, sigma), 0.005);
    let valleys: Vec<&Polyline> = lines.iter().filter(|l| l.kind == LineKind::Valley).collect();
    assert_eq!(
        valleys.len(),
        1,
        "one valley: {:?}",
        lines.iter().map(|l| (l.kind, l.points.len())).collect::<Vec<_>>()
    );
    let v = valleys[0];
    let off = v.points.iter().map(|p| x_of(*p, n).abs()).fold(0.0, f32::max);
    assert!(off < 1.0, "the valley is {off} px off the axis");
    let (top, bottom) = v.points.iter().fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p.y), b.max(p.y)));
    assert!(top < 12.0 && bottom > n as f32 - 12.0, "over its whole length: rows {top}..{bottom}");
    for r in lines.iter().filter(|l| l.kind == LineKind::Ridge) {
        for p in &r.points {
            let x = x_of(*p, n).abs();
            assert!((x - 3f32.sqrt() * sigma).abs() < 2.0, "a ridge at |x| = {x}, not at √3σ");
        }
    }
}

/// The lines of kind `kind` among `lines`.
fn of_kind(lines: &[Polyline], kind: LineKind) -> Vec<Polyline> {
    lines.iter().filter(|l| l.kind == kind).cloned().collect()
}

#[test]
fn ridges_and_valleys_keep_to_their_own_thresholds() {
    let (n, sigma) = (384, 30.0);
    let gb = groove(n, 60.0, sigma);
    let d = cpu::descriptor(&gb, &AnalysisParams { scale: 0.005, ..Default::default() }).unwrap();
    let base = FeatureParams { ridges: true, valleys: true, ..Default::default() };
    let lines = |ridge_threshold, valley_threshold| {
        let p = FeatureParams { ridge_threshold, valley_threshold, ..base };
        features::extract(&gb, &d, &p, &LineParams::default())
    };
    let both = lines(base.ridge_threshold, base.valley_threshold);
    let (ridges, valleys) = (of_kind(&both, LineKind::Ridge), of_kind(&both, LineKind::Valley));
    assert!(!ridges.is_empty() && valleys.len() == 1, "{} ridges, {} valleys", ridges.len(), valleys.len());
    // The strongest |κ| each kind reaches along its lines.
    let peak = |ls: &[Polyline], threshold: f32| {
        ls.iter().flat_map(|l| l.strength.iter()).fold(0.0f32, |a, s| a.max(*s)) * threshold
    };
    let (kr, kv) = (peak(&ridges, base.ridge_threshold), peak(&valleys, base.valley_threshold));
    assert!(kv > kr, "the valley ({kv}) is sharper than the shoulders ({kr})");
    // A valley threshold above the valley's |κ| but below nothing the ridges need: the
    // valley goes, the ridges are the same lines (and the other way round).
    let ridges_only = lines(base.ridge_threshold, 2.0 * kv);
    assert_eq!(of_kind(&ridges_only, LineKind::Valley), vec![], "the valley stays at threshold {}", 2.0 * kv);
    assert_eq!(of_kind(&ridges_only, LineKind::Ridge), ridges);
    let valleys_only = lines(2.0 * kr, base.valley_threshold);
    assert_eq!(of_kind(&valleys_only, LineKind::Ridge), vec![], "ridges stay at threshold {}", 2.0 * kr);
    assert_eq!(of_kind(&valleys_only, LineKind::Valley), valleys);
}

#[test]
fn a_valley_is_as_strong_as_its_curvature_along_it() {
    // A groove deepening up the picture, A(y) from 20 to 60 px: at its axis the surface
    // bends by κ = A / σ² per pixel (the slope there is small), n times that per image
    // height; a valley's strength is that over its threshold.
    let (n, sigma) = (384u32, 30.0f32);
    let depth = |y: f32| 40.0 + 40.0 * y / n as f32;
    let gb = height_field(n, |p| {
        let e = (-p.x * p.x / (2.0 * sigma * sigma)).exp();
        let a = depth(p.y);
        (-a * e, Vec2::new(a * e * p.x / (sigma * sigma), -40.0 / n as f32 * e))
    });
    let found = feature_lines(&gb, 0.005);
    let valleys = of_kind(&found, LineKind::Valley);
    assert_eq!(valleys.len(), 1, "one valley");
    let v = &valleys[0];
    assert_eq!(v.strength.len(), v.points.len(), "a strength per vertex");
    let threshold = FeatureParams::default().valley_threshold;
    // Strength × threshold over the groove's κ every 8 rows, away from the ends (where the
    // picture's border bounds the descriptor). Between vertices the line's pen, 1 /
    // strength, is the straight blend of theirs (simplification keeps it so within 0.04).
    let pen_at = |y: f32| {
        let seg =
            v.points.windows(2).zip(v.strength.windows(2)).find(|(p, _)| (p[0].y - y) * (p[1].y - y) <= 0.0);
        seg.map(|(p, s)| {
            let t = (y - p[0].y) / (p[1].y - p[0].y);
            1.0 / s[0] + t * (1.0 / s[1] - 1.0 / s[0])
        })
    };
    let ratios: Vec<f32> = (-168..=168)
        .step_by(8)
        // The field's y is up, the picture's rows down.
        .filter_map(|y| pen_at(n as f32 / 2.0 - y as f32).map(|pen| (y as f32, threshold / pen)))
        .map(|(y, k)| k / (depth(y) / (sigma * sigma) * n as f32))
        .collect();
    assert!(ratios.len() > 30, "{} rows checked along the valley", ratios.len());
    // The descriptor's smoothing at this scale takes a few percent off the peak.
    assert!(ratios.iter().all(|r| (r - 1.0).abs() < 0.08), "strength × threshold / κ: {ratios:?}");
    let first = v.points.iter().zip(&v.strength).min_by(|a, b| a.0.y.total_cmp(&b.0.y)).unwrap();
    let last = v.points.iter().zip(&v.strength).max_by(|a, b| a.0.y.total_cmp(&b.0.y)).unwrap();
    assert!(first.1 > &(2.0 * last.1), "strength {} at the top, {} at the bottom", first.1, last.1);
}

#[test]
fn bumps_and_a_sphere_give_what_their_shapes_have() {
    let n = 384;
    // Isotropic bump: nothing crosses the summit's centre.
    let s = 40.0;
    let bump = height_field(n, |p| {
        let e = (-p.length_squared() / (2.0 * s * s)).exp();
        (40.0 * e, -40.0 * e * p / (s * s))
    });
    for l in feature_lines(&bump, 0.005) {
        assert!(
            l.points.iter().all(|p| (*p - Vec2::splat(n as f32 / 2.0)).length() > 6.0),
            "{:?} crosses the summit",
            l.kind
        );
    }
    // Elongated along y: one ridge along the crest (x = 0).
    let (sx, sy) = (25.0, 120.0);
    let ridge = height_field(n, |p| {
        let e = (-p.x * p.x / (2.0 * sx * sx) - p.y * p.y / (2.0 * sy * sy)).exp();
        (40.0 * e, Vec2::new(-40.0 * e * p.x / (sx * sx), -40.0 * e * p.y / (sy * sy)))
    });
    let lines = feature_lines(&ridge, 0.005);
    let crest: Vec<&Polyline> = lines
        .iter()
        .filter(|l| l.kind == LineKind::Ridge && l.points.iter().all(|p| x_of(*p, n).abs() < 1.5))
        .collect();
    assert_eq!(
        crest.len(),
        1,
        "one ridge along the crest: {:?}",
        lines.iter().map(|l| (l.kind, l.points.first())).collect::<Vec<_>>()
    );
    assert!(crest[0].length() > 100.0, "crest {} px", crest[0].length());
    // A sphere: |κ| grows monotonically to the rim, no interior extremum.
    let lines = feature_lines(&sphere(n, n, 150.0), 0.005);
    assert!(lines.is_empty(), "a sphere has no ridges or valleys: {} lines", lines.len());
}

#[test]
fn twice_the_size_gives_the_same_lines_scaled() {
    let lines_at = |n: u32| {
        let k = n as f32 / 256.0;
        let gb = groove(n, 30.0 * k, 20.0 * k);
        let mut l: Vec<Polyline> =
            feature_lines(&gb, 0.005).into_iter().filter(|l| l.kind == LineKind::Valley).collect();
        l.iter_mut().for_each(|l| l.points.iter_mut().for_each(|p| *p /= k));
        l
    };
    let (small, large) = (lines_at(256), lines_at(512));
    assert_eq!((small.len(), large.len()), (1, 1));
    let worst = large[0]
        .points
        .iter()
        .map(|p| small[0].points.iter().map(|q| q.distance(*p)).fold(f32::MAX, f32::min))
        .filter(|_| true)
        .fold(0.0, f32::max);
    // Near the ends the pruning differs by a pixel or two; along the line within 1 px.
    assert!(worst < 3.0, "{worst} px apart");
    let mid = large[0].points.iter().filter(|p| (p.y - 128.0).abs() < 100.0);
    let mid_worst = mid
        .map(|p| small[0].points.iter().map(|q| (q.x - p.x).abs()).fold(f32::MAX, f32::min))
        .fold(0.0, f32::max);
    assert!(mid_worst < 1.0, "{mid_worst} px apart across the line");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn real_meshes_give_strokes_not_fragments_and_svg_groups_per_kind() {
    use lightwarp::{pipeline, Input, Settings};
    let mut s = Settings::default();
    s.image.size = lightwarp::settings::Size(480, 360);
    s.lines.enabled = lightwarp::lines::LineKinds::of(&LineKind::ALL);
    for e in engines() {
        for model in [data("bunny.obj"), data("fandisk.obj")] {
            let view = s.view(&Input::Mesh(model.clone()), None, None).unwrap();
            let frame = pipeline::lines_frame(e, &view).unwrap();
            let features =
                frame.lines.iter().filter(|l| !matches!(l.kind, LineKind::Silhouette | LineKind::Crease));
            let (all, short) = features.fold((0, 0), |(a, b), l| (a + 1, b + usize::from(l.length() < 10.0)));
            assert!(all > 0, "{}: feature lines found", model.display());
            assert!(short * 20 <= all, "{}: {short} of {all} feature lines under 10 px", model.display());
        }
    }
    // A coarser descriptor gives fewer, longer lines (Figure 6's behaviour, for lines).
    for e in engines() {
        let stats = |scale: f32| {
            let mut s = s.clone();
            s.analysis.scale = scale;
            let view = s.view(&Input::BuiltIn, None, None).unwrap();
            let lines = pipeline::lines_frame(e, &view).unwrap().lines;
            let inner: Vec<f32> = lines
                .iter()
                .filter(|l| matches!(l.kind, LineKind::Ridge | LineKind::Valley))
                .map(Polyline::length)
                .collect();
            (inner.len(), inner.iter().sum::<f32>() / inner.len().max(1) as f32)
        };
        let ((fine_n, fine_len), (coarse_n, coarse_len)) = (stats(0.005), stats(0.02));
        assert!(
            coarse_n * 2 < fine_n && coarse_len > fine_len,
            "fine {fine_n} × {fine_len} px, coarse {coarse_n} × {coarse_len} px"
        );
    }
    let lines = feature_lines(&groove(256, 30.0, 20.0), 0.005);
    let doc = lightwarp::lines::svg::document(&lines, &Default::default(), 256, 256, None, "");
    assert!(
        doc.contains(r#"<g id="valleys""#) && !doc.contains(r#"<g id="suggestive""#),
        "one group per kind present"
    );
}

/// Each kind's lines do not depend on which other kinds are asked for: a pixel side may
/// hold a ridge's or valley's crossing and a suggestive contour's at once.
#[test]
fn kinds_found_together_are_the_kinds_found_alone() {
    // Grooves across each other: their valleys, ridges and suggestive contours cross.
    let (a, sigma) = (30.0f32, 14.0f32);
    let across: Vec<(Vec2, f32)> =
        [(0.1f32, -60.0f32), (1.2, 0.0), (2.3, 40.0)].map(|(t, o)| (Vec2::from_angle(t), o)).to_vec();
    let gb = height_field(256, |p| {
        across.iter().fold((0.0, Vec2::ZERO), |(z, g), &(n, o)| {
            let x = n.dot(p) - o;
            let e = (-x * x / (2.0 * sigma * sigma)).exp();
            (z - a * e, g + n * (a * e * x / (sigma * sigma)))
        })
    });
    let d = cpu::descriptor(&gb, &AnalysisParams { scale: 0.005, ..Default::default() }).unwrap();
    let lines = |ridges, valleys, suggestive| {
        let p = FeatureParams { ridges, valleys, suggestive, ..Default::default() };
        let mut out: Vec<String> = features::extract(&gb, &d, &p, &LineParams::default())
            .iter()
            .map(|l| format!("{:?} {:?}", l.kind, l.points))
            .collect();
        out.sort();
        out
    };
    let (ridges_valleys, suggestive) = (lines(true, true, false), lines(false, false, true));
    assert!(
        ridges_valleys.len() > 4 && suggestive.len() > 4,
        "{} and {}",
        ridges_valleys.len(),
        suggestive.len()
    );
    let mut alone = [ridges_valleys, suggestive].concat();
    alone.sort();
    assert_eq!(lines(true, true, true), alone);
}
