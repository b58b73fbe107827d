//! Trials: grasp execution, the physical hold test, and the outcome taxonomy.

mod batch;
mod closed_loop;
mod hold;
mod outcome;
mod plan;

pub use batch::{
    BatchEntry, BatchSummary, Comparison, Confusion, ModeSummary, mcnemar_exact_one_sided,
    normal_upper_tail, run_batch, run_jobs, summarise, trials_csv, two_proportion_z,
    wilson_interval, with_loop,
};
pub use closed_loop::{
    ClosedLoopError, CodingFigures, CorrectionStep, FingerPositioning, MatchSnapshot, TouchMatch,
    TouchMatcher, TouchSite, TrialErrors, VisualReference,
};
pub use hold::{
    Execution, Grasped, NoObserver, Phase, PlannedContact, TrialObserver, execute_grasp, hold_test,
    planned_contacts, run_hold_test, squeeze_forces_for,
};
pub use outcome::{ApproachResult, Cause, Disturbance, DisturbanceResult, HoldReport};
pub use plan::{
    CameraPlan, PipelineError, assign_fingers, grasp_from_world_contacts, plan_from_camera,
    plan_from_camera_timed, plan_true_polygon, predict_hold, render_scene, world_feasibility,
};

use serde::Serialize;
use thiserror::Error;

use crate::model::Model;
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

/// Whether a trial corrects its fingers by touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopMode {
    /// Plan, approach, squeeze: no tactile correction.
    Open,
    /// The tactile–visual correction between touch and squeeze.
    Closed,
}

impl LoopMode {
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
}

impl TrialResult {
    /// Whether the grasp held through the protocol.
    pub fn held(&self) -> bool {
        self.hold.held
    }
}

/// Wall time of each stage of one trial, seconds. Physics is the rest: the approach,
/// squeeze and hold-test steps (rapier) with the controllers that drive them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Rendering the camera frame.
    pub render_s: f64,
    /// Vision: features V from the frame.
    pub vision_s: f64,
    /// Planning the grasp map.
    pub plan_s: f64,
    /// Sampling the tactile pads at the touches.
    pub tactile_s: f64,
    /// Tactile–visual matching (reference, window, MAD search, G_e).
    pub match_s: f64,
    /// Image difference coding of each G_e.
    pub coding_s: f64,
    /// The whole trial.
    pub total_s: f64,
}

impl StageTimes {
    /// Everything that is not one of the named stages: the physics and its controllers.
    pub fn physics_s(&self) -> f64 {
        self.total_s
            - (self.render_s
                + self.vision_s
                + self.plan_s
                + self.tactile_s
                + self.match_s
                + self.coding_s)
    }
}

/// The camera of this trial: the scene's camera with the trial's drawn calibration error
/// added to its fixed one.
fn trial_camera(model: &Model, errors: &TrialErrors) -> crate::camera::CameraModel {
    let mut camera = model.camera.clone();
    if errors.camera_offset_mm != [0.0; 2] || errors.camera_rotation_deg != 0.0 {
        let mut c = camera.calibration_error.unwrap_or_default();
        c.dx_mm += errors.camera_offset_mm[0];
        c.dy_mm += errors.camera_offset_mm[1];
        c.dtheta_deg += errors.camera_rotation_deg;
        camera.calibration_error = Some(c);
    }
    camera
}

/// Runs one trial of a scene.
///
/// Render (with this trial's camera error) → vision → plan → the best grasp (or the
/// scene's `[grasp]`) → approach with this trial's finger and object errors → touch →
/// the tactile correction when `[closed_loop]` is enabled → squeeze → hold test. The
/// errors are drawn from the scene's `[errors]` and `seed`, so a trial is reproducible.
pub fn run_trial(
    model: &Model,
    seed: u64,
    observer: &mut dyn TrialObserver,
) -> Result<TrialResult, TrialError> {
    let trial_start = std::time::Instant::now();
    let mut times = StageTimes::default();
    let errors = TrialErrors::draw(&model.errors, seed);
    let closed = model.closed_loop.enabled;
    let loop_mode = if closed {
        LoopMode::Closed
    } else {
        LoopMode::Open
    };
    let pipeline = |source: PipelineError| TrialError::Pipeline {
        scene: model.scene_path.display().to_string(),
        source,
    };
    let result = |grasp: GraspOrigin,
                  positioning: Vec<FingerPositioning>,
                  object_pushed: Option<[f64; 2]>,
                  hold: HoldReport| {
        TrialResult {
            scene: model.name.clone(),
            object: model.object.asset.name.clone(),
            seed,
            loop_mode,
            errors,
            grasp,
            positioning,
            object_pushed,
            hold,
        }
    };
    // The model as the camera sees it this trial, and the world as it is when the hand
    // moves: copies only when this trial's errors change them.
    let camera_moved = errors.camera_offset_mm != [0.0; 2] || errors.camera_rotation_deg != 0.0;
    let seen: std::borrow::Cow<Model> = if camera_moved {
        let mut m = model.clone();
        m.camera = trial_camera(model, &errors);
        std::borrow::Cow::Owned(m)
    } else {
        std::borrow::Cow::Borrowed(model)
    };
    let r_tip = model.hand.model.fingertip_radius_m;

    // What the camera saw, and the grasp to execute with its believed contacts.
    // The camera's polygon (world, CCW) locates the vertices the closed loop may probe.
    let (frame, polygon, planned, forces, origin) = match &model.grasp {
        Some(grasp) => {
            let mut frame = image::GrayImage::new(1, 1);
            let mut polygon = None;
            if observer.wants_camera_plan()
                && let Ok(cam) = plan_from_camera(&seen, seed)
            {
                observer.on_camera_plan(&seen, &cam);
            }
            if closed {
                let t = std::time::Instant::now();
                crate::camera::render(&seen.camera, &render_scene(model), seed, &mut frame)
                    .map_err(|e| pipeline(PipelineError::Render(e)))?;
                times.render_s = t.elapsed().as_secs_f64();
                let t = std::time::Instant::now();
                // A scene grasp does not need the camera's features; without them (the
                // object out of view) the closed loop just cannot probe.
                polygon = crate::vision::extract_features(
                    &frame,
                    &seen.camera.nominal_mapping(),
                    &model.vision,
                )
                .ok()
                .and_then(|f| f.polygon_world().ok());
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
                plan_from_camera_timed(&seen, seed).map_err(pipeline)?;
            times.render_s = render_s;
            times.vision_s = vision_s;
            times.plan_s = plan_s;
            observer.on_camera_plan(&seen, &cam);
            let map = &cam.map;
            let Some(best) = map.best_grasps().next().or_else(|| map.selected.first()) else {
                let hold = HoldReport::early(
                    Cause::NoGrasp,
                    "the planner found no feasible force-closure grasp".into(),
                );
                return Ok(result(GraspOrigin::NoneFound, Vec::new(), None, hold));
            };
            let contacts = map.grasp_contacts(best);
            let planned = contacts.map(|c| PlannedContact {
                tip_at_contact: c.point - c.inward_normal * r_tip,
                normal: c.inward_normal,
            });
            let forces = squeeze_forces_for(model, &planned, cam.features.com.world_m);
            let q = &best.quality;
            let total_n: f64 = forces.iter().sum();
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
            let polygon = cam.features.polygon_world().ok();
            (cam.frame, polygon, planned, forces, origin)
        }
    };

    // The world as it is when the hand moves: the object may have moved since the frame.
    let truth: std::borrow::Cow<Model> = if errors.moves_object() {
        let mut m = model.clone();
        let centroid = model.object.polygon_in_world().centroid();
        m.object.pose = errors.displaced_object_pose(&model.object.pose, centroid);
        std::borrow::Cow::Owned(m)
    } else {
        std::borrow::Cow::Borrowed(model)
    };
    let setup = |e: ClosedLoopError| TrialError::ClosedLoop {
        scene: model.scene_path.display().to_string(),
        source: e,
    };
    let mut ex = match Execution::start(&truth, planned, errors.finger_offsets_m()) {
        Ok(ex) => ex,
        Err(report) => return Ok(result(origin, Vec::new(), None, *report)),
    };
    if closed {
        let mut tactile = model.hand.model.tactile;
        // Fresh sensor noise per trial, reproducible from its seed.
        tactile.seed ^= seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let sensor = TactileSensor::new(&tactile, r_tip, model.object.asset.polygon.clone())
            .map_err(|e| setup(ClosedLoopError::Tactile(e)))?;
        ex.attach_sensor(sensor);
    }
    if let Err(report) = ex.approach(observer) {
        return Ok(result(origin, Vec::new(), None, *report));
    }
    let before = closed_loop::true_errors(&ex, &planned, r_tip);
    let steps = if closed {
        let mut matcher = TouchMatcher::new(model).map_err(setup)?;
        let visual = VisualReference::new(model, &frame);
        let outcome = closed_loop::correct(
            &mut ex,
            &planned,
            &visual,
            polygon.as_ref(),
            &mut matcher,
            &model.closed_loop,
            r_tip,
            observer,
        )
        .map_err(setup)?;
        (times.match_s, times.coding_s) = matcher.times_s();
        match outcome {
            Ok(steps) => steps,
            Err(report) => return Ok(result(origin, Vec::new(), None, *report)),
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
    let pose = ex.world.object_pose();
    let pushed = Some([
        (pose.translation - truth.object.pose.translation).norm() * 1e3,
        crate::hand::wrap_angle(pose.angle_rad - truth.object.pose.angle_rad).to_degrees(),
    ]);
    times.tactile_s = ex.tactile_time_s();
    let grasped = match ex.squeeze(&forces, observer) {
        Ok(g) => g,
        Err(report) => return Ok(result(origin, positioning, pushed, *report)),
    };
    let hold = hold_test(&truth, grasped, observer);
    times.total_s = trial_start.elapsed().as_secs_f64();
    observer.on_stage_times(&times);
    Ok(result(origin, positioning, pushed, hold))
}
