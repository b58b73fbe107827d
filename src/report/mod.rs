//! Result files and human-readable summaries.
//!
//! `results.json` schema (version 1):
//! ```text
//! { "schema": "grasplab.results/1",
//!   "crate_version": "0.1.0",
//!   "scene": "default", "scene_path": "scenes/default.toml", "seed": 1,
//!   "trials": [ { "scene", "object", "seed",
//!                 "grasp": {"source": "scene"} | {"source": "none_found"} |
//!                          {"source": "planner", "contacts_mm", "distances_mm", "focus_mm",
//!                           "focus_offset_mm", "focus_radius_mm", "epsilon", "predicted_hold", "table"},
//!                 "hold": { "held": bool, "cause": "held|slipped|dropped|approach_failed|unreachable|physics_error|no_grasp",
//!                           "detail": str,
//!                           "approach": [ {"touched", "travel_mm", "touch_time_s"} x3 ],
//!                           "squeeze_force_n": [3], "contact_force_n": [3], "final_contact_force_n": [3],
//!                           "max_drift_mm", "max_drift_deg", "final_drift_mm", "final_drift_deg",
//!                           "disturbances": [ {"disturbance": {"kind": "force", "direction_deg"} | {"kind": "torque", "sign"},
//!                                              "target", "held_magnitude", "held", "peak_drift_mm", "peak_drift_deg"} ],
//!                           "sim_time_s", "steps" } } ] }
//! ```
//! Forces are newtons, torques N·m, drifts millimetres and degrees.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;
use thiserror::Error;

use crate::model::Model;
use crate::trial::{Disturbance, TrialResult};

/// Schema identifier written into every `results.json`.
pub const RESULTS_SCHEMA: &str = "grasplab.results/1";

/// Writing a result file failed.
#[derive(Debug, Error)]
pub enum ReportError {
    /// File-system error.
    #[error("{path}: {cause}")]
    Io {
        /// The file or directory.
        path: String,
        /// The error.
        cause: std::io::Error,
    },
    /// Serialisation error.
    #[error("serialising results: {0}")]
    Json(#[from] serde_json::Error),
}

#[derive(Serialize)]
struct ResultsFile<'a> {
    schema: &'static str,
    crate_version: &'static str,
    scene: &'a str,
    scene_path: String,
    seed: u64,
    trials: &'a [TrialResult],
}

/// Serialises the results of a run as pretty JSON.
pub fn results_json(model: &Model, trials: &[TrialResult]) -> Result<String, ReportError> {
    let file = ResultsFile {
        schema: RESULTS_SCHEMA,
        crate_version: env!("CARGO_PKG_VERSION"),
        scene: &model.name,
        scene_path: model.scene_path.display().to_string(),
        seed: model.seed,
        trials,
    };
    Ok(serde_json::to_string_pretty(&file)?)
}

/// Writes `results.json` into `dir` (created if needed) and returns its path.
pub fn write_results(
    dir: &Path,
    model: &Model,
    trials: &[TrialResult],
) -> Result<std::path::PathBuf, ReportError> {
    std::fs::create_dir_all(dir).map_err(|cause| ReportError::Io {
        path: dir.display().to_string(),
        cause,
    })?;
    let path = dir.join("results.json");
    let text = results_json(model, trials)?;
    std::fs::write(&path, text).map_err(|cause| ReportError::Io {
        path: path.display().to_string(),
        cause,
    })?;
    Ok(path)
}

/// A short human summary of one trial.
pub fn trial_summary(r: &TrialResult) -> String {
    let h = &r.hold;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} (object {}, seed {}): {} — {}",
        r.scene,
        r.object,
        r.seed,
        h.cause.as_str().to_uppercase(),
        h.detail
    );
    if let crate::trial::GraspOrigin::Planner {
        table,
        predicted_hold,
        ..
    } = &r.grasp
    {
        let _ = writeln!(
            s,
            "  grasp planned from the camera (open loop), predicted to {}:",
            if *predicted_hold { "hold" } else { "fail" }
        );
        for line in table.lines() {
            let _ = writeln!(s, "  {line}");
        }
    }
    if !h.contact_force_n.is_empty() {
        let list = |v: &[f64]| {
            v.iter()
                .map(|f| format!("{f:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            s,
            "  contact forces at lift [N]: {}   (commanded {})",
            list(&h.contact_force_n),
            list(&h.squeeze_force_n)
        );
    }
    let _ = writeln!(
        s,
        "  drift: max {:.3} mm / {:.3}°, final {:.3} mm / {:.3}°   ({:.2} s simulated, {} steps)",
        h.max_drift_mm, h.max_drift_deg, h.final_drift_mm, h.final_drift_deg, h.sim_time_s, h.steps
    );
    if !h.disturbances.is_empty() {
        let parts: Vec<String> = h
            .disturbances
            .iter()
            .map(|d| {
                let name = match d.disturbance {
                    Disturbance::Force { direction_deg } => format!("F{direction_deg:.0}°"),
                    Disturbance::Torque { sign } => {
                        if sign > 0.0 {
                            "T+".into()
                        } else {
                            "T-".into()
                        }
                    }
                };
                format!(
                    "{name} {:.3}/{:.3}{}",
                    d.held_magnitude,
                    d.target,
                    if d.held { "" } else { " ✗" }
                )
            })
            .collect();
        let _ = writeln!(s, "  largest disturbance held: {}", parts.join("  "));
    }
    s
}

#[derive(Serialize)]
struct BatchFile<'a> {
    schema: &'static str,
    crate_version: &'static str,
    scene: &'a str,
    scene_path: String,
    seed: u64,
    summary: &'a crate::trial::BatchSummary,
    trials: &'a [crate::trial::BatchEntry],
}

/// Writes a batch's `results.json` (the same schema, with a `summary` and, for trials
/// that could not run, `{seed, error}` entries) and `trials.csv` into `dir`.
pub fn write_batch_results(
    dir: &Path,
    model: &Model,
    entries: &[crate::trial::BatchEntry],
    summary: &crate::trial::BatchSummary,
) -> Result<(std::path::PathBuf, std::path::PathBuf), ReportError> {
    std::fs::create_dir_all(dir).map_err(|cause| ReportError::Io {
        path: dir.display().to_string(),
        cause,
    })?;
    let file = BatchFile {
        schema: RESULTS_SCHEMA,
        crate_version: env!("CARGO_PKG_VERSION"),
        scene: &model.name,
        scene_path: model.scene_path.display().to_string(),
        seed: model.seed,
        summary,
        trials: entries,
    };
    let json = dir.join("results.json");
    let csv = dir.join("trials.csv");
    for (path, text) in [
        (&json, serde_json::to_string_pretty(&file)?),
        (&csv, crate::trial::trials_csv(entries)),
    ] {
        std::fs::write(path, text).map_err(|cause| ReportError::Io {
            path: path.display().to_string(),
            cause,
        })?;
    }
    Ok((json, csv))
}
