//! Mesh formats: the committed bunny saved by another program (trimesh, see
//! scripts/make_mesh_fixtures.py) as PLY (binary, ASCII), OFF, GLB and glTF loads to the same
//! mesh and the same G-buffer as the OBJ; node transforms, normals and colours are read; a
//! truncated or mislabelled file is a clear error, never a panic.

mod common;

use common::data;

use common::*;
use glam::{Mat3, Vec3};
use lightwarp::scene::{subdivide, CameraSpec, Mesh};
use std::path::{Path, PathBuf};

const SAME_BUNNY: [&str; 5] = [
    "formats/bunny_binary.ply",
    "formats/bunny_ascii.ply",
    "formats/bunny.off",
    "formats/bunny.glb",
    "formats/bunny.gltf",
];

fn obj_bunny() -> Mesh {
    Mesh::load(&data("bunny.obj")).expect("bunny.obj")
}

#[test]
fn every_format_gives_the_obj_mesh() {
    let obj = obj_bunny();
    for name in SAME_BUNNY {
        let m = Mesh::load(&data(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.faces, obj.faces, "{name}: faces");
        assert_eq!(m.positions.len(), obj.positions.len(), "{name}: vertex count");
        let worst = m
            .positions
            .iter()
            .zip(&obj.positions)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0, f32::max);
        assert!(worst <= 1e-6 * 10.0, "{name}: positions differ by {worst}");
        assert!(m.normals.is_none() && m.colors.is_none(), "{name}: no normals or colours were written");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn every_format_gives_the_obj_gbuffer() {
    let obj = obj_bunny();
    let cam = CameraSpec::default().frame(&obj.positions, 96, 96).unwrap();
    let gbuffer = |e: &lightwarp::Engine, mesh: &Mesh| {
        let mesh = subdivide::subdivide(mesh, 1, 30.0);
        rasterize(e, &mesh, &cam)
    };
    for e in engines() {
        let want = gbuffer(e, &obj);
        assert!(want.texels.iter().filter(|t| t[3] > 0.0).count() > 96 * 96 / 5, "the bunny fills the frame");
        for file in SAME_BUNNY {
            let got = gbuffer(e, &Mesh::load(&data(file)).unwrap());
            let worst = got
                .texels
                .iter()
                .zip(&want.texels)
                .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
                .fold(0.0, f32::max);
            assert!(worst <= 1e-6, "{} {file}: the G-buffer differs by {worst}", name(e));
        }
    }
}

#[test]
fn ply_normals_and_colours_are_read() {
    let m = Mesh::load(&data("formats/bunny_normals_colors.ply")).unwrap();
    let n = m.normals.as_ref().expect("normals");
    assert!(n.iter().flatten().all(|v| (v.length() - 1.0).abs() < 1e-4), "unit normals");
    // The writer coloured each vertex by its place in the bounding box, in 8-bit sRGB.
    let (lo, hi) =
        m.positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)));
    let c = m.colors.as_ref().expect("colours");
    for (f, c) in m.faces.iter().zip(c) {
        for (&i, c) in f.iter().zip(c) {
            let p = m.positions[i as usize];
            let srgb = c.map(|v| if v <= 0.0031308 { v * 12.92 } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 });
            let want = (p - lo) / (hi - lo);
            assert!((srgb - want).abs().max_element() < 0.6 / 255.0 + 1e-5, "{p}: colour {srgb} for {want}");
        }
    }
    // Normals face outwards: along the face normals of their faces, on average.
    let agree = m.faces.iter().zip(n).filter(|(f, n)| {
        let fnorm = lightwarp::scene::mesh::face_normal(&m.positions, f);
        n.iter().sum::<Vec3>().dot(fnorm) > 0.0
    });
    assert!(agree.count() as f32 > 0.95 * m.faces.len() as f32);
}

#[test]
fn gltf_nodes_are_placed_by_their_transforms_and_coloured_by_their_material() {
    // Both halves list their vertices in the same order, so one bunny is the reference.
    let obj = Mesh::load(&data("formats/bunny.glb")).unwrap();
    let m = Mesh::load(&data("formats/two_bunnies.glb")).unwrap();
    let n = obj.positions.len();
    assert_eq!(m.positions.len(), 2 * n);
    assert_eq!(m.faces.len(), 2 * obj.faces.len());
    // The fixture script: left = p + (-6, 0, 0); right = Ry(90°) · 0.5 p + (6, 1, 0).
    let turn = Mat3::from_rotation_y(std::f32::consts::FRAC_PI_2) * 0.5;
    let placed = |p: Vec3| [p + Vec3::new(-6.0, 0.0, 0.0), turn * p + Vec3::new(6.0, 1.0, 0.0)];
    let mut left = 0;
    for (i, p) in obj.positions.iter().enumerate() {
        let [a, b] = placed(*p);
        // Node order in the file decides which half comes first.
        let (x, y) = (m.positions[i], m.positions[n + i]);
        let d = |u: Vec3, v: Vec3| (u - v).abs().max_element();
        let ok = (d(x, a) < 1e-5 && d(y, b) < 1e-5) || (d(x, b) < 1e-5 && d(y, a) < 1e-5);
        assert!(ok, "vertex {i}: {x} / {y}, expected {a} and {b}");
        left += (d(x, a) < 1e-5) as usize;
    }
    let colors = m.colors.as_ref().expect("the base colour factor is read");
    let factor = Vec3::new(0.901_960_8, 0.2, 0.098_039_2);
    let first_is_left = left == n;
    let nf = obj.faces.len();
    let (red, plain) =
        if first_is_left { (&colors[..nf], &colors[nf..]) } else { (&colors[nf..], &colors[..nf]) };
    let red_ok = red.iter().flatten().all(|c| (*c - factor).abs().max_element() < 1e-6);
    assert!(red_ok, "glTF factors are linear");
    assert!(plain.iter().flatten().all(|c| c.is_nan()), "no material: the default colour");
}

/// A copy of `name` cut to `keep` bytes (or changed by `edit`), as `file_name` in `dir`.
fn damaged(dir: &Path, name: &str, file_name: &str, edit: impl Fn(Vec<u8>) -> Vec<u8>) -> PathBuf {
    let p = dir.join(file_name);
    std::fs::write(&p, edit(std::fs::read(data(name)).unwrap())).unwrap();
    p
}

fn err(path: &Path) -> String {
    match Mesh::load(path) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => {
            let s = e.to_string();
            assert!(
                s.contains(path.file_name().unwrap().to_str().unwrap()),
                "the message names the file: {s}"
            );
            s
        }
    }
}

#[test]
fn truncated_files_of_every_format_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    for name in
        SAME_BUNNY.iter().chain(&["bunny.obj", "formats/bunny_normals_colors.ply", "formats/two_bunnies.glb"])
    {
        let file = Path::new(name).file_name().unwrap().to_str().unwrap();
        for frac in [0.0, 0.02, 0.5, 0.99] {
            let cut = damaged(dir.path(), name, file, |b| b[..(b.len() as f64 * frac) as usize].to_vec());
            if *name == "bunny.obj" && frac > 0.4 {
                continue; // an OBJ has no counts: a cut one is a smaller mesh (or an error at the cut)
            }
            let msg = err(&cut);
            assert!(!msg.is_empty(), "{name} cut to {frac}");
        }
    }
}

#[test]
fn malformed_values_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let swap =
        |b: Vec<u8>| String::from_utf8(b).unwrap().replacen("0.12262200", "0.1x2262200", 1).into_bytes();
    let ply = damaged(dir.path(), "formats/bunny_ascii.ply", "bad.ply", swap);
    let msg = err(&ply);
    assert!(msg.contains("line 11") && msg.contains("vertex 1 of 1839"), "{msg}");
    let off = damaged(dir.path(), "formats/bunny.off", "bad.off", |b| {
        String::from_utf8(b).unwrap().replacen("0.122622000", "zero", 1).into_bytes()
    });
    let msg = err(&off);
    assert!(msg.contains("line 3") && msg.contains("'zero'"), "{msg}");
    let gltf = damaged(dir.path(), "formats/bunny.gltf", "bad.gltf", |b| {
        String::from_utf8(b).unwrap().replacen("\"accessors\"", "\"accessors\" :: ", 1).into_bytes()
    });
    assert!(err(&gltf).contains("malformed glTF"));
}

#[test]
fn content_must_match_the_extension() {
    let dir = tempfile::tempdir().unwrap();
    for (from, to, found) in [
        ("formats/bunny_binary.ply", "bunny.obj", "PLY"),
        ("formats/bunny.glb", "bunny.ply", "glTF"),
        ("formats/bunny.off", "bunny.gltf", "OFF"),
        ("bunny.obj", "bunny.off", "header"),
    ] {
        let p = damaged(dir.path(), from, to, |b| b);
        let msg = err(&p);
        assert!(msg.contains(found), "{from} as {to}: {msg}");
    }
    let msg = err(&damaged(dir.path(), "bunny.obj", "bunny.stl", |b| b));
    assert!(msg.contains(".obj, .ply, .off, .gltf or .glb"), "{msg}");
}

#[test]
fn ply_and_off_variants_parse() {
    let dir = tempfile::tempdir().unwrap();
    // A big-endian binary quad with a double coordinate, a ushort colour and an extra element.
    let mut ply =
        b"ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\n\
property double z\nproperty ushort red\nproperty ushort green\nproperty ushort blue\nelement face 1\n\
property list uchar uint vertex_indices\nelement edge 1\nproperty int a\nproperty int b\nend_header\n"
            .to_vec();
    for (x, y) in [(0.0f64, 0.0f64), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        [x, y, 0.0].iter().for_each(|v| ply.extend(v.to_be_bytes()));
        [65535u16, 0, 65535].iter().for_each(|v| ply.extend(v.to_be_bytes()));
    }
    ply.push(4);
    [0u32, 1, 2, 3].iter().for_each(|v| ply.extend(v.to_be_bytes()));
    [0i32, 1].iter().for_each(|v| ply.extend(v.to_be_bytes()));
    let p = dir.path().join("quad.ply");
    std::fs::write(&p, &ply).unwrap();
    let m = Mesh::load(&p).unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 0.0));
    assert_eq!(m.colors.unwrap()[0][0], Vec3::new(1.0, 0.0, 1.0));
    // COFF with 0-255 colours and alpha, header counts on the magic line, comments.
    let off = dir.path().join("quad.off");
    std::fs::write(
        &off,
        "COFF 4 1 0 # a quad\n0 0 0 255 0 0 255\n1 0 0 255 0 0 255\n1 1 0 255 0 0 255\n0 1 0 255 0 0 255\n4 0 1 2 3\n",
    )
    .unwrap();
    let m = Mesh::load(&off).unwrap();
    assert_eq!(m.faces.len(), 2);
    assert!(m.colors.unwrap().iter().flatten().all(|c| *c == Vec3::new(1.0, 0.0, 0.0)));
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn cli_renders_a_glb_and_refuses_a_truncated_one() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("bunny.png");
    let run = |model: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_lightwarp"))
            .args(["render", model.to_str().unwrap(), "-o", png.to_str().unwrap(), "--size", "120x90"])
            .output()
            .unwrap()
    };
    let out = run(&data("formats/two_bunnies.glb"));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::remove_file(&png).unwrap();
    let cut = damaged(dir.path(), "formats/two_bunnies.glb", "cut.glb", |b| b[..b.len() / 2].to_vec());
    let out = run(&cut);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cut.glb"), "{err}");
    assert!(!png.exists(), "no output from a bad input");
}
