//! Mutation fuzzing of every parser we wrote or feed, on stable Rust and in every test run:
//! each target's seeds (the repository's fixtures) are mutated by a seeded generator (bit
//! flips, truncation, repeated and cut chunks, hostile numbers spliced into text) and fed to
//! the parser, which must return Ok or an error, never panic. `LIGHTWARP_FUZZ_CASES`
//! (default 150) sets the cases per target; a failing case is written to
//! `target/fuzz-failures/` with its seed, to be kept as a regression test.

mod common;

use lightwarp::scene::formats::{self, Format};
use std::path::{Path, PathBuf};

/// xorshift64*: small, seeded, enough to mutate bytes.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Numbers that broke parsers before: wrapping, huge counts, non-finite, negative.
const HOSTILE: [&str; 8] =
    ["18446744073709551615", "4294967295", "-1", "nan", "inf", "1e39", "0", "2147483647"];

/// One mutation of `seed`.
fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len());
        match rng.below(6) {
            0 if !b.is_empty() => b[at] ^= 1 << rng.below(8),
            1 => b.truncate(at),
            2 if !b.is_empty() => {
                let len = rng.below(64).min(b.len() - at);
                let chunk = b[at..at + len].to_vec();
                b.splice(at..at, chunk);
            }
            3 if !b.is_empty() => {
                let len = rng.below(64).min(b.len() - at);
                b.drain(at..at + len);
            }
            4 => {
                let word = HOSTILE[rng.below(HOSTILE.len())].as_bytes();
                b.splice(at..at, word.iter().copied());
            }
            _ => {
                // Replace the number at `at` (text formats) with a hostile one.
                let end =
                    (at..b.len()).find(|&i| !(b[i].is_ascii_digit() || b[i] == b'.')).unwrap_or(b.len());
                let word = HOSTILE[rng.below(HOSTILE.len())].as_bytes();
                b.splice(at..end, word.iter().copied());
            }
        }
    }
    b
}

fn cases() -> usize {
    std::env::var("LIGHTWARP_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(150)
}

/// Feeds `cases()` mutations of every seed to `parse`; a panic fails the test after the
/// case is saved.
fn fuzz(target: &str, seeds: &[PathBuf], parse: impl Fn(&[u8], &Path) + std::panic::RefUnwindSafe) {
    let dir = tempfile::tempdir().unwrap();
    for (s, seed_path) in seeds.iter().enumerate() {
        let seed = std::fs::read(seed_path).unwrap();
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ ((s as u64 + 1) * 0x1000_0001));
        for case in 0..cases() {
            let bytes = mutate(&seed, &mut rng);
            let file = dir.path().join(seed_path.file_name().unwrap());
            std::fs::write(&file, &bytes).unwrap();
            // The case in flight is kept until it passes: an abort (which no catch_unwind
            // sees) leaves it behind as target/fuzz-failures/in-flight-TARGET.
            let keep = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fuzz-failures");
            std::fs::create_dir_all(&keep).unwrap();
            let in_flight = keep.join(format!("in-flight-{target}"));
            std::fs::write(&in_flight, &bytes).unwrap();
            if std::panic::catch_unwind(|| parse(&bytes, &file)).is_ok() {
                let _ = std::fs::remove_file(&in_flight);
            } else {
                let name = format!("{target}-{case}-{}", seed_path.file_name().unwrap().to_string_lossy());
                std::fs::write(keep.join(&name), &bytes).unwrap();
                panic!(
                    "{target}: case {case} of {} panicked; kept as target/fuzz-failures/{name}",
                    seed_path.display()
                );
            }
        }
    }
}

#[test]
fn mesh_parsers_never_panic() {
    for (name, format) in [
        ("bunny.obj", Format::Obj),
        ("hard/box.gltf", Format::Gltf),
        ("hard/cone_flat.obj", Format::Obj),
        ("hard/bracket_flat.ply", Format::Ply),
        ("hard/bracket_soup.off", Format::Off),
        ("formats/bunny_ascii.ply", Format::Ply),
        ("formats/bunny_normals_colors.ply", Format::Ply),
        ("formats/two_bunnies.glb", Format::Gltf),
    ] {
        fuzz(&format!("{format:?}"), &[common::data(name)], |bytes, path| {
            let _ = formats::parse(bytes, format, path);
        });
    }
}

#[test]
fn environment_maps_never_panic() {
    fuzz(
        "environment",
        &[common::data("courtyard_small.hdr"), common::data("studio_dwab.exr")],
        |_, path| {
            let _ = lightwarp::shading::Environment::load(path);
        },
    );
}

#[test]
fn normal_images_never_panic() {
    let seeds =
        [common::data("normalmaps/tile_0000.webp"), common::data("normalmaps/check_normal_sphere.exr")];
    fuzz("normal image", &seeds, |_, path| {
        let spec = lightwarp::scene::normal_image::NormalImageSpec {
            normals: path.to_path_buf(),
            mask: None,
            albedo: None,
            depth: None,
            encoding: Default::default(),
            green: Default::default(),
        };
        let _ = lightwarp::scene::normal_image::NormalImage::load(&spec);
    });
}

#[test]
fn styles_and_set_values_never_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("styles");
    let seeds: Vec<PathBuf> =
        lightwarp::style::BUILTIN.iter().map(|(n, _)| root.join(format!("{n}.toml"))).collect();
    fuzz("style", &seeds, |bytes, path| {
        let text = String::from_utf8_lossy(bytes);
        let _ = lightwarp::style::parse(&text, path, "fuzzed");
        // Each line as a --set value too.
        let sets: Vec<String> = text.lines().map(|l| format!("image.{}", l.trim())).collect();
        let _ = lightwarp::Settings::default().apply_sets(&sets);
    });
}
