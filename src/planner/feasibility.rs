//! The hand's say: can the fingers reach a grasp without colliding?
//!
//! Reachability and finger collisions belong to the hand (inverse kinematics
//! of the finger chains, link geometry), which the planner does not know. The
//! planner asks through [`GraspFeasibility`]; the integrator implements it with
//! hand IK. [`AlwaysFeasible`] accepts everything (for tests and `--plan-only`
//! without a hand).

use nalgebra::Vector2;
use serde::Serialize;

use super::contact::Contact;

/// Why a candidate grasp is in the rejected set G_r.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum RejectReason {
    /// The segment is shorter than a fingertip's diameter 2·f_r (seed eq. 6).
    RegionTooShort,
    /// The contacts cannot resist every disturbance wrench.
    NotForceClosure,
    /// Some finger cannot reach its contact (hand IK).
    Unreachable,
    /// Fingers (or a finger and the object) would collide.
    Collision,
}

impl RejectReason {
    /// A short lowercase name for tables.
    pub fn as_str(self) -> &'static str {
        match self {
            RejectReason::RegionTooShort => "region too short",
            RejectReason::NotForceClosure => "not force closure",
            RejectReason::Unreachable => "unreachable",
            RejectReason::Collision => "collision",
        }
    }
}

/// Decides whether the hand can execute a grasp.
pub trait GraspFeasibility {
    /// `contacts[i]` is the contact of finger f_{i+1}, in the object frame the
    /// planner was given. Return `Err(Unreachable)` or `Err(Collision)` to
    /// reject (other reasons are accepted but mean nothing to the planner).
    fn check(&self, contacts: &[Contact; 3]) -> Result<(), RejectReason>;

    /// Whether finger `finger` (0-based) can plan its approach to `contact` when it lands
    /// `offset_m` (the planner's frame) off it: the test the trial makes before the
    /// fingers move, with the hand's positioning error. Accepts by default.
    fn approach_feasible(&self, finger: usize, contact: &Contact, offset_m: Vector2<f64>) -> bool {
        let _ = (finger, contact, offset_m);
        true
    }
}

/// Accepts every grasp.
#[derive(Debug, Clone, Copy, Default)]
pub struct AlwaysFeasible;

impl GraspFeasibility for AlwaysFeasible {
    fn check(&self, _contacts: &[Contact; 3]) -> Result<(), RejectReason> {
        Ok(())
    }
}

impl<F> GraspFeasibility for F
where
    F: Fn(&[Contact; 3]) -> Result<(), RejectReason>,
{
    fn check(&self, contacts: &[Contact; 3]) -> Result<(), RejectReason> {
        self(contacts)
    }
}
