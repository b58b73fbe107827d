//! The physical hold test: lift (the table support is removed), settle, then the
//! disturbance protocol: forces in evenly spaced in-plane directions and torques of both
//! signs, each ramped to its peak, held, and released. Drift is the object's pose relative
//! to the palm, measured from the lift.

use nalgebra::{Point2, Vector2};

use super::execution::{Execution, Grasped, conclude, physics_error, planned_contacts};
use super::hold_model::protocol_wrenches;
use super::observer::{Phase, TrialObserver};
use super::outcome::{Cause, Disturbance, DisturbanceResult, DriftFigures, HoldReport, Verdict};
use super::statics::squeeze_forces_for;
use crate::FINGER_COUNT;
use crate::geometry::wrap_angle;
use crate::model::{GraspSpec, Model};
use crate::world::World;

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

/// Preshape, approach until touch, and squeeze, with ideal positioning and no correction.
/// Returns the squeezed world, or the final report when the grasp could not be executed
/// (unreachable, approach failed, physics).
pub fn execute_grasp(
    model: &Model,
    grasp: &GraspSpec,
    observer: &mut dyn TrialObserver,
) -> Result<Grasped, Box<HoldReport>> {
    let contacts = planned_contacts(model, grasp);
    let forces = grasp.forces_n.clone().unwrap_or_else(|| {
        squeeze_forces_for(model, &contacts, model.object.polygon_in_world().centroid())
    });
    let mut ex = Execution::start(
        model,
        &model.object.pose,
        contacts,
        [Vector2::zeros(); FINGER_COUNT],
    )?;
    ex.approach(observer)?;
    ex.squeeze(&forces, observer)
}

/// Lift (remove the support), settle, and run the disturbance protocol.
pub fn hold_test(model: &Model, grasped: Grasped, observer: &mut dyn TrialObserver) -> HoldReport {
    let t = &model.trial;
    let Grasped {
        mut world,
        mut measured,
    } = grasped;
    let dt = world.dt_s();
    macro_rules! step_or_fail {
        ($phase:expr, $tracker:expr) => {{
            world.step();
            observer.on_step(&world, $phase);
            if let Some(f) = physics_error(&world, t.max_speed_m_s) {
                return conclude(measured, &world, Some($tracker.figures()), f);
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
            return conclude(measured, &world, Some(tracker.figures()), f);
        }
    }

    // Disturbance protocol.
    let palm = world.palm_pose();
    let ramp = (t.disturbance_ramp_s / dt).ceil().max(1.0) as u64;
    let hold = (t.disturbance_hold_s / dt).ceil() as u64;
    let relax = (t.disturbance_relax_s / dt).ceil() as u64;
    for entry in protocol_wrenches(model, &palm) {
        let (dist, target) = (entry.disturbance, entry.target);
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
            let (force_n, torque_nm) = entry.wrench(mag);
            world.set_disturbance(force_n, torque_nm);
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
            measured.disturbances.push(result);
            let f = classify_failure(&mut world, observer, model, &mut tracker, &what);
            return conclude(measured, &world, Some(tracker.figures()), f);
        }
        result.held = true;
        measured.disturbances.push(result);
    }
    world.set_disturbance(Vector2::zeros(), 0.0);
    let f = Verdict {
        cause: Cause::Held,
        detail: format!(
            "held every disturbance (force {:.2} N in {} directions, torque ±{:.4} N·m)",
            t.disturbance_force_n, t.disturbance_directions, t.disturbance_torque_nm
        ),
    };
    conclude(measured, &world, Some(tracker.figures()), f)
}

/// After the drift tolerance is exceeded, keeps the current load for a short window and
/// decides between slipped (still between the fingers) and dropped.
fn classify_failure(
    world: &mut World,
    observer: &mut dyn TrialObserver,
    model: &Model,
    tracker: &mut DriftTracker,
    what: &str,
) -> Verdict {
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
        Verdict {
            cause: Cause::Dropped,
            detail: format!(
                "dropped {what}: {:.1} mm / {:.1}° from the lift pose, {touching} fingertip(s) touching",
                d * 1e3,
                a.to_degrees()
            ),
        }
    } else {
        Verdict {
            cause: Cause::Slipped,
            detail: format!(
                "slipped {what}: drift {:.2} mm / {:.2}° beyond tolerance",
                d * 1e3,
                a.to_degrees()
            ),
        }
    }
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

    fn figures(&self) -> DriftFigures {
        DriftFigures {
            max: (self.max_m, self.max_rad),
            current: self.current,
        }
    }

    fn reset_peak(&mut self) {
        self.peak_m = 0.0;
        self.peak_rad = 0.0;
    }
}
