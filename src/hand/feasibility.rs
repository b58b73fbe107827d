//! The hand's answer to the planner: can the fingers reach a grasp, approach it along the
//! contact normals, and do so without their fingertips colliding?

use std::cell::RefCell;
use std::collections::HashMap;

use nalgebra::{Point2, Vector2};

use super::kinematics::{FingerChain, IkError, IkSolution};
use crate::geometry::Pose2;
use crate::model::{FINGER_COUNT, HandPlacement};
use crate::planner::{Contact, GraspFeasibility, RejectReason};

/// The preshape of one finger and the distal angle it keeps along the approach line.
#[derive(Debug, Clone, Copy)]
pub struct ApproachPlan {
    /// Joint angles at the preshape, `clearance` behind the contact.
    pub preshape: IkSolution,
}

/// Plans one finger's approach: the fingertip centre starts `clearance_m` behind
/// `tip_at_contact` (along −normal) and must be able to travel, with its distal link
/// fixed, to `overtravel_m` past it; the whole straight path is checked as the approach
/// controller follows it ([`FingerChain::straight_path`]).
pub fn plan_approach(
    chain: &FingerChain,
    tip_at_contact: Point2<f64>,
    normal: Vector2<f64>,
    clearance_m: f64,
    overtravel_m: f64,
) -> Result<ApproachPlan, IkError> {
    let start = tip_at_contact - normal * clearance_m;
    let end = tip_at_contact + normal * overtravel_m;
    let preshape = chain.straight_path(start, end, normal, PATH_CHECK_STEP_M)?;
    Ok(ApproachPlan { preshape })
}

/// How finely an approach path is checked: the controller's own steps are finer, but a
/// joint's motion between two checks this close is a fraction of a degree.
pub const PATH_CHECK_STEP_M: f64 = 0.5e-3;

/// [`GraspFeasibility`] from the hand's inverse kinematics, for contacts given in a frame
/// related to the world by `frame_in_world` (the world itself when planning from camera
/// features, the object frame when planning from the asset polygon).
#[derive(Debug, Clone)]
pub struct HandFeasibility {
    chains: Vec<FingerChain>,
    frame_in_world: Pose2,
    fingertip_radius_m: f64,
    clearance_m: f64,
    overtravel_m: f64,
    /// Whether finger i can approach a contact, by (finger, the contact's bits): the
    /// planner asks about every contact once per triple it appears in, and the path check
    /// (an IK solve every 0.5 mm, at several distal angles) is its costliest part.
    reach: RefCell<HashMap<(usize, [u64; 4]), bool>>,
    /// The object's outline in the planner's frame (closed, any orientation), when the
    /// fingertips' paths are to be checked against it ([`HandFeasibility::with_object`]).
    object: Vec<Point2<f64>>,
    /// Whether a contact's approach corridor is clear, by the contact's bits.
    corridor: RefCell<HashMap<[u64; 4], bool>>,
    /// Whether the fingers' reach is asked at all ([`HandFeasibility::ignoring_reach`]).
    reach_checked: bool,
}

/// How far a fingertip may dip into the object's outline before its path counts as
/// blocked, m: the planned fingertip touches its own edge at exactly f_r, and rounding
/// must not reject it.
const CORRIDOR_TOLERANCE_M: f64 = 0.1e-3;

impl HandFeasibility {
    /// Builds the check for a placed hand and the approach distances of the trial protocol.
    pub fn new(
        hand: &HandPlacement,
        frame_in_world: Pose2,
        clearance_m: f64,
        overtravel_m: f64,
    ) -> Self {
        let m = &hand.model;
        Self {
            chains: m
                .fingers
                .iter()
                .map(|f| FingerChain::new(f, &hand.palm_pose, m.max_approach_deviation_rad))
                .collect(),
            frame_in_world,
            fingertip_radius_m: m.fingertip_radius_m,
            clearance_m,
            overtravel_m,
            reach: RefCell::new(HashMap::new()),
            object: Vec::new(),
            corridor: RefCell::new(HashMap::new()),
            reach_checked: true,
        }
    }

    /// The same check without the fingers' reach: what a hand could do wherever its palm
    /// were put. The fingertips' way in (along the contact normals, so independent of the
    /// palm) and their spacing are still checked. The palm placement plans with it to find
    /// the grasp the object itself affords best, then places the palm for that grasp.
    pub fn ignoring_reach(mut self) -> Self {
        self.reach_checked = false;
        self
    }

    /// Also checks each fingertip's way in against the object's outline `vertices` (the
    /// planner's frame, the polygon it plans on): the fingertip disk, swept from its start
    /// `clearance` behind the contact to the contact, must not cut the outline, and a
    /// displaced start must not lie on the object. Without it a contact deep in a
    /// concavity, or on an edge whose neighbour lies within a fingertip radius of the
    /// approach line, passes the kinematic test while the real fingertip lands on the
    /// other part first.
    pub fn with_object(mut self, vertices: &[Point2<f64>]) -> Self {
        self.object = vertices.to_vec();
        self.corridor.borrow_mut().clear();
        self
    }

    /// The smallest distance from segment `p`–`q` to the object's outline (infinite
    /// without an object).
    fn outline_distance(&self, p: Point2<f64>, q: Point2<f64>) -> f64 {
        let v = &self.object;
        (0..v.len())
            .map(|i| crate::geometry::segment_distance(p, q, v[i], v[(i + 1) % v.len()]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether the fingertip's straight way in to `contact` (planner frame) is clear of
    /// the object, answered once per distinct contact.
    fn corridor_clear(&self, contact: &Contact) -> bool {
        if self.object.is_empty() {
            return true;
        }
        let (p, n) = (contact.point, contact.inward_normal);
        let key = [p.x, p.y, n.x, n.y].map(f64::to_bits);
        if let Some(&ok) = self.corridor.borrow().get(&key) {
            return ok;
        }
        let r = self.fingertip_radius_m;
        let tip = contact.fingertip_centre(r);
        let ok = self.outline_distance(tip - n * self.clearance_m, tip) >= r - CORRIDOR_TOLERANCE_M;
        self.corridor.borrow_mut().insert(key, ok);
        ok
    }

    /// Whether finger `i` can approach the contact at fingertip centre `tip` (world)
    /// along inward normal `n`, answered once per distinct contact.
    fn reachable(&self, i: usize, tip: Point2<f64>, n: Vector2<f64>) -> bool {
        if !self.reach_checked {
            return true;
        }
        let key = (i, [tip.x, tip.y, n.x, n.y].map(f64::to_bits));
        if let Some(&ok) = self.reach.borrow().get(&key) {
            return ok;
        }
        let ok =
            plan_approach(&self.chains[i], tip, n, self.clearance_m, self.overtravel_m).is_ok();
        self.reach.borrow_mut().insert(key, ok);
        ok
    }
}

impl GraspFeasibility for HandFeasibility {
    fn check(&self, contacts: &[Contact; 3]) -> Result<(), RejectReason> {
        let r = self.fingertip_radius_m;
        let mut starts = [Point2::origin(); FINGER_COUNT];
        let mut ends = [Point2::origin(); FINGER_COUNT];
        for (i, c) in contacts.iter().enumerate() {
            if !self.corridor_clear(c) {
                return Err(RejectReason::Collision);
            }
            let n = self.frame_in_world.transform_vector(c.inward_normal);
            let tip = self.frame_in_world.transform_point(c.fingertip_centre(r));
            if !self.reachable(i, tip, n) {
                return Err(RejectReason::Unreachable);
            }
            starts[i] = tip - n * self.clearance_m;
            ends[i] = tip;
        }
        // Fingertip disks must not overlap at the preshape nor at the contact (the links
        // are above the table and cannot collide).
        for i in 0..FINGER_COUNT {
            for j in (i + 1)..FINGER_COUNT {
                if (starts[i] - starts[j]).norm() < 2.0 * r || (ends[i] - ends[j]).norm() < 2.0 * r
                {
                    return Err(RejectReason::Collision);
                }
            }
        }
        Ok(())
    }

    fn approach_feasible(&self, finger: usize, contact: &Contact, offset_m: Vector2<f64>) -> bool {
        // The displaced fingertip starts where it is put: on the object it cannot start.
        if !self.object.is_empty() {
            let r = self.fingertip_radius_m;
            let start =
                contact.fingertip_centre(r) + offset_m - contact.inward_normal * self.clearance_m;
            if self.outline_distance(start, start) < r - CORRIDOR_TOLERANCE_M {
                return false;
            }
        }
        if !self.reach_checked {
            return true;
        }
        let n = self.frame_in_world.transform_vector(contact.inward_normal);
        let tip = self
            .frame_in_world
            .transform_point(contact.fingertip_centre(self.fingertip_radius_m))
            + self.frame_in_world.transform_vector(offset_m);
        self.chains.get(finger).is_some_and(|chain| {
            plan_approach(chain, tip, n, self.clearance_m, self.overtravel_m).is_ok()
        })
    }
}
