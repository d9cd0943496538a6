//! Environment maps (Radiance HDR and OpenEXR, by their magic numbers): the loader reads a
//! file, so each case is written to one in memory-backed /dev/shm.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let ext = if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) { "exr" } else { "hdr" };
    let path = case_file(bytes, ext);
    let _ = lightwarp::shading::Environment::load(&path);
});

/// `bytes` as this process's case file with extension `ext`.
fn case_file(bytes: &[u8], ext: &str) -> std::path::PathBuf {
    let path = std::path::PathBuf::from(format!("/dev/shm/lightwarp-fuzz-{}.{ext}", std::process::id()));
    std::fs::write(&path, bytes).expect("/dev/shm is writable");
    path
}
