//! The squeeze's statics: the normal forces each fingertip is commanded, from the planned
//! contacts and the believed centre of mass.

use nalgebra::Point2;

use super::execution::PlannedContact;
use crate::FINGER_COUNT;
use crate::model::Model;

/// The squeeze's normal forces for `contacts` about the believed centre of mass `com`:
/// the frictionless balance when one exists, else the planner's grip-force distribution
/// (see the hold module docs), scaled so that the largest is the scene's squeeze force.
pub fn squeeze_forces_for(
    model: &Model,
    contacts: &[PlannedContact; FINGER_COUNT],
    com: Point2<f64>,
) -> Vec<f64> {
    squeeze_forces(
        contacts,
        com,
        model.hand.model.fingertip_radius_m,
        model.object.friction,
    )
    .iter()
    .map(|x| x * model.trial.squeeze_force_n)
    .collect()
}

/// The share of the contact friction (μ) the squeeze itself may use: the rest is left for
/// the disturbances of the hold test.
pub const SQUEEZE_FRICTION_SHARE: f64 = 0.5;

/// Normal-force magnitudes (largest = 1) for the squeeze: an internal force, so the object
/// stays in equilibrium without load.
///
/// The most even squeeze that leans on at most [`SQUEEZE_FRICTION_SHARE`] of the friction
/// ([`crate::planner::even_squeeze`]); when the contacts admit none, the frictionless
/// balance of the three normals, or else the planner's grip-force program (clarabel) at
/// the smallest friction half-angle that admits a balance (found by bisection), with a
/// 20 % margin below the real friction; equal forces when even the real friction admits
/// none (the grasp is not force closure, and physics says so).
fn squeeze_forces(
    contacts: &[PlannedContact],
    com: Point2<f64>,
    r_tip: f64,
    mu: f64,
) -> [f64; FINGER_COUNT] {
    let pc: [crate::planner::Contact; FINGER_COUNT] = std::array::from_fn(|i| {
        crate::planner::Contact::new(
            contacts[i].tip_at_contact + contacts[i].normal * r_tip,
            contacts[i].normal,
        )
    });
    if let Ok(f) = crate::planner::even_squeeze(&pc, com, (SQUEEZE_FRICTION_SHARE * mu).atan()) {
        return f;
    }
    if let Some(f) = balanced_normal_forces(contacts, com, r_tip) {
        return f;
    }
    let grip = |alpha: f64| {
        crate::planner::grip_forces(
            &pc,
            com,
            alpha,
            crate::planner::Wrench2::default(),
            1.0,
            crate::planner::GripObjective::SumSquaredNormal,
        )
        .ok()
    };
    let alpha_max = mu.atan();
    if alpha_max <= 0.0 || grip(alpha_max).is_none() {
        return [1.0; FINGER_COUNT];
    }
    let (mut lo, mut hi) = (0.0, alpha_max);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if mid > 0.0 && grip(mid).is_some() {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let alpha = (hi * 1.2).min(alpha_max);
    match grip(alpha) {
        Some(g) => {
            let max = g.normal_n.iter().copied().fold(f64::MIN, f64::max);
            g.normal_n.map(|f| f / max)
        }
        None => [1.0; FINGER_COUNT],
    }
}

/// Normal-force magnitudes (largest = 1) that balance each other without friction, when the
/// three normals admit such an internal force (their lines meet in a point, or are parallel,
/// with a positive combination); `None` otherwise. A squeeze with these forces leaves the
/// object in equilibrium without leaning on friction.
fn balanced_normal_forces(
    contacts: &[PlannedContact],
    com: Point2<f64>,
    r_tip: f64,
) -> Option<[f64; FINGER_COUNT]> {
    let mut g = nalgebra::Matrix3::zeros();
    let mut scale = 0.0f64;
    for (i, c) in contacts.iter().enumerate() {
        let p = c.tip_at_contact + c.normal * r_tip - com;
        scale = scale.max(p.norm());
        g[(0, i)] = c.normal.x;
        g[(1, i)] = c.normal.y;
        g[(2, i)] = p.x * c.normal.y - p.y * c.normal.x;
    }
    for i in 0..FINGER_COUNT {
        g[(2, i)] /= scale.max(1e-9);
    }
    let svd = g.svd(false, true);
    let v_t = svd.v_t?;
    let (imin, smin) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |acc, (i, &s)| if s < acc.1 { (i, s) } else { acc },
            );
    if smin > 1e-6 * svd.singular_values.max() {
        return None;
    }
    let v = v_t.row(imin);
    let sign = if v.sum() < 0.0 { -1.0 } else { 1.0 };
    let f: Vec<f64> = v.iter().map(|x| x * sign).collect();
    let max = f.iter().copied().fold(f64::MIN, f64::max);
    // Every finger must push (a small minimum keeps contact).
    if f.iter().any(|&x| x < 0.05 * max) {
        return None;
    }
    Some([f[0] / max, f[1] / max, f[2] / max])
}
