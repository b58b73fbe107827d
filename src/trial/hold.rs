//! Grasp execution and the physical hold test.
//!
//! Phases: preshape (fingers built at a pose `clearance` behind each contact), approach
//! along the inward normals until touch, squeeze (joint-space impedance: the servo target
//! is offset by K⁻¹ Jᵀ f so that the blocked fingertip pushes with force f), lift (the
//! table support is removed), settle, then the disturbance protocol: forces in evenly
//! spaced in-plane directions and torques of both signs, each ramped to its peak, held,
//! and released. Drift is the object's pose relative to the palm, measured from the lift.

use nalgebra::{Point2, Vector2};

use super::outcome::{ApproachResult, Cause, Disturbance, DisturbanceResult, HoldReport};
use crate::hand::{plan_approach, wrap_angle};
use crate::model::{FINGER_COUNT, GraspSpec, MAX_JOINTS, Model, Pose2};
use crate::world::World;

/// The phase a step belongs to, for observers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Fingers moving towards the object.
    Approach,
    /// Grip force ramping up and held on the support.
    Squeeze,
    /// Support removed, waiting for equilibrium.
    Settle,
    /// A disturbance is applied.
    Disturb,
}

/// Watches a trial step by step (recording, plotting). The default does nothing, so a
/// trial without an observer pays nothing.
pub trait TrialObserver {
    /// Called after every physics step.
    fn on_step(&mut self, _world: &World, _phase: Phase) {}
}

/// The observer that observes nothing.
pub struct NoObserver;
impl TrialObserver for NoObserver {}

/// One finger's planned contact in the world.
#[derive(Debug, Clone, Copy)]
struct PlannedContact {
    tip_at_contact: Point2<f64>,
    normal: Vector2<f64>,
}

struct Failure {
    cause: Cause,
    detail: String,
}

fn physics_error(world: &World, max_speed: f64) -> Option<Failure> {
    let (speed, finite) = world.health();
    if !finite {
        return Some(Failure {
            cause: Cause::PhysicsError,
            detail: format!("non-finite body state at t = {:.3} s", world.time_s),
        });
    }
    if speed > max_speed {
        return Some(Failure {
            cause: Cause::PhysicsError,
            detail: format!(
                "blow-up: a body moves at {speed:.1} m/s (limit {max_speed} m/s) at t = {:.3} s",
                world.time_s
            ),
        });
    }
    None
}

/// A world in which the hand has closed on the object and squeezed it, still on the
/// table support: the state between grasp execution and the hold test.
pub struct Grasped {
    /// The simulated world.
    pub world: World,
    /// What has been measured so far (approach, squeeze).
    pub report: HoldReport,
}

/// Runs the hold test of `grasp` (contacts in the object frame, f1..f3) on `model`.
pub fn run_hold_test(
    model: &Model,
    grasp: &GraspSpec,
    observer: &mut dyn TrialObserver,
) -> HoldReport {
    match execute_grasp(model, grasp, observer) {
        Ok(g) => hold_test(model, g, observer),
        Err(report) => *report,
    }
}

/// Preshape, approach until touch, and squeeze. Returns the squeezed world, or the final
/// report when the grasp could not be executed (unreachable, approach failed, physics).
pub fn execute_grasp(
    model: &Model,
    grasp: &GraspSpec,
    observer: &mut dyn TrialObserver,
) -> Result<Grasped, Box<HoldReport>> {
    let t = &model.trial;
    let hand = &model.hand.model;
    let r_tip = hand.fingertip_radius_m;
    let obj_pose = model.object.pose;
    let contacts: Vec<PlannedContact> = grasp
        .contacts
        .iter()
        .map(|c| {
            let p = obj_pose.transform_point(c.point);
            let n = obj_pose.transform_vector(c.normal);
            PlannedContact {
                tip_at_contact: p - n * r_tip,
                normal: n,
            }
        })
        .collect();

    // Preshape and reachability of the whole approach segment, by IK.
    let mut chains = Vec::with_capacity(FINGER_COUNT);
    let mut preshape = [[0.0; MAX_JOINTS]; FINGER_COUNT];
    let mut distal = [0.0; FINGER_COUNT];
    for (i, finger) in hand.fingers.iter().enumerate() {
        let chain = crate::hand::FingerChain::new(
            finger,
            &model.hand.palm_pose,
            hand.max_approach_deviation_rad,
        );
        let c = contacts[i];
        let plan = plan_approach(
            &chain,
            c.tip_at_contact,
            c.normal,
            t.approach_clearance_m,
            t.approach_overtravel_m,
        )
        .map_err(|(what, e)| {
            Box::new(HoldReport::early(
                Cause::Unreachable,
                format!("{} {what}: {e}", finger.name),
            ))
        })?;
        let sol = plan.preshape;
        preshape[i] = sol.angles;
        distal[i] = sol.distal_angle_rad;
        chains.push(chain);
    }

    let mut world = World::build(model, &preshape).map_err(|e| {
        Box::new(HoldReport::early(
            Cause::PhysicsError,
            format!("world: {e}"),
        ))
    })?;
    let dt = world.dt_s();
    let forces: Vec<f64> = grasp.forces_n.clone().unwrap_or_else(|| {
        let com = model.object.polygon_in_world().centroid();
        squeeze_forces(&contacts, com, r_tip, model.object.friction)
            .iter()
            .map(|x| x * t.squeeze_force_n)
            .collect()
    });

    let mut report = HoldReport::early(Cause::Held, String::new());
    report.squeeze_force_n = forces.clone();

    macro_rules! step_or_fail {
        ($phase:expr) => {{
            world.step();
            observer.on_step(&world, $phase);
            if let Some(f) = physics_error(&world, t.max_speed_m_s) {
                return Err(Box::new(finish(report, &world, None, f)));
            }
        }};
    }

    // Approach: all fingers advance together; each stops at its own touch.
    let travel_max = t.approach_clearance_m + t.approach_overtravel_m;
    let mut command = preshape;
    let mut touched_at: [Option<f64>; FINGER_COUNT] = [None; FINGER_COUNT];
    let mut travel = [0.0f64; FINGER_COUNT];
    // Time for the servos to catch up with the end of the commanded path.
    let servo_slack_s = 0.15;
    let approach_steps = ((travel_max / t.approach_speed_m_s + servo_slack_s) / dt).ceil() as u64;
    for _ in 0..approach_steps {
        for i in 0..FINGER_COUNT {
            if touched_at[i].is_some() {
                continue;
            }
            let s = (travel[i] + t.approach_speed_m_s * dt).min(travel_max);
            let c = contacts[i];
            let target = c.tip_at_contact - c.normal * (t.approach_clearance_m - s);
            match chains[i].inverse_at_distal_angle(target, distal[i], &command[i]) {
                Ok(sol) => {
                    command[i] = sol.angles;
                    travel[i] = s;
                }
                Err(e) => {
                    let f = Failure {
                        cause: Cause::Unreachable,
                        detail: format!("{} approach path: {e}", hand.fingers[i].name),
                    };
                    return Err(Box::new(finish(report, &world, None, f)));
                }
            }
            world.set_joint_targets(i, &command[i]);
        }
        step_or_fail!(Phase::Approach);
        for (i, touched) in touched_at.iter_mut().enumerate() {
            if touched.is_none() && world.tip_contact(i).normal_force_n >= t.contact_force_n {
                *touched = Some(world.time_s);
            }
        }
        if touched_at.iter().all(Option::is_some) {
            break;
        }
    }
    report.approach = (0..FINGER_COUNT)
        .map(|i| ApproachResult {
            touched: touched_at[i].is_some(),
            travel_mm: travel[i] * 1e3,
            touch_time_s: touched_at[i],
        })
        .collect();
    if let Some(i) = touched_at.iter().position(Option::is_none) {
        let f = Failure {
            cause: Cause::ApproachFailed,
            detail: format!(
                "{} travelled {:.1} mm without touching the object",
                hand.fingers[i].name,
                travel[i] * 1e3
            ),
        };
        return Err(Box::new(finish(report, &world, None, f)));
    }

    // Squeeze. The servo target is offset along the impedance direction K⁻¹ Jᵀ n by a
    // force command u_i: a blocked fingertip then pushes with u_i at static equilibrium of
    // an ideal servo. rapier's iterative joint solver makes the servo softer than its
    // nominal gain, so an integral loop on the measured contact force (the fingertip's
    // force sensing) corrects u_i until the contact force reaches its target; the targets
    // are then frozen for the hold test (pure impedance).
    let k = hand.motor.stiffness_nm_per_rad;
    let mut q_touch = [[0.0; MAX_JOINTS]; FINGER_COUNT];
    for (i, q) in q_touch.iter_mut().enumerate() {
        *q = world.joint_angles(i);
    }
    let ramp_steps = (t.squeeze_ramp_s / dt).ceil().max(1.0) as u64;
    let hold_steps = (t.squeeze_hold_s / dt).ceil() as u64;
    // Force command per finger, a 2-D vector in the world: the loop drives the measured
    // contact force (normal and friction) to the planned normal force, so servo
    // anisotropy does not turn into a sideways push.
    let mut command = [Vector2::zeros(); FINGER_COUNT];
    let max_force = forces.iter().cloned().fold(0.0, f64::max);
    // Integral gain of the force loop, 1/s: settles within ~0.1 s, well inside the hold.
    let force_gain_per_s = 50.0;
    let mut targets = q_touch;
    for s in 0..(ramp_steps + hold_steps) {
        let a = ((s + 1) as f64 / ramp_steps as f64).min(1.0);
        for i in 0..FINGER_COUNT {
            let n = contacts[i].normal;
            let want = n * (a * forces[i]);
            let got = world.tip_contact(i).force_on_object_n;
            // Feed-forward of the ramp plus the integral of the force error.
            let ff = if s < ramp_steps {
                forces[i] / ramp_steps as f64
            } else {
                0.0
            };
            let mut u = command[i] + n * ff + (want - got) * (force_gain_per_s * dt);
            // Bounded by the largest squeeze force, not this finger's own (possibly small)
            // target: a finger that lost touch must be able to close the gap.
            let limit = 5.0 * max_force;
            if u.norm() > limit {
                u *= limit / u.norm();
            }
            command[i] = u;
            let tau = chains[i].torques_for_force(&q_touch[i], u);
            for j in 0..chains[i].n {
                targets[i][j] = q_touch[i][j] + tau[j] / k;
            }
            world.set_joint_targets(i, &targets[i]);
        }
        step_or_fail!(Phase::Squeeze);
    }
    report.contact_force_n = (0..FINGER_COUNT)
        .map(|i| world.tip_contact(i).normal_force_n)
        .collect();
    Ok(Grasped { world, report })
}

/// Lift (remove the support), settle, and run the disturbance protocol.
pub fn hold_test(model: &Model, grasped: Grasped, observer: &mut dyn TrialObserver) -> HoldReport {
    let t = &model.trial;
    let Grasped {
        mut world,
        mut report,
    } = grasped;
    let dt = world.dt_s();
    macro_rules! step_or_fail {
        ($phase:expr, $tracker:expr) => {{
            world.step();
            observer.on_step(&world, $phase);
            if let Some(f) = physics_error(&world, t.max_speed_m_s) {
                return finish(report, &world, Some($tracker), f);
            }
        }};
    }

    // Lift: remove the support; drift is measured from here on.
    world.set_support(0.0, 0.0);
    let mut tracker = DriftTracker::new(world.object_in_palm());
    let settle_steps = (t.settle_s / dt).ceil() as u64;
    for _ in 0..settle_steps {
        step_or_fail!(Phase::Settle, &tracker);
        let (d, a) = tracker.update(&world);
        if d > t.drift_tolerance_m || a > t.drift_tolerance_rad {
            let f = classify_failure(&mut world, observer, model, &mut tracker, "after the lift");
            return finish(report, &world, Some(&tracker), f);
        }
    }

    // Disturbance protocol.
    let palm = world.palm_pose();
    let mut protocol: Vec<(Disturbance, f64)> = (0..t.disturbance_directions)
        .map(|k| {
            let deg = 360.0 * k as f64 / t.disturbance_directions as f64;
            (
                Disturbance::Force { direction_deg: deg },
                t.disturbance_force_n,
            )
        })
        .collect();
    protocol.push((Disturbance::Torque { sign: 1.0 }, t.disturbance_torque_nm));
    protocol.push((Disturbance::Torque { sign: -1.0 }, t.disturbance_torque_nm));
    let ramp = (t.disturbance_ramp_s / dt).ceil().max(1.0) as u64;
    let hold = (t.disturbance_hold_s / dt).ceil() as u64;
    let relax = (t.disturbance_relax_s / dt).ceil() as u64;
    for (dist, target) in protocol {
        let mut result = DisturbanceResult {
            disturbance: dist,
            target,
            held_magnitude: 0.0,
            held: false,
            peak_drift_mm: 0.0,
            peak_drift_deg: 0.0,
        };
        tracker.reset_peak();
        let mut failed = false;
        for s in 0..(ramp + hold + relax) {
            let mag = if s < ramp + hold {
                target * ((s + 1) as f64 / ramp as f64).min(1.0)
            } else {
                0.0
            };
            apply(&mut world, &palm, dist, mag);
            step_or_fail!(Phase::Disturb, &tracker);
            let (d, a) = tracker.update(&world);
            result.peak_drift_mm = tracker.peak_m * 1e3;
            result.peak_drift_deg = tracker.peak_rad.to_degrees();
            if d > t.drift_tolerance_m || a > t.drift_tolerance_rad {
                failed = true;
                break;
            }
            if s < ramp + hold {
                result.held_magnitude = mag;
            }
        }
        if failed {
            let what = match dist {
                Disturbance::Force { direction_deg } => {
                    format!("under a force towards {direction_deg:.0}°")
                }
                Disturbance::Torque { sign } => format!(
                    "under a {} torque",
                    if sign > 0.0 { "positive" } else { "negative" }
                ),
            };
            let what = format!("{what} of {:.3} (of {:.3})", result.held_magnitude, target);
            report.disturbances.push(result);
            let f = classify_failure(&mut world, observer, model, &mut tracker, &what);
            return finish(report, &world, Some(&tracker), f);
        }
        result.held = true;
        report.disturbances.push(result);
    }
    apply(&mut world, &palm, Disturbance::Torque { sign: 1.0 }, 0.0);
    let f = Failure {
        cause: Cause::Held,
        detail: format!(
            "held every disturbance (force {:.2} N in {} directions, torque ±{:.4} N·m)",
            t.disturbance_force_n, t.disturbance_directions, t.disturbance_torque_nm
        ),
    };
    finish(report, &world, Some(&tracker), f)
}

/// Normal-force magnitudes (largest = 1) for the squeeze: an internal force, so the object
/// stays in equilibrium without load, that leans on friction as little as possible.
///
/// The frictionless balance of the three normals when one exists; otherwise the planner's
/// grip-force program (clarabel) at the smallest friction half-angle that admits a balance
/// (found by bisection), with a 20 % margin below the real friction; equal forces when
/// even the real friction admits none (the grasp is not force closure, and physics says so).
fn squeeze_forces(
    contacts: &[PlannedContact],
    com: Point2<f64>,
    r_tip: f64,
    mu: f64,
) -> [f64; FINGER_COUNT] {
    if let Some(f) = balanced_normal_forces(contacts, com, r_tip) {
        return f;
    }
    let pc: [crate::planner::Contact; FINGER_COUNT] = std::array::from_fn(|i| {
        crate::planner::Contact::new(
            contacts[i].tip_at_contact + contacts[i].normal * r_tip,
            contacts[i].normal,
        )
    });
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
            let max = g.normal_n.iter().cloned().fold(f64::MIN, f64::max);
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
    let max = f.iter().cloned().fold(f64::MIN, f64::max);
    // Every finger must push (a small minimum keeps contact).
    if f.iter().any(|&x| x < 0.05 * max) {
        return None;
    }
    Some([f[0] / max, f[1] / max, f[2] / max])
}

fn apply(world: &mut World, palm: &Pose2, dist: Disturbance, mag: f64) {
    match dist {
        Disturbance::Force { direction_deg } => {
            let a = direction_deg.to_radians();
            let f = palm.transform_vector(Vector2::new(a.cos(), a.sin())) * mag;
            world.set_disturbance(f, 0.0);
        }
        Disturbance::Torque { sign } => world.set_disturbance(Vector2::zeros(), sign * mag),
    }
}

/// After the drift tolerance is exceeded, keeps the current load for a short window and
/// decides between slipped (still between the fingers) and dropped.
fn classify_failure(
    world: &mut World,
    observer: &mut dyn TrialObserver,
    model: &Model,
    tracker: &mut DriftTracker,
    what: &str,
) -> Failure {
    let t = &model.trial;
    let window = (0.2 / world.dt_s()).ceil() as u64;
    let mut dropped = false;
    for _ in 0..window {
        world.step();
        observer.on_step(world, Phase::Disturb);
        if let Some(f) = physics_error(world, t.max_speed_m_s) {
            return f;
        }
        let (d, _) = tracker.update(world);
        if d > t.drop_distance_m {
            dropped = true;
            break;
        }
    }
    let touching = (0..FINGER_COUNT)
        .filter(|&i| world.tip_contact(i).touching)
        .count();
    dropped |= touching < 2;
    let (d, a) = tracker.current;
    if dropped {
        Failure {
            cause: Cause::Dropped,
            detail: format!(
                "dropped {what}: {:.1} mm / {:.1}° from the lift pose, {touching} fingertip(s) touching",
                d * 1e3,
                a.to_degrees()
            ),
        }
    } else {
        Failure {
            cause: Cause::Slipped,
            detail: format!(
                "slipped {what}: drift {:.2} mm / {:.2}° beyond tolerance",
                d * 1e3,
                a.to_degrees()
            ),
        }
    }
}

fn finish(
    mut report: HoldReport,
    world: &World,
    tracker: Option<&DriftTracker>,
    f: Failure,
) -> HoldReport {
    report.held = f.cause.is_held();
    report.cause = f.cause;
    report.detail = f.detail;
    if let Some(tr) = tracker {
        report.max_drift_mm = tr.max_m * 1e3;
        report.max_drift_deg = tr.max_rad.to_degrees();
        report.final_drift_mm = tr.current.0 * 1e3;
        report.final_drift_deg = tr.current.1.to_degrees();
    }
    report.final_contact_force_n = (0..FINGER_COUNT)
        .map(|i| world.tip_contact(i).normal_force_n)
        .collect();
    report.sim_time_s = world.time_s;
    report.steps = world.steps;
    report
}

/// Drift of the object relative to the palm, from a reference pose.
struct DriftTracker {
    reference: (Point2<f64>, f64),
    current: (f64, f64),
    max_m: f64,
    max_rad: f64,
    peak_m: f64,
    peak_rad: f64,
}

impl DriftTracker {
    fn new(reference: (Point2<f64>, f64)) -> Self {
        Self {
            reference,
            current: (0.0, 0.0),
            max_m: 0.0,
            max_rad: 0.0,
            peak_m: 0.0,
            peak_rad: 0.0,
        }
    }

    fn update(&mut self, world: &World) -> (f64, f64) {
        let (p, a) = world.object_in_palm();
        let d = (p - self.reference.0).norm();
        let r = wrap_angle(a - self.reference.1).abs();
        self.current = (d, r);
        self.max_m = self.max_m.max(d);
        self.max_rad = self.max_rad.max(r);
        self.peak_m = self.peak_m.max(d);
        self.peak_rad = self.peak_rad.max(r);
        (d, r)
    }

    fn reset_peak(&mut self) {
        self.peak_m = 0.0;
        self.peak_rad = 0.0;
    }
}
