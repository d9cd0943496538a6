//! **batch**: many inputs crossed with many styles, rendered on one device, going on past
//! failures, with a summary. `--shard K/N` takes the K-th of N fixed, contiguous slices of
//! the job list, so a cluster scheduler (Slurm job arrays, Kubernetes indexed Jobs) can
//! spread one batch over machines: every shard computes the same list and takes its part.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// One picture to make.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchJob {
    /// The model, or a normal image.
    pub input: PathBuf,
    /// The style preset.
    pub style: String,
    /// Where the picture goes.
    pub output: PathBuf,
}

/// How one job went.
#[derive(Debug)]
pub struct Outcome {
    /// The job.
    pub job: BatchJob,
    /// Ok, or the one-line error.
    pub result: std::result::Result<(), String>,
    /// Wall time.
    pub time: Duration,
}

/// Inputs from glob patterns (a plain path is a pattern matching itself) and an optional
/// manifest (one path per line, `#` comments), in order, without duplicates.
pub fn inputs(patterns: &[String], manifest: Option<&Path>) -> Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = Vec::new();
    let mut push = |p: PathBuf| {
        if !out.contains(&p) {
            out.push(p);
        }
    };
    for pat in patterns {
        let matches =
            glob::glob(pat).map_err(|e| Error::Invalid(format!("batch: bad pattern '{pat}': {e}")))?;
        let mut found: Vec<PathBuf> = matches.flatten().collect();
        if found.is_empty() {
            // Not a pattern that matched: keep it, so the job reports the missing file.
            found.push(PathBuf::from(pat));
        }
        found.sort();
        found.into_iter().for_each(&mut push);
    }
    if let Some(m) = manifest {
        let text = crate::files::read_text(m)?;
        let base = m.parent().unwrap_or(Path::new(""));
        for line in text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')) {
            let p = Path::new(line);
            push(if p.is_absolute() { p.to_path_buf() } else { base.join(p) });
        }
    }
    if out.is_empty() {
        return Err(Error::Invalid("batch: no inputs (give files, glob patterns or --manifest)".into()));
    }
    Ok(out)
}

/// Whether a batch input is a normal image (by extension) rather than a mesh.
pub fn is_normal_image(path: &Path) -> bool {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    matches!(ext.as_str(), "png" | "webp" | "exr")
}

/// Every input crossed with every style, named `OUTDIR/STEM-STYLE.EXT`.
pub fn jobs(inputs: &[PathBuf], styles: &[String], outdir: &Path, ext: &str) -> Vec<BatchJob> {
    let mut out = Vec::new();
    for input in inputs {
        let stem =
            input.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "model".into());
        for style in styles {
            let style_stem =
                Path::new(style).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let output = outdir.join(format!("{stem}-{style_stem}.{ext}"));
            out.push(BatchJob { input: input.clone(), style: style.clone(), output });
        }
    }
    out
}

/// Refuses a plan that would lose data, before any job runs: an output that is one of the
/// inputs (`batch 'dir/*.png' -o dir` could write `a-curvature.png` over an input of that
/// name), or two jobs writing one file (`a/model.obj` and `b/model.obj` both make
/// `model-STYLE.png`). The whole list is checked, so shards of it never collide either.
pub fn check_plan(jobs: &[BatchJob]) -> Result<()> {
    let inputs: std::collections::HashMap<PathBuf, &Path> =
        jobs.iter().map(|j| (resolved(&j.input), j.input.as_path())).collect();
    let mut planned: std::collections::HashMap<PathBuf, &BatchJob> = std::collections::HashMap::new();
    for job in jobs {
        let out = resolved(&job.output);
        if let Some(input) = inputs.get(&out) {
            return Err(Error::input(
                &job.output,
                format!(
                    "would overwrite the input {} (write the batch into another folder)",
                    input.display()
                ),
            ));
        }
        if let Some(first) = planned.insert(out, job) {
            return Err(Error::input(
                &job.output,
                format!(
                    "{} ({}) and {} ({}) would both write it (inputs with the same name: batch them into different folders)",
                    first.input.display(),
                    first.style,
                    job.input.display(),
                    job.style
                ),
            ));
        }
    }
    Ok(())
}

/// A path made absolute and free of `.`/`..` and links where its folder exists, so that two
/// spellings of one file compare equal.
fn resolved(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    match (p.parent().map(std::fs::canonicalize), p.file_name()) {
        (Some(Ok(dir)), Some(name)) => dir.join(name),
        _ => std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()),
    }
}

/// Parses "K/N" (1-based K).
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || Error::Invalid(format!("--shard '{s}': expected K/N with 1 <= K <= N"));
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The K-th (1-based) of N contiguous slices of `jobs`; slices differ in size by at most one.
pub fn shard(jobs: Vec<BatchJob>, k: usize, n: usize) -> Vec<BatchJob> {
    let len = jobs.len();
    let (start, end) = ((k - 1) * len / n, k * len / n);
    jobs.into_iter().skip(start).take(end - start).collect()
}

/// Runs every job with `workers` threads sharing `run_one`; `progress` hears of each job as
/// it ends (index, total, outcome). Failures do not stop the batch.
pub fn run(
    jobs: &[BatchJob],
    workers: usize,
    run_one: &(dyn Fn(&BatchJob) -> Result<()> + Sync),
    progress: &(dyn Fn(usize, usize, &Outcome) + Sync),
) -> Vec<Outcome> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Outcome)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers.max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(job) = jobs.get(i) else { break };
                let t = Instant::now();
                // A job that panics (a bug) fails alone: the batch reports it and goes on.
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_one(job)))
                    .unwrap_or_else(|panic| {
                        Err(Error::Invalid(format!("internal error: {}", panic_message(&panic))))
                    })
                    .map_err(|e| e.to_string());
                let outcome = Outcome { job: job.clone(), result, time: t.elapsed() };
                progress(done.fetch_add(1, Ordering::SeqCst) + 1, jobs.len(), &outcome);
                results.lock().unwrap_or_else(|p| p.into_inner()).push((i, outcome));
            });
        }
    });
    let mut out = results.into_inner().unwrap_or_else(|p| p.into_inner());
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, o)| o).collect()
}

/// The message a panic carried.
fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

/// The closing table: one row per job, then totals and throughput.
pub fn summary(outcomes: &[Outcome], wall: Duration) -> String {
    let mut s =
        format!("{:<6} {:>8}  {:<28} {:<12} {}\n", "status", "seconds", "input", "style", "output / error");
    for o in outcomes {
        let input = o.job.input.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let (status, detail) = match &o.result {
            Ok(()) => ("ok", o.job.output.display().to_string()),
            Err(e) => ("FAILED", e.clone()),
        };
        s.push_str(&format!(
            "{status:<6} {:>8.2}  {input:<28} {:<12} {detail}\n",
            o.time.as_secs_f64(),
            o.job.style
        ));
    }
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count();
    let secs = wall.as_secs_f64().max(1e-9);
    s.push_str(&format!(
        "{} jobs, {} ok, {failed} failed in {secs:.2} s ({:.2} frames/s)\n",
        outcomes.len(),
        outcomes.len() - failed,
        (outcomes.len() - failed) as f64 / secs
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_that_panics_fails_alone_and_the_batch_goes_on() {
        let jobs: Vec<BatchJob> = (0..5)
            .map(|i| BatchJob {
                input: format!("m{i}.obj").into(),
                style: "s".into(),
                output: format!("o{i}.png").into(),
            })
            .collect();
        let run_one = |job: &BatchJob| -> Result<()> {
            if job.input == Path::new("m2.obj") {
                panic!("a bug in one job");
            }
            Ok(())
        };
        let outcomes = run(&jobs, 2, &run_one, &|_, _, _| {});
        assert_eq!(outcomes.len(), 5, "every job ran");
        let failed: Vec<&Outcome> = outcomes.iter().filter(|o| o.result.is_err()).collect();
        assert_eq!(failed.len(), 1);
        assert!(failed[0].result.as_ref().unwrap_err().contains("a bug in one job"));
    }
}
