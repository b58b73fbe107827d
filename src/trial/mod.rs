//! Trials: grasp execution, the tactile correction, the physical hold test, and batches.
//!
//! Files by job, in dependency order: [`observer`] (hooks and phases) → `outcome` (the
//! taxonomy and reports) → `execution` (preshape, guarded moves, squeeze) → `statics`
//! (squeeze forces) → `protocol` (the hold test) → `perturbation` (what varies per trial:
//! [`RunConfig`], [`TrialErrors`], [`TrialSetup`]) → `closed_loop` (measure and correct) →
//! `plan` (camera → vision → planner on a scene) → `run` ([`run_trial`]) → `batch` and
//! `sweep` (many runs over rayon).

mod batch;
mod closed_loop;
mod execution;
mod hold_model;
pub mod observer;
mod outcome;
mod perturbation;
mod plan;
mod protocol;
mod run;
mod statics;
mod sweep;
mod tactile_observer;

pub use batch::{BatchEntry, Job, map_job_indices, map_jobs, run_batch, run_jobs};
pub use closed_loop::{
    ClosedLoopError, CodingFigures, CorrectionStep, CorrectionStop, FingerPositioning, Next,
    Offsets, Probe, ProbeSite, TouchMatch, TouchMatcher, TouchSite, VisualReference, after_miss,
    after_touch, correct, decide_at_contact, in_contact_frame, measure_touch, probe_sites,
    true_errors,
};
pub use execution::{Execution, Grasped, PlannedContact, planned_contacts};
pub use hold_model::{
    ProtocolEntry, SqueezePrediction, predict_at_squeeze, predict_from_contacts, protocol_wrenches,
    squeezed_contacts,
};
pub use observer::{MatchSnapshot, NoObserver, Phase, StageTimes, TrialObserver};
pub use outcome::{
    ApproachResult, Cause, Disturbance, DisturbanceResult, DriftFigures, HoldReport, Measured,
    Verdict,
};
pub use perturbation::{RunConfig, TrialErrors, TrialSetup};
pub use plan::{
    CameraPlan, PipelineError, assign_fingers, camera_ranking, evaluate_scene_grasp,
    feasibility_with_palm, grasp_from_world_contacts, palm_facing, plan_from_camera,
    plan_true_polygon, plan_with_camera, plan_with_camera_timed, predict_hold, predicted_epsilon,
    ranks_above, render_scene, world_feasibility,
};
pub use protocol::{execute_grasp, hold_test, run_hold_test};
pub use run::{GraspOrigin, LoopMode, TrialError, TrialNote, TrialResult, run_trial};
pub use statics::squeeze_forces_for;
pub use sweep::{SweepJob, sweep_jobs};
pub use tactile_observer::{FingerSample, TactileObserver, TactileSample};
