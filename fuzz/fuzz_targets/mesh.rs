//! Every mesh parser (OBJ through tobj, PLY, OFF, glTF and GLB through our filter and the
//! gltf crate), picked by content as the loader picks it; errors are fine, panics are not.
#![no_main]

use lightwarp::scene::formats::{self, Format};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|bytes: &[u8]| {
    let format = Format::sniff(bytes).unwrap_or(Format::Obj);
    let _ = formats::parse(bytes, format, Path::new("/nonexistent/fuzzed"));
});
