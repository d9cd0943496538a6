//! The `lightwarp` binary end to end on committed data, and every bad-input path: exit
//! code 2, one line naming the file and the problem, no output left behind.

mod common;

use common::{data_arg, error_line, lightwarp, read_exr};

use image::GenericImageView;
use std::path::{Path, PathBuf};
use std::process::Command;

fn files_in(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect()
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn curvature_renders_the_built_in_model() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("curv.png");
    let out = lightwarp(&["curvature", "-o", png.to_str().unwrap(), "--size", "240x180"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (240, 180));
    assert_eq!(img.get_pixel(0, 0).0[3], 0, "background is transparent");
    let (mut warm, mut cold, mut ink) = (0, 0, 0);
    for p in img.pixels().filter(|p| p.0[3] == 255) {
        let [r, g, b, _] = p.0.map(i32::from);
        warm += (r > b + 60) as u32;
        cold += (b > r + 60) as u32;
        ink += (r + g + b < 60) as u32;
    }
    assert!(warm > 200 && cold > 2000 && ink > 100, "warm {warm} cold {cold} ink {ink}");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn curvature_writes_raw_channels() {
    let dir = tempfile::tempdir().unwrap();
    let (png, exr) = (dir.path().join("b.png"), dir.path().join("b.exr"));
    for backend in common::backends("curvature_writes_raw_channels") {
        let out = lightwarp(&[
            "curvature",
            &data_arg("bunny.obj"),
            "-o",
            png.to_str().unwrap(),
            "--raw",
            exr.to_str().unwrap(),
            "--size",
            "160x120",
            "--backend",
            backend,
            "--azimuth",
            "-30",
        ]);
        assert!(out.status.success(), "{backend}: {}", String::from_utf8_lossy(&out.stderr));
        let (channels, size) = read_exr(&exr);
        assert_eq!(size, (160, 120));
        for want in ["depth", "nx", "ny", "nz", "coverage", "ws", "wc", "ku", "kv", "ux", "uy", "H"] {
            assert!(channels.contains_key(want), "{backend}: channel {want} missing");
        }
        let (cov, ku, kv) = (&channels["coverage"], &channels["ku"], &channels["kv"]);
        let covered = cov.iter().filter(|&&c| c == 1.0).count();
        assert!(covered > 3000, "{backend}: {covered} covered pixels");
        assert!(ku.iter().zip(kv).all(|(u, v)| u >= v), "{backend}: ku >= kv everywhere");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn gpu_and_cpu_analysis_agree_and_supersampling_keeps_the_size() {
    let dir = tempfile::tempdir().unwrap();
    let mut channels = Vec::new();
    for device in ["gpu", "cpu"] {
        let (png, exr) = (dir.path().join(format!("{device}.png")), dir.path().join(format!("{device}.exr")));
        let out = lightwarp(&[
            "curvature",
            &data_arg("fandisk.obj"),
            "-o",
            png.to_str().unwrap(),
            "--raw",
            exr.to_str().unwrap(),
            "--size",
            "150x100",
            "--supersample",
            "3",
            "--analysis",
            device,
            "--elevation",
            "30",
        ]);
        assert!(out.status.success(), "{device}: {}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(image::open(&png).unwrap().to_rgba8().dimensions(), (150, 100));
        channels.push(read_exr(&exr).0.remove("H").unwrap());
    }
    let scale = channels[1].iter().fold(0.0f32, |m, v| m.max(v.abs()));
    let worst = channels[0].iter().zip(&channels[1]).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    assert!(scale > 0.0 && worst < 1e-3 * scale, "GPU and CPU mean curvature differ by {worst} of {scale}");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_failed_second_output_leaves_neither() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let exr = dir.path().join("no/such/dir/x.exr");
    let out = lightwarp(&[
        "curvature",
        "-o",
        png.to_str().unwrap(),
        "--raw",
        exr.to_str().unwrap(),
        "--size",
        "64x48",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(error_line(&out).contains("x.exr"));
    assert!(files_in(dir.path()).is_empty(), "left {:?}", files_in(dir.path()));
}

#[test]
fn no_adapter_says_how_to_install_one() {
    let out = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
        .arg("info")
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-anywhere")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let line = error_line(&out);
    assert!(line.contains("no GPU adapter") && line.contains("mesa-vulkan-drivers"), "{line}");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn info_names_the_adapter() {
    let out = lightwarp(&["info"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("adapter:") && text.contains("backend:"), "{text}");
}

/// Runs a failing command and checks its one-line message and that nothing was written.
fn rejects(args: &[&str], file: &str, problem: &str) {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("out.png");
    let exr = dir.path().join("out.exr");
    let mut all = vec!["curvature"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["-o", png.to_str().unwrap(), "--raw", exr.to_str().unwrap(), "--size", "64x48"]);
    let out = lightwarp(&all);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    let line = error_line(&out);
    assert!(
        line.contains(file) && line.contains(problem),
        "{args:?}: message '{line}' should name '{file}' and say '{problem}'"
    );
    assert!(files_in(dir.path()).is_empty(), "{args:?}: left {:?}", files_in(dir.path()));
}

fn bad_obj(dir: &Path, name: &str, text: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn bad_meshes_are_refused_cleanly() {
    let src = tempfile::tempdir().unwrap();
    let d = src.path();
    let cases: Vec<(String, &str)> = vec![
        (bad_obj(d, "malformed.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n"), "malformed OBJ at line 4"),
        (bad_obj(d, "noface.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "no faces"),
        (bad_obj(d, "nan.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"), "NaN or infinite"),
        (bad_obj(d, "inf.obj", b"v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n"), "NaN or infinite"),
        (bad_obj(d, "flat.obj", b"v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\nf 1 1 2\n"), "degenerate"),
        (bad_obj(d, "index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n"), "index 7 is out of range"),
        (bad_obj(d, "binary.obj", &[0xff, 0xfe, 0x00, 0x12, 0x80, 0x81]), "not a text OBJ"),
        (bad_obj(d, "mesh.stl", b"solid x\nendsolid x\n"), "unsupported mesh format"),
        (d.join("missing.obj").to_str().unwrap().to_string(), "No such file"),
        (d.to_str().unwrap().to_string(), "is a directory"),
    ];
    for (file, problem) in &cases {
        let name = Path::new(file).file_name().unwrap().to_str().unwrap();
        rejects(&[file], name, problem);
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn bad_sizes_and_options_are_refused_cleanly() {
    let bunny = data_arg("bunny.obj");
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let cases = [
        (vec!["--size", "0x600"], "at least 1 pixel"),
        (vec!["--size", "20000x100"], "largest image side"),
        (vec!["--size", "big"], "expected WIDTHxHEIGHT"),
        (vec!["--scale=-1"], "--scale"),
        (vec!["--background", "mauve"], "--background"),
        (vec!["--focus", "0.5"], "--focus"),
        (vec!["--backend", "glide"], "unknown backend"),
    ];
    common::refuses(&["curvature", bunny.as_str(), "-o", png.to_str().unwrap()], &cases, &png);
}

#[test]
fn an_input_is_never_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("model.png");
    std::fs::write(&target, b"v 0 0 0\n").unwrap();
    let out =
        lightwarp(&["curvature", "--importance", target.to_str().unwrap(), "-o", target.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(error_line(&out).contains("refusing to overwrite an input"));
    assert_eq!(std::fs::read(&target).unwrap(), b"v 0 0 0\n");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn render_warps_real_environments_and_compares() {
    let dir = tempfile::tempdir().unwrap();
    for (env, material) in
        [("studio_dwab.exr", "glossy"), ("courtyard_small.hdr", "mirror"), ("sky", "glass")]
    {
        let png = dir.path().join(format!("{material}.png"));
        let env_arg = if env == "sky" { env.to_string() } else { data_arg(env) };
        let out = lightwarp(&[
            "render",
            &data_arg("bunny.obj"),
            "-o",
            png.to_str().unwrap(),
            "--env",
            &env_arg,
            "--material",
            material,
            "--size",
            "120x90",
            "--compare",
            "--gamma",
            "0.3",
        ]);
        assert!(out.status.success(), "{env}: {}", String::from_utf8_lossy(&out.stderr));
        let img = image::open(&png).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (240, 90), "unwarped | warped side by side");
        let (left, right) = (img.view(0, 0, 120, 90).to_image(), img.view(120, 0, 120, 90).to_image());
        assert_ne!(left.as_raw(), right.as_raw(), "{env}: warping changed nothing");
        assert!(left.pixels().filter(|p| p.0[3] == 255).count() > 2000);
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn render_refuses_bad_environments_and_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.hdr");
    std::fs::write(&garbage, b"not an hdr").unwrap();
    let png = dir.path().join("r.png");
    let garbage_arg = garbage.to_str().unwrap().to_string();
    let cases = [
        (vec!["--env", garbage_arg.as_str()], "garbage.hdr"),
        (vec!["--env", "nowhere.exr"], "nowhere.exr"),
        (vec!["--env", "photo.jpg"], "unsupported environment format"),
        (vec!["--alpha=-1"], "--alpha"),
        (vec!["--gamma", "2"], "--gamma"),
        (vec!["--material", "velvet"], "--material"),
        (vec!["--lights", "0"], "--lights"),
        (vec!["--color", "pink"], "--color"),
    ];
    common::refuses(&["render", "-o", png.to_str().unwrap(), "--size", "32x24"], &cases, &png);
    assert_eq!(files_in(dir.path()).len(), 1, "nothing but the garbage input is left");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn clamped_environment_texels_give_one_warning() {
    let dir = tempfile::tempdir().unwrap();
    let env = dir.path().join("nan.exr");
    let mut r = vec![0.5f32; 32 * 16];
    r[10] = f32::NAN;
    r[11] = -1.0;
    let bytes = lightwarp::export::encode_exr(
        &env,
        32,
        16,
        vec![("R", r), ("G", vec![0.5; 512]), ("B", vec![0.5; 512]), ("A", vec![1.0; 512])],
    )
    .unwrap();
    std::fs::write(&env, bytes).unwrap();
    let png = dir.path().join("w.png");
    let out = lightwarp(&[
        "render",
        "--env",
        env.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--size",
        "48x36",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("lightwarp: warning:")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(
        warnings[0].contains("nan.exr") && warnings[0].contains("2 negative, NaN or infinite"),
        "{}",
        warnings[0]
    );
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn lines_and_cartoon_outputs_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let fandisk = data_arg("fandisk.obj");
    let run = |args: &[&str]| {
        let out = lightwarp(args);
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    };
    // Lines only, as SVG and PNG.
    run(&["lines", &fandisk, "-o", &p("l.svg"), "--size", "160x120", "--elevation", "25", "--azimuth", "40"]);
    let svg = std::fs::read_to_string(p("l.svg")).unwrap();
    let tree = resvg::usvg::Tree::from_str(&svg, &Default::default()).expect("valid SVG");
    assert!(tree.root().has_children() && svg.matches("<path").count() >= 5, "{svg}");
    assert!(!svg.contains("<image"), "lines only: no raster");
    run(&["lines", &fandisk, "-o", &p("l.png"), "--size", "160x120", "--background", "white"]);
    let img = image::open(p("l.png")).unwrap().to_rgba8();
    assert!(img.pixels().filter(|px| px.0[0] < 100).count() > 200, "ink on white");
    // A cartoon render with lines, an SVG beside it, and an SVG with the picture embedded.
    run(&[
        "render",
        "-o",
        &p("c.png"),
        "--size",
        "160x120",
        "--quantize",
        "--lines",
        "--svg",
        &p("c.svg"),
        "--gamma",
        "0.4",
    ]);
    assert!(std::fs::read_to_string(p("c.svg")).unwrap().contains("<path"));
    run(&["curvature", &fandisk, "-o", &p("k.svg"), "--size", "160x120"]);
    assert!(std::fs::read_to_string(p("k.svg")).unwrap().contains("data:image/png;base64,"));
    // Any picture can be quantized.
    run(&["quantize", &p("c.png"), "-o", &p("q.png"), "--levels", "5"]);
    assert_eq!(image::open(p("q.png")).unwrap().to_rgba8().dimensions(), (160, 120));
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn bad_line_and_quantize_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out_png = dir.path().join("o.png");
    let o = out_png.to_str().unwrap();
    let cases = [
        (vec!["render", "-o", o, "--lines", "--line-width", "0"], "--line-width"),
        (vec!["render", "-o", o, "--line-color", "blurple"], "--line-color"),
        (vec!["render", "-o", o, "--quantize", "--levels", "1"], "levels"),
        (vec!["render", "-o", o, "--svg", "x.pdf"], ".svg"),
        (vec!["lines", "-o", "drawing.pdf"], ".png or .svg"),
        (vec!["quantize", "missing.png", "-o", o], "missing.png"),
    ];
    common::refuses(&[], &cases, &out_png);
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn render_writes_linear_exr_matching_the_png() {
    let dir = tempfile::tempdir().unwrap();
    let (exr, png) = (dir.path().join("r.exr"), dir.path().join("r.png"));
    let common = ["--size", "96x72", "--material", "diffuse", "--tonemap", "clamp"];
    for out in [&exr, &png] {
        let mut args = vec!["render", "-o", out.to_str().unwrap()];
        args.extend(common);
        let o = lightwarp(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (ch, size) = read_exr(&exr);
    assert_eq!(size, (96, 72));
    let img = image::open(&png).unwrap().to_rgba8();
    let (mut close, mut covered) = (0, 0);
    for (i, p) in img.pixels().enumerate() {
        if ch["A"][i] == 1.0 {
            covered += 1;
            let srgb = lightwarp::color::to_srgb8(ch["R"][i].min(1.0)) as i32;
            close += ((srgb - p.0[0] as i32).abs() <= 3) as u32;
        } else if ch["A"][i] == 0.0 {
            assert_eq!(ch["R"][i], 0.0, "premultiplied: no colour outside the object");
        }
    }
    assert!(covered > 1000 && close as f32 >= 0.95 * covered as f32, "{close} of {covered} pixels agree");
    let o = lightwarp(&["render", "-o", exr.to_str().unwrap(), "--quantize", "--size", "32x24"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(error_line(&o).contains("linear radiance"));
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn the_same_command_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str| {
        let png = dir.path().join(name);
        let out = lightwarp(&["render", "-o", png.to_str().unwrap(), "--size", "96x72", "--lines"]);
        assert!(out.status.success());
        std::fs::read(png).unwrap()
    };
    assert!(run("a.png") == run("b.png"), "two runs differ (a random iteration order somewhere?)");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn batch_goes_on_past_a_bad_file_and_shards_cover_the_list() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.obj");
    std::fs::write(&bad, "v 0 0 0\n").unwrap();
    let manifest = dir.path().join("models.txt");
    std::fs::write(&manifest, format!("# models\n{}\n{}\n", data_arg("fandisk.obj"), bad.display())).unwrap();
    let out_dir = dir.path().join("out");
    let out = lightwarp(&[
        "batch",
        &data_arg("bunny.obj"),
        "--manifest",
        manifest.to_str().unwrap(),
        "--style",
        "ink",
        "--style",
        "glossy",
        "-o",
        out_dir.to_str().unwrap(),
        "--size",
        "64x48",
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1), "a failed job makes exit code 1");
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("6 jobs, 4 ok, 2 failed")
            && table.contains("broken.obj")
            && table.contains("frames/s"),
        "{table}"
    );
    for name in ["bunny-ink.png", "bunny-glossy.png", "fandisk-ink.png", "fandisk-glossy.png"] {
        assert!(out_dir.join(name).exists(), "{name} missing");
    }
    assert!(!out_dir.join("broken-ink.png").exists());
    // Three shards of the same list: every job exactly once.
    let jobs = lightwarp::batch::jobs(
        &[bad.clone(), bad.clone().with_extension("x")],
        &["a".into(), "b".into(), "c".into(), "d".into()],
        &out_dir,
        "png",
    );
    let mut all = Vec::new();
    for k in 1..=3 {
        all.extend(lightwarp::batch::shard(jobs.clone(), k, 3));
    }
    assert_eq!(all, jobs);
    assert!(lightwarp::batch::parse_shard("4/3").is_err() && lightwarp::batch::parse_shard("0/2").is_err());
    let out = lightwarp(&[
        "batch",
        &data_arg("bunny.obj"),
        "--shard",
        "1/2",
        "-o",
        out_dir.to_str().unwrap(),
        "--size",
        "32x24",
        "--quiet",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("0 jobs,"),
        "one job: the first of two shards is empty: {text}"
    );
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn turntable_writes_numbered_frames_and_an_animation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spin.png");
    let o = lightwarp(&[
        "turntable",
        &data_arg("fandisk.obj"),
        "--frames",
        "4",
        "-o",
        out.to_str().unwrap(),
        "--size",
        "64x48",
        "--style",
        "ink",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let frames: Vec<Vec<u8>> =
        (1..=4).map(|i| std::fs::read(dir.path().join(format!("spin_{i:04}.png"))).unwrap()).collect();
    assert!(frames.windows(2).all(|w| w[0] != w[1]), "the frames turn");
    let apng = std::fs::read(&out).unwrap();
    let count = |tag: &[u8]| apng.windows(4).filter(|w| *w == tag).count();
    assert_eq!((count(b"acTL"), count(b"fcTL")), (1, 4), "an animated PNG of 4 frames");
    assert_eq!(image::open(&out).unwrap().to_rgba8().dimensions(), (64, 48));
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn bench_runs_and_names_the_adapter() {
    let out = lightwarp(&["bench", "--sizes", "64x48", "--runs", "1", "--iterations", "2"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for want in [
        "adapter:",
        "gpu analysis.diffusion",
        "cpu analysis.diffusion",
        "gpu shading",
        "lines.extract",
        "quantize",
    ] {
        assert!(text.contains(want), "bench output lacks {want}: {text}");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_frame_over_the_memory_budget_is_tiled_or_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("big.png");
    let run = |mib: &str| {
        Command::new(env!("CARGO_BIN_EXE_lightwarp"))
            .args(["render", "-o", png.to_str().unwrap(), "--size", "1200x1200", "--supersample", "1"])
            .args(["--scale", "0.001"])
            .env("LIGHTWARP_MEMORY_MIB", mib)
            .output()
            .unwrap()
    };
    // The picture (12 MB) fits; one pass over it would need 288 MB: tiles.
    let out = run("100");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(image::open(&png).unwrap().dimensions(), (1200, 1200));
    std::fs::remove_file(&png).unwrap();
    // The raw channels (168 MB whole) are written a row of tiles at a time: they fit too.
    let exr = dir.path().join("big.exr");
    let out = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
        .args(["curvature", "-o", png.to_str().unwrap(), "--raw", exr.to_str().unwrap()])
        .args(["--size", "1200x1200", "--supersample", "1"])
        .env("LIGHTWARP_MEMORY_MIB", "100")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (channels, size) = read_exr(&exr);
    assert_eq!((size, channels.len()), ((1200, 1200), 12));
    std::fs::remove_file(&png).unwrap();
    // Not even the picture fits.
    let out = run("10");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        error_line(&out).contains("MiB for the picture, more than the 10 MiB budget"),
        "{}",
        error_line(&out)
    );
    assert!(!png.exists());
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn an_existing_output_is_replaced_whole() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("o.png");
    std::fs::write(&png, b"old contents").unwrap();
    let out = lightwarp(&["curvature", "-o", png.to_str().unwrap(), "--size", "48x36"]);
    assert!(out.status.success());
    assert_eq!(image::open(&png).unwrap().to_rgba8().dimensions(), (48, 36));
    assert_eq!(files_in(dir.path()).len(), 1, "no temporary file left");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_run_without_xdg_runtime_dir_prints_only_our_own_lines() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("quiet.png");
    let out = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
        .args(["curvature", "-o", png.to_str().unwrap(), "--size", "64x48"])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.trim().is_empty(), "a good run prints nothing on stderr: {err}");
}

#[test]
fn batch_usage_errors_stop_it_before_any_job_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let model = data_arg("bunny.obj");
    let cases = [
        (vec!["--ext", "jpg"], "--ext 'jpg'"),
        (vec!["--set", "warping.alpah=1"], "unknown key 'warping.alpah'"),
        (vec!["--set", "image.supersample=9"], "image.supersample = 9 is out of range (1 to 4)"),
        (vec!["--alpha", "-1"], "--alpha -1 is out of range"),
        (vec!["--style", "nosuchstyle"], "unknown style 'nosuchstyle'"),
    ];
    // A usage error starts no job: the output folder is never made.
    common::refuses(&["batch", model.as_str(), "-o", out_dir.to_str().unwrap()], &cases, &out_dir);
}

#[test]
fn a_bad_value_names_the_key_or_flag_the_user_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let cases = [
        (vec!["--set", "image.supersample=2.5"], "image.supersample = 2.5: expected a whole number"),
        (vec!["--supersample", "2.5"], "--supersample 2.5: expected a whole number"),
        (vec!["--subdivide", "7"], "--subdivide 7: expected auto or 0 to 4 levels"),
        (vec!["--material", "velvet"], "--material velvet: expected one of diffuse"),
        (vec!["--set", "lines.width"], "--set 'lines.width': expected table.key=value"),
    ];
    common::refuses(&["render", "-o", png.to_str().unwrap()], &cases, &png);
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn styles_of_every_verb_mix_in_one_batch_and_any_folder_name_works() {
    let dir = tempfile::tempdir().unwrap();
    // An output folder named like a verb is just a folder.
    let out_dir = dir.path().join("render");
    let out = lightwarp(&[
        "batch",
        &data_arg("bunny.obj"),
        "--style",
        "curvature",
        "--style",
        "glossy",
        "--style",
        "ink",
        "-o",
        out_dir.to_str().unwrap(),
        "--size",
        "64x48",
        "--set",
        "lines.width=2",
        "--quiet",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for name in ["bunny-curvature.png", "bunny-glossy.png", "bunny-ink.png"] {
        let img = image::open(out_dir.join(name)).unwrap();
        assert_eq!(img.dimensions(), (64, 48), "{name}");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_render_with_another_verbs_style_takes_that_verbs_options_and_output() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    // A curvature style: its flags and --raw, and curvature.png by default.
    let (code, err) =
        run(&["render", "--style", "curvature", "--range", "4", "--raw", "r.exr", "--size", "48x36"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(dir.path().join("curvature.png").exists() && dir.path().join("r.exr").exists());
    // A lines style writes lines.svg by default.
    let (code, err) = run(&["render", "--style", "ink", "--size", "48x36"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(std::fs::read_to_string(dir.path().join("lines.svg")).unwrap().contains("<svg"));
    // A bool flag never takes the model's path as its value.
    let model = data_arg("hard/cube_flat.obj");
    let (code, err) = run(&["render", "--compare", &model, "-o", "c.png", "--size", "48x36"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(image::open(dir.path().join("c.png")).unwrap().dimensions(), (96, 36), "unwarped | warped");
    // --raw without a curvature view, and --set keys the verb does not use, are said.
    let (code, err) = run(&["render", "--raw", "x.exr", "--size", "48x36"]);
    assert!(code == Some(2) && err.contains("--raw needs a curvature view"), "{err}");
    let (code, err) = run(&["lines", &model, "--set", "warping.alpha=0.3", "-o", "l.svg", "--size", "48x36"]);
    assert!(code == Some(0) && err.contains("--set warping.alpha do not apply to `lines`"), "{err}");
}
