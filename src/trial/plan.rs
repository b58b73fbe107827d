//! Planning on a scene: the grasp map for the object, with the hand's feasibility, and the
//! conversion of a planned grasp into the contacts the hold test executes.

use crate::hand::HandFeasibility;
use crate::model::{ContactSpec, GraspSpec, Model, Pose2};
use crate::planner::{Contact, GraspFeasibility, GraspMap, PlannerError, plan_polygon};

/// The hand's feasibility check for contacts given in world coordinates.
pub fn world_feasibility(model: &Model) -> HandFeasibility {
    HandFeasibility::new(
        &model.hand,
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
        &world_feasibility(model),
    )
}

/// Turns contacts in world coordinates (finger order f1..f3) into the scene's grasp form
/// (object frame at the object's scene pose).
pub fn grasp_from_world_contacts(model: &Model, contacts: &[Contact; 3]) -> GraspSpec {
    let pose = model.object.pose;
    let (s, c) = (-pose.angle_rad).sin_cos();
    GraspSpec {
        contacts: contacts
            .iter()
            .map(|k| {
                let n = k.inward_normal;
                ContactSpec {
                    point: pose.inverse_transform_point(k.point),
                    normal: nalgebra::Vector2::new(c * n.x - s * n.y, s * n.x + c * n.y),
                }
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
