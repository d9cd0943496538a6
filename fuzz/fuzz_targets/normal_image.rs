//! Normal images (PNG, WebP, EXR through the image crate, format by content) with our
//! decoding, masking and green-axis guess; each case is written to /dev/shm.
#![no_main]

use lightwarp::scene::normal_image::{NormalImage, NormalImageSpec};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let path = std::path::PathBuf::from(format!("/dev/shm/lightwarp-fuzz-{}.img", std::process::id()));
    std::fs::write(&path, bytes).expect("/dev/shm is writable");
    let spec = NormalImageSpec {
        normals: path,
        mask: None,
        albedo: None,
        depth: None,
        encoding: Default::default(),
        green: Default::default(),
    };
    let _ = NormalImage::load(&spec);
});
