//! Tiled frames ([`lightwarp::tiles`]): every stage of a tile's window gives the whole
//! frame's pixels, and a frame cut into small tiles is the frame in one piece.

mod common;

use lightwarp::scene::{CameraSpec, NormalMode};
use lightwarp::tiles::Rect;

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_window_of_the_gbuffer_is_the_frames_pixels() {
    let (mesh, _) = lightwarp::pipeline::default_model().unwrap().placed();
    for e in common::engines() {
        let gpu_mesh = e.upload_mesh(&mesh, NormalMode::Auto { crease_angle: 60.0 }, None).unwrap();
        // One raster block, and two side by side (RASTER_BLOCK = 2048).
        for (w, h) in [(300, 200), (2300, 300)] {
            let camera = CameraSpec::default().frame(&mesh.positions, w, h).unwrap();
            let whole = e.gbuffer(&gpu_mesh, &camera).unwrap().download(&e.gpu).unwrap();
            assert!(
                whole.texels.iter().filter(|t| t[3] > 0.0).count() > (w * h / 40) as usize,
                "the bunny is in the frame"
            );
            for window in [
                Rect { x: 64, y: 32, w: 100, h: 90 },
                Rect { x: 0, y: 130, w, h: 70 },
                Rect { x: w / 2 - 50, y: 10, w: 120, h: 150 },
            ] {
                let part = e.gbuffer_window(&gpu_mesh, &camera, window).unwrap().download(&e.gpu).unwrap();
                let expected = Rect::whole(w, h).crop(&whole.texels, &window);
                let differ = part.texels.iter().zip(&expected).filter(|(a, b)| a != b).count();
                assert_eq!(
                    differ,
                    0,
                    "{}: {differ} texels of {window:?} differ from the frame's",
                    common::name(e)
                );
                let albedo = Rect::whole(w, h).crop(&whole.albedo, &window);
                assert!(part.albedo == albedo, "{}: the albedo of {window:?}", common::name(e));
            }
        }
    }
}
