//! Batches of trials: many seeds of one scene, in parallel over cores with the same
//! results as a sequential run, a CSV row per trial, and success rates with intervals.

use std::fmt::Write as _;

use rayon::prelude::*;
use serde::Serialize;

use super::{NoObserver, TrialResult, run_trial};
use crate::model::Model;

/// One trial of a batch: its result, or why it could not run (the batch goes on).
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum BatchEntry {
    /// The trial ran (whatever its outcome).
    Ran(Box<TrialResult>),
    /// The trial could not run; the seed and the cause.
    Failed {
        /// The trial's seed.
        seed: u64,
        /// The error, as text.
        error: String,
    },
}

/// Runs one trial per seed. With `parallel`, trials spread over rayon's pool; each
/// trial is independent and deterministic, so the entries equal a sequential run's,
/// in seed order. `on_done` is called once per finished trial (progress reporting).
pub fn run_batch(
    model: &Model,
    seeds: &[u64],
    parallel: bool,
    on_done: &(dyn Fn() + Sync),
) -> Vec<BatchEntry> {
    let one = |&seed: &u64| {
        let entry = match run_trial(model, seed, &mut NoObserver) {
            Ok(r) => BatchEntry::Ran(Box::new(r)),
            Err(e) => BatchEntry::Failed {
                seed,
                error: e.to_string(),
            },
        };
        on_done();
        entry
    };
    if parallel {
        seeds.par_iter().map(one).collect()
    } else {
        seeds.iter().map(one).collect()
    }
}

/// Wilson score interval for k successes in n trials at normal quantile `z`
/// (1.96 for 95 %); (0, 1) for n = 0.
pub fn wilson_interval(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At k = 0 and k = n the bounds are exactly 0 and 1; say so rather than round.
    let lo = if k == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// Success rate of a batch with its 95 % Wilson interval, and the count per cause.
#[derive(Debug, Clone, Serialize)]
pub struct BatchSummary {
    /// Trials attempted.
    pub trials: usize,
    /// Trials that held.
    pub held: usize,
    /// held / trials.
    pub success_rate: f64,
    /// 95 % Wilson interval of the success rate.
    pub ci95: (f64, f64),
    /// Count per outcome cause (`error` for trials that could not run).
    pub causes: std::collections::BTreeMap<String, usize>,
}

/// Summarises a batch.
pub fn summarise(entries: &[BatchEntry]) -> BatchSummary {
    let mut causes = std::collections::BTreeMap::new();
    let mut held = 0;
    for e in entries {
        let cause = match e {
            BatchEntry::Ran(r) => {
                held += usize::from(r.hold.held);
                r.hold.cause.as_str()
            }
            BatchEntry::Failed { .. } => "error",
        };
        *causes.entry(cause.to_string()).or_insert(0) += 1;
    }
    let n = entries.len();
    BatchSummary {
        trials: n,
        held,
        success_rate: if n == 0 { 0.0 } else { held as f64 / n as f64 },
        ci95: wilson_interval(held, n, 1.96),
        causes,
    }
}

/// One CSV row per trial: seed, object, grasp source, outcome, cause, drift, forces and
/// the smallest fraction of the protocol's disturbances held.
pub fn trials_csv(entries: &[BatchEntry]) -> String {
    let mut s = String::from(
        "seed,object,grasp,held,cause,max_drift_mm,max_drift_deg,contact_force_n,min_held_fraction,error\n",
    );
    for e in entries {
        match e {
            BatchEntry::Ran(r) => {
                let h = &r.hold;
                let grasp = match &r.grasp {
                    super::GraspOrigin::Scene => "scene",
                    super::GraspOrigin::Planner { .. } => "planner",
                    super::GraspOrigin::NoneFound => "none",
                };
                let forces: Vec<String> = h
                    .contact_force_n
                    .iter()
                    .map(|f| format!("{f:.4}"))
                    .collect();
                let min_held = h
                    .disturbances
                    .iter()
                    .map(|d| {
                        if d.target > 0.0 {
                            d.held_magnitude / d.target
                        } else {
                            1.0
                        }
                    })
                    .fold(f64::INFINITY, f64::min);
                let min_held = if min_held.is_finite() {
                    format!("{min_held:.4}")
                } else {
                    String::new()
                };
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{:.4},{:.4},{},{},",
                    r.seed,
                    r.object,
                    grasp,
                    h.held,
                    h.cause.as_str(),
                    h.max_drift_mm,
                    h.max_drift_deg,
                    forces.join(";"),
                    min_held
                );
            }
            BatchEntry::Failed { seed, error } => {
                let _ = writeln!(
                    s,
                    "{seed},,,false,error,,,,,\"{}\"",
                    error.replace('"', "'")
                );
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::wilson_interval;

    #[test]
    fn wilson_interval_matches_known_values() {
        // 8 of 10: the textbook 95 % Wilson interval is (0.490, 0.943).
        let (lo, hi) = wilson_interval(8, 10, 1.96);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_interval(0, 20, 1.96);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.1611).abs() < 1e-3, "{hi}");
    }
}
