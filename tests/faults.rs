//! Faults around a run: a full disk, a read-only folder, pseudo-files as outputs, two runs
//! writing one folder at once, and SIGINT at any moment. Every one must end with a clear
//! error or a whole result, never a half-written file, and never touch what was there.
//!
//! The mounts are made in a private user and mount namespace (`unshare --user
//! --map-root-user --mount`, util-linux), so no privilege is needed and nothing leaks;
//! build.rs sets `lightwarp_no_userns` (those tests ignored, by name) where that is refused.

mod common;

use common::error_line;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Instant;

const LIGHTWARP: &str = env!("CARGO_BIN_EXE_lightwarp");

/// Runs `script` under `sh` in a private user and mount namespace, with `$LW` the binary and
/// `$D` the folder `dir`.
fn in_namespace(dir: &Path, script: &str) -> Output {
    let out = Command::new("unshare")
        .args(["--user", "--map-root-user", "--mount", "sh", "-c", script])
        .env("LW", LIGHTWARP)
        .env("D", dir)
        .output()
        .expect("unshare (util-linux) runs");
    out
}

/// The names in `dir` that a run left as temporaries.
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("lightwarp-tmp"))
        .collect()
}

/// Whether `path` holds a whole PNG of `w` x `h`.
fn whole_png(path: &Path, (w, h): (u32, u32)) -> bool {
    image::open(path).is_ok_and(|i| (i.width(), i.height()) == (w, h))
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[cfg_attr(lightwarp_no_userns, ignore = "needs unprivileged user namespaces (unshare -rm)")]
#[test]
fn a_full_disk_leaves_the_old_file_and_no_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    // A 64 KiB tmpfs holds the old file, not the new 800x600 picture (~220 KB).
    let out = in_namespace(
        dir.path(),
        r#"mount -t tmpfs -o size=64k none "$D" || exit 90
           printf old > "$D/pic.png"
           "$LW" curvature -o "$D/pic.png"; echo "rc=$?"
           echo "old=$(cat "$D/pic.png")"; ls -A "$D""#,
    );
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("rc=2") && said.contains("old=old"), "{said}");
    assert_eq!(said.lines().filter(|l| !l.contains('=')).collect::<Vec<_>>(), ["pic.png"], "{said}");
    let line = error_line(&out);
    assert!(line.contains("pic.png") && line.contains("No space left"), "{line}");
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[cfg_attr(lightwarp_no_userns, ignore = "needs unprivileged user namespaces (unshare -rm)")]
#[test]
fn a_read_only_folder_is_an_error_that_touches_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cube.obj");
    std::fs::copy(common::hard("cube_welded.obj"), &input).unwrap();
    std::fs::write(dir.path().join("pic.png"), "old").unwrap();
    let before = std::fs::read(&input).unwrap();
    let out = in_namespace(
        dir.path(),
        r#"mount --bind "$D" "$D" && mount -o remount,ro,bind "$D" || exit 90
           exec "$LW" curvature "$D/cube.obj" --size 64x48 -o "$D/pic.png""#,
    );
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let line = error_line(&out);
    assert!(line.contains("pic.png") && line.contains("Read-only file system"), "{line}");
    assert_eq!(std::fs::read(&input).unwrap(), before, "the input is untouched");
    assert_eq!(std::fs::read_to_string(dir.path().join("pic.png")).unwrap(), "old");
    assert!(temporaries(dir.path()).is_empty());
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn proc_and_sys_files_are_not_outputs() {
    let targets =
        ["/proc/version", "/proc/self/picture.png", "/sys/kernel/picture.png", "/sys/kernel/uevent_seqnum"];
    for target in targets {
        let before = std::fs::read(target).ok();
        let out =
            Command::new(LIGHTWARP).args(["curvature", "--size", "64x48", "-o", target]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{target}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(error_line(&out).contains(target), "{target}: {}", error_line(&out));
        assert_eq!(std::fs::read(target).ok(), before, "{target} is as it was");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn two_batches_writing_one_folder_at_once_both_leave_whole_files() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = ["cube_welded.obj", "bracket_flat.ply", "cone_flat.obj"].map(common::hard);
    let batch = || {
        Command::new(LIGHTWARP)
            .args(["batch", "--style", "curvature", "--style", "cartoon", "--size", "96x72", "-o"])
            .arg(dir.path())
            .args(&inputs)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (batch(), batch());
    for run in [a, b] {
        let out = run.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 6, "one file per job: {names:?}");
    for n in &names {
        assert!(whole_png(&dir.path().join(n), (96, 72)), "{n} is a whole picture");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn sigint_at_any_moment_leaves_a_whole_picture_or_none() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pic.png");
    let run = || {
        Command::new(LIGHTWARP)
            .args(["render", "--size", "320x240", "-o"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    let start = Instant::now();
    assert!(run().wait().unwrap().success());
    let whole = start.elapsed();
    std::fs::remove_file(&out).unwrap();
    // Ten moments over the first three quarters of a run (a loaded machine makes runs
    // vary); an old file waits at the output each time.
    let (mut stopped, mut finished) = (0, 0);
    for i in 0..10u32 {
        std::fs::write(&out, "old").unwrap();
        let mut child = run();
        std::thread::sleep(whole * i / 12);
        Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
        let ok = child.wait().unwrap().success();
        let old = std::fs::read(&out).unwrap() == b"old";
        if ok {
            finished += 1;
            assert!(whole_png(&out, (320, 240)), "moment {i}: a finished run leaves its picture");
        } else {
            stopped += 1;
            // Stopped after its commit, a run has its whole picture; before, the old file.
            assert!(old || whole_png(&out, (320, 240)), "moment {i}: the output is neither old nor whole");
        }
        assert!(temporaries(dir.path()).is_empty(), "moment {i}: temporaries left");
    }
    assert!(stopped >= 3, "moments fall inside the run ({stopped} stopped, {finished} finished)");
}
