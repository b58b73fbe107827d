//! Batches, several scenes and sweeps: jobs, progress, per-scene and suite reports.

use std::path::PathBuf;

use anyhow::Context as _;
use grasplab::model::Model;
use grasplab::record::RecordOptions;
use grasplab::runs::{Finished, Modes, Run, RunSpec, SweepReport};
use grasplab::trial::BatchEntry;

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

/// The run the arguments ask for over `models`.
pub fn run_spec(args: &Args) -> RunSpec {
    RunSpec {
        trials: args.trials,
        seed: args.seed,
        modes: match args.loop_mode {
            None => Modes::Scene,
            Some(LoopArg::Open) => Modes::Open,
            Some(LoopArg::Closed) => Modes::Closed,
            Some(LoopArg::Both) => Modes::Both,
        },
        sweep_mm: args.sweep.as_ref().map(|s| s.0.clone()),
    }
}

/// Where a run of `models` keeps its journal and writes its files: the scene's output
/// directory for one scene, the suite's for several (a sweep's: [`sweep_dir`]).
pub fn run_root(args: &Args, models: &[Model]) -> PathBuf {
    if args.sweep.is_some() {
        return sweep_dir(args, models);
    }
    match models {
        [m] => out_dir(args, m),
        _ => suite_dir(args),
    }
}

/// Runs the batch or sweep the arguments ask for: the jobs still to do (all, or those a
/// `--resume`d journal lacks; this `--shard`'s only) run and go to the journal as each
/// finishes; then, unless this is one shard, the final files are made from the journal.
pub fn run_journalled(
    args: &Args,
    models: &[Model],
    out: &mut impl std::io::Write,
) -> anyhow::Result<()> {
    let run = Run::new(models, &run_spec(args));
    let root = run_root(args, models);
    let prepared = grasplab::runs::prepare(&root, &run.shape, args.shard, args.resume)?;
    let label = if args.sweep.is_some() {
        "sweep".to_string()
    } else if let [m] = models {
        m.name.clone()
    } else {
        format!("{} scenes", models.len())
    };
    if prepared.done > 0 {
        writeln!(
            out,
            "resuming {}: {} trials already done, {} to run",
            prepared.writer.path().display(),
            prepared.done,
            prepared.pending.len()
        )?;
    }
    let progress = Progress::new(prepared.pending.len() as u64, label);
    let tick = || progress.tick();
    let parallel = !args.sequential;
    let start = std::time::Instant::now();
    let pending = &prepared.pending;
    let journal = &prepared.writer;
    match &args.rrd_all {
        None => {
            grasplab::runs::run_into(&run, pending, journal, parallel, &tick, BatchEntry::run)?;
        }
        Some(dir) => {
            let options = RecordOptions {
                every_k_steps: args.rrd_every,
            };
            grasplab::runs::run_into(&run, pending, journal, parallel, &tick, |job| {
                grasplab::record::record_job(job, dir, options)
            })?;
        }
    }
    progress.bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let ran = pending.len();
    if let Some(shard) = args.shard {
        writeln!(
            out,
            "shard {shard}: {ran} trials in {wall:.2} s wall; journal: {}\n  merge the shards' \
             directories with `sim merge OUT DIR...`",
            journal.path().display()
        )?;
        return Ok(());
    }
    let journal_path = journal.path().to_path_buf();
    let finished = grasplab::runs::finish(&root, &[journal_path])
        .with_context(|| format!("writing the results into {}", root.display()))?;
    print_finished(&finished, out)?;
    writeln!(
        out,
        "{ran} trials in {wall:.2} s wall ({:.1} trials/s)",
        ran as f64 / wall.max(1e-9)
    )?;
    Ok(())
}

/// What the final files say, for people.
pub fn print_finished(finished: &Finished, out: &mut impl std::io::Write) -> anyhow::Result<()> {
    match finished {
        Finished::Batch(reports) => {
            for r in reports {
                write!(
                    out,
                    "{}",
                    grasplab::report::batch_summary_text(&r.label, &r.summary)
                )?;
                writeln!(
                    out,
                    "  results: {}  trials: {}",
                    r.json.display(),
                    r.csv.display()
                )?;
                for note in &r.object_notes {
                    writeln!(out, "  object: {note}")?;
                }
            }
        }
        Finished::Sweep(sweep) => print_sweep(sweep, out)?,
    }
    Ok(())
}

fn print_sweep(sweep: &SweepReport, out: &mut impl std::io::Write) -> anyhow::Result<()> {
    let summaries = &sweep.summaries;
    let points = grasplab::stats::sweep_points(summaries);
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
    for s in summaries {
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
    let files = &sweep.files;
    writeln!(
        out,
        "  sweep: {}  plot: {}{}, causes {}, prediction {}  summary: {}  trials: {}",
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
    )?;
    Ok(())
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
