//! The `lightwarp` binary: the one command-line parse of the crate, then library calls.
//! Exit codes come from the error's type: 0 success, 1 a batch that lost jobs, 2 a usage,
//! input or device error (one line on stderr naming the file or option and the problem).

mod args;

use args::{Cli, Command, ViewArgs};
use clap::{ArgMatches, CommandFactory, FromArgMatches};
use lightwarp::pipeline::{EnvSource, ViewSpec};
use lightwarp::settings::{Settings, Size, Verb};
use lightwarp::{bench, pipeline, style, Engine, Input, Result};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    lightwarp::gpu::context::quiet_mesa_wsi();
    let mut cmd = Cli::command();
    for (name, verb) in args::SETTINGS_VERBS {
        cmd = cmd.mut_subcommand(name, |c| c.args(args::settings_flags(verb)));
    }
    let parsed = cmd.mut_subcommands(|c| c.args_override_self(true)).try_get_matches();
    let parsed = parsed.and_then(|m| Cli::from_arg_matches(&m).map(|cli| (m, cli)));
    let (matches, cli) = match parsed {
        Ok(p) => p,
        Err(e) => return usage_error(e),
    };
    // Ctrl-C, SIGTERM, SIGHUP: outputs only ever appear by rename, and the stop waits for a
    // commit in progress, so nothing is partial and no temporary file stays.
    let _ = ctrlc::set_handler(|| lightwarp::export::stop(130));
    // RUST_LOG picks what is logged; by default only lightwarp's own warnings (-v: info),
    // not what drivers say through wgpu (a GL-only machine's Vulkan loader complains that
    // it found no driver on every run).
    let default = if cli.verbose { "lightwarp=info" } else { "lightwarp=warn" };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(default))
        .format_target(false)
        .init();
    let sub = matches.subcommand().map(|(_, m)| m).expect("clap requires a verb");
    match run(&cli, sub) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lightwarp: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Help and version go out as clap writes them; a usage error is one line, like every
/// other error, with exit code 2.
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    let text = e.render().to_string();
    let first = text.lines().next().unwrap_or("bad arguments").trim_start_matches("error: ");
    eprintln!("lightwarp: error: {first} (see lightwarp --help)");
    ExitCode::from(2)
}

fn engine(cli: &Cli) -> Result<Engine> {
    use std::io::IsTerminal;
    if cli.verbose || std::io::stderr().is_terminal() {
        // Software adapters compile shaders at the first frame: say so, or it looks like a hang.
        eprintln!("lightwarp: opening the GPU and preparing pipelines (the first frame compiles shaders)…");
    }
    let engine = Engine::new(cli.backend.parse()?)?;
    if cli.verbose {
        eprintln!("lightwarp: adapter {}", engine.gpu.describe());
    }
    Ok(engine)
}

/// One view job's files: the picture (and the raw buffers of a curvature view).
struct Outputs {
    output: PathBuf,
    raw: Option<PathBuf>,
}

/// The picture a verb writes when `-o` is not given.
fn default_output(verb: Verb) -> PathBuf {
    PathBuf::from(match verb {
        Verb::Curvature => "curvature.png",
        Verb::Lines => "lines.svg",
        _ => "render.png",
    })
}

fn run(cli: &Cli, m: &ArgMatches) -> Result<()> {
    match &cli.command {
        Command::Curvature(a) => view_verb(cli, Verb::Curvature, &a.view, m, Some(&a.output), a.raw.as_ref()),
        Command::Render(a) => view_verb(cli, Verb::Render, &a.view, m, a.output.as_ref(), a.raw.as_ref()),
        Command::Lines(a) => view_verb(cli, Verb::Lines, &a.view, m, Some(&a.output), None),
        Command::Batch(b) => batch(cli, b, m),
        Command::Turntable(t) => turntable(cli, t, m),
        Command::Quantize(a) => {
            let flags = flags_for(m, Verb::Quantize);
            let s = args::settings_for(Verb::Quantize, Settings::default(), None, &[], &flags)?;
            let q = s.quantize(true)?.expect("forced");
            let engine = engine(cli)?;
            pipeline::quantize_file(&engine, &a.input, &a.output, &q)
        }
        Command::Styles(a) => styles(a),
        Command::View(a) => view(cli, a, m),
        Command::Info => {
            let engine = engine(cli)?;
            print!("{}", lightwarp::gpu::context::report(&engine.gpu));
            Ok(())
        }
        Command::Bench(b) => {
            let sizes = b.sizes.split(',').map(args::parse_size).collect::<Result<Vec<_>>>()?;
            let engine = engine(cli)?;
            if let Some(name) = &b.style {
                return bench_style(&engine, name, &sizes, b.runs.max(1));
            }
            let spec = bench::BenchSpec {
                sizes,
                iterations: b.iterations,
                runs: b.runs.max(1),
                ..Default::default()
            };
            print!("{}", bench::run(&engine, &spec)?);
            Ok(())
        }
    }
}

/// The typed settings flags that `verb` uses; the others are named once and ignored.
fn flags_for(m: &ArgMatches, verb: Verb) -> Vec<(&'static lightwarp::settings::Declared, String)> {
    let (used, unused): (Vec<_>, Vec<_>) = args::typed_flags(m).into_iter().partition(|(o, _)| verb.uses(o));
    if !unused.is_empty() {
        let names: Vec<String> = unused.iter().map(|(o, _)| format!("--{}", o.flag)).collect();
        log::warn!("{} do not apply to `{}` (ignored)", names.join(", "), verb.name());
    }
    used
}

/// curvature, render and lines: settings from style, `--set` and flags, then one job. The
/// outputs are checked and the input read before the device opens, so a bad file or option
/// is named even where no adapter exists.
fn view_verb(
    cli: &Cli,
    typed: Verb,
    view: &ViewArgs,
    m: &ArgMatches,
    output: Option<&PathBuf>,
    raw: Option<&PathBuf>,
) -> Result<()> {
    let preset = view.style.as_deref().map(style::load).transpose()?;
    let verb = style::verb_for(typed, preset.as_ref());
    if raw.is_some() && verb != Verb::Curvature {
        return Err(lightwarp::Error::Invalid(format!(
            "--raw needs a curvature view, not `{}`",
            verb.name()
        )));
    }
    let out = &Outputs { output: output.cloned().unwrap_or_else(|| default_output(verb)), raw: raw.cloned() };
    let settings =
        args::settings_for(verb, Settings::default(), preset.as_ref(), &view.set, &flags_for(m, verb))?;
    let spec = settings.view(&view.input(), view.importance.clone(), view.svg.clone())?;
    let env = match (&settings.shading.env, verb) {
        (EnvSource::File(p), Verb::Render) => Some(p.as_path()),
        _ => None,
    };
    pipeline::check_outputs(verb, &spec, env, &out.output, out.raw.as_deref())?;
    if verb == Verb::Render {
        settings.render_job(spec.clone())?.check()?;
    }
    let spec = spec.loaded()?;
    let engine = engine(cli)?;
    if verb == Verb::Render && settings.trace.enabled {
        engine.set_progress(stage_bar());
    }
    run_view(&engine, verb, &settings, spec, out, cli.verbose)
}

/// A bar for the long stages of one render (path tracing) on a terminal: it follows each
/// report and clears itself at the last.
fn stage_bar() -> Option<lightwarp::engine::Progress> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(0);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{msg} {bar:30} {percent}% {elapsed} eta {eta}")
    {
        bar.set_style(style);
    }
    Some(std::sync::Arc::new(move |stage: &str, done: u64, all: u64| {
        bar.set_length(all);
        bar.set_position(done);
        bar.set_message(stage.to_string());
        if done >= all {
            bar.finish_and_clear();
        }
    }))
}

/// One view of one input, as batch, turntable and bench run it.
struct ViewJob {
    verb: Verb,
    input: Input,
    importance: Option<PathBuf>,
    svg: Option<PathBuf>,
}

impl ViewJob {
    fn run(&self, engine: &Engine, s: &Settings, out: &Outputs, verbose: bool) -> Result<()> {
        let view = s.view(&self.input, self.importance.clone(), self.svg.clone())?;
        run_view(engine, self.verb, s, view, out, verbose)
    }
}

/// Runs `view` as `verb` into its files.
fn run_view(
    engine: &Engine,
    verb: Verb,
    s: &Settings,
    view: ViewSpec,
    out: &Outputs,
    verbose: bool,
) -> Result<()> {
    if verbose && verb == Verb::Curvature {
        eprintln!("lightwarp: analysis on the {:?}", view.device.resolve(engine));
    }
    for w in pipeline::write(engine, verb, s, view, &out.output, out.raw.as_deref())? {
        eprintln!("lightwarp: warning: {w}");
    }
    if verbose {
        eprintln!("lightwarp: wrote {}", out.output.display());
    }
    Ok(())
}

/// `lightwarp view`: settings as for `render` (a style for another verb starts the window
/// on that verb), the input read and checked before a window opens.
#[cfg(feature = "viewer")]
fn view(cli: &Cli, a: &args::ViewerArgs, m: &ArgMatches) -> Result<()> {
    let preset = a.view.style.as_deref().map(style::load).transpose()?;
    let verb = style::verb_for(Verb::Render, preset.as_ref());
    let settings =
        args::settings_for(verb, Settings::default(), preset.as_ref(), &a.view.set, &flags_for(m, verb))?;
    let spec = settings.view(&a.view.input(), None, None)?.loaded()?;
    if let Some(shot) = &a.screenshot {
        pipeline::check_output(shot, "png", &[])?;
    }
    lightwarp::viewer::run(lightwarp::viewer::ViewerOptions {
        backend: cli.backend.parse()?,
        input: spec.input,
        verb,
        settings,
        screenshot: a.screenshot.clone(),
        frames: a.frames,
        no_ui: a.no_ui,
    })
}

/// Without the `viewer` feature there is no window to open.
#[cfg(not(feature = "viewer"))]
fn view(_: &Cli, _: &args::ViewerArgs, _: &ArgMatches) -> Result<()> {
    Err(lightwarp::Error::Invalid(
        "this lightwarp was built without the viewer (cargo feature `viewer`)".into(),
    ))
}

/// Settings of one style for batch and turntable, whose own default picture size comes
/// first: then the preset, `--set` and the typed flags.
fn job_settings(m: &ArgMatches, preset: &style::Preset, sets: &[String], size: Size) -> Result<Settings> {
    let mut base = Settings::default();
    base.image.size = size;
    args::settings_for(preset.verb, base, Some(preset), sets, &flags_for(m, preset.verb))
}

/// `lightwarp batch`: every job's settings are made (and checked) before any work, then the
/// jobs run on one shared engine: no shader is compiled twice.
fn batch(cli: &Cli, b: &args::BatchArgs, m: &ArgMatches) -> Result<()> {
    if !matches!(b.ext.as_str(), "png" | "svg") {
        return Err(lightwarp::Error::Invalid(format!("--ext '{}': expected png or svg", b.ext)));
    }
    let inputs = lightwarp::batch::inputs(&b.inputs, b.manifest.as_deref())?;
    let styles = if b.style.is_empty() { vec!["glossy".to_string()] } else { b.style.clone() };
    let mut per_style = std::collections::HashMap::new();
    for name in &styles {
        let preset = style::load(name)?;
        let settings = job_settings(m, &preset, &b.set, Size(800, 600))?;
        per_style.insert(name.clone(), (preset.verb, settings));
    }
    let mut jobs = lightwarp::batch::jobs(&inputs, &styles, &b.outdir, &b.ext);
    lightwarp::batch::check_plan(&jobs)?;
    if let Some(sh) = &b.shard {
        let (k, n) = lightwarp::batch::parse_shard(sh)?;
        jobs = lightwarp::batch::shard(jobs, k, n);
    }
    let engine = engine(cli)?;
    for (_, s) in per_style.values() {
        engine.check_size(s.image.size.0, s.image.size.1)?;
    }
    std::fs::create_dir_all(&b.outdir).map_err(|e| lightwarp::Error::io(&b.outdir, e))?;
    let run_one = |job: &lightwarp::batch::BatchJob| -> Result<()> {
        let (verb, settings) = &per_style[&job.style];
        // Pictures are normal images, anything else a mesh.
        let input = if lightwarp::batch::is_normal_image(&job.input) {
            Input::NormalImage { normals: job.input.clone(), mask: None, albedo: None, depth: None }
        } else {
            Input::Mesh(job.input.clone())
        };
        let view = ViewJob { verb: *verb, input, importance: None, svg: None };
        view.run(&engine, settings, &Outputs { output: job.output.clone(), raw: None }, false)
    };
    let quiet = b.quiet;
    let progress = |i: usize, n: usize, o: &lightwarp::batch::Outcome| {
        if !quiet {
            let status = if o.result.is_ok() { "ok" } else { "FAILED" };
            eprintln!(
                "lightwarp: [{i}/{n}] {status} {} ({}) {:.2} s",
                o.job.input.display(),
                o.job.style,
                o.time.as_secs_f64()
            );
        }
    };
    let t = std::time::Instant::now();
    let outcomes = lightwarp::batch::run(&jobs, b.workers, &run_one, &progress);
    print!("{}", lightwarp::batch::summary(&outcomes, t.elapsed()));
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count();
    if failed > 0 {
        return Err(lightwarp::Error::JobsFailed { failed, total: outcomes.len() });
    }
    Ok(())
}

/// Progress for batch and turntable: a bar on a terminal, plain lines otherwise, nothing
/// with --quiet.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    quiet: bool,
}

impl Progress {
    fn new(total: usize, quiet: bool) -> Progress {
        use std::io::IsTerminal;
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) =
                indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed} eta {eta} {msg}")
            {
                b.set_style(style);
            }
            b
        });
        Progress { bar, quiet }
    }

    fn step(&self, line: &str) {
        match &self.bar {
            Some(b) => {
                b.set_message(line.to_string());
                b.inc(1);
            }
            None if !self.quiet => eprintln!("lightwarp: {line}"),
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// `bench --style`: whole frames of a preset (mesh load, G-buffer, analysis, shading,
/// stylize, lines, encoding and writing), median of `runs` after a warm-up, per size.
fn bench_style(engine: &Engine, name: &str, sizes: &[(u32, u32)], runs: usize) -> Result<()> {
    let preset = style::load(name)?;
    let dir = std::env::temp_dir().join(format!("lightwarp-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| lightwarp::Error::io(&dir, e))?;
    println!(
        "adapter: {}\nstyle {name}, built-in bunny, median of {runs} frames after a warm-up",
        engine.gpu.describe()
    );
    let job = ViewJob { verb: preset.verb, input: Input::BuiltIn, importance: None, svg: None };
    for &(w, h) in sizes {
        let mut settings = args::settings_for(preset.verb, Settings::default(), Some(&preset), &[], &[])?;
        settings.image.size = Size(w, h);
        let out = Outputs { output: dir.join("frame.png"), raw: None };
        let mut times = Vec::new();
        for run in 0..=runs {
            let t = std::time::Instant::now();
            job.run(engine, &settings, &out, false)?;
            if run > 0 {
                times.push(t.elapsed());
            }
        }
        times.sort();
        let m = times[times.len() / 2].as_secs_f64() * 1e3;
        println!("  {w}x{h}: {m:.1} ms per frame ({:.2} frames/s)", 1e3 / m);
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// `lightwarp turntable`: frames about the up axis, then the animation from them.
fn turntable(cli: &Cli, t: &args::TurntableArgs, m: &ArgMatches) -> Result<()> {
    if !(1..=3600).contains(&t.frames) {
        return Err(lightwarp::Error::Invalid(format!("--frames {} is out of range (1 to 3600)", t.frames)));
    }
    pipeline::check_output(&t.output, "png", &t.model.iter().map(|p| p.as_path()).collect::<Vec<_>>())?;
    let preset = style::load(&t.style)?;
    let mut settings = job_settings(m, &preset, &t.set, Size(480, 360))?;
    let start = settings.camera.azimuth;
    let engine = engine(cli)?;
    let input = t.model.clone().map_or(Input::BuiltIn, Input::Mesh);
    let job = ViewJob { verb: preset.verb, input, importance: None, svg: None };
    let stem = t.output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut frames = Vec::new();
    let bar = Progress::new(t.frames as usize, t.quiet);
    for i in 0..t.frames {
        let path = t.output.with_file_name(format!("{stem}_{:04}.png", i + 1));
        settings.camera.azimuth = start + 360.0 * i as f32 / t.frames as f32;
        job.run(&engine, &settings, &Outputs { output: path.clone(), raw: None }, false)?;
        bar.step(&format!("[{}/{}] {}", i + 1, t.frames, path.display()));
        frames.push(path);
    }
    bar.finish();
    let images = frames
        .iter()
        .map(|p| image::open(p).map(|i| i.to_rgba8()).map_err(|e| lightwarp::Error::input(p, e.to_string())))
        .collect::<Result<Vec<_>>>()?;
    lightwarp::export::write_atomic(&t.output, &lightwarp::export::encode_apng(&t.output, &images, t.fps)?)
}

fn styles(a: &args::StylesArgs) -> Result<()> {
    match (a.action.as_deref(), a.name.as_deref()) {
        (None, _) => {
            for p in style::list() {
                match p {
                    Ok(p) => println!("{:<14} {:<10} {}", p.name, p.verb.name(), p.description),
                    Err(e) => eprintln!("lightwarp: warning: {e}"),
                }
            }
            Ok(())
        }
        (Some("show"), Some(name)) => {
            print!("{}", style::load(name)?.to_toml());
            Ok(())
        }
        _ => Err(lightwarp::Error::Invalid("usage: lightwarp styles [show NAME]".into())),
    }
}
