//! Scene files (`scenes/*.toml`): object, hand, trial protocol, optional grasp and seed.
//!
//! Lengths are millimetres and angles degrees in the file; the validated [`Model`] is SI.
//! Asset paths resolve relative to the scene file. See `scenes/default.toml` for every key.

use std::path::{Path, PathBuf};

use nalgebra::{Point2, Vector2};
use serde::Deserialize;

use super::check::Check;
use super::hand::{FINGER_COUNT, HandModel};
use super::object::ObjectAsset;
use super::{ModelError, error};
use crate::geometry::Polygon;
use crate::geometry::Pose2;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    name: Option<String>,
    /// The label batch summaries gather this scene under (e.g. a corpus family).
    #[serde(default)]
    group: Option<String>,
    #[serde(default)]
    seed: u64,
    object: ObjectSection,
    hand: HandSection,
    #[serde(default)]
    trial: TrialSection,
    #[serde(default)]
    grasp: Option<GraspSection>,
    /// Grasp planner parameters; the fingertip radius always comes from the hand, and the
    /// friction half-angle defaults to atan(object friction).
    #[serde(default)]
    planner: Option<toml::Table>,
    /// The top-down camera (defaults: 176x144 QCIF, 0.625 mm/px, centred on the origin).
    #[serde(default)]
    camera: crate::camera::CameraModel,
    /// Vision tunables.
    #[serde(default)]
    vision: crate::vision::VisionParams,
    /// Positioning uncertainty drawn per trial.
    #[serde(default)]
    errors: super::uncertainty::ErrorsSection,
    /// The tactile correction loop.
    #[serde(default)]
    closed_loop: super::uncertainty::ClosedLoopSection,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSection {
    asset: String,
    #[serde(default, deserialize_with = "crate::strict::array")]
    position_mm: [f64; 2],
    #[serde(default)]
    angle_deg: f64,
    mass_kg: Option<f64>,
    density_kg_m2: Option<f64>,
    /// Object–fingertip friction coefficient μ; default tan(17°), the seed's cone.
    friction: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandSection {
    asset: String,
    #[serde(default, deserialize_with = "crate::strict::array")]
    palm_position_mm: [f64; 2],
    #[serde(default)]
    palm_angle_deg: f64,
    #[serde(default)]
    palm_placement: PalmPlacement,
}

/// Where the palm is when the fingers approach a planned grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PalmPlacement {
    /// At the scene's `palm_position_mm` / `palm_angle_deg`, whatever the grasp (the seed's
    /// fixed hand).
    Fixed,
    /// Placed over the planned grasp: when the planner ranks robustly (under the
    /// positioning σ, at least a camera pixel) and its best grasp may fail, it plans again
    /// with the palm moved to that grasp's fingertips, and with the palm moved and turned
    /// for the grasp the object affords best whatever the reach, and keeps the plan that
    /// ranks highest, as an arm places a hand. The disturbances, palm-frame, turn with it.
    /// A scene's own `[grasp]`, and robust ranking off (`[planner.robust] samples = 0`),
    /// keep the scene's palm.
    #[default]
    Grasp,
}

impl PalmPlacement {
    /// The scene-file spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            PalmPlacement::Fixed => "fixed",
            PalmPlacement::Grasp => "grasp",
        }
    }
}

#[derive(Debug, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
struct TrialSection {
    dt_s: f64,
    solver_iterations: usize,
    pgs_iterations: usize,
    length_unit_m: f64,
    contact_frequency_hz: f64,
    contact_damping_ratio: f64,
    approach: ApproachSection,
    squeeze: SqueezeSection,
    support: SupportSection,
    disturbance: DisturbanceSection,
    tolerance: ToleranceSection,
}

impl Default for TrialSection {
    fn default() -> Self {
        Self {
            dt_s: 0.002,
            solver_iterations: 8,
            // Eight Gauss–Seidel sweeps per substep: with fewer, held grasps creep in the
            // solver (ARCHITECTURE "The grasp creeps in the solver"); measured on the
            // corpus's development half, eight agree with a converged solver on 99.4 % of
            // verdicts (four: 98.0 %, one: 94 %) at about 1.45x the cost of four, where
            // 32 substeps cost 3.1x.
            pgs_iterations: 8,
            length_unit_m: 0.01,
            contact_frequency_hz: 1000.0,
            contact_damping_ratio: 10.0,
            approach: ApproachSection::default(),
            squeeze: SqueezeSection::default(),
            support: SupportSection::default(),
            disturbance: DisturbanceSection::default(),
            tolerance: ToleranceSection::default(),
        }
    }
}

#[derive(Debug, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
struct ApproachSection {
    clearance_mm: f64,
    overtravel_mm: f64,
    speed_mm_s: f64,
    contact_force_n: f64,
}

impl Default for ApproachSection {
    fn default() -> Self {
        Self {
            clearance_mm: 12.0,
            overtravel_mm: 12.0,
            speed_mm_s: 40.0,
            contact_force_n: 0.05,
        }
    }
}

#[derive(Debug, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
struct SqueezeSection {
    force_n: f64,
    ramp_s: f64,
    hold_s: f64,
}

impl Default for SqueezeSection {
    fn default() -> Self {
        Self {
            force_n: 4.0,
            ramp_s: 0.2,
            hold_s: 0.2,
        }
    }
}

#[derive(Debug, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
struct SupportSection {
    linear_damping_per_s: f64,
    angular_damping_per_s: f64,
    friction: f64,
    settle_s: f64,
}

impl Default for SupportSection {
    fn default() -> Self {
        Self {
            linear_damping_per_s: 30.0,
            angular_damping_per_s: 30.0,
            friction: 0.3,
            settle_s: 0.3,
        }
    }
}

#[derive(Debug, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
struct DisturbanceSection {
    force_n: f64,
    torque_nm: f64,
    directions: usize,
    ramp_s: f64,
    hold_s: f64,
    relax_s: f64,
}

impl Default for DisturbanceSection {
    fn default() -> Self {
        Self {
            force_n: 1.0,
            torque_nm: 0.01,
            directions: 8,
            ramp_s: 0.3,
            hold_s: 0.2,
            relax_s: 0.15,
        }
    }
}

#[derive(Debug, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
struct ToleranceSection {
    drift_mm: f64,
    drift_deg: f64,
    drop_mm: f64,
    max_speed_m_s: f64,
}

impl Default for ToleranceSection {
    fn default() -> Self {
        Self {
            drift_mm: 2.0,
            drift_deg: 3.0,
            drop_mm: 15.0,
            max_speed_m_s: 20.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspSection {
    contacts: Vec<ContactSpecFile>,
    #[serde(default)]
    forces_n: Option<Vec<f64>>,
}

/// A contact either on an edge (index and fraction along it) or as a point and inward normal.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactSpecFile {
    edge: Option<usize>,
    at: Option<f64>,
    #[serde(default, deserialize_with = "crate::strict::option_array")]
    point_mm: Option<[f64; 2]>,
    #[serde(default, deserialize_with = "crate::strict::option_array")]
    normal: Option<[f64; 2]>,
}

/// Physics and timing of a trial.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrialParams {
    /// Physics time step, seconds.
    pub dt_s: f64,
    /// rapier solver iterations per step.
    pub solver_iterations: usize,
    /// rapier's projected Gauss–Seidel iterations within each of those (its
    /// `num_internal_pgs_iterations`).
    pub pgs_iterations: usize,
    /// rapier's length unit (typical object size), metres.
    pub length_unit_m: f64,
    /// Natural frequency of rapier's soft contact constraints, Hz.
    pub contact_frequency_hz: f64,
    /// Damping ratio of rapier's soft contact constraints.
    pub contact_damping_ratio: f64,
    /// Distance from the surface at which each fingertip starts its approach, metres.
    pub approach_clearance_m: f64,
    /// How far past the expected contact a finger may travel before the approach fails, metres.
    pub approach_overtravel_m: f64,
    /// Fingertip approach speed, m/s.
    pub approach_speed_m_s: f64,
    /// Normal force at which a fingertip counts as touching, newtons.
    pub contact_force_n: f64,
    /// Squeeze force per finger on average, newtons: the fingers' forces total
    /// `FINGER_COUNT` times this (unless the grasp gives its own).
    pub squeeze_force_n: f64,
    /// Time over which the squeeze ramps up, seconds.
    pub squeeze_ramp_s: f64,
    /// Time the squeeze is held on the support before lifting, seconds.
    pub squeeze_hold_s: f64,
    /// Table support as velocity damping before the lift, 1/s.
    pub support_linear_damping_per_s: f64,
    /// Table support as angular velocity damping before the lift, 1/s.
    pub support_angular_damping_per_s: f64,
    /// Object–table friction coefficient before the lift (Coulomb, under g = 9.81 m/s²).
    pub support_friction: f64,
    /// Settling time after the support is removed, seconds.
    pub settle_s: f64,
    /// Peak disturbance force, newtons.
    pub disturbance_force_n: f64,
    /// Peak disturbance torque, N·m.
    pub disturbance_torque_nm: f64,
    /// Number of in-plane force directions, evenly spaced.
    pub disturbance_directions: usize,
    /// Ramp time of each disturbance, seconds.
    pub disturbance_ramp_s: f64,
    /// Hold time at peak, seconds.
    pub disturbance_hold_s: f64,
    /// Relaxation time between disturbances, seconds.
    pub disturbance_relax_s: f64,
    /// Translation drift (object relative to palm) beyond which the grasp has slipped, metres.
    pub drift_tolerance_m: f64,
    /// Rotation drift beyond which the grasp has slipped, radians.
    pub drift_tolerance_rad: f64,
    /// Translation beyond which a slipped object counts as dropped, metres.
    pub drop_distance_m: f64,
    /// Any body faster than this is a physics blow-up, m/s.
    pub max_speed_m_s: f64,
}

/// One planned contact, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ContactSpec {
    /// Contact point on the object's boundary, object frame, metres.
    pub point: Point2<f64>,
    /// Unit inward normal at the contact, object frame.
    pub normal: Vector2<f64>,
}

/// The grasp to execute: one contact per finger, f1..f3 in order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GraspSpec {
    /// Contacts for f1, f2, f3.
    pub contacts: Vec<ContactSpec>,
    /// Squeeze force per finger in newtons, when the scene sets them.
    pub forces_n: Option<Vec<f64>>,
}

/// The object as placed in the scene.
#[derive(Debug, Clone)]
pub struct ObjectModel {
    /// The asset.
    pub asset: ObjectAsset,
    /// Pose of the body frame in the world.
    pub pose: Pose2,
    /// Mass in kilograms.
    pub mass_kg: f64,
    /// Object–fingertip friction coefficient.
    pub friction: f64,
}

impl ObjectModel {
    /// The polygon in world coordinates at the initial pose.
    pub fn polygon_in_world(&self) -> Polygon {
        self.asset
            .polygon
            .transformed(self.pose.angle_rad, self.pose.translation)
    }
}

/// The hand as placed in the scene.
#[derive(Debug, Clone)]
pub struct HandPlacement {
    /// The asset.
    pub model: HandModel,
    /// Pose of the palm frame in the world (the scene's; a planned grasp may move it,
    /// see [`PalmPlacement`]).
    pub palm_pose: Pose2,
    /// Whether the planner may move the palm over its grasp.
    pub palm_placement: PalmPlacement,
}

/// A validated scene: everything static about a trial (the MuJoCo "model").
#[derive(Debug, Clone)]
pub struct Model {
    /// The scene file.
    pub scene_path: PathBuf,
    /// Scene name (defaults to the file stem).
    pub name: String,
    /// The label batch summaries gather this scene under (`group`; e.g. the corpus
    /// family); without one, the scene is its own group.
    pub group: Option<String>,
    /// Base seed of the scene's random processes.
    pub seed: u64,
    /// The object.
    pub object: ObjectModel,
    /// The hand.
    pub hand: HandPlacement,
    /// Physics and protocol.
    pub trial: TrialParams,
    /// The grasp to execute, when the scene gives one.
    pub grasp: Option<GraspSpec>,
    /// Grasp planner parameters (fingertip radius taken from the hand).
    pub planner: crate::planner::PlannerParams,
    /// The camera.
    pub camera: crate::camera::CameraModel,
    /// Vision tunables.
    pub vision: crate::vision::VisionParams,
    /// Positioning uncertainty drawn per trial.
    pub errors: super::uncertainty::ErrorModel,
    /// The tactile correction loop.
    pub closed_loop: super::uncertainty::ClosedLoopParams,
}

impl Model {
    /// Loads a scene file and every asset it names, validating all of it.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = error::read_file(path)?;
        Self::parse(path, &text)
    }

    /// Parses scene text; `path` names it in errors and anchors relative asset paths.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ModelError> {
        Self::parse_with(path, text, Assets::Files)
    }

    /// [`Model::parse`] with the assets read from `assets`.
    pub(super) fn parse_with(
        path: &Path,
        text: &str,
        assets: Assets<'_>,
    ) -> Result<Self, ModelError> {
        let f: SceneFile = error::parse_toml(path, text)?;
        let dir = path.parent().unwrap_or(Path::new("."));

        // The name first: it becomes a directory and file names of the output.
        let name = match f.name {
            Some(n) => {
                check_name(&n).map_err(|reason| ModelError::invalid(path, "name", reason))?;
                n
            }
            None => {
                let stem = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "scene".into());
                check_name(&stem).map_err(|reason| {
                    ModelError::invalid(
                        path,
                        "name",
                        format!("absent, and the file name `{stem}` cannot stand for it: {reason}; set `name`"),
                    )
                })?;
                stem
            }
        };
        let asset = match assets.text(&f.object.asset) {
            Some(t) => ObjectAsset::parse(&dir.join(&f.object.asset), t),
            None => ObjectAsset::load(&dir.join(&f.object.asset)),
        }
        .map_err(|e| e.read_as_asset("object", path, "object.asset"))?;
        let oc = Check::new(path, "object");
        let pos = oc.pair(
            "position_mm",
            f.object.position_mm,
            -WORKSPACE_MM,
            WORKSPACE_MM,
            "mm",
        )?;
        let angle = oc.range("angle_deg", f.object.angle_deg, -360.0, 360.0, "deg")?;
        let mass_kg = match (f.object.mass_kg, f.object.density_kg_m2) {
            (Some(m), None) => oc.range("mass_kg", m, MASS_KG.0, MASS_KG.1, "kg")?,
            (None, Some(rho)) => {
                let m =
                    oc.range("density_kg_m2", rho, 1e-3, 1e5, "kg/m²")? * asset.polygon.area_m2();
                if !(MASS_KG.0..=MASS_KG.1).contains(&m) {
                    return Err(oc.err(
                        "density_kg_m2",
                        format!(
                            "gives a mass of {} kg (density × area {} mm²); the mass must lie in [{}, {}] kg",
                            super::check::num(m),
                            super::check::num(asset.polygon.area_m2() * 1e6),
                            MASS_KG.0,
                            MASS_KG.1
                        ),
                    ));
                }
                m
            }
            (Some(_), Some(_)) => {
                return Err(oc.err("mass_kg", "give either mass_kg or density_kg_m2, not both"));
            }
            (None, None) => return Err(oc.err("mass_kg", "missing: give mass_kg or density_kg_m2")),
        };
        let friction = match f.object.friction {
            Some(mu) => oc.range("friction", mu, 0.0, 10.0, "")?,
            None => 17.0_f64.to_radians().tan(),
        };
        let object = ObjectModel {
            asset,
            pose: Pose2::new(
                Vector2::new(pos[0] * 1e-3, pos[1] * 1e-3),
                angle.to_radians(),
            ),
            mass_kg,
            friction,
        };

        let hc = Check::new(path, "hand");
        let hand_model = match assets.text(&f.hand.asset) {
            Some(t) => HandModel::parse(&dir.join(&f.hand.asset), t),
            None => HandModel::load(&dir.join(&f.hand.asset)),
        }
        .map_err(|e| e.read_as_asset("hand", path, "hand.asset"))?;
        let palm = hc.pair(
            "palm_position_mm",
            f.hand.palm_position_mm,
            -WORKSPACE_MM,
            WORKSPACE_MM,
            "mm",
        )?;
        let palm_angle = hc.range(
            "palm_angle_deg",
            f.hand.palm_angle_deg,
            -360.0,
            360.0,
            "deg",
        )?;
        let hand = HandPlacement {
            model: hand_model,
            palm_pose: Pose2::new(
                Vector2::new(palm[0] * 1e-3, palm[1] * 1e-3),
                palm_angle.to_radians(),
            ),
            palm_placement: f.hand.palm_placement,
        };

        let trial = validate_trial(path, &f.trial)?;
        let grasp = match &f.grasp {
            Some(g) => Some(validate_grasp(path, g, &object.asset.polygon)?),
            None => None,
        };
        let planner_invalid = |reason: String| ModelError::Invalid {
            path: path.to_path_buf(),
            key: "planner".into(),
            reason,
        };
        let (mut planner, alpha_given) = match f.planner {
            Some(tbl) => {
                if tbl.contains_key("fingertip_radius_m") {
                    return Err(ModelError::invalid(
                        path,
                        "planner.fingertip_radius_m",
                        "is not a scene key: the planner takes the fingertip radius from the \
                         hand asset (`fingertip_radius_mm`)",
                    ));
                }
                let given = tbl.contains_key("friction_half_angle_deg");
                let p: crate::planner::PlannerParams =
                    tbl.try_into().map_err(|e: toml::de::Error| {
                        planner_invalid(e.message().trim().to_string())
                    })?;
                (p, given)
            }
            None => (crate::planner::PlannerParams::default(), false),
        };
        planner.fingertip_radius_m = hand.model.fingertip_radius_m;
        if !alpha_given {
            // Planner and physics agree by construction (μ = tan α); a frictionless object
            // plans with a vanishing cone, which admits no force closure.
            planner.friction_half_angle_deg = object.friction.atan().to_degrees().max(0.01);
        }
        planner
            .validate()
            .map_err(|e| planner_invalid(e.to_string()))?;
        // Counts the planner leaves open: each is work per trial.
        let pc = Check::new(path, "planner");
        pc.count("best_count", planner.best_count, 1, 1000)?;
        pc.count(
            "rejected_sample_per_reason",
            planner.rejected_sample_per_reason,
            0,
            100_000,
        )?;
        pc.count("robust.candidates", planner.robust.candidates, 1, 100_000)?;
        pc.count(
            "robust.hand_checked",
            planner.robust.hand_checked,
            0,
            10_000,
        )?;
        f.camera.validate().map_err(|e| ModelError::Invalid {
            path: path.to_path_buf(),
            key: format!("camera.{}", e.field),
            reason: e.reason.clone(),
        })?;
        // Vision is validated here like every other section, so a bad `[vision]` is a load
        // error even for a scene whose own grasp never needs the camera's features.
        if let Err(crate::vision::VisionError::InvalidParams { field, reason }) =
            f.vision.validate()
        {
            return Err(ModelError::Invalid {
                path: path.to_path_buf(),
                key: format!("vision.{field}"),
                reason,
            });
        }
        let errors = super::uncertainty::validate_errors(path, &f.errors)?;
        let closed_loop =
            super::uncertainty::validate_closed_loop(path, &f.closed_loop, &hand.model.tactile)?;
        // The camera is needed to plan (no scene grasp) and by the tactile correction (its
        // window is the camera frame): an object it cannot see fails every trial, so say so
        // now, naming the keys, rather than after a trial started.
        if grasp.is_none() || closed_loop.enabled {
            check_in_view(path, &object, &f.camera, &f.vision)?;
        }
        Ok(Self {
            scene_path: path.to_path_buf(),
            name,
            group: f.group,
            seed: f.seed,
            object,
            hand,
            trial,
            grasp,
            planner,
            camera: f.camera,
            vision: f.vision,
            errors,
            closed_loop,
        })
    }
}

/// Where [`Model::parse_with`] reads a scene's assets.
#[derive(Debug, Clone, Copy)]
pub(super) enum Assets<'a> {
    /// From the files the scene names (relative to the scene file).
    Files,
    /// Asset texts given as (path as written in the scene, text); anything else from files.
    Given(&'a [(&'a str, &'a str)]),
}

impl Assets<'_> {
    fn text(&self, written: &str) -> Option<&str> {
        match self {
            Assets::Files => None,
            Assets::Given(list) => list.iter().find(|(p, _)| *p == written).map(|(_, t)| *t),
        }
    }
}

/// The optional scene sections at their defaults, as TOML tables in the order a scene
/// writes them (`[trial]`, `[planner]`, `[camera]`, `[vision]`, `[errors]`,
/// `[closed_loop]`). The planner's keys that the scene fills in (`fingertip_radius_m`,
/// and `friction_half_angle_deg` from the object's friction) are left out.
pub(super) fn default_sections() -> Vec<(&'static str, toml::Table)> {
    fn table<T: serde::Serialize>(v: &T) -> toml::Table {
        toml::Table::try_from(v).expect("a section's defaults serialise to a TOML table")
    }
    let mut planner = table(&crate::planner::PlannerParams::default());
    planner.remove("fingertip_radius_m");
    planner.remove("friction_half_angle_deg");
    vec![
        ("trial", table(&TrialSection::default())),
        ("planner", planner),
        ("camera", table(&crate::camera::CameraModel::default())),
        ("vision", table(&crate::vision::VisionParams::default())),
        (
            "errors",
            table(&super::uncertainty::ErrorsSection::default()),
        ),
        (
            "closed_loop",
            table(&super::uncertainty::ClosedLoopSection::default()),
        ),
    ]
}

fn validate_trial(path: &Path, t: &TrialSection) -> Result<TrialParams, ModelError> {
    let c = Check::new(path, "trial");
    let dt = c.range("dt_s", t.dt_s, 1e-5, 0.02, "s")?;
    c.count("solver_iterations", t.solver_iterations, 1, 100)?;
    c.count("pgs_iterations", t.pgs_iterations, 1, 100)?;
    let length_unit = c.range("length_unit_m", t.length_unit_m, 1e-4, 10.0, "m")?;
    let a = Check::new(path, "trial.approach");
    let s = Check::new(path, "trial.squeeze");
    let su = Check::new(path, "trial.support");
    let d = Check::new(path, "trial.disturbance");
    let tol = Check::new(path, "trial.tolerance");
    d.count("directions", t.disturbance.directions, 1, 64)?;
    // Times: each phase at most a minute of simulated time; forces within what the hand's
    // servos (N·m torques on ~0.1 m links) and the objects (grams to kilograms) make
    // meaningful.
    let p = TrialParams {
        dt_s: dt,
        solver_iterations: t.solver_iterations,
        pgs_iterations: t.pgs_iterations,
        length_unit_m: length_unit,
        contact_frequency_hz: c.range(
            "contact_frequency_hz",
            t.contact_frequency_hz,
            1.0,
            1e5,
            "Hz",
        )?,
        contact_damping_ratio: c.range(
            "contact_damping_ratio",
            t.contact_damping_ratio,
            0.0,
            1e3,
            "",
        )?,
        approach_clearance_m: a.above("clearance_mm", t.approach.clearance_mm, 0.0, 100.0, "mm")?
            * 1e-3,
        approach_overtravel_m: a.above(
            "overtravel_mm",
            t.approach.overtravel_mm,
            0.0,
            100.0,
            "mm",
        )? * 1e-3,
        approach_speed_m_s: a.range("speed_mm_s", t.approach.speed_mm_s, 1.0, 1000.0, "mm/s")?
            * 1e-3,
        contact_force_n: a.range(
            "contact_force_n",
            t.approach.contact_force_n,
            1e-4,
            10.0,
            "N",
        )?,
        squeeze_force_n: s.range("force_n", t.squeeze.force_n, 1e-3, MAX_FORCE_N, "N")?,
        squeeze_ramp_s: s.range("ramp_s", t.squeeze.ramp_s, 1e-3, MAX_PHASE_S, "s")?,
        squeeze_hold_s: s.range("hold_s", t.squeeze.hold_s, 0.0, MAX_PHASE_S, "s")?,
        support_linear_damping_per_s: su.range(
            "linear_damping_per_s",
            t.support.linear_damping_per_s,
            0.0,
            1e4,
            "1/s",
        )?,
        support_angular_damping_per_s: su.range(
            "angular_damping_per_s",
            t.support.angular_damping_per_s,
            0.0,
            1e4,
            "1/s",
        )?,
        support_friction: su.range("friction", t.support.friction, 0.0, 10.0, "")?,
        settle_s: su.range("settle_s", t.support.settle_s, 0.0, MAX_PHASE_S, "s")?,
        disturbance_force_n: d.range("force_n", t.disturbance.force_n, 0.0, MAX_FORCE_N, "N")?,
        disturbance_torque_nm: d.range("torque_nm", t.disturbance.torque_nm, 0.0, 10.0, "N·m")?,
        disturbance_directions: t.disturbance.directions,
        disturbance_ramp_s: d.range("ramp_s", t.disturbance.ramp_s, 1e-3, MAX_PHASE_S, "s")?,
        disturbance_hold_s: d.range("hold_s", t.disturbance.hold_s, 0.0, MAX_PHASE_S, "s")?,
        disturbance_relax_s: d.range("relax_s", t.disturbance.relax_s, 0.0, MAX_PHASE_S, "s")?,
        drift_tolerance_m: tol.above("drift_mm", t.tolerance.drift_mm, 0.0, 100.0, "mm")? * 1e-3,
        drift_tolerance_rad: tol
            .above("drift_deg", t.tolerance.drift_deg, 0.0, 90.0, "deg")?
            .to_radians(),
        drop_distance_m: tol.above("drop_mm", t.tolerance.drop_mm, 0.0, 1000.0, "mm")? * 1e-3,
        // Any positive threshold: tests set a tiny one to provoke a reported blow-up.
        max_speed_m_s: tol.above(
            "max_speed_m_s",
            t.tolerance.max_speed_m_s,
            0.0,
            1000.0,
            "m/s",
        )?,
    };
    if p.drop_distance_m <= p.drift_tolerance_m {
        return Err(tol.err("drop_mm", "must exceed drift_mm"));
    }
    // The hold test's length (squeeze, settle, every disturbance) in steps: each key may be
    // in range while their product is hours of wall time.
    let hold_s = p.squeeze_ramp_s
        + p.squeeze_hold_s
        + p.settle_s
        + (p.disturbance_directions + 2) as f64
            * (p.disturbance_ramp_s + p.disturbance_hold_s + p.disturbance_relax_s);
    let steps = hold_s / p.dt_s;
    if steps > MAX_HOLD_TEST_STEPS {
        return Err(c.err(
            "dt_s",
            format!(
                "the hold test (squeeze, settle and {} disturbances) lasts {} s of simulated \
                 time, {} steps of {} s; at most {} steps: shorten trial.squeeze, \
                 trial.support.settle_s or trial.disturbance times, or raise dt_s",
                p.disturbance_directions + 2,
                super::check::num(hold_s),
                super::check::num(steps.round()),
                p.dt_s,
                super::check::num(MAX_HOLD_TEST_STEPS)
            ),
        ));
    }
    Ok(p)
}

/// Positions (object, palm) lie within this distance of the origin on each axis, mm: the
/// table the hand works on (its fingers reach about 95 mm from their bases).
pub const WORKSPACE_MM: f64 = 1000.0;

/// Accepted object masses, kg.
const MASS_KG: (f64, f64) = (1e-3, 50.0);

/// The largest squeeze or disturbance force, N.
const MAX_FORCE_N: f64 = 100.0;

/// The longest phase of the protocol (a ramp, a hold, the settling), s of simulated time.
const MAX_PHASE_S: f64 = 60.0;

/// The most physics steps the hold test may take (the default takes about 3600).
const MAX_HOLD_TEST_STEPS: f64 = 2e6;

/// The longest scene name (it names a directory and recording files).
pub const MAX_NAME_LEN: usize = 100;

/// A scene name is a file-name-safe identifier: it names the scene's output directory
/// (`<out>/<name>/`) and its recordings, so `../x`, `/abs` or `a/b` would write
/// outside `--out`, and `.hidden` or an empty name would hide or merge them.
fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("must not be empty".into());
    }
    if name.chars().count() > MAX_NAME_LEN {
        return Err(format!(
            "must be at most {MAX_NAME_LEN} characters, got {}",
            name.chars().count()
        ));
    }
    if let Some(bad) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
    {
        return Err(format!(
            "`{}` holds {bad:?}; a name may use ASCII letters, digits, `_`, `-` and `.` \
             (it names the output directory)",
            name.escape_default()
        ));
    }
    if name.starts_with('.') {
        return Err(format!("`{name}` must not start with `.`"));
    }
    Ok(())
}

/// The object must be in the camera's view and large enough there to be an object, not a
/// speck, when the trial needs the camera.
fn check_in_view(
    path: &Path,
    object: &ObjectModel,
    camera: &crate::camera::CameraModel,
    vision: &crate::vision::VisionParams,
) -> Result<(), ModelError> {
    let poly = object.polygon_in_world();
    let (mut lo, mut hi) = (
        Point2::new(f64::INFINITY, f64::INFINITY),
        Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for &v in poly.vertices() {
        let q = camera.world_to_px(v);
        lo = Point2::new(lo.x.min(q.x), lo.y.min(q.y));
        hi = Point2::new(hi.x.max(q.x), hi.y.max(q.y));
    }
    let (w, h) = (f64::from(camera.width_px), f64::from(camera.height_px));
    if hi.x <= 0.0 || hi.y <= 0.0 || lo.x >= w || lo.y >= h {
        return Err(ModelError::invalid(
            path,
            "object.position_mm",
            format!(
                "puts the object outside the camera's {}x{} px view (its outline spans \
                 pixels ({:.0}, {:.0}) to ({:.0}, {:.0})); the trial plans and corrects from \
                 that view: move the object or the camera ([camera.pose])",
                camera.width_px, camera.height_px, lo.x, lo.y, hi.x, hi.y
            ),
        ));
    }
    let corners = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)];
    if corners
        .iter()
        .all(|&(u, v)| poly.contains(camera.px_to_world(Point2::new(u, v))))
    {
        return Err(ModelError::invalid(
            path,
            "camera.width_px",
            format!(
                "the camera's {}x{} px view ({:.1} x {:.1} mm) lies inside the object: vision \
                 needs the object's outline against the table; widen the view",
                camera.width_px,
                camera.height_px,
                w * camera.pixel_pitch_mm,
                h * camera.pixel_pitch_mm
            ),
        ));
    }
    let area_px = poly.area_m2() / (camera.pixel_pitch_m() * camera.pixel_pitch_m());
    if area_px < f64::from(vision.min_blob_area_px) {
        return Err(ModelError::invalid(
            path,
            "camera.pixel_pitch_mm",
            format!(
                "makes the object {area_px:.1} px in area, below vision.min_blob_area_px = {}: \
                 the camera would see a speck",
                vision.min_blob_area_px
            ),
        ));
    }
    Ok(())
}

fn validate_grasp(path: &Path, g: &GraspSection, poly: &Polygon) -> Result<GraspSpec, ModelError> {
    let c = Check::new(path, "grasp");
    if g.contacts.len() != FINGER_COUNT {
        return Err(c.err(
            "contacts",
            format!(
                "needs exactly {FINGER_COUNT} contacts (f1, f2, f3), found {}",
                g.contacts.len()
            ),
        ));
    }
    let mut contacts = Vec::with_capacity(FINGER_COUNT);
    for (i, cs) in g.contacts.iter().enumerate() {
        let cc = Check::new(path, &format!("grasp.contacts[{i}]"));
        let spec = match (cs.edge, cs.at, cs.point_mm, cs.normal) {
            (Some(e), at, None, None) => {
                if e >= poly.len() {
                    return Err(cc.err(
                        "edge",
                        format!("the object has edges 0..{}, got {e}", poly.len() - 1),
                    ));
                }
                let t = cc.range("at", at.unwrap_or(0.5), 0.0, 1.0, "(fraction of the edge)")?;
                let edge = poly.edge(e);
                ContactSpec {
                    point: edge.point_at(t),
                    normal: edge.inward_normal,
                }
            }
            (None, None, Some(p), Some(n)) => {
                let p = cc.pair("point_mm", p, -WORKSPACE_MM, WORKSPACE_MM, "mm")?;
                let n = cc.pair("normal", n, -1e3, 1e3, "")?;
                let n = Vector2::new(n[0], n[1]);
                if n.norm() < 1e-9 {
                    return Err(cc.err("normal", "must be a non-zero vector"));
                }
                let point = Point2::new(p[0] * 1e-3, p[1] * 1e-3);
                let dist = poly.distance_to_boundary_m(point);
                if dist > 1e-4 {
                    return Err(cc.err(
                        "point_mm",
                        format!(
                            "lies {:.3} mm from the object's boundary; contacts must be on it",
                            dist * 1e3
                        ),
                    ));
                }
                let normal = n.normalize();
                check_inward(&cc, poly, point, normal)?;
                ContactSpec { point, normal }
            }
            _ => {
                return Err(cc.err(
                    "edge",
                    "give either `edge` (and optional `at`) or both `point_mm` and `normal`",
                ));
            }
        };
        contacts.push(spec);
    }
    let forces_n = match &g.forces_n {
        Some(v) => {
            if v.len() != FINGER_COUNT {
                return Err(c.err(
                    "forces_n",
                    format!("needs {FINGER_COUNT} values, found {}", v.len()),
                ));
            }
            for (i, &f) in v.iter().enumerate() {
                c.range(&format!("forces_n[{i}]"), f, 0.0, MAX_FORCE_N, "N")?;
                if f <= 0.0 {
                    return Err(c.err(&format!("forces_n[{i}]"), format!("must be > 0 N, got {f}")));
                }
            }
            Some(v.clone())
        }
        None => None,
    };
    Ok(GraspSpec { contacts, forces_n })
}

/// A contact's normal must point into the object: along the inward normal of the edge the
/// point lies on (at a vertex, of either edge meeting there). A normal pointing out would
/// have the finger approach from inside the object.
fn check_inward(
    cc: &Check<'_>,
    poly: &Polygon,
    point: Point2<f64>,
    normal: Vector2<f64>,
) -> Result<(), ModelError> {
    let mut best: Option<(f64, usize, f64)> = None;
    for (i, e) in poly.edges().enumerate() {
        let d = (e.end - e.start).norm_squared();
        let t = if d > 0.0 {
            ((point - e.start).dot(&(e.end - e.start)) / d).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let dist = (point - e.point_at(t)).norm();
        let dot = normal.dot(&e.inward_normal);
        // Edges within the on-boundary tolerance (1e-4 m) all count: the best agreement wins.
        if dist <= 1e-4 && best.is_none_or(|(_, _, b)| dot > b) {
            best = Some((dist, i, dot));
        }
    }
    match best {
        Some((_, _, dot)) if dot > 0.0 => Ok(()),
        Some((_, i, dot)) => Err(cc.err(
            "normal",
            format!(
                "points out of the object (its dot product with the inward normal of edge {i} \
                 is {dot:.3}); give the inward normal at the contact"
            ),
        )),
        None => Ok(()),
    }
}
