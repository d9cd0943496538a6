//! Image inputs: a captured normal sphere gives convex, umbilic curvature inside and one
//! circular silhouette; `--green down` flips the y derivative terms; every encoding, mask
//! source, albedo and depth behaves as documented; bad images are clear errors.

mod common;

use common::lightwarp;

use common::*;
use glam::{Vec2, Vec3};
use lightwarp::analysis::{cpu, AnalysisParams};
use lightwarp::lines::{self, LineKind, LineParams};
use lightwarp::scene::normal_image::{GreenAxis, NormalEncoding, NormalImage, NormalImageSpec};
use lightwarp::{Descriptor, GBuffer};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/normalmaps").join(name)
}

fn spec(normals: PathBuf) -> NormalImageSpec {
    NormalImageSpec {
        normals,
        mask: None,
        albedo: None,
        depth: None,
        encoding: NormalEncoding::Auto,
        green: GreenAxis::Auto,
    }
}

#[test]
fn the_green_convention_is_found_from_the_curl() {
    // The sphere capture is OpenGL-style (its name says +y); the tile's round dents only
    // come out as dents (concave inside a convex rim) with green down.
    assert_eq!(sphere_capture(GreenAxis::Auto).green, GreenAxis::Up);
    assert_eq!(NormalImage::load(&spec(data("tile_0000.webp"))).unwrap().green, GreenAxis::Down);
    // A synthetic DirectX sphere decodes to the true normals.
    let dir = tempfile::tempdir().unwrap();
    let n = 64;
    let want = sphere_normals(n, 28.0);
    let png = dir.path().join("directx.png");
    image::RgbImage::from_fn(n, n, |x, y| {
        let q = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
        want[(y * n + x) as usize].map_or(image::Rgb([0, 0, 0]), |v| image::Rgb([q(v.x), q(-v.y), q(v.z)]))
    })
    .save(&png)
    .unwrap();
    let img = NormalImage::load(&spec(png)).unwrap();
    assert_eq!(img.green, GreenAxis::Down);
    assert!(max_angle(&img, &want) < 1.0);
}

fn sphere_capture(green: GreenAxis) -> NormalImage {
    NormalImage::load(&NormalImageSpec { green, ..spec(data("check_normal_sphere.exr")) }).expect("sphere")
}

/// The capture's sphere: centre and radius in pixels (row-down), from the mask's area.
fn disc(img: &NormalImage) -> (Vec2, f32) {
    let area = img.normals().filter(|n| n.is_some()).count() as f32;
    (Vec2::new(img.width as f32, img.height as f32) * 0.5, (area / std::f32::consts::PI).sqrt())
}

/// The descriptor of `gb` from the CPU twin and every GPU backend.
fn descriptors(gb: &GBuffer) -> Vec<(String, Descriptor)> {
    let params = AnalysisParams::default();
    let mut out = vec![("cpu".to_string(), cpu::descriptor(gb, &params).unwrap())];
    out.extend(engines().iter().map(|e| (name(e), gpu_descriptor(e, gb, &params))));
    out
}

#[test]
fn the_sphere_capture_is_decoded_and_masked() {
    let img = sphere_capture(GreenAxis::Up);
    assert_eq!(img.encoding, NormalEncoding::Srgb, "its values are sRGB-decoded encodings");
    let (c, r) = disc(&img);
    assert!((250.0..=257.0).contains(&r), "disc radius {r}");
    // Decoded normals match the sphere's own: n = (p − c) / r, z towards the viewer.
    let mut worst: f32 = 0.0;
    for (i, n) in img.normals().enumerate() {
        let p = Vec2::new((i as u32 % img.width) as f32 + 0.5, (i as u32 / img.width) as f32 + 0.5) - c;
        let rho = p.length() / r;
        match n {
            Some(n) if rho < 0.9 => {
                let want = Vec3::new(p.x / r, -p.y / r, (1.0 - rho * rho).sqrt());
                worst = worst.max(n.angle_between(want).to_degrees());
            }
            None => assert!(rho > 0.98, "background inside the disc at ρ = {rho}"),
            _ => {}
        }
    }
    assert!(worst < 2.0, "decoded normals are off by up to {worst}°");
}

#[test]
fn the_sphere_capture_is_convex_and_umbilic_inside() {
    let img = sphere_capture(GreenAxis::Up);
    let (_, r) = disc(&img);
    let (w, h) = (img.width, img.height);
    let gb = img.gbuffer(1);
    let at = |rho_max: f32| select(w, h, |p| p.length() < rho_max * r);
    for (dev, d) in descriptors(&gb) {
        let inside = at(0.9);
        let convex = inside.iter().filter(|&&i| d.ku(i) < 0.0 && d.kv(i) < 0.0).count();
        assert_eq!(convex, inside.len(), "{dev}: both curvatures convex everywhere inside");
        // The closed form of a sphere r pixels wide, per image height, ring by ring: the
        // median within 5% (the capture's sphere is a hair smaller than its mask), and 98% of
        // pixels within 12% (its lossy half-float storage is noisy).
        let want = |i: usize| sphere_kappa(pixel_pos(w, h, i), r, h);
        for rho in [0.1f32, 0.2, 0.3, 0.4, 0.5, 0.6] {
            let ring = select(w, h, |p| (p.length() / r - rho).abs() < 0.02);
            for (k, got, truth) in [("κu", 0, 0), ("κv", 1, 1)] {
                let mut e: Vec<f32> = ring
                    .iter()
                    .map(|&i| {
                        let want = [want(i).0, want(i).1][truth];
                        (d.curv[i][got] - want) / want.abs()
                    })
                    .collect();
                e.sort_by(f32::total_cmp);
                let (lo, mid, hi) = (e[e.len() / 100], e[e.len() / 2], e[e.len() * 99 / 100]);
                assert!(
                    mid.abs() < 0.05 && lo > -0.12 && hi < 0.12,
                    "{dev} ρ={rho} {k}: errors {lo} {mid} {hi}"
                );
            }
        }
        // κu ≈ κv near the centre, where the view meets the sphere head on.
        let centre = at(0.2);
        let ratio = centre.iter().map(|&i| d.kv(i) / d.ku(i)).fold(1.0, f32::max);
        assert!(ratio < 1.1, "{dev}: κv/κu up to {ratio} at the centre");
    }
}

#[test]
fn the_sphere_capture_has_one_circular_silhouette() {
    let img = sphere_capture(GreenAxis::Up);
    let (c, r) = disc(&img);
    let found = lines::extract(&img.gbuffer(1), &LineParams::default());
    let outline: Vec<_> = found.iter().filter(|l| l.kind == LineKind::Silhouette).collect();
    assert!(!outline.is_empty());
    // The disc touches the frame at four points, so the circle may come in arcs between them.
    for l in &outline {
        let off = l.points.iter().map(|p| (p.distance(c) - r).abs()).fold(0.0, f32::max);
        assert!(off < 2.0, "a silhouette point lies {off} px off the circle");
    }
    // It goes all the way round (1° bins) but where it runs within a pixel or two of the
    // frame, a few degrees either side of the four touching points.
    let mut bins = [false; 360];
    for seg in outline.iter().flat_map(|l| l.points.windows(2)) {
        for k in 0..=16 {
            let p = seg[0].lerp(seg[1], k as f32 / 16.0);
            bins[(p - c).to_angle().to_degrees().rem_euclid(360.0) as usize % 360] = true;
        }
    }
    let covered = bins.iter().filter(|b| **b).count();
    assert!(covered >= 330, "the outline covers {covered} of 360 degrees");
    let length: f32 = outline.iter().map(|l| l.length()).sum();
    let want = 2.0 * std::f32::consts::PI * r;
    assert!(length > 0.9 * want && length < 1.02 * want, "outline {length} px, 2πr = {want}");
    // No crease inside the smooth sphere (the anti-aliased outline pixels may add a few
    // crease cracks on the outline itself).
    let inner = found
        .iter()
        .filter(|l| l.kind == LineKind::Crease)
        .flat_map(|l| &l.points)
        .filter(|p| p.distance(c) < 0.97 * r)
        .count();
    assert_eq!(inner, 0, "crease points inside the sphere");
}

#[test]
fn green_down_flips_the_y_derivative_terms() {
    let up = sphere_capture(GreenAxis::Up);
    let down = sphere_capture(GreenAxis::Down);
    // Within the stored normals' step (32 bits a normal: 1e-4 rad).
    for (a, b) in up.normals().zip(down.normals()) {
        if let (Some(a), Some(b)) = (a, b) {
            assert!(angle(b, Vec3::new(a.x, -a.y, a.z)) < 1e-4, "{a} {b}");
        }
    }
    // ∂g_y/∂y changes sign, ∂g_x/∂x does not: the convex sphere reads as a saddle, concave
    // along y (κu > 0, u vertical) and still convex along x.
    let (_, r) = disc(&down);
    let (w, h) = (down.width, down.height);
    let centre = select(w, h, |p| p.length() < 0.2 * r);
    for (dev, d) in descriptors(&down.gbuffer(1)) {
        for &i in &centre {
            let (ku, kv) = (d.ku(i), d.kv(i));
            assert!(ku > 0.0 && kv < 0.0, "{dev}: a saddle ({ku}, {kv})");
            assert!((ku + kv).abs() < 0.1 * ku, "{dev}: of equal magnitudes ({ku}, {kv})");
            assert!(axis_angle_deg(d.u(i), Vec2::Y) < 10.0, "{dev}: concave along y, u = {}", d.u(i));
        }
    }
}

/// Writes a synthetic sphere (radius `r` pixels, `n` pixels square) through `encode`.
fn sphere_normals(n: u32, r: f32) -> Vec<Option<Vec3>> {
    (0..n * n)
        .map(|i| {
            let p = Vec2::new((i % n) as f32 + 0.5, (i / n) as f32 + 0.5) - Vec2::splat(n as f32 * 0.5);
            let z2 = r * r - p.length_squared();
            (z2 > 0.0).then(|| Vec3::new(p.x, -p.y, z2.sqrt()) / r)
        })
        .collect()
}

/// The angle between unit vectors, from their chord: f32's `acos` of the dot product is off
/// by 3e-4 rad near zero, more than the stored normals' own error.
fn angle(a: Vec3, b: Vec3) -> f32 {
    2.0 * ((a - b).length() / 2.0).min(1.0).asin()
}

fn max_angle(got: &NormalImage, want: &[Option<Vec3>]) -> f32 {
    got.normals()
        .zip(want)
        .map(|(g, w)| match (g, w) {
            (Some(g), Some(w)) => angle(g, *w).to_degrees(),
            (None, None) => 0.0,
            _ => 180.0,
        })
        .fold(0.0, f32::max)
}

#[test]
fn png_encodings_and_mask_sources() {
    let dir = tempfile::tempdir().unwrap();
    let n = 64;
    let want = sphere_normals(n, 28.0);
    let enc = |v: f32| v * 0.5 + 0.5;
    // 16-bit RGBA: the alpha is the mask.
    let png16 = dir.path().join("sphere16.png");
    image::ImageBuffer::<image::Rgba<u16>, _>::from_fn(n, n, |x, y| {
        let q = |v: f32| (enc(v) * 65535.0).round() as u16;
        match want[(y * n + x) as usize] {
            Some(v) => image::Rgba([q(v.x), q(v.y), q(v.z), 65535]),
            None => image::Rgba([32768, 32768, 65535, 0]),
        }
    })
    .save(&png16)
    .unwrap();
    let img = NormalImage::load(&spec(png16)).unwrap();
    assert_eq!((img.encoding, img.mask_source), (NormalEncoding::Linear, "the alpha channel"));
    assert!(max_angle(&img, &want) < 0.05, "16-bit: {}°", max_angle(&img, &want));
    // 8-bit RGB on black: black is no normal, so it is the background.
    let png8 = dir.path().join("sphere8.png");
    image::RgbImage::from_fn(n, n, |x, y| {
        let q = |v: f32| (enc(v) * 255.0).round() as u8;
        want[(y * n + x) as usize].map_or(image::Rgb([0, 0, 0]), |v| image::Rgb([q(v.x), q(v.y), q(v.z)]))
    })
    .save(&png8)
    .unwrap();
    let img = NormalImage::load(&spec(png8.clone())).unwrap();
    assert_eq!(img.mask_source, "the pixels without a normal");
    assert!(max_angle(&img, &want) < 1.0, "8-bit: {}°", max_angle(&img, &want));
    // A mask image wins over everything: keep the left half only.
    let mask = dir.path().join("mask.png");
    image::GrayImage::from_fn(n, n, |x, _| image::Luma([if x < n / 2 { 255 } else { 0 }]))
        .save(&mask)
        .unwrap();
    let img = NormalImage::load(&NormalImageSpec { mask: Some(mask), ..spec(png8) }).unwrap();
    assert!(img.normals().enumerate().all(|(i, v)| v.is_none() || (i as u32 % n) < n / 2));
}

#[test]
fn signed_float_normals_are_detected() {
    let dir = tempfile::tempdir().unwrap();
    let n = 48;
    let want = sphere_normals(n, 20.0);
    let path = dir.path().join("signed.exr");
    image::Rgb32FImage::from_fn(n, n, |x, y| {
        image::Rgb(want[(y * n + x) as usize].unwrap_or(Vec3::ZERO).to_array())
    })
    .save(&path)
    .unwrap();
    let img = NormalImage::load(&spec(path)).unwrap();
    assert_eq!(img.encoding, NormalEncoding::Signed);
    assert_eq!(img.mask_source, "the pixels without a normal", "zero-length normals are background");
    assert!(max_angle(&img, &want) < 0.01);
}

#[test]
fn a_lossy_webp_tangent_map_is_all_surface_with_unit_normals() {
    let img = NormalImage::load(&spec(data("tile_0000.webp"))).unwrap();
    assert_eq!((img.width, img.height), (512, 512));
    assert!(img.normals().all(|n| n.is_some_and(|n| (n.length() - 1.0).abs() < 1e-5)));
    let mean_z = img.normals().flatten().map(|n| n.z).sum::<f32>() / img.normals().len() as f32;
    assert!(mean_z > 0.8, "a tangent-space map faces the viewer (mean nz {mean_z})");
}

#[test]
fn depth_jumps_make_silhouettes_inside_the_mask() {
    let dir = tempfile::tempdir().unwrap();
    let n = 64u32;
    // Flat normals everywhere; a near square in front of a far plane.
    let normals = dir.path().join("flat.png");
    image::RgbImage::from_pixel(n, n, image::Rgb([128, 128, 255])).save(&normals).unwrap();
    let inner = |x: u32, y: u32| (16..48).contains(&x) && (16..48).contains(&y);
    let depth = dir.path().join("depth.exr");
    image::Rgb32FImage::from_fn(n, n, |x, y| image::Rgb([if inner(x, y) { 1.0 } else { 1.5 }; 3]))
        .save(&depth)
        .unwrap();
    let img = NormalImage::load(&NormalImageSpec { depth: Some(depth), ..spec(normals.clone()) }).unwrap();
    let gb = img.gbuffer(1);
    let d = cpu::descriptor(&gb, &AnalysisParams::default()).unwrap();
    let ws = |x: u32, y: u32| d.ws((y * n + x) as usize);
    assert!(ws(16, 30) > 0.99 && ws(47, 30) > 0.99, "the square's outline is a silhouette");
    assert!(ws(30, 30) < 0.01 && ws(4, 30) < 0.01, "flat parts are not");
    // Without depth there is no outline at all: every pixel is surface.
    let flat = NormalImage::load(&spec(normals)).unwrap();
    assert_eq!(flat.mask_source, "nothing: every pixel is surface");
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let good = data("tile_0000.webp");
    let garbage = dir.path().join("garbage.png");
    std::fs::write(&garbage, b"not a picture at all").unwrap();
    let small = dir.path().join("small.png");
    image::GrayImage::new(8, 8).save(&small).unwrap();
    let depth_png = dir.path().join("depth.png");
    image::GrayImage::new(512, 512).save(&depth_png).unwrap();
    let cases = [
        (spec(garbage.clone()), "garbage.png", "not a readable normal image"),
        (spec(dir.path().join("missing.png")), "missing.png", ""),
        (NormalImageSpec { mask: Some(small.clone()), ..spec(good.clone()) }, "small.png", "is 8x8"),
        (NormalImageSpec { albedo: Some(small), ..spec(good.clone()) }, "small.png", "albedo"),
        (NormalImageSpec { depth: Some(depth_png), ..spec(good.clone()) }, "depth.png", "OpenEXR"),
        (
            NormalImageSpec { mask: Some(dir.path().join("black.png")), ..spec(good) },
            "tile_0000.webp",
            "no pixel is surface",
        ),
    ];
    image::GrayImage::new(512, 512).save(dir.path().join("black.png")).unwrap();
    for (s, file, words) in cases {
        let e = NormalImage::load(&s).expect_err(file).to_string();
        assert!(e.contains(file) && e.contains(words), "{e}");
    }
}

/// A 16-bit sphere normal map `w` x `h` on a transparent background, and a red albedo.
fn sphere_files(dir: &Path, w: u32, h: u32) -> (PathBuf, PathBuf) {
    let (normals, albedo) = (dir.join("sphere.png"), dir.join("red.png"));
    let r = h as f32 * 0.45;
    image::ImageBuffer::<image::Rgba<u16>, _>::from_fn(w, h, |x, y| {
        let p = Vec2::new(x as f32 + 0.5 - w as f32 * 0.5, h as f32 * 0.5 - y as f32 - 0.5);
        let z2 = r * r - p.length_squared();
        let q = |v: f32| ((v * 0.5 + 0.5) * 65535.0).round() as u16;
        if z2 > 0.0 {
            image::Rgba([q(p.x / r), q(p.y / r), q(z2.sqrt() / r), 65535])
        } else {
            image::Rgba([0, 0, 0, 0])
        }
    })
    .save(&normals)
    .unwrap();
    image::RgbImage::from_pixel(w, h, image::Rgb([220, 20, 20])).save(&albedo).unwrap();
    (normals, albedo)
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn cli_renders_normal_images_at_their_own_size() {
    let dir = tempfile::tempdir().unwrap();
    let (normals, albedo) = sphere_files(dir.path(), 96, 64);
    let (n, a) = (normals.to_str().unwrap(), albedo.to_str().unwrap());
    let out = dir.path().join("render.png");
    let o = out.to_str().unwrap();
    let run = lightwarp(&["render", "--normals", n, "--albedo", a, "-o", o, "--size", "300x200", "--lines"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let img = image::open(&out).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (96, 64), "the picture takes the normal image's size");
    let [r, g, b, alpha] = img.get_pixel(48, 32).0;
    assert!(alpha == 255 && r > 2 * g.max(b), "the albedo colours the centre: {r} {g} {b}");
    assert_eq!(img.get_pixel(1, 1).0[3], 0, "the background stays transparent");
    // The curvature view with its raw buffers, and lines only.
    let raw = dir.path().join("raw.exr");
    let curv = dir.path().join("curv.png");
    let run = lightwarp(&[
        "curvature",
        "--normals",
        n,
        "-o",
        curv.to_str().unwrap(),
        "--raw",
        raw.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(raw.exists() && curv.exists());
    let svg = dir.path().join("lines.svg");
    let run = lightwarp(&["lines", "--normals", n, "-o", svg.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<path"));
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn cli_batch_takes_normal_images_beside_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let (normals, _) = sphere_files(dir.path(), 48, 48);
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/formats/bunny.off");
    let outdir = dir.path().join("out");
    let run = lightwarp(&[
        "batch",
        normals.to_str().unwrap(),
        mesh.to_str().unwrap(),
        "--style",
        "curvature",
        "--size",
        "80x60",
        "-o",
        outdir.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let sphere = image::open(outdir.join("sphere-curvature.png")).unwrap();
    let bunny = image::open(outdir.join("bunny-curvature.png")).unwrap();
    assert_eq!((sphere.width(), bunny.width()), (48, 80));
}

#[test]
fn cli_refuses_bad_image_inputs_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (normals, _) = sphere_files(dir.path(), 40, 30);
    let small = dir.path().join("small_mask.png");
    image::GrayImage::new(8, 8).save(&small).unwrap();
    let out = dir.path().join("out.png");
    let (n, o) = (normals.to_str().unwrap(), out.to_str().unwrap());
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bunny.obj");
    let cases = [
        (vec!["render", "--normals", n, "--mask", small.to_str().unwrap(), "-o", o], "small_mask.png"),
        (vec!["render", mesh.to_str().unwrap(), "--normals", n, "-o", o], "--normals"),
        (vec!["curvature", "--normals", n, "--green", "sideways", "-o", o], "sideways"),
        (vec!["render", "--normals", n, "-o", n], "overwrite"),
    ];
    common::refuses(&[], &cases, &out);
}
