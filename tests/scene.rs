//! Scene loading: base colours from MTL Kd and from OBJ vertex colours reach the G-buffer.

mod common;

use common::*;
use glam::Vec3;
use lightwarp::scene::{CameraSpec, Mesh, NormalMode};

fn albedo_at_centre(mesh: &Mesh) -> Vec<[f32; 3]> {
    let cam = CameraSpec::default().frame(&mesh.positions, 32, 32).unwrap();
    engines()
        .iter()
        .map(|e| {
            let m = e.upload_mesh(mesh, NormalMode::default(), None).unwrap();
            let gb = e.gbuffer(&m, &cam).unwrap().download(&e.gpu).unwrap();
            let a = gb.albedo[16 * 32 + 16];
            [a[0], a[1], a[2]]
        })
        .collect()
}

#[test]
fn mtl_kd_and_vertex_colours_become_the_base_colour() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("paint.mtl"), "newmtl red\nKd 0.8 0.1 0.05\n").unwrap();
    let obj = dir.path().join("quad.obj");
    std::fs::write(
        &obj,
        "mtllib paint.mtl\nusemtl red\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    let mesh = Mesh::load(&obj).unwrap();
    for a in albedo_at_centre(&mesh) {
        assert!((Vec3::from(a) - Vec3::new(0.8, 0.1, 0.05)).abs().max_element() < 2e-3, "Kd: {a:?}");
    }
    // Vertex colours (sRGB in the file) win over nothing, and are linearised.
    let obj = dir.path().join("coloured.obj");
    std::fs::write(
        &obj,
        "v -1 -1 0 1 0.5 0\nv 1 -1 0 1 0.5 0\nv 1 1 0 1 0.5 0\nv -1 1 0 1 0.5 0\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    let mesh = Mesh::load(&obj).unwrap();
    for a in albedo_at_centre(&mesh) {
        assert!(
            (Vec3::from(a) - Vec3::new(1.0, 0.214, 0.0)).abs().max_element() < 3e-3,
            "vertex colour: {a:?}"
        );
    }
    // A missing MTL is no error: the default colour applies.
    let obj = dir.path().join("nomtl.obj");
    std::fs::write(&obj, "mtllib gone.mtl\nusemtl x\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nf 1 2 3\n").unwrap();
    assert!(Mesh::load(&obj).unwrap().colors.is_none());
}

#[test]
fn loop_subdivision_keeps_creases_and_smooths_the_rest() {
    use lightwarp::scene::subdivide::{subdivide, Subdivide};
    let sharp = subdivide(&cube(), 3, 60.0);
    assert_eq!(sharp.faces.len(), 12 * 64);
    // Creases kept: every vertex stays on the cube's surface, corners stay put.
    for p in &sharp.positions {
        assert!((p.abs().max_element() - 0.5).abs() < 1e-5, "{p} left the cube");
    }
    assert!(sharp.positions.iter().any(|p| (*p - Vec3::splat(0.5)).length() < 1e-6), "corner moved");
    // No creases: the cube rounds off towards a smooth blob.
    let round = subdivide(&cube(), 3, 180.0);
    let inside = round.positions.iter().filter(|p| p.abs().max_element() < 0.45).count();
    assert!(inside > round.positions.len() / 2, "the uncreased cube did not round off");
    assert_eq!(Subdivide::Auto.levels(3674), 2);
    assert_eq!(Subdivide::Auto.levels(200_000), 0);
}
