//! Planning on a scene: the grasp map for the object, with the hand's feasibility, and the
//! conversion of a planned grasp into the contacts the hold test executes.

use crate::camera::CameraModel;
use crate::geometry::Pose2;
use crate::hand::HandFeasibility;
use crate::model::{ContactSpec, GraspSpec, Model};
use crate::planner::{
    AmongEquals, Contact, GraspFeasibility, GraspMap, PlannerError, plan_polygon,
};

/// The hand's feasibility check for contacts given in world coordinates.
pub fn world_feasibility(model: &Model) -> HandFeasibility {
    feasibility_with_palm(model, model.hand.palm_pose)
}

/// [`world_feasibility`] with the palm at `palm_pose` instead of the scene's.
pub fn feasibility_with_palm(model: &Model, palm_pose: Pose2) -> HandFeasibility {
    let hand = crate::model::HandPlacement {
        palm_pose,
        ..model.hand.clone()
    };
    HandFeasibility::new(
        &hand,
        Pose2::identity(),
        model.trial.approach_clearance_m,
        model.trial.approach_overtravel_m,
    )
}

/// Plans on the object's true polygon (world coordinates, at its scene pose): the grasp
/// map a perfect camera would give. Vision-based planning feeds measured features instead.
pub fn plan_true_polygon(model: &Model) -> Result<GraspMap, PlannerError> {
    let poly = model.object.polygon_in_world();
    plan_polygon(
        &poly,
        poly.centroid(),
        &model.planner,
        &world_feasibility(model).with_object(poly.vertices()),
    )
}

/// Turns contacts in world coordinates (finger order f1..f3) into the scene's grasp form
/// (object frame at the object's scene pose).
pub fn grasp_from_world_contacts(model: &Model, contacts: &[Contact; 3]) -> GraspSpec {
    let pose = model.object.pose;
    GraspSpec {
        contacts: contacts
            .iter()
            .map(|k| ContactSpec {
                point: pose.inverse_transform_point(k.point),
                normal: pose.inverse_transform_vector(k.inward_normal),
            })
            .collect(),
        forces_n: None,
    }
}

/// Assigns fingers to three unordered contacts: the first of the six orders the hand can
/// execute, or `None`.
pub fn assign_fingers(
    feasibility: &impl GraspFeasibility,
    contacts: [Contact; 3],
) -> Option<[Contact; 3]> {
    const ORDERS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [1, 2, 0],
        [2, 0, 1],
        [0, 2, 1],
        [2, 1, 0],
        [1, 0, 2],
    ];
    ORDERS.iter().find_map(|o| {
        let c = [contacts[o[0]], contacts[o[1]], contacts[o[2]]];
        feasibility.check(&c).ok().map(|_| c)
    })
}

/// The analytic prediction of the hold test: a force-closure grasp with Ferrari–Canny
/// ε (L1: the wrench ball, in (fx, fy, τ/ρ), that unit total normal force can resist)
/// squeezed with a total normal force Σf resists every wrench of norm up to ε·Σf. The
/// protocol's largest wrench has norm max(F_d, τ_d/ρ), so the grasp is predicted to hold
/// iff it is force closure and ε·Σf reaches that norm. `epsilon` is 0 for a grasp that is
/// not force closure.
pub fn predict_hold(epsilon: f64, total_normal_n: f64, model: &Model) -> bool {
    let rho = model.object.asset.polygon.radius_about_centroid_m();
    let t = &model.trial;
    let need = t
        .disturbance_force_n
        .max(t.disturbance_torque_nm / rho.max(1e-9));
    epsilon > 0.0 && epsilon * total_normal_n >= need
}

/// What the planner's robust ranking asks of a grasp: the trial's disturbance, resisted
/// by the squeeze of every finger (the rule of [`predict_hold`]).
pub fn hold_requirement(model: &Model) -> crate::planner::HoldRequirement {
    let t = &model.trial;
    crate::planner::HoldRequirement {
        force_n: t.disturbance_force_n,
        torque_nm: t.disturbance_torque_nm,
        total_normal_n: t.squeeze_force_n * model.hand.model.fingers.len() as f64,
    }
}

/// The ε [`predict_hold`] judges a planned grasp by, for the loop that executes it.
///
/// Open loop, the fingers land where the positioning error puts them: the grasp's median
/// ε over the planner's Monte-Carlo shifts (misses and unreachable shifts count 0), so
/// the prediction is "holds more likely than not". Closed loop, the correction brings the
/// fingers back to the plan (to about a third of the error), so the planned ε. Without a
/// robust evaluation (robust ranking off) the planned ε in both loops.
pub fn predicted_epsilon(grasp: &crate::planner::Grasp, loop_mode: super::LoopMode) -> f64 {
    let planned = grasp.quality.epsilon;
    match (loop_mode, grasp.robust) {
        (super::LoopMode::Open, Some(r)) if r.samples > 0 => r.epsilon_p50,
        _ => planned,
    }
}

/// Why the camera pipeline could not produce a grasp map.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The frame could not be rendered.
    #[error("camera: {0}")]
    Render(#[from] crate::camera::RenderError),
    /// Vision found no usable object.
    #[error("vision: {0}")]
    Vision(#[from] crate::vision::VisionError),
    /// The planner refused its input.
    #[error("planner: {0}")]
    Planner(#[from] PlannerError),
}

/// What the camera saw and what the planner made of it.
pub struct CameraPlan {
    /// The rendered frame (8-bit grey).
    pub frame: image::GrayImage,
    /// Visual features V = {vlist, slist, llist, com}, in pixels and world metres.
    pub features: crate::vision::VisualFeatures,
    /// The grasp map planned on V (world coordinates through the nominal camera mapping).
    pub map: GraspMap,
    /// Where the palm is when the fingers execute the map's grasps: the scene's, or the
    /// pose [`crate::model::PalmPlacement::Grasp`] moved it to.
    pub palm_pose: Pose2,
}

/// The scene as the camera sees it before the grasp: the object at its scene pose, the
/// hand still out of view above it.
pub fn render_scene(model: &Model) -> crate::camera::RenderScene {
    crate::camera::RenderScene {
        objects: vec![model.object.polygon_in_world()],
        fingertips: Vec::new(),
        links: Vec::new(),
    }
}

/// Render → vision → plan: the grasp map from the scene camera's view, with the hand's
/// feasibility. A calibration error in the camera model shifts the true view, not the
/// nominal mapping, so the planned contacts carry it into the world.
pub fn plan_from_camera(model: &Model, seed: u64) -> Result<CameraPlan, PipelineError> {
    plan_with_camera(model, &model.camera, model.errors.finger_sigma_m, seed)
}

/// [`plan_from_camera`] through `camera` (a trial's camera, with its drawn calibration
/// error) instead of the scene's, ranking robustly (when `[planner.robust]` asks) for
/// the per-finger positioning σ `finger_sigma_m`, at least a camera pixel
/// ([`camera_ranking`]), unless the scene fixes its own.
pub fn plan_with_camera(
    model: &Model,
    camera: &CameraModel,
    finger_sigma_m: f64,
    seed: u64,
) -> Result<CameraPlan, PipelineError> {
    plan_with_camera_timed(model, camera, finger_sigma_m, seed).map(|(plan, _)| plan)
}

/// [`plan_with_camera`] with the wall time of each stage: (render, vision, plan), seconds.
pub fn plan_with_camera_timed(
    model: &Model,
    camera: &CameraModel,
    finger_sigma_m: f64,
    seed: u64,
) -> Result<(CameraPlan, [f64; 3]), PipelineError> {
    let t0 = std::time::Instant::now();
    let mut frame = image::GrayImage::new(1, 1);
    crate::camera::render(camera, &render_scene(model), seed, &mut frame)?;
    let t1 = std::time::Instant::now();
    let features =
        crate::vision::extract_features(&frame, &camera.nominal_mapping(), &model.vision)?;
    let t2 = std::time::Instant::now();
    let input = crate::planner::PlannerInput {
        vertices: features.vlist.iter().map(|v| v.world_m).collect(),
        com: features.com.world_m,
    };
    let mut params = model.planner.clone();
    if params.robust.sigma_m.is_none() {
        let (sigma_m, among_equals) = camera_ranking(finger_sigma_m, camera);
        params.robust.sigma_m = Some(sigma_m);
        params.robust.among_equals = among_equals;
    }
    params
        .robust
        .requirement
        .get_or_insert(hold_requirement(model));
    let (map, palm_pose) = plan_and_place(model, &input, &params)?;
    let t3 = std::time::Instant::now();
    let times = [
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        (t3 - t2).as_secs_f64(),
    ];
    Ok((
        CameraPlan {
            frame,
            features,
            map,
            palm_pose,
        },
        times,
    ))
}

/// How the planner ranks a camera plan: the σ of its samples and the order among grasps
/// of equal chance to hold.
///
/// The σ is the fingers' positioning σ, but never less than one pixel of the camera. The
/// planner plans on the outline the camera traced, which locates edges and vertices to
/// about a pixel however well the fingers are placed. Without it (σ = 0) nothing asked
/// whether the seed's best grasp covers the load or survives a pixel's shift: on the
/// corpus's development halves it chose grasps `predict_hold` itself rejected
/// (`ARCHITECTURE.md`, "Robust ranking"). When the pixel is the larger, the samples stand
/// for the camera alone: they decide whether a grasp holds, and the seed's score which of
/// those that hold ([`AmongEquals::SeedScore`]); otherwise the expected ε does.
pub fn camera_ranking(finger_sigma_m: f64, camera: &CameraModel) -> (f64, AmongEquals) {
    let pixel_m = camera.pixel_pitch_m();
    if pixel_m > finger_sigma_m {
        (pixel_m, AmongEquals::SeedScore)
    } else {
        (finger_sigma_m, AmongEquals::ExpectedEpsilon)
    }
}

/// Palm moves shorter than this are not planned again for: the map would barely change.
const PALM_MOVE_MIN_M: f64 = 0.5e-3;

/// Plans with the scene's palm and, when the scene lets the palm move
/// ([`crate::model::PalmPlacement::Grasp`]), the planner ranks robustly and the best grasp
/// fails on some of its samples, plans again for two other palm poses and keeps the plan
/// whose best grasp ranks highest by the map's own order ([`ranks_above`]; the scene's
/// palm on a tie), so placing never trades a grasp for a worse one:
///
/// - the palm moved (not turned) to the centroid of the best grasp's fingertip centres (on
///   the object's centre of mass when nothing was found): the fingers' workspace is a ring
///   about the palm, so a grasp off the palm's centre leaves some finger at the edge of
///   its reach, where the positioning error makes it unreachable;
/// - the palm placed for the grasp the object itself affords best, planned without the
///   fingers' reach ([`HandFeasibility::ignoring_reach`]): centred on its fingertips and
///   turned so that each finger's base lies behind its contact ([`palm_facing`]). The
///   scene's palm may admit only grasps that the object makes poor (a long tool whose
///   blade the fixed fingers cannot surround), which no move alone repairs.
fn plan_and_place(
    model: &Model,
    input: &crate::planner::PlannerInput,
    params: &crate::planner::PlannerParams,
) -> Result<(GraspMap, Pose2), PlannerError> {
    let palm = model.hand.palm_pose;
    let hand_at = |palm| feasibility_with_palm(model, palm).with_object(&input.vertices);
    // The maps for other palm poses rank the same candidates under the same samples: their
    // casts, force closure and ε do not depend on the hand.
    let mut samples = crate::planner::SampleCache::new();
    let map = crate::planner::plan_cached(input, params, &hand_at(palm), &mut samples)?;
    if model.hand.palm_placement != crate::model::PalmPlacement::Grasp {
        return Ok((map, palm));
    }
    // Only a robustly ranked map says what moving buys (the chance to hold under the
    // positioning error); without one (robust ranking off) the fixed palm's plan stands.
    if params.robust.active_sigma_m().is_none() {
        return Ok((map, palm));
    }
    let best = map.best_grasps().next();
    // Every sample of the best grasp already holds: nothing a move could win is worth a
    // second map (its cost is the first's).
    if best.is_some_and(|g| g.robust.is_some_and(|r| r.p_success >= 1.0)) {
        return Ok((map, palm));
    }
    let r = model.hand.model.fingertip_radius_m;
    let centre = match best {
        Some(g) => fingertip_centroid(&map.grasp_contacts(g), r),
        None => input.com,
    };
    let mut candidates = vec![Pose2::new(centre.coords, palm.angle_rad)];
    // The grasp the object affords: every selected grasp is a candidate (up to a cap), as
    // the seed's score, which preselects the robust candidates of a map, favours focus
    // points near the centre of mass and may leave the robust ones out (development half,
    // tool_020, 64 samples: the most robust of the seed's best 200 held on 33 % of its
    // samples, the most robust of all on 97 %). Fewer samples are taken here, as the palm
    // pose it suggests is planned again in full and kept only when it ranks higher; on
    // the development half (seeds 1–4) 2000 × 16 did as well as every candidate × 64,
    // though with 16 samples many grasps tie at every sample held and tool_020's palm is
    // no longer turned.
    let mut free_params = params.clone();
    free_params.robust.candidates = FREE_MAP_CANDIDATES.max(params.robust.candidates);
    free_params.robust.samples = FREE_MAP_SAMPLES.min(params.robust.samples);
    let free = crate::planner::plan(input, &free_params, &hand_at(palm).ignoring_reach())?;
    if let Some(g) = free.best_grasps().next() {
        candidates.push(palm_facing(
            &model.hand.model,
            &free.grasp_contacts(g),
            palm.angle_rad,
        ));
    }
    let mut chosen = (map, palm);
    for pose in candidates {
        let moved = (pose.translation - palm.translation).norm() >= PALM_MOVE_MIN_M
            || crate::geometry::wrap_angle(pose.angle_rad - palm.angle_rad).abs()
                >= PALM_TURN_MIN_RAD;
        if !moved {
            continue;
        }
        let there = crate::planner::plan_cached(input, params, &hand_at(pose), &mut samples)?;
        if ranks_above(&there, &chosen.0) {
            chosen = (there, pose);
        }
    }
    Ok(chosen)
}

/// How many of the seed's best candidates the reach-free map ranks robustly.
const FREE_MAP_CANDIDATES: usize = 2000;

/// Monte-Carlo samples per grasp of the reach-free map.
const FREE_MAP_SAMPLES: usize = 16;

/// Palm turns smaller than this are not planned again for, radians.
const PALM_TURN_MIN_RAD: f64 = 0.5_f64.to_radians();

/// The centroid of a grasp's fingertip centres.
fn fingertip_centroid(contacts: &[Contact; 3], fingertip_radius_m: f64) -> nalgebra::Point2<f64> {
    let tips = contacts.map(|c| c.fingertip_centre(fingertip_radius_m).coords);
    nalgebra::Point2::from((tips[0] + tips[1] + tips[2]) / 3.0)
}

/// A palm pose for `contacts` (world): centred on their fingertips and turned so that the
/// fingers' bases, seen from the palm's centre, point as nearly as they can along the
/// contacts' outward normals, where each finger approaches from. Of the finger orders
/// that keep the cyclic order of those normals (fingers taken counter-clockwise by their
/// bases), the one whose directions agree best (the longest resultant of the angle
/// differences) sets the turn, their circular mean. `current_rad` is kept when the
/// directions say nothing (no resultant).
pub fn palm_facing(
    hand: &crate::model::HandModel,
    contacts: &[Contact; 3],
    current_rad: f64,
) -> Pose2 {
    let centre = fingertip_centroid(contacts, hand.fingertip_radius_m);
    let base_rad: Vec<f64> = hand
        .fingers
        .iter()
        .map(|f| f.base_in_palm.y.atan2(f.base_in_palm.x))
        .collect();
    let outward_rad = contacts.map(|c| (-c.inward_normal.y).atan2(-c.inward_normal.x));
    // Fingers in counter-clockwise order of their bases, contacts in that of their normals.
    let mut fingers: Vec<usize> = (0..base_rad.len()).collect();
    fingers.sort_by(|&a, &b| base_rad[a].total_cmp(&base_rad[b]));
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| outward_rad[a].total_cmp(&outward_rad[b]));
    let mut best: Option<(f64, f64)> = None;
    for shift in 0..order.len() {
        let (mut sx, mut sy) = (0.0, 0.0);
        for (k, &f) in fingers.iter().take(order.len()).enumerate() {
            let d = outward_rad[order[(k + shift) % order.len()]] - base_rad[f];
            sx += d.cos();
            sy += d.sin();
        }
        let len = sx.hypot(sy);
        if len > 1e-9 && best.is_none_or(|(l, _)| len > l) {
            best = Some((len, sy.atan2(sx)));
        }
    }
    Pose2::new(centre.coords, best.map_or(current_rad, |(_, a)| a))
}

/// Whether `a`'s best grasp ranks strictly above `b`'s by the planner's order: the chance
/// to hold, then the expected ε, when both were ranked robustly; the seed's score
/// otherwise. A map with a grasp ranks above one without.
pub fn ranks_above(a: &GraspMap, b: &GraspMap) -> bool {
    let (Some(ga), Some(gb)) = (a.best_grasps().next(), b.best_grasps().next()) else {
        return a.best_grasps().next().is_some() && b.best_grasps().next().is_none();
    };
    match (ga.robust, gb.robust) {
        (Some(ra), Some(rb)) => ra.rank_key() > rb.rank_key(),
        _ => ga.score.unwrap_or(f64::NEG_INFINITY) > gb.score.unwrap_or(f64::NEG_INFINITY),
    }
}

/// The scene's own grasp (`[grasp]`) evaluated by the planner on the object's true polygon:
/// force closure, quality and the hand's feasibility in the given finger order. `None`
/// when the scene gives no grasp.
pub fn evaluate_scene_grasp(
    model: &Model,
) -> Option<Result<crate::planner::GraspEvaluation, PlannerError>> {
    let g = model.grasp.as_ref()?;
    let poly = model.object.polygon_in_world();
    let pose = model.object.pose;
    let contacts: [Contact; 3] = std::array::from_fn(|i| {
        let c = g.contacts[i];
        Contact::new(
            pose.transform_point(c.point),
            pose.transform_vector(c.normal),
        )
    });
    let input = crate::planner::PlannerInput {
        vertices: poly.vertices().to_vec(),
        com: poly.centroid(),
    };
    Some(crate::planner::evaluate_grasp(
        &input,
        &contacts,
        &model.planner,
        &world_feasibility(model).with_object(poly.vertices()),
    ))
}
