//! The command line.

use std::path::PathBuf;

use clap::Parser;
use grasplab::record::RecordOptions;

/// The most trials per scene and loop mode (`--trials`): the library's limit.
pub const MAX_TRIALS: u64 = grasplab::runs::RunSpec::MAX_TRIALS;

/// The most trials one process may run (scenes × loop modes × σ values × `--trials`, a
/// shard's slice of them): a batch keeps a digest per trial and its `results.json` grows by
/// about 7 KB per trial; larger runs are sharded (`--shard`) and merged.
pub const MAX_RUN_TRIALS: u64 = 100_000;

/// The most σ values of a sweep: the library's limit.
pub const MAX_SWEEP_POINTS: usize = grasplab::runs::RunSpec::MAX_SWEEP_POINTS;

#[derive(Parser, Debug)]
#[command(
    version,
    about = "Run grasplab scenes: grasp, squeeze, lift and disturb an object in a rapier2d world",
    after_help = "Exit status: 0 when every run completed (whatever the grasp outcome); \
                  1 on bad input (one line naming the file and key) or a failed run; \
                  2 on a command-line usage error (one line naming the flag)."
)]
pub struct Args {
    /// Scene files (TOML).
    #[arg(required_unless_present = "print_scene")]
    pub scenes: Vec<PathBuf>,
    /// Print the scene reference and exit: a complete scene file with every key at its
    /// default, what it means and the values the loader accepts (generated from the
    /// loader; it loads as it is from `scenes/`).
    #[arg(long, exclusive = true)]
    pub print_scene: bool,
    /// Directory for result files (default: out/<scene name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override the scene's seed (a non-negative integer).
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = parse_seed)]
    pub seed: Option<u64>,
    /// Run a batch of N trials (seeds seed, seed+1, ...; N at most 10000, and at most
    /// 100000 trials in all per run) in parallel over the cores; writes results.json and
    /// trials.csv and prints the success rate with its 95 % interval. Batches write no
    /// recording.
    #[arg(long, value_name = "N", default_value_t = 1, allow_hyphen_values = true,
          value_parser = parse_trials)]
    pub trials: u64,
    /// With --trials: run the batch on one thread (the results are identical).
    #[arg(long)]
    pub sequential: bool,
    /// Open loop, closed loop (the tactile correction), or both on the same seeds
    /// (default: as the scene's `[closed_loop] enabled` says). `both` runs a batch and
    /// compares the loops (two-proportion z-test and the paired McNemar test).
    #[arg(long = "loop", value_enum, value_name = "MODE")]
    pub loop_mode: Option<LoopArg>,
    /// Sweep the per-finger positioning σ (one argument, mm, comma-separated, distinct, in
    /// [0, 50], at most 64 values, e.g. --sweep 0,1,2,3,4,6): for each value and scene,
    /// --trials trials open and closed loop; writes sweep.csv and sweep.png to the output
    /// directory.
    #[arg(long, value_name = "MM,MM,...", allow_hyphen_values = true, value_parser = parse_sweep)]
    pub sweep: Option<Sigmas>,
    /// Plan only: print the grasp map (seed Table 1 layout) and write grasp_map.json;
    /// when the scene gives a grasp, also report that grasp's force closure and quality.
    #[arg(long)]
    pub plan_only: bool,
    /// With --plan-only: plan on the object's true polygon instead of the camera's view.
    #[arg(long, requires = "plan_only")]
    pub true_polygon: bool,
    /// Write the camera frame to this PNG, and the extracted features drawn over it
    /// beside it (`<stem>_features.png`).
    #[arg(long, value_name = "PATH.png")]
    pub frame: Option<PathBuf>,
    /// Write the trial's rerun recording here (default: <out>/recording.rrd). One scene only.
    #[arg(long, value_name = "PATH.rrd", conflicts_with = "no_rrd")]
    pub rrd: Option<PathBuf>,
    /// Do not write a rerun recording.
    #[arg(long)]
    pub no_rrd: bool,
    /// Log the world every K-th physics step in the recording (phase changes always).
    #[arg(long, value_name = "K", default_value_t = RecordOptions::default().every_k_steps,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub rrd_every: u64,
    /// In a batch (--trials, --loop both, --sweep): write one recording per trial into
    /// DIR, named <scene>_<loop>_<seed>.rrd (batches record nothing otherwise).
    #[arg(long, value_name = "DIR")]
    pub rrd_all: Option<PathBuf>,
    /// Open the recording in the rerun viewer (0.36) when a `rerun` binary is on PATH.
    #[arg(long, conflicts_with = "no_rrd")]
    pub spawn: bool,
    /// In a batch or sweep: run only the K-th of N interleaved slices of its trials (jobs
    /// i with i % N == K), for a cluster's job array; writes the slice's journal
    /// (journal-K-of-N.jsonl) to the output directory, and no results:
    /// `sim merge OUT DIR...` makes them from the shards' directories.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<grasplab::runs::Shard>,
    /// In a batch or sweep: continue the run whose journal is in the output directory
    /// (same scenes and flags): the trials it holds are not run again, and the final
    /// files are identical to an uninterrupted run's. Without a journal, starts afresh.
    #[arg(long)]
    pub resume: bool,
}

/// `sim merge OUT DIR...`.
#[derive(Parser, Debug)]
#[command(
    name = "sim merge",
    about = "Merge the journals of a run's shards (or of any run) into its final files: \
             results.json and trials.csv (per scene and for the suite), or a sweep's files; \
             byte-identical to the run done in one piece"
)]
pub struct MergeArgs {
    /// Where the final files go (laid out as `sim ... --out OUT` lays them out).
    pub out: PathBuf,
    /// Directories holding the shards' journals (journal*.jsonl).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
}

fn parse_shard(s: &str) -> Result<grasplab::runs::Shard, String> {
    grasplab::runs::Shard::parse(s).map_err(|e| format!("--shard: {e}"))
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopArg {
    Open,
    Closed,
    Both,
}

/// The σ values of `--sweep`, mm, in the order given.
#[derive(Clone, Debug, PartialEq)]
pub struct Sigmas(pub Vec<f64>);

/// `--seed`: clap would read `-1` as a flag and say "unexpected argument".
fn parse_seed(s: &str) -> Result<u64, String> {
    s.trim().parse::<u64>().map_err(|_| {
        format!(
            "--seed expects a non-negative integer (0 to {}), got `{s}`",
            u64::MAX
        )
    })
}

fn parse_trials(s: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(n) if (1..=MAX_TRIALS).contains(&n) => Ok(n),
        _ => Err(format!(
            "--trials expects an integer from 1 to {MAX_TRIALS}, got `{s}`"
        )),
    }
}

/// `--sweep` takes one comma-separated argument, so `--sweep 0 scene.toml` reads the
/// scene as a scene, not as a σ.
fn parse_sweep(s: &str) -> Result<Sigmas, String> {
    let mut out: Vec<f64> = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        let v: f64 = part.parse().map_err(|_| {
            format!(
                "--sweep expects comma-separated σ values in mm (e.g. 0,1,3), got `{part}` in `{s}`"
            )
        })?;
        if !(v.is_finite() && (0.0..=50.0).contains(&v)) {
            return Err(format!(
                "--sweep: positioning σ must lie in [0, 50] mm, got {part}"
            ));
        }
        if out.contains(&v) {
            return Err(format!("--sweep: σ = {part} mm is given twice"));
        }
        if out.len() == MAX_SWEEP_POINTS {
            return Err(format!("--sweep: at most {MAX_SWEEP_POINTS} σ values"));
        }
        out.push(v);
    }
    Ok(Sigmas(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flag_values_are_checked_with_a_message() {
        assert_eq!(parse_seed("7"), Ok(7));
        assert!(
            parse_seed("-1")
                .unwrap_err()
                .contains("non-negative integer")
        );
        assert!(parse_trials("0").is_err());
        assert!(
            parse_trials("18446744073709551615")
                .unwrap_err()
                .contains("1 to 10000")
        );
        assert_eq!(parse_sweep("0, 1,3"), Ok(Sigmas(vec![0.0, 1.0, 3.0])));
        assert!(parse_sweep("0,0").unwrap_err().contains("twice"));
        assert!(parse_sweep("0,-0").unwrap_err().contains("twice"));
        assert!(
            parse_sweep("scene.toml")
                .unwrap_err()
                .contains("comma-separated")
        );
        assert!(parse_sweep("nan").is_err());
        let many: Vec<String> = (0..65).map(|i| format!("{}", f64::from(i) * 0.5)).collect();
        assert!(
            parse_sweep(&many.join(","))
                .unwrap_err()
                .contains("at most 64")
        );
    }
}
