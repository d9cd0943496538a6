//! Hostile input: files, arguments and signals that once crashed, hung, aborted or lost
//! data. Each case names the class it stands for; every one must end quickly with exit 2
//! (or a clean result), one error line naming the file or option, and nothing written.

mod common;

use common::{data_arg, error_line};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs lightwarp with `args` (and `env`), failing the test if it runs longer than `limit`.
fn run_within(args: &[&str], env: &[(&str, &str)], limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
        .args(args)
        .envs(env.iter().copied())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().ok();
            panic!("{args:?} still running after {limit:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Expects exit 2 within 20 s and one error line saying `says`.
fn refused(args: &[&str], env: &[(&str, &str)], says: &str) {
    let out = run_within(args, env, Duration::from_secs(20));
    assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    let line = error_line(&out);
    assert!(line.contains(says), "{args:?}: '{line}' should say '{says}'");
}

/// `bytes` written to `dir/name`, as a path argument.
fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_str().unwrap().to_string()
}

/// A PLY file: `vertices` x, y, z floats, then the `more` header lines, then `body`.
fn ply_file(format: &str, vertices: u64, more: &str, body: &[u8]) -> Vec<u8> {
    let header = format!(
        "ply\nformat {format} 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n{more}end_header\n"
    );
    [header.as_bytes(), body].concat()
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().map(|s| s.success()).unwrap_or(false);
    assert!(ok, "mkfifo {} failed", path.display());
}

/// A PNG whose header declares `w` x `h` pixels and holds none (CRCs computed).
fn png_header(w: u32, h: u32) -> Vec<u8> {
    fn crc(bytes: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut png = vec![0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    png.extend(13u32.to_be_bytes());
    png.extend(&ihdr);
    png.extend(crc(&ihdr).to_be_bytes());
    png.extend(0u32.to_be_bytes());
    png.extend(b"IEND");
    png.extend(crc(b"IEND").to_be_bytes());
    png
}

#[test]
fn inputs_that_are_not_regular_files_are_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("model.obj");
    mkfifo(&fifo);
    let out = dir.path().join("o.png");
    let f = fifo.to_str().unwrap();
    refused(&["curvature", f, "-o", out.to_str().unwrap()], &[], "not a regular file");
    refused(
        &["render", "--env", "/dev/zero", "-o", out.to_str().unwrap()],
        &[],
        "unsupported environment format",
    );
    let hdr = dir.path().join("sky.hdr");
    mkfifo(&hdr);
    refused(
        &["render", "--env", hdr.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &[],
        "not a regular file",
    );
    assert!(!out.exists());
}

#[test]
fn an_mtllib_that_never_ends_is_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let obj = write(dir.path(), "m.obj", b"mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let mesh = lightwarp::scene::Mesh::load(Path::new(&obj)).expect("the mesh loads without its materials");
    assert!(mesh.colors.is_none());
}

#[test]
fn a_bad_memory_budget_is_an_error_not_the_default() {
    for v in ["lots", "-5", "0"] {
        refused(
            &["curvature", "-o", "never.png", "--size", "32x24"],
            &[("LIGHTWARP_MEMORY_MIB", v)],
            "LIGHTWARP_MEMORY_MIB",
        );
    }
}

#[test]
fn sizes_declared_in_headers_are_checked_before_anything_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.png");
    let o = out.to_str().unwrap();
    let huge = write(dir.path(), "huge.png", &png_header(2_147_483_647, 2));
    refused(&["curvature", "--normals", &huge, "-o", o], &[], "huge.png");
    let wide = write(dir.path(), "wide.png", &png_header(30_000, 30_000));
    refused(&["curvature", "--normals", &wide, "-o", o], &[("LIGHTWARP_MEMORY_MIB", "512")], "wide.png");
    let hdr = write(dir.path(), "huge.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2147483647 +X 2\n");
    refused(&["render", "--env", &hdr, "-o", o], &[], "huge.hdr");
    let mask = write(dir.path(), "mask.png", &png_header(2_147_483_647, 2));
    let normals = data_arg("normalmaps/tile_0000.webp");
    refused(&["curvature", "--normals", &normals, "--mask", &mask, "-o", o], &[], "mask.png");
    assert!(!out.exists());
}

#[test]
fn outputs_that_are_not_regular_files_are_never_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("o.png");
    mkfifo(&fifo);
    refused(&["curvature", "-o", fifo.to_str().unwrap(), "--size", "32x24"], &[], "not a regular file");
    let device = dir.path().join("device.png");
    std::os::unix::fs::symlink("/dev/null", &device).unwrap();
    refused(&["curvature", "-o", device.to_str().unwrap(), "--size", "32x24"], &[], "not a regular file");
    let sub = dir.path().join("sub.png");
    std::fs::create_dir(&sub).unwrap();
    refused(&["curvature", "-o", sub.to_str().unwrap(), "--size", "32x24"], &[], "not a regular file");
    assert!(fifo.exists() && sub.is_dir(), "both left as they were");
}

#[test]
fn nan_and_infinite_values_are_refused_by_name() {
    for (args, says) in [
        (vec!["--eye", "nan,0,0"], "--eye"),
        (vec!["--target", "inf,0,0", "--eye", "1,1,1"], "--target"),
        (vec!["--env-rotate", "nan"], "--env-rotate"),
        (vec!["--line-taper", "nan"], "--line-taper"),
        (vec!["--alpha", "inf"], "--alpha"),
        (vec!["--focus", "0.5,nan"], "--focus"),
    ] {
        let mut all = vec!["render", "-o", "never.png", "--size", "32x24"];
        all.extend(args.iter().copied());
        refused(&all, &[], says);
    }
}

#[test]
fn tiny_files_that_declare_endless_work_end_quickly() {
    let dir = tempfile::tempdir().unwrap();
    let ply = write(
        dir.path(),
        "empty_element.ply",
        &ply_file("binary_little_endian", 3, "element junk 18446744073709551615\n", &[0; 36]),
    );
    refused(&["curvature", &ply, "-o", "never.png"], &[], "junk");
    let counted =
        write(dir.path(), "counted.ply", &ply_file("binary_little_endian", 1_000_000_000_000, "", &[]));
    refused(&["curvature", &counted, "-o", "never.png"], &[], "more than the file");
    // Each node lists the next one twice: 2^60 paths if walked naively.
    let nodes: Vec<String> =
        (0..60).map(|i| format!("{{\"children\": [{}, {}]}}", i + 1, i + 1)).chain(["{}".into()]).collect();
    let gltf = format!(
        "{{\"asset\": {{\"version\": \"2.0\"}}, \"scene\": 0, \"scenes\": [{{\"nodes\": [0]}}], \"nodes\": [{}]}}",
        nodes.join(", ")
    );
    let path = write(dir.path(), "dag.gltf", gltf.as_bytes());
    refused(&["curvature", &path, "-o", "never.png"], &[], "reached twice");
}

#[test]
fn a_negative_ply_index_is_named_as_negative() {
    let dir = tempfile::tempdir().unwrap();
    let faces = "element face 1\nproperty list uchar int vertex_indices\n";
    let ply = write(dir.path(), "neg.ply", &ply_file("ascii", 3, faces, b"0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n"));
    refused(&["curvature", &ply, "-o", "never.png"], &[], "negative vertex index");
}

#[test]
fn a_batch_never_writes_over_its_inputs_or_twice_to_one_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // An input named like the output another input would make.
    std::fs::copy(common::data("hard/cube_flat.obj"), d.join("a.obj")).unwrap();
    let victim = d.join("a-curvature.png");
    std::fs::copy(common::data("normalmaps/tile_0000.webp"), d.join("a-curvature.webp")).unwrap();
    std::fs::write(&victim, png_header(4, 4)).unwrap();
    let before = std::fs::read(&victim).unwrap();
    let out = run_within(
        &[
            "batch",
            d.join("a.obj").to_str().unwrap(),
            victim.to_str().unwrap(),
            "--style",
            "curvature",
            "-o",
            d.to_str().unwrap(),
        ],
        &[],
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(error_line(&out).contains("would overwrite the input"), "{}", error_line(&out));
    assert_eq!(std::fs::read(&victim).unwrap(), before, "the input is untouched");
    // Two inputs with one name in different folders.
    for sub in ["x", "y"] {
        std::fs::create_dir(d.join(sub)).unwrap();
        std::fs::copy(common::data("hard/cube_flat.obj"), d.join(sub).join("model.obj")).unwrap();
    }
    let outdir = d.join("out");
    let out = run_within(
        &[
            "batch",
            d.join("x/model.obj").to_str().unwrap(),
            d.join("y/model.obj").to_str().unwrap(),
            "-o",
            outdir.to_str().unwrap(),
        ],
        &[],
        Duration::from_secs(20),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(error_line(&out).contains("would both write it"), "{}", error_line(&out));
    assert!(!outdir.exists(), "no job ran");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn sigterm_and_sighup_leave_no_temporary_files() {
    for signal in ["-TERM", "-HUP"] {
        let dir = tempfile::tempdir().unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
            .args(["turntable", "--frames", "400", "--size", "96x72", "-q", "-o"])
            .arg(dir.path().join("spin.png"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Wait for the first frames, then stop it mid-run.
        let start = Instant::now();
        while std::fs::read_dir(dir.path()).unwrap().count() < 3 && start.elapsed() < Duration::from_secs(60)
        {
            std::thread::sleep(Duration::from_millis(50));
        }
        let pid = child.id().to_string();
        assert!(Command::new("kill").args([signal, &pid]).status().unwrap().success());
        let status = child.wait().unwrap();
        assert!(!status.success(), "{signal}: stopped, not finished");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains("lightwarp-tmp"))
            .collect();
        assert!(left.is_empty(), "{signal} left {left:?}");
        assert!(!dir.path().join("spin.png").exists(), "{signal}: no animation from a stopped run");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn a_supersampled_size_is_named_in_the_users_terms() {
    refused(
        &["curvature", "-o", "never.png", "--size", "16384x1"],
        &[],
        "--size 16384x1 at --supersample 2 renders 32768x2",
    );
}

#[test]
fn messages_say_what_the_user_wrote() {
    // A remote buffer is named as remote, not as a missing file.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::hard("box.gltf")).unwrap();
    let start = text.find("data:application").unwrap();
    let end = start + text[start..].find('"').unwrap();
    let remote = write(
        dir.path(),
        "remote.gltf",
        format!("{}http://example.invalid/box.bin{}", &text[..start], &text[end..]).as_bytes(),
    );
    refused(&["curvature", &remote, "-o", "never.png"], &[], "reads only files beside the glTF");
    // A missing style file.
    refused(&["render", "--style", "/no/such/style.toml", "-o", "never.png"], &[], "no such style file");
}

#[test]
fn an_obj_index_beyond_the_file_is_refused_not_overflowed() {
    // Found by tests/fuzz.rs: tobj multiplied such an index unchecked and overflowed.
    let dir = tempfile::tempdir().unwrap();
    let obj = write(dir.path(), "far.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//-117\n");
    refused(&["curvature", &obj, "-o", "never.png"], &[], "index -117 is out of range (1 normals so far)");
}

#[test]
fn gltf_references_and_types_the_crate_trusts_are_checked_first() {
    // Found by tests/fuzz.rs: a primitive naming a missing accessor, and POSITION as VEC2,
    // each panicked inside the gltf crate.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::hard("box.gltf")).unwrap();
    for (name, from, to, says) in [
        ("noaccessors.gltf", "\"accessors\"", "\"accessor0s\"", "but the file has 0 accessors"),
        ("vec2.gltf", "\"type\": \"VEC3\"", "\"type\": \"VEC2\"", "is not an allowed type here"),
    ] {
        let gltf = write(dir.path(), name, text.replacen(from, to, 1).as_bytes());
        refused(&["curvature", &gltf, "-o", "never.png"], &[], says);
    }
}

/// Found by tests/fuzz.rs (15,000 cases per seed): a DWAB EXR whose DC section declares
/// 2⁶⁰ values made the exr crate's decoder reserve that much memory, and the process
/// aborted; the chunk headers are now checked before decoding.
#[test]
fn a_dwa_exr_declaring_a_huge_section_is_refused_not_aborted() {
    let exr = data_arg("fuzz/dwa_alloc_abort.exr");
    refused(
        &["render", "--env", &exr, "-o", "never.png", "--size", "32x24"],
        &[],
        "more than its block holds",
    );
}

#[test]
fn bad_depth_values_are_blamed_on_the_depth_image() {
    let dir = tempfile::tempdir().unwrap();
    let normals = data_arg("normalmaps/check_normal_sphere.exr");
    let depth = |name: &str, value: f32| {
        let n = 512 * 512;
        let mut values = vec![value; n];
        values[n - 1] = if value.is_nan() { value } else { 0.0 };
        let path = dir.path().join(name);
        let bytes = lightwarp::export::encode_exr(&path, 512, 512, vec![("Z", values)]).unwrap();
        write(dir.path(), name, &bytes)
    };
    let (nan, negative) = (depth("nan.exr", f32::NAN), depth("negative.exr", -1.0));
    let args =
        |d: &str| ["curvature", "--normals", &normals, "--depth", d, "-o", "never.png"].map(String::from);
    let run = |d: &str, says: &str| refused(&args(d).each_ref().map(String::as_str), &[], says);
    run(&nan, "nan.exr: the depth image holds NaN at pixel (0, 0)");
    run(&negative, "negative.exr: no depth is positive inside the mask");
    assert!(!dir.path().join("never.png").exists() && !Path::new("never.png").exists());
}

#[test]
fn a_glb_declaring_less_than_its_header_is_refused_not_underflowed() {
    // Found by `cargo fuzz run mesh`: the gltf crate subtracted the header's size from the
    // declared length unchecked (a panic with overflow checks).
    let glb = data_arg("fuzz/glb_length_underflow.glb");
    refused(&["curvature", &glb, "-o", "never.png"], &[], "the GLB header declares 2 bytes");
}

#[test]
fn a_colour_with_multibyte_characters_is_refused_not_sliced() {
    // Found by `cargo fuzz run style`: '#dțǛc' is 7 bytes and was sliced by byte.
    refused(&["curvature", "--background", "#dțǛc", "-o", "never.png"], &[], "--background");
    let style = data_arg("fuzz/style_multibyte_colour.toml");
    refused(&["render", "--style", &style, "-o", "never.png"], &[], "color");
}
