//! Style TOML and `--set` values: a style file's text, and each of its lines as a setting.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|bytes: &[u8]| {
    let text = String::from_utf8_lossy(bytes);
    let _ = lightwarp::style::parse(&text, Path::new("fuzzed.toml"), "fuzzed");
    // Each line as `--set` gets it, as written and under a section.
    let lines: Vec<String> = text.lines().map(|l| l.trim().to_string()).collect();
    let _ = lightwarp::Settings::default().apply_sets(&lines);
    let sets: Vec<String> = lines.iter().map(|l| format!("image.{l}")).collect();
    let _ = lightwarp::Settings::default().apply_sets(&sets);
});
