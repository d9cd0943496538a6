//! Every verb and preset renders what it rendered before a refactor: small frames of each
//! compared with pictures recorded from the commit before (tests/data/golden/, one per
//! backend). Within one 8-bit level, since llvmpipe's code depends on the host CPU; the
//! test says how many frames were bit-exact. `LIGHTWARP_BLESS=1 cargo test --test golden`
//! records them anew (only for a change that is meant to alter pictures: say why in the
//! commit).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// (name, arguments): every preset through `render`, every other picture verb, both inputs.
fn cases() -> Vec<(String, Vec<String>)> {
    let data = |p: &str| format!("{}/tests/data/{p}", env!("CARGO_MANIFEST_DIR"));
    let camera = ["--size", "96x72", "--azimuth", "0", "--elevation", "0"].map(String::from);
    let mut out: Vec<(String, Vec<String>)> = lightwarp::style::BUILTIN
        .iter()
        .map(|(style, _)| {
            (format!("render-{style}"), ["render", "--style", style].map(String::from).to_vec())
        })
        .collect();
    let fandisk = data("fandisk.obj");
    out.push(("curvature".into(), vec!["curvature".into()]));
    out.push(("curvature-fandisk".into(), vec!["curvature".into(), fandisk.clone()]));
    out.push(("lines-fandisk".into(), vec!["lines".into(), fandisk]));
    for (_, args) in &mut out {
        args.extend(camera.iter().cloned());
    }
    let box_args = [
        "render",
        &data("hard/box.gltf"),
        "--compare",
        "--size",
        "96x72",
        "--azimuth",
        "35",
        "--elevation",
        "25",
    ];
    out.push(("render-box".into(), box_args.map(String::from).to_vec()));
    let normals = data("normalmaps/tile_0000.webp");
    out.push((
        "render-normal-image".into(),
        ["render", "--normals", &normals, "--supersample", "1", "--material", "glossy"]
            .map(String::from)
            .to_vec(),
    ));
    out
}

/// Whether a case's preset casts occlusion rays (its picture is a Monte Carlo estimate).
fn casts_rays(name: &str) -> bool {
    let Some(preset) = name.strip_prefix("render-").and_then(|style| lightwarp::style::load(style).ok())
    else {
        return false;
    };
    let mut s = lightwarp::Settings::default();
    preset.apply(&mut s, lightwarp::Verb::Render).is_ok()
        && s.occlusion.mode != lightwarp::occlusion::Occlusion::Off
}

fn golden(name: &str, backend: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/golden/{name}-{backend}.png"))
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn every_verb_and_preset_renders_as_recorded() {
    let bless = std::env::var_os("LIGHTWARP_BLESS").is_some();
    let dir = tempfile::tempdir().unwrap();
    let mut exact = 0;
    let mut compared = 0;
    for backend in common::backends("every_verb_and_preset_renders_as_recorded") {
        for (name, args) in cases() {
            let png = dir.path().join(format!("{name}-{backend}.png"));
            let out = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
                .args(&args)
                .args(["--backend", backend, "-o", png.to_str().unwrap()])
                .output()
                .unwrap();
            assert!(out.status.success(), "{name} on {backend}: {}", String::from_utf8_lossy(&out.stderr));
            let want = golden(&name, backend);
            if bless {
                std::fs::create_dir_all(want.parent().unwrap()).unwrap();
                std::fs::copy(&png, &want).unwrap();
                continue;
            }
            let got = image::open(&png).unwrap().to_rgba8();
            let want = image::open(&want).unwrap_or_else(|e| panic!("{}: {e}", want.display())).to_rgba8();
            assert_eq!(got.dimensions(), want.dimensions(), "{name} on {backend}: size");
            let diffs: Vec<u8> =
                got.as_raw().iter().zip(want.as_raw()).map(|(a, b)| a.abs_diff(*b)).collect();
            let diff = diffs.iter().copied().max().unwrap_or(0);
            if casts_rays(&name) {
                // Rays: a normal one bit off on another host can turn a grazing ray, one of
                // the 8 of a sample (1/32 of the pixel: 8 levels at most per ray).
                let far = diffs.iter().filter(|d| **d > 1).count();
                assert!(
                    far * 100 <= diffs.len() && diff <= 24,
                    "{name} on {backend}: {far} values apart, {diff} levels"
                );
            } else {
                assert!(diff <= 1, "{name} on {backend}: {diff} levels from the recorded picture");
            }
            exact += usize::from(diff == 0);
            compared += 1;
        }
    }
    eprintln!("golden: {exact} of {compared} frames bit-exact, the rest within one level");
}
