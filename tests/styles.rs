//! Style presets: every built-in renders every committed mesh and looks different from the
//! others; precedence preset < --set < flags; errors name file, line, key and range.

mod common;

use common::{data_arg, error_line, lightwarp};

use lightwarp::style;
use std::process::Command;

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn every_preset_renders_every_mesh_and_they_differ() {
    let dir = tempfile::tempdir().unwrap();
    for mesh in ["bunny.obj", "fandisk.obj"] {
        let mut pictures = Vec::new();
        for (name, _) in style::BUILTIN {
            let png = dir.path().join(format!("{name}.png"));
            let out = lightwarp(&[
                "render",
                &data_arg(mesh),
                "--style",
                name,
                "-o",
                png.to_str().unwrap(),
                "--size",
                "96x72",
                "--supersample",
                "1",
            ]);
            assert!(out.status.success(), "{name} on {mesh}: {}", String::from_utf8_lossy(&out.stderr));
            pictures.push((name, image::open(&png).unwrap().to_rgba8()));
        }
        for (i, (a, pa)) in pictures.iter().enumerate() {
            for (b, pb) in &pictures[i + 1..] {
                let diff: u64 = pa
                    .as_raw()
                    .iter()
                    .zip(pb.as_raw())
                    .map(|(x, y)| (*x as i64 - *y as i64).unsigned_abs())
                    .sum();
                let mean = diff as f64 / pa.as_raw().len() as f64;
                assert!(mean > 2.0, "{a} and {b} look alike on {mesh} (mean difference {mean:.2})");
            }
        }
    }
}

#[test]
fn presets_round_trip_through_toml() {
    for (name, _) in style::BUILTIN {
        let p = style::load(name).unwrap();
        assert!(!p.description.is_empty(), "{name} has a description");
        let back = style::parse(&p.to_toml(), std::path::Path::new("shown.toml"), name).unwrap();
        assert_eq!(back, p, "{name}");
    }
    let listed = lightwarp(&["styles"]);
    let text = String::from_utf8_lossy(&listed.stdout);
    assert!(style::BUILTIN.iter().all(|(n, _)| text.contains(n)), "{text}");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn flags_override_set_which_overrides_the_preset() {
    let dir = tempfile::tempdir().unwrap();
    let render = |name: &str, args: &[&str]| {
        let png = dir.path().join(name);
        let mut all = vec!["render", "-o", png.to_str().unwrap(), "--size", "80x60"];
        all.extend(args);
        let out = lightwarp(&all);
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        std::fs::read(png).unwrap()
    };
    let plain = render("plain.png", &["--material", "glossy", "--alpha", "0"]);
    assert!(render("flag.png", &["--style", "glossy", "--alpha", "0"]) == plain, "a flag beats the preset");
    assert!(
        render("set.png", &["--style", "glossy", "--set", "warping.alpha=0"]) == plain,
        "--set beats the preset"
    );
    assert!(render("preset.png", &["--style", "glossy"]) != plain, "the preset's own alpha applies");
    // A user preset from the config folder.
    let config = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(config.path().join("lightwarp/styles")).unwrap();
    std::fs::write(
        config.path().join("lightwarp/styles/mine.toml"),
        "description = \"mine\"\n[shading]\nmaterial = \"glossy\"\n[warping]\nalpha = 0\n",
    )
    .unwrap();
    let png = dir.path().join("mine.png");
    let out = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
        .args(["render", "--style", "mine", "-o", png.to_str().unwrap(), "--size", "80x60"])
        .env("XDG_CONFIG_HOME", config.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(png).unwrap() == plain, "the user preset renders like its options");
}

#[test]
fn preset_errors_name_the_file_line_key_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let cases = [
        (
            write("typo.toml", "description = \"x\"\n[warping]\nalpah = 1\n"),
            vec!["typo.toml", "line 3", "warping.alpah", "valid in [warping]: alpha"],
        ),
        (
            write("type.toml", "[shading]\nmaterial = 3\n"),
            vec!["type.toml", "line 2", "shading.material = 3 must be a string"],
        ),
        (
            write("alpha.toml", "[warping]\nalpha = 500\n"),
            vec!["alpha.toml", "warping.alpha = 500 is out of range (0 to 100)"],
        ),
        (
            write("gamma.toml", "\n[stylize]\ngamma = -3\n"),
            vec!["gamma.toml", "line 3", "out of range (-1 to 1)"],
        ),
        (write("syntax.toml", "[warping\n"), vec!["syntax.toml", "line 1, column"]),
        (write("table.toml", "[warp]\nalpha = 1\n"), vec!["table.toml", "unknown table [warp]"]),
        ("nosuchstyle".to_string(), vec!["unknown style 'nosuchstyle'", "cartoon"]),
    ];
    for (style_arg, wants) in cases {
        let out =
            lightwarp(&["render", "--style", &style_arg, "-o", dir.path().join("o.png").to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{style_arg}");
        let line = error_line(&out);
        assert!(wants.iter().all(|w| line.contains(w)), "{style_arg}: '{line}' lacks one of {wants:?}");
        assert!(!dir.path().join("o.png").exists());
    }
    let out = lightwarp(&["render", "--set", "stylize.gamma=4"]);
    assert!(error_line(&out).contains("stylize.gamma = 4 is out of range"));
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_style_for_another_verb_applies_what_applies_and_says_what_it_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("c.png");
    let out = lightwarp(&["curvature", "--style", "cartoon", "-o", png.to_str().unwrap(), "--size", "64x48"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    let said: Vec<&str> = err.lines().filter(|l| l.contains("do not apply")).collect();
    assert_eq!(said.len(), 1, "said once: {err}");
    assert!(said[0].contains("warping.alpha") && said[0].contains("`curvature`"), "{}", said[0]);
}

#[test]
fn the_key_table_in_styles_readme_is_the_declared_one() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("styles/README.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let (start, end) = (
        "<!-- keys: generated from src/settings, `LIGHTWARP_BLESS=1 cargo test --test styles` -->\n",
        "<!-- /keys -->",
    );
    let (Some(i), Some(j)) = (text.find(start), text.find(end)) else {
        panic!("styles/README.md lacks the key table markers")
    };
    let table = lightwarp::settings::key_table();
    if std::env::var_os("LIGHTWARP_BLESS").is_some() {
        std::fs::write(&path, format!("{}{start}{table}{}", &text[..i], &text[j..])).unwrap();
        return;
    }
    let written = &text[i + start.len()..j];
    let first = written.lines().zip(table.lines()).find(|(a, b)| a != b);
    assert!(
        written == table,
        "styles/README.md's key table differs from the declarations (LIGHTWARP_BLESS=1 rewrites it); first: {first:?}"
    );
}

#[test]
fn every_declared_default_round_trips_through_toml_and_its_flag() {
    let defaults = lightwarp::Settings::default();
    for o in lightwarp::settings::OPTIONS {
        let Some(v) = (o.get)(&defaults) else { continue };
        let mut s = lightwarp::Settings::default();
        s.set(&o.name(), &v).unwrap_or_else(|e| panic!("{}: {e}", o.name()));
        assert_eq!(s, defaults, "{} = {v} changed the settings", o.name());
        let text = match &v {
            toml::Value::String(t) => t.clone(),
            other => other.to_string(),
        };
        s.set_flag(o, &text).unwrap_or_else(|e| panic!("--{} {text}: {e}", o.flag));
        assert_eq!(s, defaults, "--{} {text} changed the settings", o.flag);
        assert!(
            lightwarp::settings::by_flag(o.flag).is_some_and(|d| d.name() == o.name()),
            "{}: one flag",
            o.flag
        );
    }
}
