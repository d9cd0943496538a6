//! Hard-surface models keep their shape: vertices split per face (flat-shaded exports,
//! glTF, triangle soups) are welded, the file's normals mark creases, and subdivision keeps
//! corners, so cubes stay cubes and flat-faced models keep their outlines.

mod common;

use common::hard;

use glam::Vec3;
use lightwarp::scene::subdivide::subdivide;
use lightwarp::scene::Mesh;
use std::path::{Path, PathBuf};

fn load(name: &str) -> Mesh {
    Mesh::load(&hard(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Distance from `p` to the triangle `[a, b, c]`.
fn to_triangle(p: Vec3, [a, b, c]: [Vec3; 3]) -> f32 {
    let n = (b - a).cross(c - a).normalize();
    let q = p - n * n.dot(p - a);
    let inside = [(a, b), (b, c), (c, a)].iter().all(|&(u, v)| (v - u).cross(q - u).dot(n) >= -1e-7);
    if inside {
        return (p - q).length();
    }
    let seg = |u: Vec3, v: Vec3| {
        let t = ((p - u).dot(v - u) / (v - u).length_squared()).clamp(0.0, 1.0);
        (p - (u + (v - u) * t)).length()
    };
    seg(a, b).min(seg(b, c)).min(seg(c, a))
}

/// The largest distance from a vertex of `fine` to the surface of `coarse`.
fn off_surface(fine: &Mesh, coarse: &Mesh) -> f32 {
    let tris: Vec<[Vec3; 3]> = coarse.faces.iter().map(|f| f.map(|i| coarse.positions[i as usize])).collect();
    fine.positions
        .iter()
        .map(|&p| tris.iter().map(|&t| to_triangle(p, t)).fold(f32::INFINITY, f32::min))
        .fold(0.0, f32::max)
}

#[test]
fn split_vertices_weld_into_one_surface() {
    for (name, points, faces) in [
        ("cube_flat.obj", 8, 12),
        ("cube_welded.obj", 8, 12),
        ("box.gltf", 8, 12),
        ("cone_flat.obj", 17, 30),
        ("bracket_flat.ply", 12, 20),
        ("bracket_soup.off", 12, 20),
    ] {
        let m = load(name);
        assert_eq!(
            (m.positions.len(), m.faces.len()),
            (points, faces),
            "{name}: points and faces after welding"
        );
    }
    // The file's normals jump across the cube's 12 edges (and not across face diagonals).
    assert_eq!(load("cube_flat.obj").creases.len(), 12);
    assert_eq!(load("box.gltf").creases.len(), 12);
    // Every edge of the flat cone is drawn sharp by its normals, however shallow.
    assert_eq!(load("cone_flat.obj").creases.len(), 16 + 16);
    assert!(load("cube_welded.obj").creases.is_empty(), "no normals, no recorded creases");
    // A smooth surface split at its UV seam and poles (equal normals on both sides) welds
    // into a closed surface with no crease.
    let sphere = lightwarp::scene::procedural::uv_sphere(Vec3::ZERO, 1.0, 16, 32);
    assert!(sphere.creases.is_empty(), "{} creases on a smooth sphere", sphere.creases.len());
    assert!(sphere.edges().iter().all(|(_, s)| s.len() == 2), "the welded sphere is closed");
}

#[test]
fn subdivision_keeps_flat_faced_models_on_their_surface() {
    for name in [
        "cube_flat.obj",
        "cube_welded.obj",
        "box.gltf",
        "cone_flat.obj",
        "bracket_flat.ply",
        "bracket_soup.off",
        "square.obj",
        "triangle.gltf",
    ] {
        let m = load(name);
        let fine = subdivide(&m, 3, 60.0);
        assert_eq!(fine.faces.len(), m.faces.len() * 64);
        let off = off_surface(&fine, &m);
        assert!(off < 1e-5, "{name}: a vertex left the surface by {off}");
        // Every corner of the model is still a vertex.
        for p in &m.positions {
            let d = fine.positions.iter().map(|q| q.distance(*p)).fold(f32::INFINITY, f32::min);
            assert!(d < 1e-6, "{name}: the corner {p} moved by {d}");
        }
    }
}

use common::engines;
use lightwarp::scene::{CameraSpec, Subdivide};

/// The mesh as `render` prepares it with `--subdivide auto` (or `levels`).
fn prepared(m: &Mesh, levels: Subdivide) -> Mesh {
    subdivide(m, levels.levels(m.triangle_count()), 60.0)
}

/// Coverage of `mesh` seen by `cam`, row-major.
fn coverage(e: &lightwarp::Engine, mesh: &Mesh, cam: &lightwarp::scene::Camera) -> Vec<bool> {
    common::rasterize(e, mesh, cam).texels.iter().map(|t| t[3] > 0.0).collect()
}

/// Pixels of `a` that no pixel of `b` within one pixel (8-neighbourhood) matches.
fn unmatched(a: &[bool], b: &[bool], w: usize) -> usize {
    let h = a.len() / w;
    (0..a.len())
        .filter(|&i| {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let near = (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (x + dx, y + dy)));
            let hit = near
                .filter(|&(u, v)| u >= 0 && v >= 0 && u < w as i64 && v < h as i64)
                .any(|(u, v)| b[(v * w as i64 + u) as usize] == a[i]);
            !hit
        })
        .count()
}

/// Whether every face of `m` lies flat against its neighbours or meets them at a crease: a
/// model of planar faces, whose outline subdivision must not move.
fn flat_faced(m: &Mesh) -> bool {
    let unit: Vec<Vec3> =
        m.faces.iter().map(|f| lightwarp::scene::mesh::face_normal(&m.positions, f).normalize()).collect();
    m.edges().iter().all(|((a, b), sides)| match sides[..] {
        [s, t] => {
            let cos = unit[s.face as usize].dot(unit[t.face as usize]);
            cos > 1.0 - 1e-6 || cos < 60f32.to_radians().cos() || m.is_crease(a, b)
        }
        _ => true,
    })
}

/// Every mesh file under the repository's test data and assets.
fn mesh_fixtures() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out: Vec<PathBuf> = ["tests/data/**/*", "assets/*"]
        .iter()
        .flat_map(|g| glob::glob(root.join(g).to_str().unwrap()).unwrap().flatten())
        // tests/data/fuzz holds hostile inputs, refused by design.
        .filter(|p| !p.components().any(|c| c.as_os_str() == "fuzz"))
        .filter(|p| {
            let ext = p.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
            lightwarp::scene::formats::Format::from_extension(&ext).is_some()
        })
        .collect();
    out.sort();
    out
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn auto_subdivision_moves_no_outline_pixel_of_a_flat_faced_model() {
    let spec = CameraSpec { azimuth: 35.0, elevation: 25.0, ..Default::default() };
    let (w, h) = (160, 120);
    let mut flat = Vec::new();
    for path in mesh_fixtures() {
        let m = Mesh::load(&path).unwrap_or_else(|e| panic!("{e}"));
        if !flat_faced(&m) {
            continue;
        }
        flat.push(path.file_name().unwrap().to_string_lossy().into_owned());
        let cam = spec.frame(&m.referenced_positions(), w, h).unwrap();
        for e in engines() {
            let coarse = coverage(e, &prepared(&m, Subdivide::Levels(0)), &cam);
            let fine = coverage(e, &prepared(&m, Subdivide::Auto), &cam);
            let moved = unmatched(&fine, &coarse, w as usize) + unmatched(&coarse, &fine, w as usize);
            assert_eq!(
                moved,
                0,
                "{} {}: {moved} outline pixels moved by more than 1 px",
                common::name(e),
                path.display()
            );
        }
    }
    // The classification found the hard-surface fixtures, and only them.
    let want = [
        "box.gltf",
        "bracket_flat.ply",
        "bracket_soup.off",
        "cone_flat.obj",
        "cube_flat.obj",
        "cube_welded.obj",
        "square.obj",
        "triangle.gltf",
    ];
    assert_eq!(flat, want, "flat-faced fixtures");
}

/// Area of a convex polygon given counter-clockwise or clockwise.
fn polygon_area(p: &[glam::Vec2]) -> f32 {
    (0..p.len()).map(|i| p[i].perp_dot(p[(i + 1) % p.len()])).sum::<f32>().abs() * 0.5
}

/// The convex hull of points (Andrew's monotone chain), counter-clockwise in (x, y).
fn hull(mut pts: Vec<glam::Vec2>) -> Vec<glam::Vec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let mut out: Vec<glam::Vec2> = Vec::new();
    for pass in 0..2 {
        let start = out.len();
        for &p in &pts {
            while out.len() >= start + 2
                && (out[out.len() - 1] - out[out.len() - 2]).perp_dot(p - out[out.len() - 1]) <= 0.0
            {
                out.pop();
            }
            out.push(p);
        }
        out.pop();
        if pass == 0 {
            pts.reverse();
        }
    }
    out
}

/// Signed distance from `q` to the convex polygon (negative inside).
fn polygon_distance(poly: &[glam::Vec2], q: glam::Vec2) -> f32 {
    let mut inside = true;
    let mut d = f32::INFINITY;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        inside &= (b - a).perp_dot(q - a) >= 0.0;
        let t = ((q - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        d = d.min((q - (a + (b - a) * t)).length());
    }
    if inside {
        -d
    } else {
        d
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_cube_outline_matches_its_analytic_projection() {
    let spec = CameraSpec { azimuth: 30.0, elevation: 35.0, ortho: Some(None), ..Default::default() };
    let (w, h) = (240, 200);
    for name in ["cube_flat.obj", "cube_welded.obj", "box.gltf"] {
        let m = load(name);
        let cam = spec.frame(&m.referenced_positions(), w, h).unwrap();
        // The image is y down: the hull is counter-clockwise in (column, row), which is
        // what polygon_distance takes as inside.
        let outline = hull(m.positions.iter().map(|&p| cam.project(p)).collect());
        assert_eq!(outline.len(), 6, "a cube seen from a general direction is a hexagon");
        let want = polygon_area(&outline);
        for e in engines() {
            let cov = coverage(e, &prepared(&m, Subdivide::Auto), &cam);
            let area = cov.iter().filter(|&&c| c).count() as f32;
            assert!(
                (area / want - 1.0).abs() < 0.01,
                "{} {name}: area {area} px, the projection has {want}",
                common::name(e)
            );
            // Every pixel more than a pixel from the outline is on the right side of it, so
            // no corner is cut or rounded by more than 1 px.
            let wrong = (0..cov.len())
                .filter(|&i| {
                    let q = glam::Vec2::new((i % w as usize) as f32 + 0.5, (i / w as usize) as f32 + 0.5);
                    let d = polygon_distance(&outline, q);
                    d.abs() > 1.0 && (d < 0.0) != cov[i]
                })
                .count();
            assert_eq!(wrong, 0, "{} {name}: {wrong} pixels off the analytic outline", common::name(e));
        }
    }
}

#[test]
fn fandisk_keeps_its_creases() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fandisk.obj");
    let m = Mesh::load(&path).unwrap();
    // The dihedral angle (degrees) across every edge that descends from a crease of the
    // original, after two levels.
    let angles = |crease_angle: f32| -> Vec<f32> {
        let fine = subdivide(&m, 2, crease_angle);
        let unit: Vec<Vec3> = fine
            .faces
            .iter()
            .map(|f| lightwarp::scene::mesh::face_normal(&fine.positions, f).normalize())
            .collect();
        let marked = subdivide(&m, 2, 60.0);
        fine.edges()
            .iter()
            .filter(|&((a, b), s)| s.len() == 2 && marked.is_crease(a, b))
            .map(|(_, s)| {
                unit[s[0].face as usize].dot(unit[s[1].face as usize]).clamp(-1.0, 1.0).acos().to_degrees()
            })
            .collect()
    };
    let kept = angles(60.0);
    assert!(kept.len() > 1000, "fandisk has long creases: {}", kept.len());
    let sharp = kept.iter().filter(|&&a| a > 30.0).count() as f32 / kept.len() as f32;
    assert!(sharp > 0.98, "only {:.1}% of crease edges stay sharp", sharp * 100.0);
    // Without creases, the same edges round off: the measure can tell.
    let smoothed = angles(180.0);
    let sharp = smoothed.iter().filter(|&&a| a > 30.0).count() as f32 / smoothed.len() as f32;
    assert!(sharp < 0.5, "{:.1}% of uncreased edges stayed sharp", sharp * 100.0);
}

#[test]
fn a_triangle_soup_welds_into_the_shared_vertex_mesh() {
    use lightwarp::scene::mesh::IndexedMesh;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bunny.obj");
    let bunny = Mesh::load(&path).unwrap();
    // Every triangle with its own three vertices, as STL-like exports write them.
    let soup = IndexedMesh {
        positions: bunny.faces.iter().flatten().map(|&i| bunny.positions[i as usize]).collect(),
        faces: (0..bunny.faces.len() as u32).map(|f| [3 * f, 3 * f + 1, 3 * f + 2]).collect(),
        ..Default::default()
    };
    let welded = soup.into_mesh(&path).unwrap();
    assert_eq!(welded.faces, bunny.faces);
    assert_eq!(welded.positions, bunny.positions);
}

/// `lightwarp render` of `model` with `args` at 160x120: the picture and what it said on
/// stderr.
fn render(model: &Path, args: &[&str], dir: &Path) -> (image::RgbaImage, String) {
    let png = dir.join(format!("{}.png", model.file_stem().unwrap().to_string_lossy()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lightwarp"))
        .arg("render")
        .arg(model)
        .args(["-o", png.to_str().unwrap(), "--size", "160x120", "--azimuth", "35", "--elevation", "25"])
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{}: {err}", model.display());
    (image::open(&png).unwrap().to_rgba8(), err)
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_flat_shaded_split_cube_renders_as_the_welded_cube_in_every_preset() {
    let dir = tempfile::tempdir().unwrap();
    for (style, _) in lightwarp::style::BUILTIN {
        let (flat, _) = render(&hard("cube_flat.obj"), &["--style", style], dir.path());
        let (welded, _) = render(&hard("cube_welded.obj"), &["--style", style], dir.path());
        let coverage = |img: &image::RgbaImage| img.pixels().filter(|p| p[3] > 0).count();
        // A cube seen at this angle covers about half the frame.
        assert!(coverage(&flat) > 160 * 120 / 4, "{style}: the cube is there");
        let worst = flat
            .pixels()
            .zip(welded.pixels())
            .flat_map(|(a, b)| (0..4).map(move |c| a[c].abs_diff(b[c])))
            .max()
            .unwrap();
        assert!(worst <= 1, "{style}: the split and the welded cube differ by {worst} levels");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn gltf_parts_lightwarp_does_not_read_are_ignored_once_and_said() {
    let dir = tempfile::tempdir().unwrap();
    let (_, err) = render(&hard("box.gltf"), &[], dir.path());
    let said: Vec<&str> = err.lines().filter(|l| l.contains("ignored")).collect();
    assert_eq!(said.len(), 1, "one line says what was ignored: {err}");
    for part in
        ["cameras", "animations", "skins", "textures", "images", "material properties", "VENDOR_made_up"]
    {
        assert!(said[0].contains(part), "{part} is named: {}", said[0]);
    }
}

#[test]
fn gltf_geometry_is_still_checked_strictly() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(hard("box.gltf")).unwrap();
    let edited = |name: &str, from: &str, to: &str| {
        let p = dir.path().join(name);
        assert!(text.contains(from), "the fixture has {from}");
        std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
        Mesh::load(&p).map(|_| ()).unwrap_err().to_string()
    };
    // A required extension that changes the geometry cannot be skipped.
    let msg = edited(
        "draco.gltf",
        "\"extensionsUsed\"",
        "\"extensionsRequired\": [\"KHR_draco_mesh_compression\"], \"extensionsUsed\"",
    );
    assert!(msg.contains("draco.gltf") && msg.contains("KHR_draco_mesh_compression"), "{msg}");
    // What lightwarp reads keeps its checks: an accessor's component type, its buffer view.
    let msg = edited("type.gltf", "\"componentType\": 5126", "\"componentType\": 7");
    assert!(msg.contains("type.gltf") && msg.contains("malformed glTF"), "{msg}");
    let msg = edited("view.gltf", "\"bufferView\": 0", "\"bufferView\": 9");
    assert!(msg.contains("view.gltf") && msg.contains("malformed glTF"), "{msg}");
    // A stride shorter than an element (the gltf crate's reader panicked on it).
    let msg = edited("stride.gltf", "\"byteLength\": 288,", "\"byteLength\": 288, \"byteStride\": 4,");
    assert!(msg.contains("stride.gltf") && msg.contains("a stride of 4 bytes for 12-byte elements"), "{msg}");
    let msg = edited("overrun.gltf", "\"byteLength\": 288,", "\"byteLength\": 200,");
    assert!(msg.contains("overrun.gltf") && msg.contains("overrun"), "{msg}");
}
