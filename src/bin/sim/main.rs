//! `sim`: runs grasplab scenes and writes their results.
//!
//! ```text
//! sim scenes/default.toml [--out DIR] [--seed N] [--rrd PATH | --no-rrd] [--spawn]
//! ```
//! A trial writes a rerun recording `<out>/recording.rrd` next to `results.json` unless
//! `--no-rrd`; `--spawn` opens it in the `rerun` viewer when one is on PATH.
//! Exit status 0 when every run completed, whatever the grasp outcome; 1 with a one-line
//! reason on bad input or a failed run; 2 with a one-line reason on a usage error.
//! Everything that can be refused (scenes, names, the run's size, the output
//! directories) is refused before the first trial runs.

mod args;
mod batch;
mod plan;

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Parser as _;
use grasplab::model::Model;
use grasplab::record::{RecordError, RecordOptions, record_trial_to_file};
use grasplab::trial::{NoObserver, RunConfig, run_trial};

use args::{Args, LoopArg};

/// The `rerun` binary on PATH, if any.
fn rerun_on_path() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join("rerun"))
        .find(|p| p.is_file())
}

/// Where this scene's recording goes, or `None` without one.
fn rrd_path(args: &Args, model: &Model) -> Option<PathBuf> {
    if args.no_rrd {
        return None;
    }
    Some(
        args.rrd
            .clone()
            .unwrap_or_else(|| out_dir(args, model).join("recording.rrd")),
    )
}

pub(crate) fn out_dir(args: &Args, model: &Model) -> PathBuf {
    match &args.out {
        Some(d) if args.scenes.len() == 1 => d.clone(),
        Some(d) => d.join(&model.name),
        None => PathBuf::from("out").join(&model.name),
    }
}

fn run(args: &Args, created: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    if args.print_scene {
        use std::io::Write as _;
        std::io::stdout()
            .lock()
            .write_all(grasplab::model::scene_reference()?.as_bytes())?;
        return Ok(());
    }
    if args.rrd.is_some() && args.scenes.len() > 1 {
        anyhow::bail!(
            "--rrd names one file: give one scene (or use the default <out>/recording.rrd)"
        );
    }
    let mut out = std::io::stdout().lock();
    let models = args
        .scenes
        .iter()
        .map(|p| Model::load(p))
        .collect::<Result<Vec<_>, _>>()?;
    preflight(args, &models, created)?;
    let batch = args.trials > 1 || args.loop_mode == Some(LoopArg::Both);
    if args.sweep.is_some() || (batch && !args.plan_only) {
        return batch::run_journalled(args, &models, &mut out);
    }
    if args.shard.is_some() || args.resume {
        anyhow::bail!(
            "--shard and --resume are for batches and sweeps (--trials N, --loop both, --sweep)"
        );
    }
    for model in &models {
        let scene = &model.scene_path;
        if args.plan_only {
            plan::plan_only(args, model, &mut out)?;
            continue;
        }
        let seed = args.seed.unwrap_or(model.seed);
        let run = RunConfig::of(model)
            .with_loop(batch::run_spec(args).modes.of(model, false)[0])
            .with_seed(seed);
        if let Some(path) = &args.frame {
            let cam = grasplab::trial::plan_from_camera(model, seed)
                .with_context(|| format!("camera view of {}", scene.display()))?;
            plan::write_frame(path, &cam, &mut out)?;
        }
        let start = std::time::Instant::now();
        let rrd = rrd_path(args, model);
        let (result, recorded) = match &rrd {
            None => (run_trial(model, &run, &mut NoObserver)?, None),
            Some(path) => {
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir)
                        .with_context(|| format!("creating {}", dir.display()))?;
                }
                let options = RecordOptions {
                    every_k_steps: args.rrd_every,
                };
                // A trial's own error reads as without a recording; the recorder's says so.
                let (result, stats) =
                    record_trial_to_file(model, &run, path, options).map_err(|e| match e {
                        RecordError::Trial(t) => anyhow::Error::from(t),
                        e => anyhow::Error::from(e)
                            .context(format!("recording to {}", path.display())),
                    })?;
                (result, Some((path, stats)))
            }
        };
        let wall = start.elapsed().as_secs_f64();
        write!(out, "{}", grasplab::report::trial_summary(&result))?;
        for note in &model.object.asset.notes {
            writeln!(out, "  object: {note}")?;
        }
        let dir = out_dir(args, model);
        let path = grasplab::report::write_results(&dir, model, std::slice::from_ref(&result))
            .with_context(|| format!("writing results for {}", scene.display()))?;
        writeln!(
            out,
            "  wall time {:.3} s ({:.1} simulated s per wall s); results: {}",
            wall,
            result.hold.sim_time_s / wall.max(1e-9),
            path.display()
        )?;
        if let Some((rrd, stats)) = recorded {
            writeln!(
                out,
                "  recording: {} ({} of {} steps logged; open with `rerun {}`)",
                rrd.display(),
                stats.steps_logged,
                stats.steps_seen,
                rrd.display()
            )?;
            if args.spawn {
                spawn_viewer(rrd, &mut out)?;
            }
        }
    }
    Ok(())
}

/// Files a run of several scenes writes into `--out` itself: a scene of that name would
/// have its directory collide with them.
const SUITE_FILES: [&str; 4] = ["results.json", "trials.csv", "sweep.csv", "sweep.png"];

/// Refuses, before any trial, a run that could not finish or would overwrite its own
/// results: two scenes of one name (they would share an output directory), a run larger
/// than the caps, an output directory that is not a writable directory.
fn preflight(args: &Args, models: &[Model], created: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    for (i, m) in models.iter().enumerate() {
        if let Some(other) = models[..i].iter().find(|o| o.name == m.name) {
            anyhow::bail!(
                "{} and {} are both named `{}`: their results would share {}; give one of \
                 them another `name`",
                other.scene_path.display(),
                m.scene_path.display(),
                m.name,
                out_dir(args, m).display()
            );
        }
        if models.len() > 1 && SUITE_FILES.contains(&m.name.as_str()) {
            anyhow::bail!(
                "{}: `name`: `{}` is the name of a file the run writes into {}; rename the scene",
                m.scene_path.display(),
                m.name,
                batch::suite_dir(args).display()
            );
        }
    }
    let batch = args.trials > 1 || args.loop_mode == Some(LoopArg::Both);
    let trials: u64 = if args.sweep.is_some() || (batch && !args.plan_only) {
        batch::run_spec(args).jobs(models)
    } else {
        models.len() as u64
    };
    // A shard runs its slice only (the results are merged by `sim merge`).
    let trials = args
        .shard
        .map_or(trials, |s| trials.div_ceil(s.count as u64));
    if trials > args::MAX_RUN_TRIALS {
        anyhow::bail!(
            "this run asks for {trials} trials ({} scene(s) x loop modes{} x --trials {}); at \
             most {} per run",
            models.len(),
            if args.sweep.is_some() {
                " x σ values"
            } else {
                ""
            },
            args.trials,
            args::MAX_RUN_TRIALS
        );
    }
    // Every directory the run writes into, checked (and created) now.
    let mut dirs: Vec<PathBuf> = Vec::new();
    if args.sweep.is_some() {
        dirs.push(batch::sweep_dir(args, models));
    } else {
        dirs.extend(models.iter().map(|m| out_dir(args, m)));
        if batch && !args.plan_only && models.len() > 1 {
            dirs.push(batch::suite_dir(args));
        }
        if !batch && !args.plan_only {
            dirs.extend(models.iter().filter_map(|m| {
                rrd_path(args, m).and_then(|p| p.parent().map(std::path::Path::to_path_buf))
            }));
        }
    }
    if let Some(d) = &args.rrd_all {
        dirs.push(d.clone());
    }
    if let Some(parent) = args.frame.as_ref().and_then(|p| p.parent()) {
        dirs.push(parent.to_path_buf());
    }
    for dir in dirs {
        if dir.as_os_str().is_empty() {
            continue;
        }
        let mut missing = Vec::new();
        let mut d = dir.as_path();
        while !d.exists() {
            missing.push(d.to_path_buf());
            match d.parent() {
                Some(p) if !p.as_os_str().is_empty() => d = p,
                _ => break,
            }
        }
        grasplab::fsio::ensure_writable_dir(&dir)
            .with_context(|| format!("output directory {}", dir.display()))?;
        created.extend(missing);
    }
    Ok(())
}

/// Removes the directories the preflight created, deepest first, where they are still
/// empty: a run that failed leaves nothing behind.
fn remove_created(created: &mut [PathBuf]) {
    created.sort_by_key(|d| std::cmp::Reverse(d.components().count()));
    for d in created.iter() {
        // Fails, harmlessly, on a directory that holds anything.
        let _ = std::fs::remove_dir(d);
    }
}

/// The error on one line, each cause once: library errors print their cause in their own
/// message *and* return it as their source (thiserror's `{0}` with `#[from]`), so anyhow's
/// `{:#}` chain repeated it ("vision: no object ...: vision: no object ...: no object ...").
fn one_line(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.contains(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A clap usage error as one line: its message up to the first blank line (the usage
/// block and tips follow it).
fn usage_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let head: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    let line = head.join(" ");
    line.strip_prefix("error: ").unwrap_or(&line).to_string()
}

fn spawn_viewer(rrd: &std::path::Path, out: &mut impl std::io::Write) -> anyhow::Result<()> {
    match rerun_on_path() {
        Some(bin) => {
            std::process::Command::new(&bin)
                .arg(rrd)
                .spawn()
                .with_context(|| format!("starting {}", bin.display()))?;
            writeln!(out, "  viewer: {} {}", bin.display(), rrd.display())?;
        }
        None => writeln!(
            out,
            "  --spawn: no `rerun` viewer on PATH; install one of the same \
             version (0.36), e.g. `pip install rerun-sdk==0.36.*` or \
             `cargo install rerun-cli@0.36 --locked`, then run `rerun {}`",
            rrd.display()
        )?,
    }
    Ok(())
}

/// `sim merge OUT DIR...`: the shards' journals in the DIRs, finished into OUT.
fn merge(args: &args::MergeArgs) -> anyhow::Result<()> {
    let mut journals = Vec::new();
    for dir in &args.dirs {
        let found = grasplab::runs::journals_in(dir)
            .with_context(|| format!("looking for journals in {}", dir.display()))?;
        if found.is_empty() {
            anyhow::bail!(
                "{}: no journal*.jsonl (a batch or shard's output directory?)",
                dir.display()
            );
        }
        journals.extend(found);
    }
    grasplab::fsio::ensure_writable_dir(&args.out)
        .with_context(|| format!("output directory {}", args.out.display()))?;
    let finished = grasplab::runs::finish(&args.out, &journals)?;
    let mut out = std::io::stdout().lock();
    batch::print_finished(&finished, &mut out)?;
    writeln!(
        out,
        "merged {} journal(s) into {}",
        journals.len(),
        args.out.display()
    )?;
    Ok(())
}

/// The parsed command line, or the exit code after clap's help or version (0) or a usage
/// error on one line (2, pointing to `<command> --help`).
fn parse_or_exit<T>(parsed: Result<T, clap::Error>, command: &str) -> Result<T, ExitCode> {
    parsed.map_err(|e| {
        use clap::error::ErrorKind;
        if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        eprintln!("error: {} (see `{command} --help`)", usage_line(&e));
        ExitCode::from(2)
    })
}

fn main() -> ExitCode {
    // `sim merge ...` is its own command line (the scenes' positional list would take
    // `merge` as a scene file otherwise).
    if std::env::args_os().nth(1).is_some_and(|a| a == "merge") {
        let args = match parse_or_exit(
            args::MergeArgs::try_parse_from(std::env::args_os().skip(1)),
            "sim merge",
        ) {
            Ok(a) => a,
            Err(code) => return code,
        };
        return match merge(&args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {}", one_line(&e));
                ExitCode::FAILURE
            }
        };
    }
    let args = match parse_or_exit(Args::try_parse(), "sim") {
        Ok(a) => a,
        Err(code) => return code,
    };
    let mut created = Vec::new();
    let result = run(&args, &mut created);
    if result.is_err() {
        remove_created(&mut created);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed pipe (`sim ... | head`) is not an error of the run.
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}
