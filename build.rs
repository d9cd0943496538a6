//! Tells the tests whether this machine can have a GPU adapter, so that a test that needs
//! one is *ignored* (counted as skipped, by name) where none can exist, instead of passing
//! without running. The probe looks for the files an adapter needs (a Vulkan driver
//! manifest, or Mesa's EGL and a DRI driver for GL); creating a device here would mean
//! building wgpu twice. Where a driver is found but no adapter answers, the GPU tests fail
//! (tests/common::engines), and with LIGHTWARP_REQUIRE_GPU set (CI) they always run.
//!
//! Likewise `lightwarp_no_userns`: tests/faults.rs mounts a full disk and a read-only folder
//! in a private user namespace, which some kernels and containers forbid.

use std::path::Path;

fn main() {
    userns();
    xvfb();
    println!("cargo::rustc-check-cfg=cfg(lightwarp_no_gpu)");
    for var in ["LIGHTWARP_REQUIRE_GPU", "VK_ICD_FILENAMES", "VK_DRIVER_FILES", "WGPU_BACKEND"] {
        println!("cargo::rerun-if-env-changed={var}");
    }
    for dir in VULKAN_DIRS.iter().chain(&EGL_DIRS) {
        if let Some(watched) = watched(dir) {
            println!("cargo::rerun-if-changed={}", watched.display());
        }
    }
    let required = std::env::var_os("LIGHTWARP_REQUIRE_GPU").is_some_and(|v| v != "0");
    if required || !cfg!(target_os = "linux") || vulkan() || gl() {
        return; // Metal and DX12 come with their systems
    }
    println!("cargo::rustc-cfg=lightwarp_no_gpu");
    println!(
        "cargo::warning=no Vulkan driver or Mesa EGL found: GPU tests are ignored (apt-get install mesa-vulkan-drivers, or libegl-mesa0 libgl1-mesa-dri)"
    );
}

const VULKAN_DIRS: [&str; 3] =
    ["/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d"];
const EGL_DIRS: [&str; 2] = ["/usr/share/glvnd/egl_vendor.d", "/etc/glvnd/egl_vendor.d"];

/// What to watch for a driver folder: the folder, or where it would appear. A missing path
/// must not be named (cargo then reruns the script and rebuilds the crate on every build),
/// nor a broad folder such as /etc or /usr/share; a driver installed where nothing was
/// watched is seen after `cargo clean -p lightwarp`.
fn watched(dir: &str) -> Option<&Path> {
    Path::new(dir).ancestors().find(|p| p.is_dir()).filter(|p| p.components().count() > 3)
}

/// Whether `dir` holds a `.json` manifest.
fn has_manifest(dir: &str) -> bool {
    std::fs::read_dir(dir)
        .map(|d| d.flatten().any(|e| e.path().extension().is_some_and(|x| x == "json")))
        .unwrap_or(false)
}

fn vulkan() -> bool {
    // The loader's own override wins: a list of manifests, none of which may exist.
    for var in ["VK_DRIVER_FILES", "VK_ICD_FILENAMES"] {
        if let Some(list) = std::env::var_os(var) {
            return std::env::split_paths(&list).any(|p| p.is_file());
        }
    }
    VULKAN_DIRS.iter().any(|d| has_manifest(d))
}

fn gl() -> bool {
    let dri =
        ["/usr/lib/x86_64-linux-gnu/dri", "/usr/lib/aarch64-linux-gnu/dri", "/usr/lib64/dri", "/usr/lib/dri"];
    EGL_DIRS.iter().any(|d| has_manifest(d)) && dri.iter().any(|d| Path::new(d).is_dir())
}

/// Sets `lightwarp_no_xvfb` where no `xvfb-run` is installed (the viewer's window tests
/// need a display server), unless LIGHTWARP_REQUIRE_GPU asks every test to run.
fn xvfb() {
    println!("cargo::rustc-check-cfg=cfg(lightwarp_no_xvfb)");
    let required = std::env::var_os("LIGHTWARP_REQUIRE_GPU").is_some_and(|v| v != "0");
    if !required && !Path::new("/usr/bin/xvfb-run").is_file() {
        println!("cargo::rustc-cfg=lightwarp_no_xvfb");
        println!("cargo::warning=no xvfb-run: the viewer's window tests are ignored (apt-get install xvfb)");
    }
}

/// Sets `lightwarp_no_userns` unless `unshare` can make a user and mount namespace here.
fn userns() {
    println!("cargo::rustc-check-cfg=cfg(lightwarp_no_userns)");
    let ok = std::process::Command::new("unshare")
        .args(["--user", "--map-root-user", "--mount", "true"])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        println!("cargo::rustc-cfg=lightwarp_no_userns");
        println!("cargo::warning=no unprivileged user namespaces (unshare -rm): full-disk and read-only tests are ignored");
    }
}
