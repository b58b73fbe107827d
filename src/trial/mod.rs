//! Trials: grasp execution, the physical hold test, and the outcome taxonomy.

mod hold;
mod outcome;
mod plan;

pub use hold::{
    Grasped, NoObserver, Phase, TrialObserver, execute_grasp, hold_test, run_hold_test,
};
pub use outcome::{ApproachResult, Cause, Disturbance, DisturbanceResult, HoldReport};
pub use plan::{
    CameraPlan, PipelineError, assign_fingers, grasp_from_world_contacts, plan_from_camera,
    plan_true_polygon, predict_hold, render_scene, world_feasibility,
};

use serde::Serialize;
use thiserror::Error;

use crate::model::Model;

/// Why a trial could not be run at all (as opposed to a grasp that failed).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TrialError {
    /// The scene gives no grasp to execute.
    #[error(
        "{scene}: the scene has no [grasp] section: give three contacts (edge/at or point_mm/normal)"
    )]
    NoGrasp {
        /// The scene file.
        scene: String,
    },
}

/// The result of one trial, as written to `results.json`.
#[derive(Debug, Clone, Serialize)]
pub struct TrialResult {
    /// Scene name.
    pub scene: String,
    /// Object asset name.
    pub object: String,
    /// The trial's seed.
    pub seed: u64,
    /// The hold test.
    pub hold: HoldReport,
}

/// Runs one trial of a scene: executes the scene's grasp and the hold test.
pub fn run_trial(
    model: &Model,
    seed: u64,
    observer: &mut dyn TrialObserver,
) -> Result<TrialResult, TrialError> {
    let grasp = model.grasp.as_ref().ok_or_else(|| TrialError::NoGrasp {
        scene: model.scene_path.display().to_string(),
    })?;
    let hold = run_hold_test(model, grasp, observer);
    Ok(TrialResult {
        scene: model.name.clone(),
        object: model.object.asset.name.clone(),
        seed,
        hold,
    })
}
