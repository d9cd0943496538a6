//! The `lightwarp` binary: parses arguments and calls the library. Exit codes: 0 success,
//! 2 a usage, input or device error (one line on stderr naming the file and the problem).

mod args;

use args::{Cli, Command};
use clap::Parser;
use lightwarp::{bench, pipeline, Engine, Result};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lightwarp: error: {e}");
            ExitCode::from(2)
        }
    }
}

fn engine(cli: &Cli) -> Result<Engine> {
    let engine = Engine::new(args::backend(&cli.backend)?)?;
    if cli.verbose {
        eprintln!("lightwarp: adapter {}", engine.gpu.describe());
    }
    Ok(engine)
}

fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Curvature(a) => {
            let job = a.job()?;
            let engine = engine(cli)?;
            if cli.verbose {
                eprintln!("lightwarp: analysis on the {:?}", job.view.device.resolve(&engine));
            }
            pipeline::curvature(&engine, &job)?;
            if cli.verbose {
                eprintln!("lightwarp: wrote {}", job.output.display());
            }
            Ok(())
        }
        Command::Render(a) => {
            let job = a.job()?;
            let engine = engine(cli)?;
            for w in pipeline::render(&engine, &job)? {
                eprintln!("lightwarp: warning: {w}");
            }
            if cli.verbose {
                eprintln!("lightwarp: wrote {}", job.output.display());
            }
            Ok(())
        }
        Command::Lines(a) => {
            let view = a.view.spec()?;
            let engine = engine(cli)?;
            pipeline::lines_only(&engine, &view, &a.output)
        }
        Command::Quantize(a) => {
            let q = a.quantize.params(true)?.expect("forced");
            let engine = engine(cli)?;
            pipeline::quantize_file(&engine, &a.input, &a.output, &q)
        }
        Command::Info => {
            let engine = engine(cli)?;
            print!("{}", lightwarp::gpu::context::report(&engine.gpu));
            Ok(())
        }
        Command::Bench(b) => {
            let sizes = b.sizes.split(',').map(args::parse_size).collect::<Result<Vec<_>>>()?;
            let engine = engine(cli)?;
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
