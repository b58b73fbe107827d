//! `sim`: runs grasplab scenes and writes their results.
//!
//! ```text
//! sim scenes/default.toml [--out DIR] [--seed N]
//! ```
//! Exit status 0 when every run completed, whatever the grasp outcome; 1 with a one-line
//! reason on bad input.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Parser;
use grasplab::model::Model;
use grasplab::trial::{NoObserver, run_trial};

#[derive(Parser, Debug)]
#[command(
    version,
    about = "Run grasplab scenes: grasp, squeeze, lift and disturb an object in a rapier2d world"
)]
struct Args {
    /// Scene files (TOML).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Directory for result files (default: out/<scene name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scene's seed.
    #[arg(long)]
    seed: Option<u64>,
}

fn run(args: &Args) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    for scene in &args.scenes {
        let model = Model::load(scene)?;
        let seed = args.seed.unwrap_or(model.seed);
        let start = std::time::Instant::now();
        let result = run_trial(&model, seed, &mut NoObserver)?;
        let wall = start.elapsed().as_secs_f64();
        write!(out, "{}", grasplab::report::trial_summary(&result))?;
        let dir = match &args.out {
            Some(d) if args.scenes.len() == 1 => d.clone(),
            Some(d) => d.join(&model.name),
            None => PathBuf::from("out").join(&model.name),
        };
        let path = grasplab::report::write_results(&dir, &model, std::slice::from_ref(&result))
            .with_context(|| format!("writing results for {}", scene.display()))?;
        writeln!(
            out,
            "  wall time {:.3} s ({:.1} simulated s per wall s); results: {}",
            wall,
            result.hold.sim_time_s / wall.max(1e-9),
            path.display()
        )?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed pipe (`sim ... | head`) is not an error of the run.
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
