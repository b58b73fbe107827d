//! Result files and human-readable summaries.
//!
//! The machine-checkable schemas are in the repository's `schemas/`
//! (`results.schema.json`, `grasp_map.schema.json`, `trials_csv.md`), validated against
//! what the CLI writes by `tests/schemas.rs`; the sketch below is for reading.
//!
//! `results.json` schema (version 4: the hold report carries the prediction made at the
//! squeeze, the summaries its confusion matrix; version 3 put the planned grasp's Table 1
//! row in as data):
//! ```text
//! { "schema": "grasplab.results/4",
//!   "crate_version": "0.1.0",
//!   "scenes": [ {"name", "path", "object_notes": [str] (absent when none)} ], "seed": 1,
//!   "summary": {...},                       (batches: per loop mode, see below)
//!   "trials": [ { "scene", "object", "seed", "loop_mode": "open|closed",
//!                 "errors": { "finger_offsets_mm": [[x, y] x3], "object_offset_mm", "object_rotation_deg",
//!                             "camera_offset_mm", "camera_rotation_deg" },
//!                 "grasp": {"source": "scene"} | {"source": "none_found"} |
//!                          {"source": "planner", "contacts_mm", "distances_mm", "focus_mm",
//!                           "focus_offset_mm", "focus_radius_mm", "epsilon", "regions", "predicted_hold"},
//!                 "positioning": [ { "finger", "error_before_mm": [t, n], "error_after_mm": [t, n],
//!                                    "correction_mm",
//!                                    "steps": [ { "time_s", "site": "planned|probe|corrected",
//!                                                 "matched": null | { "motion_px": [u, v], "recentred",
//!                                                     "tangent_observable", "normal_observable", "weak",
//!                                                     "out_of_range", "mad",
//!                                                     "coding": {"bits", "entropy_bits", "psnr_db", "mean_abs_error"} },
//!                                                 "estimated_error_mm": [t, n], "next_target_mm" } ] } x3 ],
//!                 "object_pushed": [mm, deg] | null,
//!                 "notes": [ {"kind": "no_vertex_probes", "reason"} ]   (absent when none),
//!                 "hold": { "held": bool, "cause": "held|slipped|dropped|approach_failed|unreachable|physics_error|no_grasp",
//!                           "detail": str,
//!                           "approach": [ {"touched", "travel_mm", "touch_time_s"} x3 ],
//!                           "squeeze_force_n": [3], "contact_force_n": [3], "final_contact_force_n": [3],
//!                           "squeeze_prediction": null | { "held", "max_drift_mm" (null: unbounded),
//!                                "max_rotation_deg", "worst": {disturbance as below}, "touching" },
//!                           "max_drift_mm", "max_drift_deg", "final_drift_mm", "final_drift_deg",
//!                           "disturbances": [ {"disturbance": {"kind": "force", "direction_deg"} | {"kind": "torque", "sign"},
//!                                              "target", "held_magnitude", "held", "peak_drift_mm", "peak_drift_deg"} ],
//!                           "sim_time_s", "steps" } }
//!               | { "scene", "seed", "loop_mode", "error" } ] }
//! summary: { "trials", "modes": [ { "loop_mode", "trials", "held", "success_rate", "ci95": [lo, hi],
//!                                   "causes": {cause: n}, "confusion": {...}, "confusion_at_squeeze": {...},
//!                                   "mean_tangential_error_mm": [before, after],
//!                                   "pushed": {"measured", "beyond_tolerance", "max_mm"} } ],
//!           "groups": [ { "group", "scenes", "modes": [as above], "comparison" } ],  (by the scenes' `group` key, else per scene)
//!            "comparison": null | { "difference", "z", "p_one_sided", "only_closed_held", "only_open_held",
//!                                   "mcnemar_p_one_sided" } }
//! ```
//! Positioning errors are (tangential, normal) along the planned contact's tangent and
//! inward normal. Forces are newtons, torques N·m, drifts millimetres and degrees.

mod plot;

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;
use thiserror::Error;

mod csv;

pub use crate::stats::SweepPoint;
pub use csv::{TRIALS_CSV_HEADER, trials_csv, trials_csv_row};

use crate::model::Model;
use crate::trial::{Disturbance, TrialResult};

/// Schema identifier written into every `results.json`.
pub const RESULTS_SCHEMA: &str = "grasplab.results/4";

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
    /// Drawing a plot failed.
    #[error("{path}: plotting: {reason}")]
    Plot {
        /// The image file.
        path: String,
        /// What failed.
        reason: String,
    },
    /// Writing an image failed.
    #[error("{path}: writing the image: {reason}")]
    Image {
        /// The image file.
        path: String,
        /// What failed.
        reason: String,
    },
}

/// A scene as result files name it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneRef {
    /// The scene's name.
    pub name: String,
    /// The scene file, as given.
    pub path: String,
    /// What loading the object changed (holes ignored, collider simplified); absent when
    /// nothing.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub object_notes: Vec<String>,
}

impl SceneRef {
    /// How result files name `model`.
    pub fn of(model: &Model) -> Self {
        SceneRef {
            name: model.name.clone(),
            path: model.scene_path.display().to_string(),
            object_notes: model.object.asset.notes.clone(),
        }
    }
}

fn scene_refs(models: &[&Model]) -> Vec<SceneRef> {
    models.iter().map(|m| SceneRef::of(m)).collect()
}

#[derive(Serialize)]
struct ResultsFile<'a> {
    schema: &'static str,
    crate_version: &'static str,
    scenes: Vec<SceneRef>,
    seed: u64,
    trials: &'a [TrialResult],
}

/// Serialises the results of a run as pretty JSON.
pub fn results_json(model: &Model, trials: &[TrialResult]) -> Result<String, ReportError> {
    let file = ResultsFile {
        schema: RESULTS_SCHEMA,
        crate_version: env!("CARGO_PKG_VERSION"),
        scenes: scene_refs(&[model]),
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
    create_dir(dir)?;
    let path = dir.join("results.json");
    write_text(&path, &results_json(model, trials)?)?;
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
    for note in &r.notes {
        match note {
            crate::trial::TrialNote::NoVertexProbes { reason } => {
                let _ = writeln!(
                    s,
                    "  note: the closed loop ran without vertex probes: vision found no object \
                     polygon in the frame ({reason})"
                );
            }
        }
    }
    let mode = match r.loop_mode {
        crate::trial::LoopMode::Open => "open loop",
        crate::trial::LoopMode::Closed => "closed loop",
    };
    match &r.grasp {
        crate::trial::GraspOrigin::Planner {
            quality,
            predicted_hold,
            ..
        } => {
            let table = crate::planner::format_rows([*quality]);
            let _ = writeln!(
                s,
                "  grasp planned from the camera ({mode}), predicted to {}:",
                if *predicted_hold { "hold" } else { "fail" }
            );
            for line in table.lines() {
                let _ = writeln!(s, "  {line}");
            }
        }
        crate::trial::GraspOrigin::Scene => {
            let _ = writeln!(s, "  the scene's grasp ({mode})");
        }
        crate::trial::GraspOrigin::NoneFound => {}
    }
    if !r.positioning.is_empty() {
        let _ = writeln!(
            s,
            "  positioning (tangential, normal) mm: error at touch -> after correction; moves by touch"
        );
        for p in &r.positioning {
            let probes = p
                .steps
                .iter()
                .filter(|s| s.site == crate::trial::TouchSite::Probe)
                .count();
            let first = p.steps.first().and_then(|s| s.matched);
            let motion = first.map_or("no match".to_string(), |m| {
                format!(
                    "motion ({:+.1}, {:+.1}) px{}",
                    m.motion_px[0],
                    m.motion_px[1],
                    if m.tangent_observable {
                        ""
                    } else {
                        ", tangent undetermined"
                    }
                )
            });
            let bits: usize = p
                .steps
                .iter()
                .filter_map(|s| s.matched.map(|m| m.coding.bits))
                .sum();
            let _ = writeln!(
                s,
                "    {}: ({:+.2}, {:+.2}) -> ({:+.2}, {:+.2}); correction {:+.2} mm; {} touches ({} probes); first {}; G_e coded in {} bits",
                p.finger,
                p.error_before_mm[0],
                p.error_before_mm[1],
                p.error_after_mm[0],
                p.error_after_mm[1],
                p.correction_mm,
                p.steps.len(),
                probes,
                motion,
                bits
            );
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
    if let Some(p) = &h.squeeze_prediction {
        let figure = |x: f64, unit: &str| {
            if x.is_finite() {
                format!("{x:.3}{unit}")
            } else {
                "unbounded".to_string()
            }
        };
        let _ = writeln!(
            s,
            "  predicted at the squeeze: {} (stiffness model over the protocol: drift up to {} / {}, {} fingertips pressing)",
            if p.held { "hold" } else { "fail" },
            figure(p.max_drift_mm, " mm"),
            figure(p.max_rotation_deg, "°"),
            p.touching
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
struct BatchFile<'a, T: Serialize + ?Sized> {
    schema: &'static str,
    crate_version: &'static str,
    scenes: &'a [SceneRef],
    seed: u64,
    summary: &'a crate::stats::BatchSummary,
    trials: &'a T,
}

/// Every result file is written to a temporary name and renamed when complete
/// ([`crate::fsio::AtomicFile`]), so a failed write leaves no partial file.
fn write_text(path: &Path, text: &str) -> Result<(), ReportError> {
    crate::fsio::write_atomic(path, text.as_bytes()).map_err(|cause| io_error(path, cause))
}

fn io_error(path: &Path, cause: std::io::Error) -> ReportError {
    ReportError::Io {
        path: path.display().to_string(),
        cause,
    }
}

/// Writes pretty JSON of `value` to `path` as it serialises (a batch of many trials never
/// holds its whole text in memory), through a temporary file.
fn write_json(path: &Path, value: &impl Serialize) -> Result<(), ReportError> {
    write_streamed(path, &mut |out| {
        Ok(serde_json::to_writer_pretty(out, value)?)
    })
}

/// Writes `path` through a temporary file as `write` produces it (buffered): a file of
/// many trials is never held whole in memory.
fn write_streamed(
    path: &Path,
    write: &mut dyn FnMut(&mut dyn std::io::Write) -> Result<(), ReportError>,
) -> Result<(), ReportError> {
    use std::io::Write as _;
    let file = crate::fsio::AtomicFile::new(path);
    let out = std::fs::File::create(file.temp_path()).map_err(|e| io_error(path, e))?;
    let mut out = std::io::BufWriter::new(out);
    write(&mut out)?;
    out.flush().map_err(|e| io_error(path, e))?;
    drop(out);
    file.commit().map_err(|e| io_error(path, e))
}

fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|cause| ReportError::Io {
        path: dir.display().to_string(),
        cause,
    })
}

/// Writes a batch's `results.json` (the same schema, with a `summary` and, for trials
/// that could not run, `{scene, seed, loop_mode, error}` entries) and `trials.csv` into
/// `dir`. `models` are the scenes the batch ran; `seed` its first seed.
pub fn write_batch_results(
    dir: &Path,
    models: &[&Model],
    seed: u64,
    entries: &[crate::trial::BatchEntry],
    summary: &crate::stats::BatchSummary,
) -> Result<(std::path::PathBuf, std::path::PathBuf), ReportError> {
    let rows = |out: &mut dyn std::io::Write| -> std::io::Result<()> {
        for e in entries {
            out.write_all(trials_csv_row(e).as_bytes())?;
        }
        Ok(())
    };
    write_batch_files(dir, &scene_refs(models), seed, summary, entries, &rows)
}

/// [`write_batch_results`] with the trials from elsewhere: `trials` serialises as the
/// `trials` list (e.g. streamed from a journal), `csv_rows` writes `trials.csv`'s rows in
/// the same order (the header is written first).
pub fn write_batch_files<T: Serialize + ?Sized>(
    dir: &Path,
    scenes: &[SceneRef],
    seed: u64,
    summary: &crate::stats::BatchSummary,
    trials: &T,
    csv_rows: &dyn Fn(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(std::path::PathBuf, std::path::PathBuf), ReportError> {
    create_dir(dir)?;
    let file = BatchFile {
        schema: RESULTS_SCHEMA,
        crate_version: env!("CARGO_PKG_VERSION"),
        scenes,
        seed,
        summary,
        trials,
    };
    let json = dir.join("results.json");
    let csv = dir.join("trials.csv");
    write_json(&json, &file)?;
    write_streamed(&csv, &mut |out| {
        out.write_all(TRIALS_CSV_HEADER.as_bytes())
            .and_then(|()| csv_rows(out))
            .map_err(|e| io_error(&csv, e))
    })?;
    Ok((json, csv))
}

/// A batch summary in a few lines: per loop mode the success rate with its interval, the
/// causes and the prediction's agreement; then closed against open.
pub fn batch_summary_text(label: &str, summary: &crate::stats::BatchSummary) -> String {
    let mut s = String::new();
    for m in &summary.modes {
        let c = &m.confusion;
        let _ = writeln!(
            s,
            "{label} [{} loop]: {} trials, held {} = {:.1} % (95 % CI {:.1}-{:.1} %); causes {}",
            m.loop_mode.as_str(),
            m.trials,
            m.held,
            100.0 * m.success_rate,
            100.0 * m.ci95.0,
            100.0 * m.ci95.1,
            m.causes
                .by_name()
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(
            s,
            "  |tangential error| mean {:.2} mm at touch -> {:.2} mm at the squeeze; prediction vs outcome: \
             held/held {}, held/failed {}, failed/held {}, failed/failed {}, unpredicted {}",
            m.mean_tangential_error_mm.0,
            m.mean_tangential_error_mm.1,
            c.predicted_held_and_held,
            c.predicted_held_but_failed,
            c.predicted_failed_but_held,
            c.predicted_failed_and_failed,
            c.unpredicted
        );
        let q = &m.confusion_at_squeeze;
        let _ = writeln!(
            s,
            "  prediction at the squeeze vs outcome: held/held {}, held/failed {}, failed/held {}, \
             failed/failed {} (agreement {:.1} %), not squeezed {}",
            q.predicted_held_and_held,
            q.predicted_held_but_failed,
            q.predicted_failed_but_held,
            q.predicted_failed_and_failed,
            100.0 * q.agreement(),
            q.unpredicted
        );
        let p = &m.pushed;
        let _ = writeln!(
            s,
            "  object pushed before the squeeze beyond {} mm or {}°: {} of {} trials (largest {:.2} mm)",
            crate::stats::PushSummary::TOLERANCE_MM,
            crate::stats::PushSummary::TOLERANCE_DEG,
            p.beyond_tolerance,
            p.measured,
            p.max_mm
        );
    }
    if let Some(c) = &summary.comparison {
        let _ = writeln!(
            s,
            "  closed - open: {:+.1} points; two-proportion z = {:.2} (one-sided p = {:.2e}); \
             paired: {} seeds held only closed, {} only open (McNemar exact one-sided p = {:.2e})",
            100.0 * c.difference,
            c.z,
            c.p_one_sided,
            c.only_closed_held,
            c.only_open_held,
            c.mcnemar_p_one_sided
        );
    }
    if summary.groups.len() > 1 {
        let _ = writeln!(
            s,
            "  per group: held (95 % CI), prediction agreement (planned / at the squeeze), pushed beyond tolerance"
        );
        for g in &summary.groups {
            let mut line = format!("    {:<14} {:>3} scenes", g.group, g.scenes);
            for m in &g.modes {
                let _ = write!(
                    line,
                    " | {} {:>5.1} % ({:>5.1}-{:>5.1}) agree {:>5.1}/{:>5.1} % pushed {}/{}",
                    m.loop_mode.as_str(),
                    100.0 * m.success_rate,
                    100.0 * m.ci95.0,
                    100.0 * m.ci95.1,
                    100.0 * m.confusion.agreement(),
                    100.0 * m.confusion_at_squeeze.agreement(),
                    m.pushed.beyond_tolerance,
                    m.pushed.measured
                );
            }
            let _ = writeln!(s, "{line}");
        }
    }
    s
}

/// The files a sweep wrote.
#[derive(Debug, Clone)]
pub struct SweepFiles {
    /// `sweep.csv`: one row per σ, group ("all" first) and loop mode.
    pub csv: std::path::PathBuf,
    /// `sweep.png`: success rate against σ over all scenes, both loops.
    pub png: std::path::PathBuf,
    /// `sweep_groups.png`: the same per group (absent with a single group).
    pub groups_png: Option<std::path::PathBuf>,
    /// `sweep_causes.png`: per σ and loop mode, the outcome causes stacked.
    pub causes_png: std::path::PathBuf,
    /// `sweep_confusion.png`: per σ and loop mode, the prediction's confusion matrix
    /// against the hold test, as a table.
    pub confusion_png: std::path::PathBuf,
    /// `sweep_summary.json`: the batch summary at every σ (groups, causes, confusion
    /// matrices, closed against open).
    pub json: std::path::PathBuf,
    /// `sweep_trials.csv`: the `trials.csv` rows of every σ, with σ first.
    pub trials_csv: std::path::PathBuf,
}

/// Writes a sweep's files into `dir` ([`SweepFiles`]): `summaries` one per σ;
/// `trial_rows(k, out)` writes the `trials.csv` rows of the trials at `summaries[k]`'s σ,
/// in order.
pub fn write_sweep(
    dir: &Path,
    title: &str,
    summaries: &[crate::stats::SweepSummary],
    trial_rows: &dyn Fn(usize, &mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<SweepFiles, ReportError> {
    create_dir(dir)?;
    let points = crate::stats::sweep_points(summaries);
    let mut csv = String::from(
        "finger_sigma_mm,group,loop,trials,held,success_rate,ci95_lo,ci95_hi,\
         mean_tangential_error_before_mm,mean_tangential_error_after_mm,pushed_beyond_tolerance,\
         pushed_measured,prediction_agreement,squeeze_prediction_agreement\n",
    );
    let nan_empty = |x: f64| {
        if x.is_finite() {
            format!("{x:.4}")
        } else {
            String::new()
        }
    };
    for p in &points {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{:.4},{:.4},{:.4},{},{},{},{},{},{}",
            p.finger_sigma_mm,
            p.group.as_deref().unwrap_or("all"),
            p.loop_mode.as_str(),
            p.trials,
            p.held,
            p.success_rate,
            p.ci95.0,
            p.ci95.1,
            nan_empty(p.mean_tangential_error_mm.0),
            nan_empty(p.mean_tangential_error_mm.1),
            p.pushed.beyond_tolerance,
            p.pushed.measured,
            nan_empty(p.agreement_planned),
            nan_empty(p.agreement_at_squeeze)
        );
    }
    let csv_path = dir.join("sweep.csv");
    write_text(&csv_path, &csv)?;
    let json_path = dir.join("sweep_summary.json");
    write_json(
        &json_path,
        &serde_json::json!({ "schema": "grasplab.sweep/1", "sweep": summaries }),
    )?;
    // `trials.csv` of each σ, its header once, σ first.
    let trials_path = dir.join("sweep_trials.csv");
    write_streamed(&trials_path, &mut |out| {
        let mut rows = || -> std::io::Result<()> {
            write!(out, "finger_sigma_mm,{TRIALS_CSV_HEADER}")?;
            for (k, s) in summaries.iter().enumerate() {
                let mut of = Vec::new();
                trial_rows(k, &mut of)?;
                for line in String::from_utf8_lossy(&of).lines() {
                    writeln!(out, "{},{line}", s.finger_sigma_mm)?;
                }
            }
            Ok(())
        };
        rows().map_err(|e| io_error(&trials_path, e))
    })?;
    let all: Vec<SweepPoint> = points
        .iter()
        .filter(|p| p.group.is_none())
        .cloned()
        .collect();
    let png_path = dir.join("sweep.png");
    write_png(&png_path, |tmp| plot::sweep_png(tmp, title, &all))?;
    let mut groups: Vec<(String, Vec<SweepPoint>)> = Vec::new();
    for p in points.iter().filter(|p| p.group.is_some()) {
        let g = p.group.clone().unwrap_or_default();
        match groups.iter_mut().find(|(name, _)| *name == g) {
            Some((_, v)) => v.push(p.clone()),
            None => groups.push((g, vec![p.clone()])),
        }
    }
    let causes_png = dir.join("sweep_causes.png");
    write_png(&causes_png, |tmp| {
        plot::sweep_causes_png(tmp, &format!("{title}: outcomes"), summaries)
    })?;
    let confusion_png = dir.join("sweep_confusion.png");
    write_png(&confusion_png, |tmp| {
        plot::confusion_png(
            tmp,
            &format!("{title}: prediction against physics"),
            summaries,
        )
    })?;
    let groups_png = if groups.len() > 1 {
        let path = dir.join("sweep_groups.png");
        write_png(&path, |tmp| plot::sweep_groups_png(tmp, &groups))?;
        Some(path)
    } else {
        None
    };
    Ok(SweepFiles {
        csv: csv_path,
        png: png_path,
        groups_png,
        causes_png,
        confusion_png,
        json: json_path,
        trials_csv: trials_path,
    })
}

/// Writes a PNG through `draw` (which writes to the path it is given) atomically.
fn write_png(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), ReportError> {
    let png = crate::fsio::AtomicFile::new(path);
    draw(png.temp_path()).map_err(|e| ReportError::Plot {
        path: path.display().to_string(),
        reason: e,
    })?;
    png.commit().map_err(|e| io_error(path, e))
}

/// The first line of a plan-only run: what the camera and vision saw.
pub fn camera_plan_text(model: &Model, cam: &crate::trial::CameraPlan) -> String {
    let v = &cam.features;
    format!(
        "{} (object {}): camera {}x{} px at {} mm/px; vision: {} vertices, com ({:.2}, {:.2}) mm{}\n",
        model.name,
        model.object.asset.name,
        model.camera.width_px,
        model.camera.height_px,
        model.camera.pixel_pitch_mm,
        v.vlist.len(),
        v.com.world_m.x * 1e3,
        v.com.world_m.y * 1e3,
        if v.notes.partial {
            " (object cut by the frame border)"
        } else {
            ""
        }
    ) + &palm_text(model, cam)
}

/// A line on where the plan put the palm, when it moved or turned it
/// (`palm_placement = "grasp"`).
fn palm_text(model: &Model, cam: &crate::trial::CameraPlan) -> String {
    let (was, now) = (model.hand.palm_pose, cam.palm_pose);
    if was == now {
        return String::new();
    }
    format!(
        "palm placed over the grasp: ({:.2}, {:.2}) mm, {:.1}° (the scene's: ({:.2}, {:.2}) mm, {:.1}°)\n",
        now.translation.x * 1e3,
        now.translation.y * 1e3,
        now.angle_rad.to_degrees(),
        was.translation.x * 1e3,
        was.translation.y * 1e3,
        was.angle_rad.to_degrees()
    )
}

/// One line on the scene's own grasp as the planner judges it.
pub fn scene_grasp_text(eval: &crate::planner::GraspEvaluation) -> String {
    let a = &eval.analysis;
    format!(
        "scene grasp: force closure {} (geometric {}, wrench {}), epsilon {:.4}, feasible {}\n",
        a.force_closure,
        a.geometric,
        a.wrench,
        a.quality.as_ref().map_or(0.0, |q| q.epsilon),
        eval.infeasible
            .map_or("yes".to_string(), |r| format!("no ({})", r.as_str()))
    )
}

/// Writes the camera frame to `path` and, beside it, `<stem>_features.png` with the
/// features drawn; returns the overlay's path.
pub fn write_frame_images(
    path: &Path,
    cam: &crate::trial::CameraPlan,
) -> Result<std::path::PathBuf, ReportError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        create_dir(dir)?;
    }
    let image_error = |p: &Path, e: image::ImageError| ReportError::Image {
        path: p.display().to_string(),
        reason: e.to_string(),
    };
    let frame = crate::fsio::AtomicFile::new(path);
    cam.frame
        .save(frame.temp_path())
        .map_err(|e| image_error(path, e))?;
    let stem = path
        .file_stem()
        .map_or("frame".into(), |s| s.to_string_lossy().into_owned());
    let overlay = path.with_file_name(format!("{stem}_features.png"));
    let overlay_file = crate::fsio::AtomicFile::new(&overlay);
    crate::vision::draw_features(&cam.frame, &cam.features)
        .save(overlay_file.temp_path())
        .map_err(|e| image_error(&overlay, e))?;
    frame.commit().map_err(|e| io_error(path, e))?;
    overlay_file.commit().map_err(|e| io_error(&overlay, e))?;
    Ok(overlay)
}
