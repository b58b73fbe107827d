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

/// Runs the jobs, each recorded into `--rrd-all DIR` when asked.
fn run_jobs_cli(args: &Args, jobs: &[Job], progress: &Progress) -> anyhow::Result<Vec<BatchEntry>> {
    let tick = || progress.tick();
    Ok(match &args.rrd_all {
        None => grasplab::trial::run_jobs(jobs, !args.sequential, &tick),
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let options = RecordOptions {
                every_k_steps: args.rrd_every,
            };
            grasplab::record::record_jobs(jobs, dir, options, !args.sequential, &tick)
        }
    })
}

/// The jobs of `models`, each in its loop modes, --trials seeds each.
fn jobs<'m>(args: &Args, models: &'m [Model]) -> Vec<Job<'m>> {
    let mut jobs = Vec::new();
    for model in models {
        let seed = args.seed.unwrap_or(model.seed);
        for mode in args.modes(model) {
            let run = RunConfig::of(model).with_loop(mode);
            for i in 0..args.trials {
                jobs.push(Job {
                    model,
                    run: run.with_seed(seed.wrapping_add(i)),
                });
            }
        }
    }
    jobs
}

pub fn run_batch_cli(
    args: &Args,
    models: &[Model],
    out: &mut impl std::io::Write,
) -> anyhow::Result<()> {
    let jobs = jobs(args, models);
    let label = if models.len() == 1 {
        models[0].name.clone()
    } else {
        format!("{} scenes", models.len())
    };
    let progress = Progress::new(jobs.len() as u64, label.clone());
    let start = std::time::Instant::now();
    let entries = run_jobs_cli(args, &jobs, &progress)?;
    progress.bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    // Per scene, then (with several scenes) the suite.
    let mut report = |dir: PathBuf,
                      models: &[&Model],
                      label: &str,
                      entries: &[BatchEntry]|
     -> anyhow::Result<()> {
        let group_of = |scene: &str| {
            models
                .iter()
                .find(|m| m.name == scene)
                .and_then(|m| m.group.clone())
                .unwrap_or_else(|| scene.to_string())
        };
        let summary = grasplab::stats::summarise_by(entries, group_of);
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
        let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("out"));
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
    if let Some(bad) = sigmas
        .iter()
        .find(|s| !(s.is_finite() && (0.0..=50.0).contains(*s)))
    {
        anyhow::bail!("--sweep: positioning σ must lie in [0, 50] mm, got {bad}");
    }
    let modes = match args.loop_mode {
        Some(LoopArg::Open) => vec![LoopMode::Open],
        Some(LoopArg::Closed) => vec![LoopMode::Closed],
        _ => vec![LoopMode::Open, LoopMode::Closed],
    };
    let sweep = grasplab::trial::sweep_jobs(models, sigmas, &modes, args.seed, args.trials);
    let jobs: Vec<Job> = sweep.iter().map(|s| s.job).collect();
    let progress = Progress::new(jobs.len() as u64, "sweep".into());
    let start = std::time::Instant::now();
    let entries = run_jobs_cli(args, &jobs, &progress)?;
    progress.bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let points = grasplab::stats::sweep_points(&sweep, &entries, sigmas, &modes);
    for p in &points {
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
    let dir = match (&args.out, models) {
        (Some(d), _) => d.clone(),
        (None, [m]) => PathBuf::from("out").join(&m.name),
        (None, _) => PathBuf::from("out"),
    };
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
    let (csv, png) = grasplab::report::write_sweep(&dir, &title, &points)?;
    writeln!(
        out,
        "  sweep: {}  plot: {}  ({} trials in {:.1} s wall)",
        csv.display(),
        png.display(),
        entries.len(),
        wall
    )?;
    Ok(())
}
