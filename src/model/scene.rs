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
    #[serde(default)]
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
    #[serde(default)]
    palm_position_mm: [f64; 2],
    #[serde(default)]
    palm_angle_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct TrialSection {
    dt_s: f64,
    solver_iterations: usize,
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

#[derive(Debug, Deserialize)]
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

#[derive(Debug, Deserialize)]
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

#[derive(Debug, Deserialize)]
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

#[derive(Debug, Deserialize)]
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

#[derive(Debug, Deserialize)]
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
    point_mm: Option<[f64; 2]>,
    normal: Option<[f64; 2]>,
}

/// Physics and timing of a trial.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrialParams {
    /// Physics time step, seconds.
    pub dt_s: f64,
    /// rapier solver iterations per step.
    pub solver_iterations: usize,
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
    /// Squeeze force per finger, newtons (unless the grasp gives its own).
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
    /// Pose of the palm frame in the world.
    pub palm_pose: Pose2,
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
        let f: SceneFile = error::parse_toml(path, text)?;
        let dir = path.parent().unwrap_or(Path::new("."));

        let asset = ObjectAsset::load(&dir.join(&f.object.asset))?;
        let oc = Check::new(path, "object");
        let pos = oc.finite2("position_mm", f.object.position_mm)?;
        let angle = oc.finite("angle_deg", f.object.angle_deg)?;
        let mass_kg = match (f.object.mass_kg, f.object.density_kg_m2) {
            (Some(m), None) => oc.positive("mass_kg", m)?,
            (None, Some(rho)) => oc.positive("density_kg_m2", rho)? * asset.polygon.area_m2(),
            (Some(_), Some(_)) => {
                return Err(oc.err("mass_kg", "give either mass_kg or density_kg_m2, not both"));
            }
            (None, None) => return Err(oc.err("mass_kg", "missing: give mass_kg or density_kg_m2")),
        };
        let friction = match f.object.friction {
            Some(mu) => oc.range("friction", mu, 0.0, 10.0)?,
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
        let hand_model = HandModel::load(&dir.join(&f.hand.asset))?;
        let palm = hc.finite2("palm_position_mm", f.hand.palm_position_mm)?;
        let palm_angle = hc.finite("palm_angle_deg", f.hand.palm_angle_deg)?;
        let hand = HandPlacement {
            model: hand_model,
            palm_pose: Pose2::new(
                Vector2::new(palm[0] * 1e-3, palm[1] * 1e-3),
                palm_angle.to_radians(),
            ),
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
        let name = f.name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into())
        });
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

fn validate_trial(path: &Path, t: &TrialSection) -> Result<TrialParams, ModelError> {
    let c = Check::new(path, "trial");
    let dt = c.range("dt_s", t.dt_s, 1e-5, 0.02)?;
    if !(1..=100).contains(&t.solver_iterations) {
        return Err(c.err(
            "solver_iterations",
            format!("must lie in [1, 100], got {}", t.solver_iterations),
        ));
    }
    let length_unit = c.range("length_unit_m", t.length_unit_m, 1e-4, 10.0)?;
    let a = Check::new(path, "trial.approach");
    let s = Check::new(path, "trial.squeeze");
    let su = Check::new(path, "trial.support");
    let d = Check::new(path, "trial.disturbance");
    let tol = Check::new(path, "trial.tolerance");
    if !(1..=64).contains(&t.disturbance.directions) {
        return Err(d.err(
            "directions",
            format!("must lie in [1, 64], got {}", t.disturbance.directions),
        ));
    }
    let p = TrialParams {
        dt_s: dt,
        solver_iterations: t.solver_iterations,
        length_unit_m: length_unit,
        contact_frequency_hz: c.range("contact_frequency_hz", t.contact_frequency_hz, 1.0, 1e5)?,
        contact_damping_ratio: c.range(
            "contact_damping_ratio",
            t.contact_damping_ratio,
            0.0,
            1e3,
        )?,
        approach_clearance_m: a.positive("clearance_mm", t.approach.clearance_mm)? * 1e-3,
        approach_overtravel_m: a.positive("overtravel_mm", t.approach.overtravel_mm)? * 1e-3,
        approach_speed_m_s: a.positive("speed_mm_s", t.approach.speed_mm_s)? * 1e-3,
        contact_force_n: a.positive("contact_force_n", t.approach.contact_force_n)?,
        squeeze_force_n: s.positive("force_n", t.squeeze.force_n)?,
        squeeze_ramp_s: s.positive("ramp_s", t.squeeze.ramp_s)?,
        squeeze_hold_s: s.non_negative("hold_s", t.squeeze.hold_s)?,
        support_linear_damping_per_s: su
            .non_negative("linear_damping_per_s", t.support.linear_damping_per_s)?,
        support_angular_damping_per_s: su
            .non_negative("angular_damping_per_s", t.support.angular_damping_per_s)?,
        support_friction: su.range("friction", t.support.friction, 0.0, 10.0)?,
        settle_s: su.non_negative("settle_s", t.support.settle_s)?,
        disturbance_force_n: d.non_negative("force_n", t.disturbance.force_n)?,
        disturbance_torque_nm: d.non_negative("torque_nm", t.disturbance.torque_nm)?,
        disturbance_directions: t.disturbance.directions,
        disturbance_ramp_s: d.positive("ramp_s", t.disturbance.ramp_s)?,
        disturbance_hold_s: d.non_negative("hold_s", t.disturbance.hold_s)?,
        disturbance_relax_s: d.non_negative("relax_s", t.disturbance.relax_s)?,
        drift_tolerance_m: tol.positive("drift_mm", t.tolerance.drift_mm)? * 1e-3,
        drift_tolerance_rad: tol
            .positive("drift_deg", t.tolerance.drift_deg)?
            .to_radians(),
        drop_distance_m: tol.positive("drop_mm", t.tolerance.drop_mm)? * 1e-3,
        max_speed_m_s: tol.positive("max_speed_m_s", t.tolerance.max_speed_m_s)?,
    };
    if p.drop_distance_m <= p.drift_tolerance_m {
        return Err(tol.err("drop_mm", "must exceed drift_mm"));
    }
    Ok(p)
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
                let t = cc.range("at", at.unwrap_or(0.5), 0.0, 1.0)?;
                let edge = poly.edge(e);
                ContactSpec {
                    point: edge.point_at(t),
                    normal: edge.inward_normal,
                }
            }
            (None, None, Some(p), Some(n)) => {
                let p = cc.finite2("point_mm", p)?;
                let n = cc.finite2("normal", n)?;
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
                ContactSpec {
                    point,
                    normal: n.normalize(),
                }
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
                c.positive(&format!("forces_n[{i}]"), f)?;
            }
            Some(v.clone())
        }
        None => None,
    };
    Ok(GraspSpec { contacts, forces_n })
}
