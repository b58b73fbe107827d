//! Batches of trials: many runs (seeds, scenes, loop modes, error levels) in parallel over
//! cores with the same results as a sequential run. A trial that cannot run is recorded with
//! its error and the batch goes on.

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Serialize, Serializer};

use super::observer::NoObserver;
use super::perturbation::RunConfig;
use super::run::{LoopMode, TrialResult, run_trial};
use crate::model::Model;

/// One trial to run: a model and how to run it.
#[derive(Debug, Clone, Copy)]
pub struct Job<'m> {
    /// The scene.
    pub model: &'m Model,
    /// Seed, loop mode and error model of this trial.
    pub run: RunConfig,
}

/// One trial of a batch: its result, or why it could not run (the batch goes on).
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum BatchEntry {
    /// The trial ran (whatever its outcome).
    Ran(Box<TrialResult>),
    /// The trial could not run; the seed and the cause.
    Failed {
        /// Scene name.
        scene: String,
        /// The trial's seed.
        seed: u64,
        /// Open or closed loop.
        loop_mode: LoopMode,
        /// The error, kept whole (a [`TrialError`], or a recorder's error wrapping one:
        /// downcast to inspect it; shared, since entries are cloned into per-scene
        /// summaries); written as its message.
        #[serde(serialize_with = "display")]
        error: Arc<dyn std::error::Error + Send + Sync>,
    },
}

fn display<S: Serializer>(
    e: &Arc<dyn std::error::Error + Send + Sync>,
    s: S,
) -> Result<S::Ok, S::Error> {
    s.collect_str(e)
}

impl BatchEntry {
    /// The entry of `job`, run without an observer.
    pub fn run(job: &Job) -> Self {
        match run_trial(job.model, &job.run, &mut NoObserver) {
            Ok(r) => BatchEntry::Ran(Box::new(r)),
            Err(e) => BatchEntry::failed(job, e),
        }
    }

    /// The entry of `job` that could not run because of `error`.
    pub fn failed(job: &Job, error: impl std::error::Error + Send + Sync + 'static) -> Self {
        BatchEntry::Failed {
            scene: job.model.name.clone(),
            seed: job.run.seed,
            loop_mode: job.run.loop_mode,
            error: Arc::new(error),
        }
    }

    /// The loop mode the trial ran (or was to run) in.
    pub fn loop_mode(&self) -> LoopMode {
        match self {
            BatchEntry::Ran(r) => r.loop_mode,
            BatchEntry::Failed { loop_mode, .. } => *loop_mode,
        }
    }

    /// The trial's seed.
    pub fn seed(&self) -> u64 {
        match self {
            BatchEntry::Ran(r) => r.seed,
            BatchEntry::Failed { seed, .. } => *seed,
        }
    }

    /// The scene's name.
    pub fn scene(&self) -> &str {
        match self {
            BatchEntry::Ran(r) => &r.scene,
            BatchEntry::Failed { scene, .. } => scene,
        }
    }

    /// Whether the grasp held (false for a trial that could not run).
    pub fn held(&self) -> bool {
        matches!(self, BatchEntry::Ran(r) if r.hold.held)
    }
}

/// Runs one trial of `model` per seed (in its own loop mode and errors). With `parallel`,
/// trials spread over rayon's pool; each trial is independent and deterministic, so the
/// entries equal a sequential run's, in seed order. `on_done` is called once per finished
/// trial (progress reporting).
pub fn run_batch(
    model: &Model,
    seeds: &[u64],
    parallel: bool,
    on_done: &(dyn Fn() + Sync),
) -> Vec<BatchEntry> {
    let run = RunConfig::of(model);
    let jobs: Vec<Job> = seeds
        .iter()
        .map(|&s| Job {
            model,
            run: run.with_seed(s),
        })
        .collect();
    run_jobs(&jobs, parallel, on_done)
}

/// Runs `jobs` in the given order, over rayon's pool when `parallel`.
pub fn run_jobs(jobs: &[Job], parallel: bool, on_done: &(dyn Fn() + Sync)) -> Vec<BatchEntry> {
    map_jobs(jobs, parallel, on_done, BatchEntry::run)
}

/// The entry `run` makes of each job, in the jobs' order, over rayon's pool when
/// `parallel` (each trial is independent and deterministic, so both orders of work give
/// the same entries); `on_done` after each.
pub fn map_jobs(
    jobs: &[Job],
    parallel: bool,
    on_done: &(dyn Fn() + Sync),
    run: impl Fn(&Job) -> BatchEntry + Sync,
) -> Vec<BatchEntry> {
    map_job_indices(jobs.len(), &|i| jobs[i], parallel, on_done, run)
}

/// [`map_jobs`] over `count` jobs made on demand by `job_at(i)`, i in 0..count, in that
/// order: a batch of many trials never holds its list of jobs, only their entries.
pub fn map_job_indices<'m>(
    count: usize,
    job_at: &(dyn Fn(usize) -> Job<'m> + Sync),
    parallel: bool,
    on_done: &(dyn Fn() + Sync),
    run: impl Fn(&Job) -> BatchEntry + Sync,
) -> Vec<BatchEntry> {
    let one = |i: usize| {
        let entry = run(&job_at(i));
        on_done();
        entry
    };
    if parallel {
        (0..count).into_par_iter().map(one).collect()
    } else {
        (0..count).map(one).collect()
    }
}
