//! Runs of many trials — batches and sweeps — as numbered jobs, with a journal that makes
//! them resumable, shardable and mergeable.
//!
//! A run is a [`RunShape`]: the scenes (as result files name them), the loop modes, the
//! trials per scene and mode, the σ values of a sweep. Its jobs are numbered `0..len()` in
//! a fixed order (per σ, per scene, per loop mode, per seed), and job `i` is the same
//! trial whoever runs it: the CLI on one machine, shard `i % N` of a cluster job array, or
//! a Ray task. Each finished job is one line of a journal ([`journal`]): its result as the
//! result files write it, its `trials.csv` row and its [`TrialDigest`]. The final files
//! (`results.json`, `trials.csv`, or a sweep's files) are always made from journals
//! ([`finish`]), so a run, a resumed run and merged shards write the same bytes.

mod finish;
pub mod journal;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use finish::{BatchReport, Finished, SweepReport, finish};
pub use journal::{JournalHeader, JournalWriter, check_line, journal_line, read_journal};

use crate::model::Model;
use crate::trial::{Job, LoopMode, RunConfig};

#[cfg(doc)]
use crate::stats::TrialDigest;

/// A run could not be journalled, resumed, merged or finished.
#[derive(Debug, Error)]
pub enum RunsError {
    /// File-system error.
    #[error("{path}: {cause}")]
    Io {
        /// The file or directory.
        path: String,
        /// The error.
        cause: std::io::Error,
    },
    /// A journal line is not what this build writes.
    #[error("{path}: line {line}: {reason}")]
    Journal {
        /// The journal.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Journals (or a journal and this run) are not of the same run.
    #[error("{path}: {reason}")]
    Mismatch {
        /// The journal.
        path: String,
        /// What differs.
        reason: String,
    },
    /// Jobs are missing from the journals.
    #[error("{missing} of {jobs} jobs are in no journal (first missing: job {first}){hint}")]
    Incomplete {
        /// Jobs missing.
        missing: usize,
        /// Jobs of the run.
        jobs: usize,
        /// The first missing job.
        first: usize,
        /// What to do about it.
        hint: String,
    },
    /// A bad `--shard` or shard set.
    #[error("shard: {0}")]
    Shard(String),
    /// A run that cannot be run as asked (out-of-range sizes, two scenes of one name).
    #[error("{0}")]
    Spec(String),
    /// Writing the final files failed.
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
}

pub(crate) fn io_error(path: &Path, cause: std::io::Error) -> RunsError {
    RunsError::Io {
        path: path.display().to_string(),
        cause,
    }
}

/// Which loop modes a run asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Modes {
    /// Each scene's own (`[closed_loop] enabled`); a sweep runs both.
    Scene,
    /// Open loop only.
    Open,
    /// Closed loop only.
    Closed,
    /// Both, on the same seeds (paired).
    Both,
}

impl Modes {
    /// The modes `model` runs in: a batch takes the scene's own for [`Modes::Scene`], a
    /// sweep (`sweep` true) both.
    pub fn of(self, model: &Model, sweep: bool) -> Vec<LoopMode> {
        match self {
            Modes::Open => vec![LoopMode::Open],
            Modes::Closed => vec![LoopMode::Closed],
            Modes::Both => vec![LoopMode::Open, LoopMode::Closed],
            Modes::Scene if sweep => vec![LoopMode::Open, LoopMode::Closed],
            Modes::Scene => vec![LoopMode::of(model)],
        }
    }
}

/// What a run asks for, beside its scenes (the command line's `--trials`, `--seed`,
/// `--loop` and `--sweep`).
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Trials per scene, loop mode (and σ): seeds `seed`, `seed + 1`, ...
    pub trials: u64,
    /// The first seed of every scene (default: each scene's own).
    pub seed: Option<u64>,
    /// The loop modes.
    pub modes: Modes,
    /// The σ values of a sweep, mm (the per-finger positioning σ replaces each scene's);
    /// `None` for a batch.
    pub sweep_mm: Option<Vec<f64>>,
}

impl RunSpec {
    /// The most trials per scene and loop mode (and σ).
    pub const MAX_TRIALS: u64 = 10_000;
    /// The most σ values of a sweep.
    pub const MAX_SWEEP_POINTS: usize = 64;

    /// Refuses a run the CLI would refuse: trials outside 1..=[`Self::MAX_TRIALS`], σ
    /// values outside [0, 50] mm, repeated, or more than [`Self::MAX_SWEEP_POINTS`]; two
    /// scenes of one name (their results would share a directory).
    pub fn check(&self, models: &[Model]) -> Result<(), RunsError> {
        let bad = |s: String| Err(RunsError::Spec(s));
        if !(1..=Self::MAX_TRIALS).contains(&self.trials) {
            return bad(format!(
                "trials: expected 1 to {}, got {}",
                Self::MAX_TRIALS,
                self.trials
            ));
        }
        if let Some(sigmas) = &self.sweep_mm {
            if sigmas.is_empty() || sigmas.len() > Self::MAX_SWEEP_POINTS {
                return bad(format!(
                    "sweep: 1 to {} σ values, got {}",
                    Self::MAX_SWEEP_POINTS,
                    sigmas.len()
                ));
            }
            for (i, &v) in sigmas.iter().enumerate() {
                if !(v.is_finite() && (0.0..=50.0).contains(&v)) {
                    return bad(format!("sweep: σ must lie in [0, 50] mm, got {v}"));
                }
                if sigmas[..i].contains(&v) {
                    return bad(format!("sweep: σ = {v} mm is given twice"));
                }
            }
        }
        for (i, m) in models.iter().enumerate() {
            if let Some(o) = models[..i].iter().find(|o| o.name == m.name) {
                return bad(format!(
                    "{} and {} are both named `{}`: their results would share a directory; \
                     give one of them another `name`",
                    o.scene_path.display(),
                    m.scene_path.display(),
                    m.name
                ));
            }
        }
        if models.is_empty() {
            return bad("no scenes".into());
        }
        Ok(())
    }
}

impl RunSpec {
    /// The number of jobs this run has over `models` (what [`RunShape::len`] gives, without
    /// building the shape).
    pub fn jobs(&self, models: &[Model]) -> u64 {
        let sweep = self.sweep_mm.is_some();
        let modes: u64 = models
            .iter()
            .map(|m| self.modes.of(m, sweep).len() as u64)
            .sum();
        modes * self.trials * self.sweep_mm.as_ref().map_or(1, |s| s.len() as u64)
    }
}

/// One scene of a run, as the journal and the result files know it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeScene {
    /// The scene's name.
    pub name: String,
    /// The scene file, as given.
    pub path: String,
    /// Its `group` (a corpus family), if any.
    pub group: Option<String>,
    /// Its own seed.
    pub seed: u64,
    /// What loading the object changed.
    pub object_notes: Vec<String>,
    /// The loop modes it runs in, in order.
    pub modes: Vec<LoopMode>,
    /// A digest of the loaded scene (every parameter and the object): a journal is only
    /// resumed or merged with the scene it was written for.
    pub model_digest: String,
}

/// A run's jobs, fully determined: the same shape numbers the same jobs the same way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunShape {
    /// The scenes, in order.
    pub scenes: Vec<ShapeScene>,
    /// Trials per scene, mode and σ.
    pub trials: u64,
    /// The first seed of every scene, when the run overrides theirs.
    pub seed: Option<u64>,
    /// The σ values of a sweep, mm; `None` for a batch.
    pub sweep_mm: Option<Vec<f64>>,
}

/// Where job `i` of a run sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JobKey {
    /// Index into [`RunShape::scenes`].
    pub scene: usize,
    /// Its loop mode.
    pub loop_mode: LoopMode,
    /// Index into [`RunShape::sweep_mm`] (0 for a batch).
    pub sigma: usize,
    /// Its seed.
    pub seed: u64,
}

impl RunShape {
    /// The shape of `spec` over `models`.
    pub fn new(models: &[Model], spec: &RunSpec) -> Self {
        let sweep = spec.sweep_mm.is_some();
        RunShape {
            scenes: models
                .iter()
                .map(|m| ShapeScene {
                    name: m.name.clone(),
                    path: m.scene_path.display().to_string(),
                    group: m.group.clone(),
                    seed: m.seed,
                    object_notes: m.object.asset.notes.clone(),
                    modes: spec.modes.of(m, sweep),
                    model_digest: model_digest(m),
                })
                .collect(),
            trials: spec.trials,
            seed: spec.seed,
            sweep_mm: spec.sweep_mm.clone(),
        }
    }

    /// The most jobs a journal's shape may number (a journal is input: its shape is
    /// checked before anything is sized by it): far beyond any run `sim` makes.
    pub const MAX_JOBS: usize = 100_000_000;

    /// Why this shape (read from a journal) is not one a run makes, if it is not: no
    /// scenes, a scene without loop modes or with one twice, trials or σ values outside
    /// the run's limits, or more than [`Self::MAX_JOBS`] jobs.
    pub fn validate(&self) -> Result<(), String> {
        if self.scenes.is_empty() {
            return Err("a run of no scenes".into());
        }
        for s in &self.scenes {
            if s.modes.is_empty()
                || s.modes.len() > 2
                || (s.modes.len() == 2 && s.modes[0] == s.modes[1])
            {
                return Err(format!("scene `{}`: loop modes {:?}", s.name, s.modes));
            }
        }
        if !(1..=RunSpec::MAX_TRIALS).contains(&self.trials) {
            return Err(format!(
                "trials {} outside 1..={}",
                self.trials,
                RunSpec::MAX_TRIALS
            ));
        }
        if let Some(sigmas) = &self.sweep_mm
            && (sigmas.is_empty() || sigmas.len() > RunSpec::MAX_SWEEP_POINTS)
        {
            return Err(format!("{} σ values", sigmas.len()));
        }
        let modes: usize = self.scenes.iter().map(|s| s.modes.len()).sum();
        let jobs = (modes as u128)
            * u128::from(self.trials)
            * self.sweep_mm.as_ref().map_or(1, Vec::len) as u128;
        if jobs > Self::MAX_JOBS as u128 {
            return Err(format!("{jobs} jobs, more than {}", Self::MAX_JOBS));
        }
        Ok(())
    }

    /// Jobs at one σ (all of a batch).
    fn per_sigma(&self) -> usize {
        self.scenes.iter().map(|s| s.modes.len()).sum::<usize>() * self.trials as usize
    }

    /// The number of jobs.
    pub fn len(&self) -> usize {
        self.per_sigma() * self.sweep_mm.as_ref().map_or(1, Vec::len)
    }

    /// Whether the run has no jobs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Where job `i` (< [`Self::len`]) sits: per σ, per scene, per loop mode, per seed.
    pub fn key(&self, i: usize) -> JobKey {
        let per_sigma = self.per_sigma();
        let (sigma, mut rest) = (i / per_sigma, i % per_sigma);
        let trials = self.trials as usize;
        for (scene, s) in self.scenes.iter().enumerate() {
            let here = s.modes.len() * trials;
            if rest < here {
                let first = self.seed.unwrap_or(s.seed);
                return JobKey {
                    scene,
                    loop_mode: s.modes[rest / trials],
                    sigma,
                    seed: first.wrapping_add((rest % trials) as u64),
                };
            }
            rest -= here;
        }
        unreachable!("job {i} of a run of {} jobs", self.len())
    }

    /// The jobs of scene `scene` at σ index `sigma`, a contiguous range.
    pub fn scene_jobs(&self, sigma: usize, scene: usize) -> std::ops::Range<usize> {
        let trials = self.trials as usize;
        let before: usize = self.scenes[..scene].iter().map(|s| s.modes.len()).sum();
        let start = sigma * self.per_sigma() + before * trials;
        start..start + self.scenes[scene].modes.len() * trials
    }

    /// The jobs at σ index `sigma` (all jobs of a batch).
    pub fn sigma_jobs(&self, sigma: usize) -> std::ops::Range<usize> {
        let n = self.per_sigma();
        sigma * n..(sigma + 1) * n
    }

    /// The group of each scene by name (its `group`, else the scene alone).
    pub fn group_of(&self) -> impl Fn(&str) -> String + '_ {
        move |scene| {
            self.scenes
                .iter()
                .find(|s| s.name == scene)
                .and_then(|s| s.group.clone())
                .unwrap_or_else(|| scene.to_string())
        }
    }
}

/// A run over loaded scenes: its shape and each job's trial.
#[derive(Debug, Clone)]
pub struct Run<'m> {
    /// The scenes.
    pub models: &'m [Model],
    /// The jobs.
    pub shape: RunShape,
}

impl<'m> Run<'m> {
    /// The run `spec` asks for over `models`.
    pub fn new(models: &'m [Model], spec: &RunSpec) -> Self {
        Run {
            models,
            shape: RunShape::new(models, spec),
        }
    }

    /// The number of jobs.
    pub fn len(&self) -> usize {
        self.shape.len()
    }

    /// Whether the run has no jobs.
    pub fn is_empty(&self) -> bool {
        self.shape.is_empty()
    }

    /// Job `i`'s trial.
    pub fn job(&self, i: usize) -> Job<'m> {
        let k = self.shape.key(i);
        let model = &self.models[k.scene];
        let mut run = RunConfig::of(model)
            .with_loop(k.loop_mode)
            .with_seed(k.seed);
        if let Some(sigmas) = &self.shape.sweep_mm {
            run = run.with_finger_sigma_m(sigmas[k.sigma] * 1e-3);
        }
        Job { model, run }
    }
}

/// A slice of a run for one machine of many: the jobs `i` with `i % count == index`
/// (interleaved, so every slice costs about the same).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This slice, `0..count`.
    pub index: usize,
    /// The number of slices.
    pub count: usize,
}

impl Shard {
    /// Reads `K/N` (0 ≤ K < N).
    pub fn parse(s: &str) -> Result<Self, RunsError> {
        let bad = || {
            RunsError::Shard(format!(
                "expected K/N with 0 <= K < N (e.g. 3/100), got `{s}`"
            ))
        };
        let (k, n) = s.trim().split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether job `i` is in this slice.
    pub fn has(self, i: usize) -> bool {
        i % self.count == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The journal's file name in a run's directory: `journal.jsonl`, or
/// `journal-K-of-N.jsonl` for a shard.
pub fn journal_name(shard: Option<Shard>) -> String {
    match shard {
        None => "journal.jsonl".into(),
        Some(s) => format!("journal-{}-of-{}.jsonl", s.index, s.count),
    }
}

/// The journals in `dir`: `journal.jsonl` and `journal-K-of-N.jsonl`, in name order.
pub fn journals_in(dir: &Path) -> Result<Vec<PathBuf>, RunsError> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| io_error(dir, e))? {
        let e = e.map_err(|e| io_error(dir, e))?;
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with("journal") && name.ends_with(".jsonl") {
            found.push(e.path());
        }
    }
    found.sort();
    Ok(found)
}

/// A stable 64-bit FNV-1a digest of the loaded scene's every parameter (its `Debug` form:
/// no hash maps, floats in shortest round-trip form), as hex.
pub fn model_digest(model: &Model) -> String {
    struct Fnv(u64);
    impl std::fmt::Write for Fnv {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            for b in s.bytes() {
                self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
            Ok(())
        }
    }
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let _ = std::fmt::Write::write_fmt(&mut h, format_args!("{model:?}"));
    format!("{:016x}", h.0)
}

/// A run's journal opened for the jobs still to do.
#[derive(Debug)]
pub struct Prepared {
    /// Appends finished jobs.
    pub writer: JournalWriter,
    /// The jobs (of this shard) not yet in the journal, in order.
    pub pending: Vec<usize>,
    /// Jobs already in the journal (resumed).
    pub done: usize,
}

/// Opens the journal of `shape` (or of its slice `shard`) in `dir`: with `resume`, an
/// existing journal of the same run is continued and its jobs skipped (a journal of another
/// run is an error naming what differs); otherwise the journal starts afresh.
pub fn prepare(
    dir: &Path,
    shape: &RunShape,
    shard: Option<Shard>,
    resume: bool,
) -> Result<Prepared, RunsError> {
    let path = dir.join(journal_name(shard));
    let header = JournalHeader::new(shape.clone(), shard);
    let in_slice = |i: &usize| shard.is_none_or(|s| s.has(*i));
    if resume && path.exists() {
        let journal = read_journal(&path)?;
        header.same_run(&journal.header, &path)?;
        if journal.header.shard != shard {
            return Err(RunsError::Mismatch {
                path: path.display().to_string(),
                reason: "a journal of another shard".into(),
            });
        }
        let mut done = vec![false; shape.len()];
        for j in &journal.jobs {
            done[j.job] = true;
        }
        let pending: Vec<usize> = (0..shape.len())
            .filter(|i| in_slice(i) && !done[*i])
            .collect();
        let done = done.iter().filter(|d| **d).count();
        return Ok(Prepared {
            writer: JournalWriter::resume(&journal)?,
            pending,
            done,
        });
    }
    Ok(Prepared {
        writer: JournalWriter::create(&path, &header)?,
        pending: (0..shape.len()).filter(in_slice).collect(),
        done: 0,
    })
}

/// Runs the jobs `pending` of `run` with `runner` (over rayon's pool when `parallel`),
/// appending each to `journal` as it finishes; `on_done` after each. Stops at the first
/// journal write that fails.
pub fn run_into(
    run: &Run,
    pending: &[usize],
    journal: &JournalWriter,
    parallel: bool,
    on_done: &(dyn Fn() + Sync),
    runner: impl Fn(&Job) -> crate::trial::BatchEntry + Sync,
) -> Result<(), RunsError> {
    use rayon::prelude::*;
    let one = |&i: &usize| -> Result<(), RunsError> {
        let entry = runner(&run.job(i));
        journal.append(&journal_line(i, &entry))?;
        on_done();
        Ok(())
    };
    if parallel {
        pending.par_iter().try_for_each(one)
    } else {
        pending.iter().try_for_each(one)
    }
}
