//! The `lightwarp` binary: parses arguments and calls the library. Exit codes: 0 success,
//! 2 a usage, input or device error (one line on stderr naming the file and the problem).

mod args;

use args::{Cli, Command};
use clap::{CommandFactory, FromArgMatches};
use lightwarp::{bench, pipeline, style, Engine, Result};
use std::process::ExitCode;

fn main() -> ExitCode {
    lightwarp::gpu::context::quiet_mesa_wsi();
    let argv = match with_style(std::env::args().collect()) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("lightwarp: error: {e}");
            return ExitCode::from(2);
        }
    };
    let cmd = Cli::command().mut_subcommands(|c| c.args_override_self(true));
    let cli = match cmd.try_get_matches_from(argv).and_then(|m| Cli::from_arg_matches(&m)) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    // Ctrl-C: no partial output (outputs only ever appear by rename), no stray temporary file.
    let _ = ctrlc::set_handler(|| {
        lightwarp::export::remove_pending();
        std::process::exit(130);
    });
    // RUST_LOG picks what is logged; -v means info from lightwarp.
    let default = if cli.verbose { "lightwarp=info" } else { "warn" };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(default))
        .format_target(false)
        .init();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lightwarp: error: {e}");
            // A batch that ran but lost jobs is 1; usage, input and device errors are 2.
            let batch_failed =
                matches!(cli.command, Command::Batch(_)) && e.to_string().contains("jobs failed");
            ExitCode::from(if batch_failed { 1 } else { 2 })
        }
    }
}

/// Expands `--style NAME` into the preset's options, then `--set` overrides, placed right
/// after the verb, so that options typed on the command line come last and win. A `render`
/// with a preset for another verb (curvature, lines) runs that verb.
fn with_style(argv: Vec<String>) -> Result<Vec<String>> {
    let Some(v) = argv.iter().position(|a| style::VERBS.contains(&a.as_str())) else { return Ok(argv) };
    let value_of = |name: &str| -> Vec<String> {
        let mut out = Vec::new();
        for (i, a) in argv.iter().enumerate().skip(v + 1) {
            if a == name {
                out.extend(argv.get(i + 1).cloned());
            } else if let Some(x) = a.strip_prefix(&format!("{name}=")) {
                out.push(x.to_string());
            }
        }
        out
    };
    let styles = value_of("--style");
    let sets = value_of("--set");
    if styles.is_empty() && sets.is_empty() {
        return Ok(argv);
    }
    let mut verb = argv[v].clone();
    let mut inserted = Vec::new();
    if let Some(name) = styles.last() {
        let preset = style::load(name)?;
        if preset.verb != verb {
            if verb != "render" {
                return Err(lightwarp::Error::Invalid(format!(
                    "style '{}' is for `lightwarp {}`, not `{verb}`",
                    preset.name, preset.verb
                )));
            }
            verb = preset.verb.clone();
        }
        inserted.extend(preset.args());
    }
    inserted.extend(style::set_args(&sets)?);
    let mut out: Vec<String> = argv[..v].to_vec();
    out.push(verb);
    out.extend(inserted);
    out.extend(argv[v + 1..].iter().cloned());
    Ok(out)
}

fn engine(cli: &Cli) -> Result<Engine> {
    use std::io::IsTerminal;
    if cli.verbose || std::io::stderr().is_terminal() {
        // Software adapters compile shaders at the first frame: say so, or it looks like a hang.
        eprintln!("lightwarp: opening the GPU and preparing pipelines (the first frame compiles shaders)…");
    }
    let engine = Engine::new(args::backend(&cli.backend)?)?;
    if cli.verbose {
        eprintln!("lightwarp: adapter {}", engine.gpu.describe());
    }
    Ok(engine)
}

fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Curvature(_) | Command::Render(_) | Command::Lines(_) => {
            let engine = engine(cli)?;
            render_verb(&engine, &cli.command, cli.verbose)
        }
        Command::Batch(b) => batch(cli, b),
        Command::Turntable(t) => turntable(cli, t),
        Command::Quantize(a) => {
            let q = a.quantize.params(true)?.expect("forced");
            let engine = engine(cli)?;
            pipeline::quantize_file(&engine, &a.input, &a.output, &q)
        }
        Command::Styles(a) => styles(a),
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

/// The rendering verbs, on an engine that may serve many jobs.
fn render_verb(engine: &Engine, command: &Command, verbose: bool) -> Result<()> {
    match command {
        Command::Curvature(a) => {
            let job = a.job()?;
            if verbose {
                eprintln!("lightwarp: analysis on the {:?}", job.view.device.resolve(engine));
            }
            pipeline::curvature(engine, &job)?;
            if verbose {
                eprintln!("lightwarp: wrote {}", job.output.display());
            }
            Ok(())
        }
        Command::Render(a) => {
            let job = a.job()?;
            for w in pipeline::render(engine, &job)? {
                eprintln!("lightwarp: warning: {w}");
            }
            if verbose {
                eprintln!("lightwarp: wrote {}", job.output.display());
            }
            Ok(())
        }
        Command::Lines(a) => pipeline::lines_only(engine, &a.view.spec()?, &a.output),
        _ => Err(lightwarp::Error::Invalid("not a rendering verb".into())),
    }
}

/// `lightwarp batch`: every job is parsed like a command line of its own (so styles and
/// `--set` mean the same), on one shared engine: no shader is compiled twice.
fn batch(cli: &Cli, b: &args::BatchArgs) -> Result<()> {
    let inputs = lightwarp::batch::inputs(&b.inputs, b.manifest.as_deref())?;
    let styles = if b.style.is_empty() { vec!["glossy".to_string()] } else { b.style.clone() };
    for s in &styles {
        style::load(s)?; // a bad style fails the batch before any work
    }
    let mut jobs = lightwarp::batch::jobs(&inputs, &styles, &b.outdir, &b.ext);
    if let Some(sh) = &b.shard {
        let (k, n) = lightwarp::batch::parse_shard(sh)?;
        jobs = lightwarp::batch::shard(jobs, k, n);
    }
    std::fs::create_dir_all(&b.outdir).map_err(|e| lightwarp::Error::io(&b.outdir, e))?;
    let engine = engine(cli)?;
    let run_one = |job: &lightwarp::batch::BatchJob| -> Result<()> {
        let mut extra = vec!["--size".to_string(), b.size.clone()];
        for s in &b.set {
            extra.extend(["--set".to_string(), s.clone()]);
        }
        // Pictures are normal images, anything else a mesh.
        let model = if lightwarp::batch::is_normal_image(&job.input) {
            extra.extend(["--normals".to_string(), job.input.to_string_lossy().into_owned()]);
            extra.extend([
                "--normal-encoding".to_string(),
                b.normal_encoding.clone(),
                "--green".into(),
                b.green.clone(),
            ]);
            None
        } else {
            Some(job.input.as_path())
        };
        render_one(&engine, model, &job.style, &job.output, &extra)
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
    if outcomes.iter().any(|o| o.result.is_err()) {
        return Err(lightwarp::Error::Invalid(format!(
            "{} of {} jobs failed",
            outcomes.iter().filter(|o| o.result.is_err()).count(),
            outcomes.len()
        )));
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

/// One `render MODEL --style STYLE -o OUTPUT EXTRA…`, parsed as a command line (so a job
/// means exactly what it would typed), run on a shared engine.
fn render_one(
    engine: &Engine,
    model: Option<&std::path::Path>,
    style_name: &str,
    output: &std::path::Path,
    extra: &[String],
) -> Result<()> {
    let mut argv: Vec<String> = ["lightwarp", "render"].map(String::from).to_vec();
    argv.extend(model.map(|m| m.to_string_lossy().into_owned()));
    argv.extend([
        "--style".to_string(),
        style_name.to_string(),
        "-o".into(),
        output.to_string_lossy().into_owned(),
    ]);
    argv.extend(extra.iter().cloned());
    let argv = with_style(argv)?;
    let cmd = Cli::command().mut_subcommands(|c| c.args_override_self(true));
    let parsed = cmd.try_get_matches_from(argv).and_then(|m| Cli::from_arg_matches(&m)).map_err(|e| {
        lightwarp::Error::Invalid(e.to_string().lines().next().unwrap_or("bad options").to_string())
    })?;
    render_verb(engine, &parsed.command, false)
}

/// `bench --style`: whole frames of a preset (mesh load, G-buffer, analysis, shading,
/// stylize, lines, encoding and writing), median of `runs` after a warm-up, per size.
fn bench_style(engine: &Engine, name: &str, sizes: &[(u32, u32)], runs: usize) -> Result<()> {
    style::load(name)?;
    let dir = std::env::temp_dir().join(format!("lightwarp-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| lightwarp::Error::io(&dir, e))?;
    println!(
        "adapter: {}\nstyle {name}, built-in bunny, median of {runs} frames after a warm-up",
        engine.gpu.describe()
    );
    for &(w, h) in sizes {
        let out = dir.join("frame.png");
        let extra = vec!["--size".to_string(), format!("{w}x{h}")];
        let mut times = Vec::new();
        for run in 0..=runs {
            let t = std::time::Instant::now();
            render_one(engine, None, name, &out, &extra)?;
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
fn turntable(cli: &Cli, t: &args::TurntableArgs) -> Result<()> {
    if !(1..=3600).contains(&t.frames) {
        return Err(lightwarp::Error::Invalid(format!("--frames {} is out of range (1 to 3600)", t.frames)));
    }
    pipeline::check_output(&t.output, "png", &t.model.iter().map(|p| p.as_path()).collect::<Vec<_>>())?;
    style::load(&t.style)?;
    let engine = engine(cli)?;
    let stem = t.output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut frames = Vec::new();
    let bar = Progress::new(t.frames as usize, t.quiet);
    for i in 0..t.frames {
        let path = t.output.with_file_name(format!("{stem}_{:04}.png", i + 1));
        let azimuth = t.azimuth + 360.0 * i as f32 / t.frames as f32;
        let mut extra = vec!["--size".to_string(), t.size.clone(), format!("--azimuth={azimuth}")];
        extra.extend(t.set.iter().flat_map(|s| ["--set".to_string(), s.clone()]));
        render_one(&engine, t.model.as_deref(), &t.style, &path, &extra)?;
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
                    Ok(p) => println!("{:<14} {:<10} {}", p.name, p.verb, p.description),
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
