//! The outcome taxonomy of a grasp trial and the figures reported with it.

use serde::{Deserialize, Serialize};

use super::hold_model::SqueezePrediction;

/// Why a trial ended the way it did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// The object stayed within tolerance through the whole disturbance protocol.
    Held,
    /// The object drifted beyond tolerance but stayed between the fingers.
    Slipped,
    /// The object left the hand (drifted past the drop distance, or fewer than two
    /// fingertips still touch it).
    Dropped,
    /// A fingertip travelled past the expected contact without touching.
    ApproachFailed,
    /// A contact, or the approach path to it, is outside a finger's workspace.
    Unreachable,
    /// The simulation produced NaN or a blow-up (a body faster than the configured limit).
    PhysicsError,
    /// The planner found no feasible force-closure grasp, so nothing was executed.
    NoGrasp,
}

impl Cause {
    /// Whether this cause means the grasp held.
    pub fn is_held(self) -> bool {
        self == Cause::Held
    }

    /// The snake_case name used in result files.
    pub fn as_str(self) -> &'static str {
        match self {
            Cause::Held => "held",
            Cause::Slipped => "slipped",
            Cause::Dropped => "dropped",
            Cause::ApproachFailed => "approach_failed",
            Cause::Unreachable => "unreachable",
            Cause::PhysicsError => "physics_error",
            Cause::NoGrasp => "no_grasp",
        }
    }
}

/// What kind of disturbance a protocol entry applies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Disturbance {
    /// A force at the object's centre of mass, direction in the palm frame.
    Force {
        /// Direction in the palm frame, degrees.
        direction_deg: f64,
    },
    /// A torque about the object's centre of mass; +1 counter-clockwise.
    Torque {
        /// +1.0 or −1.0.
        sign: f64,
    },
}

/// How one disturbance of the protocol went.
#[derive(Debug, Clone, Serialize)]
pub struct DisturbanceResult {
    /// What was applied.
    pub disturbance: Disturbance,
    /// The configured peak magnitude (N or N·m).
    pub target: f64,
    /// The largest magnitude reached while the object was within tolerance (N or N·m).
    pub held_magnitude: f64,
    /// Whether the whole ramp, hold and relaxation stayed within tolerance.
    pub held: bool,
    /// Largest translation drift during this entry, mm.
    pub peak_drift_mm: f64,
    /// Largest rotation drift during this entry, degrees.
    pub peak_drift_deg: f64,
}

/// The approach of one finger.
#[derive(Debug, Clone, Serialize)]
pub struct ApproachResult {
    /// Whether the fingertip touched the object.
    pub touched: bool,
    /// Commanded travel from the preshape until touch, mm.
    pub travel_mm: f64,
    /// Simulated time of touch, seconds from the start.
    pub touch_time_s: Option<f64>,
}

/// Everything a hold-test trial measured.
#[derive(Debug, Clone, Serialize)]
pub struct HoldReport {
    /// Whether the grasp held.
    pub held: bool,
    /// The cause of the outcome.
    pub cause: Cause,
    /// One line saying what happened, for people.
    pub detail: String,
    /// Per-finger approach.
    pub approach: Vec<ApproachResult>,
    /// Commanded squeeze force per finger, N.
    pub squeeze_force_n: Vec<f64>,
    /// Measured normal contact force per finger at the lift, N.
    pub contact_force_n: Vec<f64>,
    /// The hold test foretold from the squeezed contacts (absent when the trial ended
    /// before the squeeze).
    pub squeeze_prediction: Option<SqueezePrediction>,
    /// Measured normal contact force per finger at the end of the trial, N.
    pub final_contact_force_n: Vec<f64>,
    /// Largest translation drift of the object relative to the palm after the lift, mm.
    pub max_drift_mm: f64,
    /// Largest rotation drift after the lift, degrees.
    pub max_drift_deg: f64,
    /// Drift at the end of the trial, mm.
    pub final_drift_mm: f64,
    /// Rotation drift at the end, degrees.
    pub final_drift_deg: f64,
    /// The disturbance protocol, in order (entries after a failure are absent).
    pub disturbances: Vec<DisturbanceResult>,
    /// Simulated time, seconds.
    pub sim_time_s: f64,
    /// Physics steps taken.
    pub steps: u64,
}

/// What a trial has measured before its outcome is known (approach, squeeze, the
/// disturbances so far): the in-progress part of a [`HoldReport`].
#[derive(Debug, Clone, Default)]
pub struct Measured {
    /// Per-finger approach.
    pub approach: Vec<ApproachResult>,
    /// Commanded squeeze force per finger, N.
    pub squeeze_force_n: Vec<f64>,
    /// Measured normal contact force per finger at the lift, N.
    pub contact_force_n: Vec<f64>,
    /// The prediction made at the end of the squeeze.
    pub squeeze_prediction: Option<SqueezePrediction>,
    /// The disturbance protocol so far.
    pub disturbances: Vec<DisturbanceResult>,
}

/// How a trial ended: its cause and one line for people.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The cause of the outcome.
    pub cause: Cause,
    /// What happened, for people.
    pub detail: String,
}

impl Verdict {
    /// A verdict of `cause`, said in `detail`.
    pub fn new(cause: Cause, detail: impl Into<String>) -> Self {
        Self {
            cause,
            detail: detail.into(),
        }
    }
}

/// The object's drift relative to the palm since the lift: (largest, now), each as
/// (distance m, angle rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriftFigures {
    /// Largest (distance m, angle rad) since the lift.
    pub max: (f64, f64),
    /// Now.
    pub current: (f64, f64),
}

impl HoldReport {
    /// The report of a trial that ended with `verdict`, from what it measured, its drift
    /// since the lift (absent before the lift), the contact forces at its end, and its
    /// simulated time and steps.
    pub fn conclude(
        measured: Measured,
        drift: Option<DriftFigures>,
        final_contact_force_n: Vec<f64>,
        sim_time_s: f64,
        steps: u64,
        verdict: Verdict,
    ) -> Self {
        let d = drift.unwrap_or_default();
        Self {
            held: verdict.cause.is_held(),
            cause: verdict.cause,
            detail: verdict.detail,
            approach: measured.approach,
            squeeze_force_n: measured.squeeze_force_n,
            contact_force_n: measured.contact_force_n,
            squeeze_prediction: measured.squeeze_prediction,
            final_contact_force_n,
            max_drift_mm: d.max.0 * 1e3,
            max_drift_deg: d.max.1.to_degrees(),
            final_drift_mm: d.current.0 * 1e3,
            final_drift_deg: d.current.1.to_degrees(),
            disturbances: measured.disturbances,
            sim_time_s,
            steps,
        }
    }

    /// A report for a trial that ended before any physics ran.
    pub(crate) fn early(cause: Cause, detail: String) -> Self {
        Self {
            held: false,
            cause,
            detail,
            approach: Vec::new(),
            squeeze_force_n: Vec::new(),
            contact_force_n: Vec::new(),
            squeeze_prediction: None,
            final_contact_force_n: Vec::new(),
            max_drift_mm: 0.0,
            max_drift_deg: 0.0,
            final_drift_mm: 0.0,
            final_drift_deg: 0.0,
            disturbances: Vec::new(),
            sim_time_s: 0.0,
            steps: 0,
        }
    }
}
