//! Trials: grasp execution, the physical hold test, and the outcome taxonomy.

mod batch;
mod hold;
mod outcome;
mod plan;

pub use batch::{BatchEntry, BatchSummary, run_batch, summarise, trials_csv, wilson_interval};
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
#[derive(Debug, Error)]
pub enum TrialError {
    /// Render, vision or planning failed on a scene without a given grasp.
    #[error("{scene}: {source}")]
    Pipeline {
        /// The scene file.
        scene: String,
        /// What failed.
        #[source]
        source: PipelineError,
    },
}

/// Where the executed grasp came from, with the planner's figures when it planned it.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum GraspOrigin {
    /// The scene's `[grasp]` section.
    Scene,
    /// The best grasp of the grasp map planned from the camera (open loop).
    Planner {
        /// Contact points f1..f3 in the world, mm.
        contacts_mm: [[f64; 2]; 3],
        /// Distances d1..d3 of the contacts from the visual com, mm.
        distances_mm: [f64; 3],
        /// Focus point F, mm (absent when no focus region certifies).
        focus_mm: Option<[f64; 2]>,
        /// d = |F − com|, mm.
        focus_offset_mm: f64,
        /// Focus ball radius R, mm.
        focus_radius_mm: f64,
        /// Ferrari–Canny ε (L1).
        epsilon: f64,
        /// The analytic prediction of the hold test (`predict_hold`).
        predicted_hold: bool,
        /// The grasp in the seed's Table 1 layout.
        table: String,
    },
    /// The planner found no feasible force-closure grasp: nothing was executed.
    NoneFound,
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
    /// Where the grasp came from.
    pub grasp: GraspOrigin,
    /// The hold test.
    pub hold: HoldReport,
}

/// Runs one trial of a scene: the scene's grasp when it gives one, otherwise the best
/// grasp planned from the camera (open loop: no tactile correction yet), then the hold test.
pub fn run_trial(
    model: &Model,
    seed: u64,
    observer: &mut dyn TrialObserver,
) -> Result<TrialResult, TrialError> {
    let result = |grasp: GraspOrigin, hold: HoldReport| TrialResult {
        scene: model.name.clone(),
        object: model.object.asset.name.clone(),
        seed,
        grasp,
        hold,
    };
    if let Some(grasp) = &model.grasp {
        return Ok(result(
            GraspOrigin::Scene,
            run_hold_test(model, grasp, observer),
        ));
    }
    let cam = plan_from_camera(model, seed).map_err(|source| TrialError::Pipeline {
        scene: model.scene_path.display().to_string(),
        source,
    })?;
    let map = &cam.map;
    let Some(best) = map.best_grasps().next().or_else(|| map.selected.first()) else {
        let hold = HoldReport::early(
            Cause::NoGrasp,
            "the planner found no feasible force-closure grasp".into(),
        );
        return Ok(result(GraspOrigin::NoneFound, hold));
    };
    let contacts = map.grasp_contacts(best);
    let grasp = grasp_from_world_contacts(model, &contacts);
    let hold = run_hold_test(model, &grasp, observer);
    let q = &best.quality;
    let total_n: f64 = hold.squeeze_force_n.iter().sum();
    let mm = |p: nalgebra::Point2<f64>| [p.x * 1e3, p.y * 1e3];
    let origin = GraspOrigin::Planner {
        contacts_mm: contacts.map(|c| mm(c.point)),
        distances_mm: best.contact_distances_m.map(|d| d * 1e3),
        focus_mm: q.focus.map(|f| mm(f.point)),
        focus_offset_mm: q.focus.map_or(f64::NAN, |f| f.offset_m * 1e3),
        focus_radius_mm: q.focus_radius_m() * 1e3,
        epsilon: q.epsilon,
        predicted_hold: predict_hold(q.epsilon, total_n, model),
        table: crate::planner::format_table(map, std::iter::once(best)),
    };
    Ok(result(origin, hold))
}
