//! The squeeze's statics: the normal forces each fingertip is commanded, from the planned
//! contacts and the believed centre of mass.

use nalgebra::Point2;

use super::execution::PlannedContact;
use crate::FINGER_COUNT;
use crate::model::Model;

/// The squeeze's normal forces for `contacts` about the believed centre of mass `com`:
/// the most even internal squeeze (see [`squeeze_forces`]), scaled so that the fingers
/// press with the scene's squeeze force each on average: Σ f = n · `[trial.squeeze]
/// force_n`.
///
/// The total is what resists a load (ε · Σ f, the rule of the planner's ranking and of
/// [`super::predict_hold`], which count n · force_n for every grasp). Scaling the largest
/// force to the scene's instead left a grasp whose balance needs uneven forces, (1, 0.5,
/// 0.5) say, with two thirds of the squeeze the planner ranked it by, and such grasps
/// dropped where the planner expected them to hold (`ARCHITECTURE.md`, "The squeeze
/// delivers the total the planner counted").
pub fn squeeze_forces_for(
    model: &Model,
    contacts: &[PlannedContact; FINGER_COUNT],
    com: Point2<f64>,
) -> Vec<f64> {
    let shares = squeeze_forces(
        contacts,
        com,
        model.hand.model.fingertip_radius_m,
        model.object.friction,
    );
    let total_n = model.trial.squeeze_force_n * FINGER_COUNT as f64;
    let sum: f64 = shares.iter().sum();
    shares.iter().map(|x| x / sum * total_n).collect()
}

/// The share of the contact friction (μ) the squeeze itself may use: the rest is left for
/// the disturbances of the hold test.
pub const SQUEEZE_FRICTION_SHARE: f64 = 0.5;

/// Normal-force magnitudes (largest = 1) for the squeeze: an internal force, so the object
/// stays in equilibrium without load.
///
/// The most even squeeze that leans on at most [`SQUEEZE_FRICTION_SHARE`] of the friction
/// ([`crate::planner::even_squeeze`]; it includes the frictionless balance of the three
/// normals when one exists); when the contacts admit none, the planner's grip-force
/// program (clarabel) at the smallest friction half-angle that admits a balance (found by
/// bisection), with a 20 % margin below the real friction; equal forces when even the
/// real friction admits none (the grasp is not force closure, and physics says so).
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
