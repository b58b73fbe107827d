//! The prediction at the squeeze: the hold test's verdict foretold from the contacts the
//! squeeze made, by the quasi-static stiffness model of the grasp
//! ([`crate::planner::respond`]).
//!
//! [`super::predict_hold`] judges the *planned* grasp before the hand moves; it cannot
//! know where the positioning error will put the fingers. This one runs when the squeeze
//! has settled, on what a hand with fingertip force sensing knows then: each fingertip's
//! contact point, normal and force (from the contact the physics reports, as a tactile
//! pad and a force sensor would measure them) and the finger's posture (its servo
//! stiffness through the Jacobian). It applies each of the protocol's wrenches in turn
//! and predicts a hold iff the object stays within the drift tolerance under every one.

use nalgebra::{Matrix2, Point2, Vector2};
use serde::Serialize;

use super::outcome::Disturbance;
use crate::FINGER_COUNT;
use crate::geometry::Pose2;
use crate::model::Model;
use crate::planner::{QuasiStatic, Response, SqueezedContact, tip_stiffness};
use crate::world::World;

/// The prediction made at the end of the squeeze.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SqueezePrediction {
    /// Whether the object is predicted to stay within tolerance under every disturbance.
    pub held: bool,
    /// The largest predicted drift over the protocol, mm (infinite, `null` in JSON:
    /// nothing holds the object in some direction).
    pub max_drift_mm: f64,
    /// The largest predicted rotation, degrees (infinite as above).
    pub max_rotation_deg: f64,
    /// The disturbance with the largest drift relative to its tolerance (the first one
    /// past it when the prediction is a failure).
    pub worst: Disturbance,
    /// Fingertips touching with a positive normal force at the end of the squeeze.
    pub touching: usize,
}

/// One disturbance of the protocol: what it is, its peak magnitude (N or N·m) and how a
/// magnitude becomes a wrench at the object's centre of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProtocolEntry {
    /// What is applied.
    pub disturbance: Disturbance,
    /// The peak magnitude, N for a force, N·m for a torque.
    pub target: f64,
    /// Unit force direction in the world (zero for a torque).
    pub force_direction: Vector2<f64>,
    /// Torque sign (zero for a force).
    pub torque_sign: f64,
}

impl ProtocolEntry {
    /// The wrench (force N, torque N·m) of this disturbance at magnitude `magnitude`.
    pub fn wrench(&self, magnitude: f64) -> (Vector2<f64>, f64) {
        (
            self.force_direction * magnitude,
            self.torque_sign * magnitude,
        )
    }
}

/// The protocol's disturbances in order: forces in `directions` evenly spaced palm-frame
/// directions, then torques of both signs. The hold test ramps each to its peak in this
/// order.
pub fn protocol_wrenches(model: &Model, palm: &Pose2) -> Vec<ProtocolEntry> {
    let t = &model.trial;
    let forces = (0..t.disturbance_directions).map(|k| {
        let deg = 360.0 * k as f64 / t.disturbance_directions as f64;
        let a = deg.to_radians();
        ProtocolEntry {
            disturbance: Disturbance::Force { direction_deg: deg },
            target: t.disturbance_force_n,
            force_direction: palm.transform_vector(Vector2::new(a.cos(), a.sin())),
            torque_sign: 0.0,
        }
    });
    let torques = [1.0, -1.0].map(|sign| ProtocolEntry {
        disturbance: Disturbance::Torque { sign },
        target: t.disturbance_torque_nm,
        force_direction: Vector2::zeros(),
        torque_sign: sign,
    });
    forces.chain(torques).collect()
}

/// The contacts of the squeezed grasp in `world`, as the fingertips measure them.
pub fn squeezed_contacts(model: &Model, world: &World) -> [SqueezedContact; FINGER_COUNT] {
    let k = model.hand.model.motor.stiffness_nm_per_rad;
    std::array::from_fn(|i| {
        let c = world.tip_contact(i);
        let chain = &world.chains()[i];
        let jac = chain.jacobian(&world.joint_angles(i));
        // A singular posture is stiff along the straight finger: a large stiffness there
        // is closer to the servo than none.
        let stiffness =
            tip_stiffness(&jac[..chain.n], k).unwrap_or_else(|| Matrix2::identity() * 1e7);
        match c.point_in_world {
            Some(p) if c.touching => SqueezedContact {
                point_in_world: p,
                normal_into_object: c.normal_into_object,
                force_on_object_n: c.force_on_object_n,
                stiffness_n_per_m: stiffness,
            },
            _ => SqueezedContact {
                point_in_world: world.tip_in_world(i),
                normal_into_object: Vector2::x(),
                force_on_object_n: Vector2::zeros(),
                stiffness_n_per_m: stiffness,
            },
        }
    })
}

/// Predicts the hold test from the squeezed grasp in `world` (the table still under the
/// object: what it carries now becomes part of every load after the lift).
pub fn predict_at_squeeze(model: &Model, world: &World) -> SqueezePrediction {
    let contacts = squeezed_contacts(model, world);
    predict_from_contacts(
        model,
        &contacts,
        world.object_com_in_world(),
        &world.palm_pose(),
    )
}

/// Load increments per ramp (and per release) of each disturbance in the replay: slip is
/// path dependent, so the ramp is followed, not jumped.
const REPLAY_INCREMENTS: usize = 8;

/// [`predict_at_squeeze`] on given contacts, centre of mass and palm pose: the lift (the
/// table's share of the load passes to the fingers), then each disturbance of the protocol
/// ramped up and released in [`REPLAY_INCREMENTS`] steps, slip carried from one to the next.
/// The drift is measured from the squeezed pose, as the hold test measures it from the
/// lift.
pub fn predict_from_contacts(
    model: &Model,
    contacts: &[SqueezedContact; FINGER_COUNT],
    com: Point2<f64>,
    palm: &Pose2,
) -> SqueezePrediction {
    let t = &model.trial;
    let touching = contacts.iter().filter(|c| c.presses()).count();
    let mut q = QuasiStatic::new(contacts, com, model.object.friction);
    let (mut max_drift_m, mut max_rot_rad) = (0.0f64, 0.0f64);
    let mut worst = (f64::NEG_INFINITY, Disturbance::Torque { sign: 1.0 });
    let mut note = |r: Response, dist: Disturbance| {
        max_drift_m = max_drift_m.max(r.drift_m);
        max_rot_rad = max_rot_rad.max(r.rotation_rad);
        let ratio = (r.drift_m / t.drift_tolerance_m).max(r.rotation_rad / t.drift_tolerance_rad);
        if ratio > worst.0 {
            worst = (ratio, dist);
        }
        r.within(t.drift_tolerance_m, t.drift_tolerance_rad)
    };
    let protocol = protocol_wrenches(model, palm);
    // The lift, then each disturbance up and down; the first step past tolerance ends it.
    let mut ok = note(q.load(Vector2::zeros(), 0.0), protocol[0].disturbance);
    let entries = if ok { &protocol[..] } else { &[] };
    'protocol: for entry in entries {
        for k in (1..=REPLAY_INCREMENTS).chain((0..REPLAY_INCREMENTS).rev()) {
            let (force, torque) = entry.wrench(entry.target * k as f64 / REPLAY_INCREMENTS as f64);
            ok = note(q.load(force, torque), entry.disturbance);
            if !ok {
                break 'protocol;
            }
        }
    }
    SqueezePrediction {
        held: touching >= 2 && ok,
        max_drift_mm: max_drift_m * 1e3,
        max_rotation_deg: max_rot_rad.to_degrees(),
        worst: worst.1,
        touching,
    }
}
