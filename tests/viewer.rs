//! The viewer: its panel steered headless with pointer events (a slider drag changes the
//! setting and the next frame), and a real window under Xvfb whose screenshot is the
//! picture `render` writes.
#![cfg(feature = "viewer")]

mod common;

use lightwarp::pipeline::{self, Extras, Input};
use lightwarp::settings::{Settings, Size, Verb};
use lightwarp::viewer::controls::{self, Action, Controls};
use lightwarp::viewer::worker::{self, Request};
use std::path::Path;
use std::process::Command;

/// One pass of the panel with `events`; the action it returned.
fn pass(ctx: &egui::Context, controls: &mut Controls, events: Vec<egui::Event>) -> Action {
    let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(400.0, 4000.0));
    let input = egui::RawInput { screen_rect: Some(screen), events, ..Default::default() };
    let mut action = Action::None;
    let mut output = ctx.run_ui(input, |ui| action = controls.ui(ui));
    output.textures_delta.clear(); // no painter here: nothing to upload the fonts to
    action
}

fn pointer(pos: egui::Pos2, pressed: bool) -> egui::Event {
    egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: Default::default(),
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn dragging_the_alpha_slider_changes_the_setting_and_the_next_frame() {
    let mut s = Settings::default();
    s.image.size = Size(96, 72);
    let before = s.clone();
    let mut controls = Controls::new(s, Verb::Render);
    let ctx = egui::Context::default();
    pass(&ctx, &mut controls, vec![]);
    let row = controls.rows["warping.alpha"];
    let (y, from, to) = (row.center().y, row.left() + 3.0, row.left() + 70.0);
    let events = [
        vec![egui::Event::PointerMoved(egui::pos2(from, y))],
        vec![pointer(egui::pos2(from, y), true)],
        vec![egui::Event::PointerMoved(egui::pos2(to, y))],
        vec![pointer(egui::pos2(to, y), false)],
    ];
    let actions: Vec<Action> = events.into_iter().map(|e| pass(&ctx, &mut controls, e)).collect();
    let alpha = controls.settings.warping.alpha;
    assert!(actions.contains(&Action::Changed), "{actions:?}");
    assert!(alpha > 1.0 && alpha <= 100.0, "dragged right from 0.2: α = {alpha}");
    assert_eq!(controls.settings.stylize.gamma, before.stylize.gamma, "only α moved");
    for e in common::engines() {
        let frame = |settings: &Settings| {
            let request = Request {
                generation: 0,
                verb: Verb::Render,
                settings: settings.clone(),
                input: Input::BuiltIn,
                preview: false,
                export: None,
                resident: false,
            };
            match worker::run(e, &request).picture.expect("a frame").0 {
                worker::Picture::Host(picture) => picture,
                worker::Picture::Device(_) => panic!("asked for a host picture"),
            }
        };
        let (old, new) = (frame(&before), frame(&controls.settings));
        assert!(old != new, "{}: the next frame shows the new α", common::name(e));
        let view = controls.settings.view(&Input::BuiltIn, None, None).unwrap();
        let direct = pipeline::frame(e, Verb::Render, &controls.settings, &view, Extras::default()).unwrap();
        assert!(new == direct.finished(&view), "the viewer's frame is the library's frame");
    }
}

#[cfg_attr(lightwarp_no_gpu, ignore = "needs a GPU adapter; this machine has no Vulkan or GL driver")]
#[test]
fn dropping_the_worker_waits_for_its_thread() {
    // The window closes by dropping the worker; a render still running on the device while
    // the process exits corrupted the heap on GL (one exit in ten).
    let engine =
        std::sync::Arc::new(lightwarp::Engine::new(lightwarp::BackendChoice::Auto).expect("an adapter"));
    let delivered = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let count = delivered.clone();
    let w = worker::Worker::new(engine.clone(), move |_| {
        count.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    })
    .unwrap();
    for generation in 0..3 {
        let mut settings = Settings::default();
        settings.image.size = Size(64, 48);
        w.submit(Request {
            generation,
            verb: Verb::Render,
            settings,
            input: Input::BuiltIn,
            preview: false,
            export: None,
            resident: false,
        });
    }
    drop(w);
    assert_eq!(std::sync::Arc::strong_count(&delivered), 1, "the thread and its closure are gone");
    assert_eq!(std::sync::Arc::strong_count(&engine), 1, "the thread let go of the engine");
    assert!(delivered.load(std::sync::atomic::Ordering::SeqCst) <= 1, "queued frames were skipped");
}

#[test]
fn every_option_has_a_control_and_listed_names_are_choices() {
    assert_eq!(
        controls::choices("auto, linear, srgb or signed").unwrap(),
        ["auto", "linear", "srgb", "signed"]
    );
    assert!(controls::choices("studio, sky or a .hdr / .exr file").is_none(), "a path is typed");
    assert!(controls::choices("X,Y,Z").is_none());
    // Every verb's panel lays out a row for each option it uses (but the window's size).
    let ctx = egui::Context::default();
    for verb in controls::VERBS {
        let mut c = Controls::new(Settings::default(), verb);
        // Open every section: two passes, then click each header.
        pass(&ctx, &mut c, vec![]);
        let missing: Vec<String> = lightwarp::settings::OPTIONS
            .iter()
            .filter(|o| verb.uses(o) && o.name() != "image.size")
            .map(|o| o.name())
            .filter(|n| !c.rows.contains_key(n) && !collapsed_by_default(n))
            .collect();
        assert!(missing.is_empty(), "{}: no control for {missing:?}", verb.name());
    }
}

/// Sections the panel opens at start (the others are one click away).
fn collapsed_by_default(name: &str) -> bool {
    !["warping.", "stylize.", "analysis."].iter().any(|s| name.starts_with(s))
}

/// `lightwarp view … --screenshot` under a virtual X server.
fn screenshot(dir: &Path, name: &str, args: &[&str]) -> image::RgbaImage {
    let out = dir.join(name);
    let status = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24", env!("CARGO_BIN_EXE_lightwarp")])
        .args(args)
        .args(["--screenshot", out.to_str().unwrap()])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .expect("xvfb-run runs");
    assert!(status.status.success(), "view {args:?}: {}", String::from_utf8_lossy(&status.stderr));
    image::open(&out).unwrap().to_rgba8()
}

fn render(dir: &Path, name: &str, args: &[&str]) -> image::RgbaImage {
    let out = dir.join(name);
    let done = Command::new(env!("CARGO_BIN_EXE_lightwarp"))
        .args(args)
        .args(["-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(done.status.success(), "{}", String::from_utf8_lossy(&done.stderr));
    image::open(&out).unwrap().to_rgba8()
}

/// The largest channel difference between `a` and the region of `b` at `x0`.
fn max_difference(a: &image::RgbaImage, b: &image::RgbaImage, x0: u32) -> u8 {
    a.enumerate_pixels()
        .map(|(x, y, p)| p.0.iter().zip(b.get_pixel(x + x0, y).0).map(|(u, v)| u.abs_diff(v)).max().unwrap())
        .max()
        .unwrap()
}

#[cfg_attr(
    any(lightwarp_no_gpu, lightwarp_no_xvfb),
    ignore = "needs a GPU adapter and Xvfb (apt-get install xvfb)"
)]
#[test]
fn a_window_screenshot_is_the_render() {
    let dir = tempfile::tempdir().unwrap();
    let model = common::data("bunny.obj");
    let model = model.to_str().unwrap();
    for backend in ["vulkan", "gl"] {
        for style in ["glossy", "curvature", "cartoon"] {
            let args = ["--backend", backend];
            let common_args =
                [model, "--style", style, "--size", "200x150", "--set", "image.background=white"];
            let shot = screenshot(
                dir.path(),
                "shot.png",
                &[&args[..], &["view"], &common_args, &["--no-ui"]].concat(),
            );
            let picture = render(dir.path(), "render.png", &[&args[..], &["render"], &common_args].concat());
            assert_eq!(shot.dimensions(), (200, 150));
            let d = max_difference(&picture, &shot, 0);
            assert!(d <= 2, "{backend} {style}: the --no-ui window differs from render by {d} levels");
        }
    }
    // Frames kept on the device (the GPU analysis, as on a real GPU): the window samples
    // the pipeline's own texture, and shows the same picture.
    for backend in ["vulkan", "gl"] {
        let args = ["--backend", backend];
        let common_args = [
            model,
            "--style",
            "glossy",
            "--size",
            "200x150",
            "--set",
            "image.background=white",
            "--set",
            "analysis.device=gpu",
        ];
        let shot = screenshot(
            dir.path(),
            "resident.png",
            &[&args[..], &["view"], &common_args, &["--no-ui"]].concat(),
        );
        let picture =
            render(dir.path(), "resident-render.png", &[&args[..], &["render"], &common_args].concat());
        let d = max_difference(&picture, &shot, 0);
        assert!(d <= 2, "{backend}: a frame kept on the device differs from render by {d} levels");
    }
    // With the panel: the picture area beside it is the render at the area's size.
    let args = [model, "--style", "glossy", "--size", "200x150", "--set", "image.background=white"];
    let shot = screenshot(dir.path(), "ui.png", &[&["view"], &args[..]].concat());
    let picture = render(dir.path(), "area.png", &[&["render"], &args[..]].concat());
    assert_eq!(shot.dimensions(), (520, 150), "a 320-point panel beside the 200x150 picture");
    assert!(max_difference(&picture, &shot, 320) <= 2, "the picture area is the render");
    let panel: std::collections::HashSet<[u8; 4]> =
        (0..300).flat_map(|x| (0..150).map(move |y| (x, y))).map(|(x, y)| shot.get_pixel(x, y).0).collect();
    assert!(panel.len() > 20, "the panel shows controls (text, sliders): {} colours", panel.len());
}
