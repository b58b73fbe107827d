//! `trials.csv`: one row per trial of a batch.

use std::fmt::Write as _;

use crate::trial::{BatchEntry, GraspOrigin};

/// One CSV row per trial: scene, seed, object, loop mode, grasp (source and planned
/// contacts), per finger the tangential positioning error before and after the correction
/// and the first match's motion vector, outcome and cause, drift, forces, the smallest
/// fraction of the protocol's disturbances held, and how far the object was pushed
/// before the squeeze. Finger lists are `;`-separated f1;f2;f3.
pub fn trials_csv(entries: &[BatchEntry]) -> String {
    let mut s = String::from(TRIALS_CSV_HEADER);
    for e in entries {
        s.push_str(&trials_csv_row(e));
    }
    s
}

/// The header line of `trials.csv`, with its newline.
pub const TRIALS_CSV_HEADER: &str = "scene,seed,object,loop,grasp,contacts_mm,predicted_hold,\
     error_before_mm,error_after_mm,correction_mm,motion_px,held,cause,max_drift_mm,\
     max_drift_deg,contact_force_n,min_held_fraction,object_pushed_mm,object_pushed_deg,\
     squeeze_predicted_hold,squeeze_predicted_drift_mm,error\n";

/// The `trials.csv` line of one trial, with its newline (see [`trials_csv`]).
pub fn trials_csv_row(e: &BatchEntry) -> String {
    let mut s = String::new();
    let join = |v: Vec<String>| v.join(";");
    {
        match e {
            BatchEntry::Ran(r) => {
                let h = &r.hold;
                let (grasp, contacts, predicted) = match &r.grasp {
                    GraspOrigin::Scene => ("scene", String::new(), String::new()),
                    GraspOrigin::Planner {
                        contacts_mm,
                        predicted_hold,
                        ..
                    } => (
                        "planner",
                        join(
                            contacts_mm
                                .iter()
                                .map(|c| format!("{:.2} {:.2}", c[0], c[1]))
                                .collect(),
                        ),
                        predicted_hold.to_string(),
                    ),
                    GraspOrigin::NoneFound => ("none", String::new(), String::new()),
                };
                let pos = &r.positioning;
                let before = join(
                    pos.iter()
                        .map(|p| format!("{:.3}", p.error_before_mm[0]))
                        .collect(),
                );
                let after = join(
                    pos.iter()
                        .map(|p| format!("{:.3}", p.error_after_mm[0]))
                        .collect(),
                );
                let correction = join(
                    pos.iter()
                        .map(|p| format!("{:.3}", p.correction_mm))
                        .collect(),
                );
                let motion = join(
                    pos.iter()
                        .map(|p| {
                            p.steps
                                .first()
                                .and_then(|s| s.matched)
                                .map_or(String::new(), |m| {
                                    format!("{:.2} {:.2}", m.motion_px[0], m.motion_px[1])
                                })
                        })
                        .collect(),
                );
                let forces = join(
                    h.contact_force_n
                        .iter()
                        .map(|f| format!("{f:.4}"))
                        .collect(),
                );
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
                let (pushed, pushed_deg) =
                    r.object_pushed.map_or((String::new(), String::new()), |p| {
                        (format!("{:.4}", p[0]), format!("{:.4}", p[1]))
                    });
                let (squeeze_held, squeeze_drift) = h
                    .squeeze_prediction
                    .map_or((String::new(), String::new()), |p| {
                        (p.held.to_string(), format!("{:.4}", p.max_drift_mm))
                    });
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{:.4},{:.4},{},{},{},{},{},{},",
                    r.scene,
                    r.seed,
                    r.object,
                    r.loop_mode.as_str(),
                    grasp,
                    contacts,
                    predicted,
                    before,
                    after,
                    correction,
                    motion,
                    h.held,
                    h.cause.as_str(),
                    h.max_drift_mm,
                    h.max_drift_deg,
                    forces,
                    min_held,
                    pushed,
                    pushed_deg,
                    squeeze_held,
                    squeeze_drift
                );
            }
            BatchEntry::Failed {
                scene,
                seed,
                loop_mode,
                error,
            } => {
                let _ = writeln!(
                    s,
                    "{scene},{seed},,{},,,,,,,,false,error,,,,,,,,,\"{}\"",
                    loop_mode.as_str(),
                    error.to_string().replace('"', "'")
                );
            }
        }
    }
    s
}
