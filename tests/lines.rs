//! Line extraction, stroking and SVG against geometric truths: a sphere's outline is one
//! closed loop of length 2πr, a cube shows its 9 visible edges, strokes sit on true edges,
//! the SVG parses and rasterizes like the tiny-skia strokes.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use lightwarp::lines::{self, stroke, svg, LineKind, LineParams, LineStyle, Polyline};
use lightwarp::scene::{procedural, Camera, CameraSpec, NormalMode};

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn an_orthographic_sphere_has_one_closed_outline_of_length_two_pi_r() {
    let mesh = procedural::uv_sphere(Vec3::ZERO, 0.8, 200, 400);
    for e in engines() {
        let gb = rasterize(e, &mesh, &ortho_front(512, 512, 2.0));
        let found = lines::extract(&gb, &LineParams::default());
        assert_eq!(found.len(), 1, "{}: {} lines", name(e), found.len());
        let l = &found[0];
        assert!(l.closed && l.kind == LineKind::Silhouette);
        let want = 2.0 * std::f32::consts::PI * 0.8 * 256.0;
        let err = (l.length() - want).abs() / want;
        assert!(err < 0.02, "{}: outline {} px vs 2πr = {want} ({:.2}%)", name(e), l.length(), err * 100.0);
        // Every vertex lies on the true circle (within a pixel).
        let c = Vec2::splat(256.0);
        assert!(l.points.iter().all(|p| (p.distance(c) - 0.8 * 256.0).abs() < 1.0));
    }
}

fn cube_view(e: &lightwarp::Engine, size: u32) -> (lightwarp::GBuffer, Camera) {
    let mesh = cube();
    let cam = CameraSpec { azimuth: 35.0, elevation: 25.0, ortho: Some(None), ..Default::default() }
        .frame(&mesh.positions, size, size)
        .unwrap();
    let m = e.upload_mesh(&mesh, NormalMode::default(), None).unwrap();
    (e.gbuffer(&m, &cam).unwrap().download(&e.gpu).unwrap(), cam)
}

/// The 9 visible edges of the cube seen from the (+x, +y, +z) octant, projected.
fn visible_edges(cam: &Camera) -> Vec<(Vec2, Vec2)> {
    let v = |x: f32, y: f32, z: f32| cam.project(Vec3::new(x, y, z) * 0.5);
    let c = v(1.0, 1.0, 1.0);
    let mut edges = vec![(c, v(-1.0, 1.0, 1.0)), (c, v(1.0, -1.0, 1.0)), (c, v(1.0, 1.0, -1.0))];
    let ring = [
        v(-1.0, 1.0, 1.0),
        v(-1.0, -1.0, 1.0),
        v(1.0, -1.0, 1.0),
        v(1.0, -1.0, -1.0),
        v(1.0, 1.0, -1.0),
        v(-1.0, 1.0, -1.0),
    ];
    for k in 0..6 {
        edges.push((ring[k], ring[(k + 1) % 6]));
    }
    edges
}

fn seg_dist(p: Vec2, (a, b): (Vec2, Vec2)) -> f32 {
    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
    p.distance(a + (b - a) * t)
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_cube_shows_its_nine_visible_edges() {
    for e in engines() {
        let (gb, cam) = cube_view(e, 256);
        let found = lines::extract(&gb, &LineParams::default());
        let outlines: Vec<&Polyline> = found.iter().filter(|l| l.kind == LineKind::Silhouette).collect();
        let creases: Vec<&Polyline> = found.iter().filter(|l| l.kind == LineKind::Crease).collect();
        assert_eq!(outlines.len(), 1, "{}: one outline loop", name(e));
        assert!(outlines[0].closed);
        assert_eq!(creases.len(), 3, "{}: three creases, got {}", name(e), creases.len());
        let edges = visible_edges(&cam);
        let corner = edges[0].0;
        for c in &creases {
            let (a, b) = (c.points[0], *c.points.last().unwrap());
            let (near, far) = if a.distance(corner) < b.distance(corner) { (a, b) } else { (b, a) };
            assert!(near.distance(corner) < 1.5, "{}: crease end {near} vs corner {corner}", name(e));
            let on_outline = edges[3..].iter().map(|s| seg_dist(far, *s)).fold(f32::MAX, f32::min);
            assert!(on_outline < 1.5, "{}: crease end {far} is {on_outline} px off the outline", name(e));
        }
        // Every outline vertex lies on one of the six outline edges.
        for p in &outlines[0].points {
            let d = edges[3..].iter().map(|s| seg_dist(*p, *s)).fold(f32::MAX, f32::min);
            assert!(d < 1.5, "{}: outline vertex {p} is {d} px off", name(e));
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn stroked_pixels_lie_on_true_edges() {
    for e in engines() {
        let (gb, cam) = cube_view(e, 256);
        let found = lines::extract(&gb, &LineParams::default());
        let img = drawn(image::RgbaImage::new(256, 256), &found, &LineStyle::default());
        let edges = visible_edges(&cam);
        let (mut near, mut total) = (0, 0);
        for (x, y, p) in img.enumerate_pixels() {
            if p.0[3] > 127 {
                total += 1;
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                near += (edges.iter().map(|s| seg_dist(c, *s)).fold(f32::MAX, f32::min) <= 1.5) as u32;
            }
        }
        assert!(total > 500, "{}: {total} stroked pixels", name(e));
        assert!(
            near as f32 >= 0.95 * total as f32,
            "{}: {near} of {total} stroked pixels on true edges",
            name(e)
        );
        // Transparent background stays transparent away from the lines.
        assert_eq!(img.get_pixel(2, 2).0[3], 0);
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn svg_parses_and_rasterizes_like_the_strokes() {
    for e in engines() {
        let (gb, _) = cube_view(e, 128);
        let found = lines::extract(&gb, &LineParams::default());
        let style = LineStyle::default();
        let doc = svg::document(&found, &style, 128, 128, None, "");
        let tree = resvg::usvg::Tree::from_str(&doc, &Default::default()).expect("the SVG parses");
        let mut paths = 0;
        count_paths(tree.root(), &mut paths);
        assert_eq!(paths, found.len(), "{}: one path per polyline", name(e));
        assert_eq!(doc.matches('Z').count(), found.iter().filter(|l| l.closed).count());
        let mut pixmap = resvg::tiny_skia::Pixmap::new(128, 128).unwrap();
        resvg::render(&tree, resvg::tiny_skia::Transform::identity(), &mut pixmap.as_mut());
        let ours = drawn(image::RgbaImage::new(128, 128), &found, &style);
        let differ = pixmap
            .data()
            .chunks_exact(4)
            .zip(ours.pixels())
            .filter(|(a, b)| (a[3] as i32 - b.0[3] as i32).abs() > 64)
            .count();
        assert!(differ < 128 * 128 / 200, "{}: {differ} pixels differ between resvg and tiny-skia", name(e));
    }
}

fn count_paths(g: &resvg::usvg::Group, n: &mut usize) {
    for node in g.children() {
        match node {
            resvg::usvg::Node::Path(_) => *n += 1,
            resvg::usvg::Node::Group(g) => count_paths(g, n),
            _ => {}
        }
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_watertight_mesh_has_closed_outlines_and_few_fragments() {
    let mesh = lightwarp::pipeline::default_model().unwrap();
    let mesh = lightwarp::scene::subdivide::subdivide(&mesh, 1, 60.0);
    let cam = CameraSpec { azimuth: 30.0, ..Default::default() }.frame(&mesh.positions, 400, 300).unwrap();
    for e in engines() {
        let m = e.upload_mesh(&mesh, NormalMode::default(), None).unwrap();
        let gb = e.gbuffer(&m, &cam).unwrap().download(&e.gpu).unwrap();
        let found = lines::extract(&gb, &LineParams::default());
        // The outline against the background: cracks between covered and empty pixels only.
        let outline = lines::extract(
            &gb,
            &LineParams { depth_jump: f32::INFINITY, creases: false, ..Default::default() },
        );
        assert!(!outline.is_empty() && outline.iter().all(|l| l.closed), "{}: open outline", name(e));
        let short = found.iter().filter(|l| l.length() < 10.0).count();
        assert!(
            (short as f32) < 0.05 * found.len() as f32,
            "{}: {short} of {} paths under 10 px",
            name(e),
            found.len()
        );
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn taper_thins_far_lines_and_keeps_near_ones() {
    for e in engines() {
        let (gb, cam) = cube_view(e, 256);
        let found = lines::extract(&gb, &LineParams::default());
        assert!(found.iter().all(|l| l.depth.len() == l.points.len() && l.depth.iter().all(|d| *d > 0.0)));
        let style = LineStyle { width: 4.0, ..Default::default() };
        let tapered = LineStyle { taper: 0.8, ..style };
        let ink = |img: &image::RgbaImage| img.pixels().map(|p| p.0[3] as u32).sum::<u32>();
        let canvas = image::RgbaImage::new(256, 256);
        let (full, thin) = (drawn(canvas.clone(), &found, &style), drawn(canvas.clone(), &found, &tapered));
        assert!(ink(&thin) < ink(&full) * 9 / 10, "{}: taper removed too little ink", name(e));
        // The cube's nearest corner keeps (nearly) its full width.
        let c = cam.project(Vec3::splat(0.5));
        let near_ink = |img: &image::RgbaImage| {
            let mut s = 0u32;
            for dy in -6i32..=6 {
                for dx in -6i32..=6 {
                    s += img.get_pixel((c.x as i32 + dx) as u32, (c.y as i32 + dy) as u32).0[3] as u32;
                }
            }
            s
        };
        assert!(
            near_ink(&thin) as f32 > 0.8 * near_ink(&full) as f32,
            "{}: the nearest lines thinned",
            name(e)
        );
        let svg = svg::document(&found, &tapered, 256, 256, None, "");
        assert!(
            resvg::usvg::Tree::from_str(&svg, &Default::default()).is_ok() && svg.contains("stroke-width=\"")
        );
    }
}

#[test]
fn width_and_opacity_follow_strength_along_a_line_without_beads() {
    // A straight valley across the picture, its strength growing from 1 to 5, a vertex
    // every 2 px (so its pen changes in many runs).
    let xs: Vec<f32> = (0..=130).map(|i| 20.0 + 2.0 * i as f32).collect();
    let strength_at = |x: f32| 1.0 + 4.0 * (x - 20.0) / 260.0;
    let line = Polyline {
        points: xs.iter().map(|&x| Vec2::new(x, 50.5)).collect(),
        depth: vec![1.0; xs.len()],
        closed: false,
        kind: LineKind::Valley,
        strength: xs.iter().map(|&x| strength_at(x)).collect(),
    };
    let style = LineStyle { width: 10.0, strength_width: 1.0, strength_opacity: 1.0, ..Default::default() };
    let full = style.width_of(LineKind::Valley);
    let img = drawn(image::RgbaImage::new(300, 100), std::slice::from_ref(&line), &style);
    let alpha = |x: u32, y: u32| img.get_pixel(x, y).0[3] as f32 / 255.0;
    let mut last_centre = 0.0;
    // From where the stroke is wider than a pixel (so covers the centre row).
    for x in 40..270 {
        // 1 − 1/s at the column's centre, in the pen's steps of 1/32 (and one for the
        // segment's mean strength).
        let f = 1.0 - 1.0 / strength_at(x as f32 + 0.5);
        let centre = alpha(x, 50);
        assert!((centre - f).abs() < 0.07, "x {x}: opacity {centre}, want {f}");
        // Width × opacity of ink down the column.
        let ink: f32 = (0..100).map(|y| alpha(x, y)).sum();
        assert!(
            (ink - full * f * f).abs() < 0.1 * full * f * f + 0.15,
            "x {x}: ink {ink}, want {}",
            full * f * f
        );
        // Runs overlap where they meet: a bead would be darker than the run after it.
        assert!(centre >= last_centre - 1.5 / 255.0, "x {x}: a bead ({last_centre} before {centre})");
        last_centre = centre;
    }
    // In SVG: one path per run, widening and darkening along the line.
    let doc = svg::document(std::slice::from_ref(&line), &style, 300, 100, None, "");
    let widths: Vec<f32> =
        doc.split("stroke-width=\"").skip(2).map(|t| t[..t.find('"').unwrap()].parse().unwrap()).collect();
    assert!(widths.len() > 10 && widths.windows(2).all(|w| w[1] >= w[0]), "run widths {widths:?}");
    assert!(
        doc.contains("stroke-opacity=\"0.") && resvg::usvg::Tree::from_str(&doc, &Default::default()).is_ok()
    );
    // A pen that does not vary draws the line as one path, closed if it is.
    let ring: Vec<Vec2> =
        (0..40).map(|i| Vec2::from_angle(i as f32 * 0.157) * 30.0 + Vec2::splat(50.0)).collect();
    let ring = Polyline {
        depth: vec![1.0; 40],
        points: ring,
        closed: true,
        kind: LineKind::Valley,
        strength: vec![],
    };
    let plain = LineStyle { width: 10.0, ..Default::default() };
    let doc = svg::document(std::slice::from_ref(&ring), &plain, 300, 100, None, "");
    assert_eq!(doc.matches("<path").count(), 1);
    assert!(doc.contains(" Z\""), "{doc}");
}

/// `lines` stroked over `canvas`.
fn drawn(
    mut canvas: image::RgbaImage,
    lines: &[lightwarp::lines::Polyline],
    style: &LineStyle,
) -> image::RgbaImage {
    stroke::draw_over(&mut canvas, lines, style);
    canvas
}
