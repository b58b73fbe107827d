//! One trial of a scene, end to end: camera → vision → plan → approach with this trial's
//! errors → touch → the tactile correction (closed loop) → squeeze → hold test.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::closed_loop::{
    self, ClosedLoopError, CorrectionStop, FingerPositioning, TouchMatcher, VisualReference,
};
use super::execution::{Execution, PlannedContact, planned_contacts};
use super::observer::{StageTimes, TrialObserver};
use super::outcome::{Cause, HoldReport};
use super::perturbation::{RunConfig, TrialErrors, TrialSetup};
use super::plan::{
    PipelineError, plan_with_camera, plan_with_camera_timed, predict_hold, predicted_epsilon,
    render_scene,
};
use super::protocol::hold_test;
use super::statics::squeeze_forces_for;
use crate::geometry::wrap_angle;
use crate::model::Model;
use crate::planner::TableRow;
use crate::tactile::TactileSensor;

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
    /// The tactile correction could not be set up.
    #[error("{scene}: closed loop: {source}")]
    ClosedLoop {
        /// The scene file.
        scene: String,
        /// What failed.
        #[source]
        source: ClosedLoopError,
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
        /// The grasp's row of the seed's Table 1 (regions, d1..d3, F, d, R, ε), as data.
        #[serde(flatten)]
        quality: TableRow,
        /// The analytic prediction of the hold test (`predict_hold`).
        predicted_hold: bool,
        /// Where the palm was for the grasp (world, mm): the scene's, or where
        /// `palm_placement = "grasp"` moved it.
        palm_mm: [f64; 2],
        /// The palm's angle for the grasp (world, degrees), likewise.
        palm_deg: f64,
        /// The planner's robust figures of the grasp (its chance to hold under the
        /// positioning error, Dex-Net's robust metrics), when it ranked robustly.
        robust: Option<Box<crate::planner::RobustQuality>>,
    },
    /// The planner found no feasible force-closure grasp: nothing was executed.
    NoneFound,
}

/// Whether a trial corrects its fingers by touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopMode {
    /// Plan, approach, squeeze: no tactile correction.
    Open,
    /// The tactile–visual correction between touch and squeeze.
    Closed,
}

impl LoopMode {
    /// The scene's own loop mode: closed when its `[closed_loop] enabled` says so (the
    /// default), else open. The one place that reads that flag.
    pub fn of(model: &Model) -> Self {
        if model.closed_loop.enabled {
            LoopMode::Closed
        } else {
            LoopMode::Open
        }
    }

    /// The snake_case name used in result files.
    pub fn as_str(self) -> &'static str {
        match self {
            LoopMode::Open => "open",
            LoopMode::Closed => "closed",
        }
    }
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
    /// Open or closed loop.
    pub loop_mode: LoopMode,
    /// The positioning errors drawn for this trial.
    pub errors: TrialErrors,
    /// Where the grasp came from.
    pub grasp: GraspOrigin,
    /// Each finger's positioning error before and after the correction, with the
    /// correction's measurements (empty when the fingers never all touched).
    pub positioning: Vec<FingerPositioning>,
    /// How far the object was pushed on the table before the squeeze (by the approach and
    /// the correction's touches): (distance mm, rotation degrees); absent when the fingers
    /// never all touched.
    pub object_pushed: Option<[f64; 2]>,
    /// The hold test.
    pub hold: HoldReport,
    /// What the trial could not do as configured, and why (absent when nothing).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<TrialNote>,
}

/// Something a trial could not do as configured; it ran on without it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TrialNote {
    /// Vision found no object polygon in the camera frame, so the closed loop ran without
    /// vertex probes (a scene's own grasp needs no camera features otherwise).
    NoVertexProbes {
        /// Vision's reason.
        reason: String,
    },
}

impl TrialResult {
    /// Whether the grasp held through the protocol.
    pub fn held(&self) -> bool {
        self.hold.held
    }
}

/// Runs one trial of a scene.
///
/// Render (with this trial's camera error) → vision → plan → the best grasp (or the
/// scene's `[grasp]`) → approach with this trial's finger and object errors → touch →
/// the tactile correction in closed loop → squeeze → hold test. The errors are drawn from
/// `run`'s error model and seed ([`TrialSetup`]), so a trial is reproducible.
pub fn run_trial(
    model: &Model,
    run: &RunConfig,
    observer: &mut dyn TrialObserver,
) -> Result<TrialResult, TrialError> {
    let trial_start = std::time::Instant::now();
    let mut times = StageTimes::default();
    let setup = TrialSetup::new(model, run);
    observer.on_trial_start(model, &setup);
    let seed = run.seed;
    let closed = run.loop_mode == LoopMode::Closed;
    let pipeline = |source: PipelineError| TrialError::Pipeline {
        scene: model.scene_path.display().to_string(),
        source,
    };
    let result = |notes: Vec<TrialNote>,
                  grasp: GraspOrigin,
                  positioning: Vec<FingerPositioning>,
                  object_pushed: Option<[f64; 2]>,
                  hold: HoldReport| {
        TrialResult {
            scene: model.name.clone(),
            object: model.object.asset.name.clone(),
            seed,
            loop_mode: run.loop_mode,
            errors: setup.errors,
            grasp,
            positioning,
            object_pushed,
            hold,
            notes,
        }
    };
    let r_tip = model.hand.model.fingertip_radius_m;
    let mut notes = Vec::new();

    // What the camera saw, and the grasp to execute with its believed contacts.
    // The camera's polygon (world, CCW) locates the vertices the closed loop may probe.
    // A planned grasp may move the palm (`PalmPlacement::Grasp`): everything after the
    // plan (world, closed loop, hold test) sees the hand where it is.
    let placed: Model;
    let mut model = model;
    let (frame, polygon, planned, forces, origin) = match &model.grasp {
        Some(grasp) => {
            let mut frame = image::GrayImage::new(1, 1);
            let mut polygon = None;
            if observer.wants_camera_plan()
                && let Ok(cam) =
                    plan_with_camera(model, &setup.camera, run.errors.finger_sigma_m, seed)
            {
                observer.on_camera_plan(model, &cam);
            }
            if closed {
                let t = std::time::Instant::now();
                crate::camera::render(&setup.camera, &render_scene(model), seed, &mut frame)
                    .map_err(|e| pipeline(PipelineError::Render(e)))?;
                times.render_s = t.elapsed().as_secs_f64();
                let t = std::time::Instant::now();
                // A scene grasp does not need the camera's features; without them (the
                // object out of view) the closed loop cannot probe, and the result says so.
                let features = crate::vision::extract_features(
                    &frame,
                    &setup.camera.nominal_mapping(),
                    &model.vision,
                );
                let found = features
                    .map_err(|e| e.to_string())
                    .and_then(|f| f.polygon_world().map_err(|e| e.to_string()));
                match found {
                    Ok(p) => polygon = Some(p),
                    Err(reason) => notes.push(TrialNote::NoVertexProbes { reason }),
                }
                times.vision_s = t.elapsed().as_secs_f64();
            }
            let planned = planned_contacts(model, grasp);
            let forces = grasp.forces_n.clone().unwrap_or_else(|| {
                squeeze_forces_for(model, &planned, model.object.polygon_in_world().centroid())
            });
            (frame, polygon, planned, forces, GraspOrigin::Scene)
        }
        None => {
            let (cam, [render_s, vision_s, plan_s]) =
                plan_with_camera_timed(model, &setup.camera, run.errors.finger_sigma_m, seed)
                    .map_err(pipeline)?;
            times.render_s = render_s;
            times.vision_s = vision_s;
            times.plan_s = plan_s;
            observer.on_camera_plan(model, &cam);
            if cam.palm_pose != model.hand.palm_pose {
                let mut m = model.clone();
                m.hand.palm_pose = cam.palm_pose;
                placed = m;
                model = &placed;
            }
            let map = &cam.map;
            let Some(best) = map.best_grasps().next().or_else(|| map.selected.first()) else {
                let hold = HoldReport::early(
                    Cause::NoGrasp,
                    "the planner found no feasible force-closure grasp".into(),
                );
                return Ok(result(
                    notes,
                    GraspOrigin::NoneFound,
                    Vec::new(),
                    None,
                    hold,
                ));
            };
            let contacts = map.grasp_contacts(best);
            let planned = contacts.map(|c| PlannedContact {
                tip_at_contact: c.point - c.inward_normal * r_tip,
                normal: c.inward_normal,
            });
            let forces = squeeze_forces_for(model, &planned, cam.features.com.world_m);
            let total_n: f64 = forces.iter().sum();
            let origin = GraspOrigin::Planner {
                contacts_mm: contacts.map(|c| [c.point.x * 1e3, c.point.y * 1e3]),
                quality: TableRow::of(map, best),
                predicted_hold: predict_hold(
                    predicted_epsilon(best, run.loop_mode),
                    total_n,
                    model,
                ),
                palm_mm: [
                    cam.palm_pose.translation.x * 1e3,
                    cam.palm_pose.translation.y * 1e3,
                ],
                palm_deg: cam.palm_pose.angle_rad.to_degrees(),
                robust: best.robust.map(Box::new),
            };
            let polygon = cam.features.polygon_world().ok();
            (cam.frame, polygon, planned, forces, origin)
        }
    };

    // The world as it is when the hand moves: the object may have moved since the frame.
    let setup_error = |e: ClosedLoopError| TrialError::ClosedLoop {
        scene: model.scene_path.display().to_string(),
        source: e,
    };
    let mut ex = match Execution::start(
        model,
        &setup.object_pose,
        planned,
        setup.errors.finger_offsets_m,
    ) {
        Ok(ex) => ex,
        Err(report) => return Ok(result(notes, origin, Vec::new(), None, *report)),
    };
    if closed {
        let mut tactile = model.hand.model.tactile;
        tactile.seed = setup.tactile_seed;
        let sensor = TactileSensor::new(&tactile, model.object.asset.polygon.clone())
            .map_err(|e| setup_error(ClosedLoopError::Tactile(e)))?;
        ex.attach_sensor(sensor);
    }
    if let Err(report) = ex.approach(observer) {
        return Ok(result(notes, origin, Vec::new(), None, *report));
    }
    let before = closed_loop::true_errors(&ex, &planned, r_tip);
    let steps = if closed {
        let mut matcher = TouchMatcher::new(model).map_err(setup_error)?;
        let visual = VisualReference::new(model, &frame);
        let outcome = closed_loop::correct(
            &mut ex,
            &planned,
            &visual,
            polygon.as_ref(),
            &mut matcher,
            &model.closed_loop,
            run.errors.finger_sigma_m,
            r_tip,
            observer,
        );
        (times.match_s, times.coding_s) = matcher.times_s();
        match outcome {
            Ok(steps) => steps,
            Err(CorrectionStop::Ended(report)) => {
                return Ok(result(notes, origin, Vec::new(), None, *report));
            }
            Err(CorrectionStop::Failed(e)) => return Err(setup_error(e)),
        }
    } else {
        Default::default()
    };
    let after = closed_loop::true_errors(&ex, &planned, r_tip);
    let positioning: Vec<FingerPositioning> = steps
        .into_iter()
        .enumerate()
        .map(|(i, steps)| {
            let d = ex.targets()[i].tip_at_contact - planned[i].tip_at_contact;
            FingerPositioning {
                finger: model.hand.model.fingers[i].name.clone(),
                error_before_mm: before[i],
                error_after_mm: after[i],
                correction_mm: closed_loop::in_contact_frame(d, planned[i].normal)[0] * 1e3,
                steps,
            }
        })
        .collect();
    let pose = ex.world().object_pose();
    let pushed = Some([
        (pose.translation - setup.object_pose.translation).norm() * 1e3,
        wrap_angle(pose.angle_rad - setup.object_pose.angle_rad).to_degrees(),
    ]);
    times.tactile_s = ex.tactile_time_s();
    let grasped = match ex.squeeze(&forces, observer) {
        Ok(g) => g,
        Err(report) => return Ok(result(notes, origin, positioning, pushed, *report)),
    };
    let hold = hold_test(model, grasped, observer);
    times.total_s = trial_start.elapsed().as_secs_f64();
    observer.on_stage_times(&times);
    Ok(result(notes, origin, positioning, pushed, hold))
}
