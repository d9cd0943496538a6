//! The library API without the command line: inputs from memory give the frames their
//! files give, frames hold what was asked, and bad arrays are clear errors.

mod common;

use common::hard;

use glam::Vec3;
use lightwarp::scene::normal_image::NormalImage;
use lightwarp::scene::Mesh;
use lightwarp::settings::Size;
use lightwarp::{pipeline, Extras, Input, Settings};
use std::sync::Arc;

fn small() -> Settings {
    let mut s = Settings::default();
    s.image.size = Size(96, 72);
    s
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_mesh_from_arrays_renders_as_its_file() {
    let file = Mesh::load(&hard("cube_welded.obj")).unwrap();
    let arrays = Mesh::from_arrays(file.positions.clone(), file.faces.clone(), None, None).unwrap();
    let s = small();
    for e in common::engines() {
        let frame = |input: Input| {
            let view = s.view(&input, None, None).unwrap();
            let f =
                pipeline::render_frame(e, &s.render_job(view.clone()).unwrap(), Extras::default()).unwrap();
            f.finished(&view)
        };
        let from_file = frame(Input::Mesh(hard("cube_welded.obj")));
        let from_memory = frame(Input::MeshData(Arc::new(arrays.clone())));
        assert!(from_file.pixels().filter(|p| p[3] > 0).count() > 96 * 72 / 5, "the cube is there");
        assert!(
            from_file == from_memory,
            "{}: the same mesh from memory renders the same bits",
            common::name(e)
        );
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn frames_hold_what_was_asked() {
    let s = small();
    let view = s.view(&Input::BuiltIn, None, None).unwrap();
    for e in common::engines() {
        let all = Extras { lines: true, radiance: true, descriptor: true };
        let r = pipeline::render_frame(e, &s.render_job(view.clone()).unwrap(), all).unwrap();
        assert_eq!(r.picture.dimensions(), (96, 72));
        assert_eq!(r.radiance.as_ref().map(Vec::len), Some(96 * 72), "radiance at the output size");
        assert!(!r.lines.is_empty() && r.unwarped.is_none());
        let c = pipeline::curvature_frame(e, &s.curvature_job(view.clone()), all).unwrap();
        let (gb, _) = c.descriptor.as_ref().expect("the descriptor was asked for");
        assert_eq!((gb.width, gb.height), (96, 72), "the descriptor at the output size");
        let plain = pipeline::curvature_frame(e, &s.curvature_job(view.clone()), Extras::default()).unwrap();
        assert!(
            plain.descriptor.is_none() && plain.lines.is_empty(),
            "nothing beyond the picture unless asked"
        );
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_normal_image_from_memory_is_a_convex_sphere() {
    let (w, h) = (128u32, 128u32);
    let normals: Vec<Option<Vec3>> = (0..w * h)
        .map(|i| {
            let (x, y) = (
                ((i % w) as f32 + 0.5) / w as f32 * 2.0 - 1.0,
                1.0 - ((i / w) as f32 + 0.5) / h as f32 * 2.0,
            );
            let z2 = 0.81 - x * x - y * y;
            (z2 > 0.0).then(|| Vec3::new(x, y, z2.sqrt()))
        })
        .collect();
    let image = NormalImage::from_normals(w, h, normals).unwrap();
    let s = small();
    let view = s.view(&Input::NormalImageData(Arc::new(image)), None, None).unwrap();
    for e in common::engines() {
        let extras = Extras { descriptor: true, ..Default::default() };
        let f = pipeline::curvature_frame(e, &s.curvature_job(view.clone()), extras).unwrap();
        assert_eq!(f.picture.dimensions(), (w, h), "the image sets the size");
        let (gb, desc) = f.descriptor.unwrap();
        // Inside (away from the outline) a sphere seen from outside is convex: H < 0.
        let centre = (h / 2 * w + w / 2) as usize;
        assert!(gb.texels[centre][3] > 0.0 && desc.mean(centre) < 0.0, "H = {}", desc.mean(centre));
    }
}

#[test]
fn bad_arrays_are_clear_errors() {
    let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    let msg = |r: lightwarp::Result<Mesh>| r.unwrap_err().to_string();
    let e = msg(Mesh::from_arrays(p.clone(), vec![[0, 1, 5]], None, None));
    assert!(e.contains("<mesh from arrays>") && e.contains("vertex 6 of 3"), "{e}");
    let e = msg(Mesh::from_arrays(p.clone(), vec![[0, 1, 2]], Some(vec![Vec3::Z]), None));
    assert!(e.contains("1 normals for 3 positions"), "{e}");
    let e = NormalImage::from_normals(2, 2, vec![None; 3]).unwrap_err().to_string();
    assert!(e.contains("3 normals for a 2x2 image"), "{e}");
    let e = NormalImage::from_normals(1, 1, vec![Some(-Vec3::Z)]).unwrap_err().to_string();
    assert!(e.contains("face the camera"), "{e}");
}
