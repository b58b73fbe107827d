//! Batches, several scenes and sweeps: jobs, progress, per-scene and suite reports.

use std::path::PathBuf;

use anyhow::Context as _;
use grasplab::model::Model;
use grasplab::record::RecordOptions;
use grasplab::trial::{BatchEntry, Job, LoopMode, RunConfig};

use crate::args::{Args, LoopArg};
use crate::out_dir;

/// Progress for `total` trials: a bar on a terminal, a line every 10 % otherwise.
struct Progress {
    bar: indicatif::ProgressBar,
    done: std::sync::atomic::AtomicU64,
    total: u64,
    plain: bool,
    label: String,
}

impl Progress {
    fn new(total: u64, label: String) -> Self {
        use std::io::IsTerminal as _;
        let terminal = std::io::stderr().is_terminal();
        let bar = if terminal {
            indicatif::ProgressBar::new(total)
        } else {
            indicatif::ProgressBar::hidden()
        };
        Self {
            bar,
            done: std::sync::atomic::AtomicU64::new(0),
            total,
            plain: !terminal,
            label,
        }
    }

    fn tick(&self) {
        self.bar.inc(1);
        let k = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let step = (self.total / 10).max(1);
        if self.plain && (k.is_multiple_of(step) || k == self.total) {
            eprintln!("{}: {k}/{} trials", self.label, self.total);
        }
    }
}

/// Runs `count` jobs made on demand by `job_at`, each recorded into `--rrd-all DIR` when
/// asked (the directory was checked writable before any trial).
fn run_jobs_cli<'m>(
    args: &Args,
    count: usize,
    job_at: &(dyn Fn(usize) -> Job<'m> + Sync),
    progress: &Progress,
) -> Vec<BatchEntry> {
    let tick = || progress.tick();
    let parallel = !args.sequential;
    match &args.rrd_all {
        None => grasplab::trial::map_job_indices(count, job_at, parallel, &tick, BatchEntry::run),
        Some(dir) => {
            let options = RecordOptions {
                every_k_steps: args.rrd_every,
            };
            grasplab::trial::map_job_indices(count, job_at, parallel, &tick, |job| {
                grasplab::record::record_job(job, dir, options)
            })
        }
    }
}

/// The jobs of `models`, each in its loop modes, --trials seeds each, made on demand: their
/// count and job `i` (a few bytes each, but never listed, whatever --trials is).
fn jobs<'m>(args: &Args, models: &'m [Model]) -> (usize, impl Fn(usize) -> Job<'m> + Sync) {
    let runs: Vec<(&Model, RunConfig, u64)> = models
        .iter()
        .flat_map(|model| {
            let seed = args.seed.unwrap_or(model.seed);
            args.modes(model)
                .into_iter()
                .map(move |mode| (model, RunConfig::of(model).with_loop(mode), seed))
        })
        .collect();
    let trials = args.trials as usize;
    let count = runs.len() * trials;
    (count, move |i: usize| {
        let (model, run, seed) = runs[i / trials];
        Job {
            model,
            run: run.with_seed(seed.wrapping_add((i % trials) as u64)),
        }
    })
}

pub fn run_batch_cli(
    args: &Args,
    models: &[Model],
    out: &mut impl std::io::Write,
) -> anyhow::Result<()> {
    let (count, job_at) = jobs(args, models);
    let label = if models.len() == 1 {
        models[0].name.clone()
    } else {
        format!("{} scenes", models.len())
    };
    let progress = Progress::new(count as u64, label.clone());
    let start = std::time::Instant::now();
    let entries = run_jobs_cli(args, count, &job_at, &progress);
    progress.bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    // Per scene, then (with several scenes) the suite.
    let mut report = |dir: PathBuf,
                      models: &[&Model],
                      label: &str,
                      entries: &[BatchEntry]|
     -> anyhow::Result<()> {
        let summary = grasplab::stats::summarise_by(entries, group_of(models.iter().copied()));
        let seed = args.seed.unwrap_or(models[0].seed);
        let (json, csv) =
            grasplab::report::write_batch_results(&dir, models, seed, entries, &summary)
                .with_context(|| format!("writing the results of {label}"))?;
        write!(
            out,
            "{}",
            grasplab::report::batch_summary_text(label, &summary)
        )?;
        writeln!(
            out,
            "  results: {}  trials: {}",
            json.display(),
            csv.display()
        )?;
        if let [m] = models {
            for note in &m.object.asset.notes {
                writeln!(out, "  object: {note}")?;
            }
        }
        Ok(())
    };
    for m in models {
        let of: Vec<_> = entries
            .iter()
            .filter(|e| e.scene() == m.name)
            .cloned()
            .collect();
        report(out_dir(args, m), &[m], &m.name, &of)?;
    }
    if models.len() > 1 {
        let dir = suite_dir(args);
        let refs: Vec<&Model> = models.iter().collect();
        report(dir, &refs, "suite", &entries)?;
    }
    writeln!(
        out,
        "{} trials in {:.2} s wall ({:.1} trials/s)",
        entries.len(),
        wall,
        entries.len() as f64 / wall.max(1e-9)
    )?;
    Ok(())
}

pub fn run_sweep(
    args: &Args,
    models: &[Model],
    sigmas: &[f64],
    out: &mut impl std::io::Write,
) -> anyhow::Result<()> {
    let modes = sweep_modes(args);
    let sweep = grasplab::trial::sweep_jobs(models, sigmas, &modes, args.seed, args.trials);
    let job_at = |i: usize| sweep[i].job;
    let progress = Progress::new(sweep.len() as u64, "sweep".into());
    let start = std::time::Instant::now();
    let entries = run_jobs_cli(args, sweep.len(), &job_at, &progress);
    progress.bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let by_sigma = grasplab::stats::entries_by_sigma(&sweep, &entries, sigmas);
    let summaries = grasplab::stats::sweep_summaries(sigmas, &by_sigma, group_of(models.iter()));
    let points = grasplab::stats::sweep_points(&summaries);
    for p in points.iter().filter(|p| p.group.is_none()) {
        writeln!(
            out,
            "σ = {} mm, {} loop: held {}/{} = {:.1} % (95 % CI {:.1}-{:.1} %); |tangential error| {:.2} -> {:.2} mm",
            p.finger_sigma_mm,
            p.loop_mode.as_str(),
            p.held,
            p.trials,
            100.0 * p.success_rate,
            100.0 * p.ci95.0,
            100.0 * p.ci95.1,
            p.mean_tangential_error_mm.0,
            p.mean_tangential_error_mm.1
        )?;
    }
    let dir = sweep_dir(args, models);
    let names: Vec<&str> = models.iter().map(|m| m.name.as_str()).collect();
    let what = if names.len() <= 2 {
        names.join(", ")
    } else {
        format!("{} scenes", names.len())
    };
    let title = format!(
        "{what}: {} trials per point ({} seeds each)",
        args.trials * models.len() as u64,
        args.trials
    );
    let files = grasplab::report::write_sweep(&dir, &title, &summaries, &by_sigma)?;
    for s in &summaries {
        if let Some(c) = &s.summary.comparison {
            writeln!(
                out,
                "σ = {} mm: same outcome in both loops on {}/{} pairs; {} held only closed, {} only open (McNemar one-sided p = {:.2e})",
                s.finger_sigma_mm,
                c.pairs - c.only_closed_held - c.only_open_held,
                c.pairs,
                c.only_closed_held,
                c.only_open_held,
                c.mcnemar_p_one_sided
            )?;
        }
    }
    writeln!(
        out,
        "  sweep: {}  plot: {}{}, causes {}, prediction {}  summary: {}  trials: {}  \
         ({} trials in {:.1} s wall)",
        files.csv.display(),
        files.png.display(),
        files
            .groups_png
            .as_ref()
            .map_or(String::new(), |p| format!(", per group {}", p.display())),
        files.causes_png.display(),
        files.confusion_png.display(),
        files.json.display(),
        files.trials_csv.display(),
        entries.len(),
        wall
    )?;
    Ok(())
}

/// The group of each scene (its `group` key, else the scene alone), for the summaries.
fn group_of<'a>(models: impl Iterator<Item = &'a Model>) -> impl Fn(&str) -> String + 'a {
    let groups: std::collections::HashMap<&str, &str> = models
        .filter_map(|m| Some((m.name.as_str(), m.group.as_deref()?)))
        .collect();
    move |scene| groups.get(scene).copied().unwrap_or(scene).to_string()
}

/// Where a run of several scenes writes the suite's files.
pub fn suite_dir(args: &Args) -> PathBuf {
    args.out.clone().unwrap_or_else(|| PathBuf::from("out"))
}

/// Where a sweep writes `sweep.csv` and `sweep.png`.
pub fn sweep_dir(args: &Args, models: &[Model]) -> PathBuf {
    match (&args.out, models) {
        (Some(d), _) => d.clone(),
        (None, [m]) => PathBuf::from("out").join(&m.name),
        (None, _) => PathBuf::from("out"),
    }
}

/// The modes a sweep runs.
pub fn sweep_modes(args: &Args) -> Vec<LoopMode> {
    match args.loop_mode {
        Some(LoopArg::Open) => vec![LoopMode::Open],
        Some(LoopArg::Closed) => vec![LoopMode::Closed],
        _ => vec![LoopMode::Open, LoopMode::Closed],
    }
}
