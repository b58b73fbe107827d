//! Stability of the finger chains (impulse joints, the default joint model) and of the
//! grasped state, plus the outcome causes that need a crafted input.

mod common;

use grasplab::model::{ContactSpec, FINGER_COUNT, GraspSpec, JointModel};
use grasplab::trial::{Cause, NoObserver, execute_grasp, run_hold_test};
use grasplab::world::World;
use nalgebra::{Point2, Vector2};

const BOX_FC: &str = "{ edge = 2, at = 0.5 }, { edge = 0, at = 0.25 }, { edge = 0, at = 0.75 }";

#[test]
fn impulse_joint_fingers_hold_their_posture_without_drift() {
    let mut model = common::scene_with("box", 0.1, BOX_FC, "");
    // Move the object out of reach: this checks the chains alone.
    model.object.pose.translation = Vector2::new(1.0, 1.0);
    let q = common::preshape(&model);
    let mut world = World::build(&model, &model.object.pose, &q).unwrap();
    let start: Vec<Point2<f64>> = (0..FINGER_COUNT).map(|i| world.tip_in_world(i)).collect();
    for _ in 0..2000 {
        world.step();
    }
    let (speed, finite) = world.health();
    assert!(finite && speed < 1e-3, "speed {speed}");
    for (i, s) in start.iter().enumerate() {
        let moved = (world.tip_in_world(i) - s).norm();
        assert!(
            moved < 5e-5,
            "finger {i} drifted {:.4} mm in 4 s",
            moved * 1e3
        );
        let fk = world.chains()[i].tip(&q[i]);
        assert!((world.tip_in_world(i) - fk).norm() < 1e-4);
    }
}

#[test]
fn grasped_box_stays_put_and_forces_stay_bounded_for_five_seconds() {
    let model = common::scene_with("box", 0.1, BOX_FC, "");
    let grasp = model.grasp.clone().unwrap();
    let Ok(mut g) = execute_grasp(&model, &grasp, &mut NoObserver) else {
        panic!("grasp execution failed")
    };
    g.world.set_support(0.0, 0.0);
    let com0 = g.world.object_com_in_world();
    let f0: Vec<f64> = (0..3)
        .map(|i| g.world.tip_contact(i).normal_force_n)
        .collect();
    for _ in 0..2500 {
        g.world.step();
    }
    // rapier reports small steady solver velocities (~2 cm/s on the links) in a static
    // squeezed state; positions do not move. A blow-up is orders of magnitude faster.
    let (speed, finite) = g.world.health();
    assert!(finite && speed < 0.1, "speed {speed}");
    let drift = (g.world.object_com_in_world() - com0).norm();
    assert!(drift < 5e-4, "object drifted {:.3} mm", drift * 1e3);
    // With contact recycling off (see world::World::build) the contacts creep slowly:
    // measured 0.07 mm in 4 s, then steady; in this ~5000 N/m grasp that raised one
    // finger's force by 20 %. A bound of 30 % keeps that visible and catches a squeeze
    // that leaks away or winds up.
    for (i, &f) in f0.iter().enumerate() {
        let now = g.world.tip_contact(i).normal_force_n;
        assert!(
            (now - f).abs() < 0.3 * f,
            "finger {i}: {f:.3} N then {now:.3} N"
        );
    }
}

#[test]
fn multibody_joint_model_builds_and_steps_without_blow_up() {
    // Measured alternative (see the physics bench): slower and less accurate, but it
    // must at least simulate.
    let mut model = common::scene_with("box", 0.1, BOX_FC, "");
    model.hand.model.joint_model = JointModel::Multibody;
    model.object.pose.translation = Vector2::new(1.0, 1.0);
    let q = common::preshape(&model);
    let mut world = World::build(&model, &model.object.pose, &q).unwrap();
    for _ in 0..500 {
        world.step();
    }
    let (speed, finite) = world.health();
    assert!(finite && speed < 1.0, "speed {speed}");
}

#[test]
fn a_contact_off_the_surface_makes_the_approach_fail() {
    let model = common::scene_with("box", 0.1, BOX_FC, "");
    let mut grasp: GraspSpec = model.grasp.clone().unwrap();
    // Move f1's contact 8 mm beyond the overtravel above the top edge: it meets nothing.
    let c = grasp.contacts[0];
    let off = model.trial.approach_overtravel_m + 0.008;
    grasp.contacts[0] = ContactSpec {
        point: c.point - c.normal * off,
        normal: c.normal,
    };
    let r = run_hold_test(&model, &grasp, &mut NoObserver);
    assert_eq!(r.cause, Cause::ApproachFailed, "{}", r.detail);
    assert!(r.detail.contains("f1"), "{}", r.detail);
    assert!(!r.approach[0].touched && r.approach[1].touched && r.approach[2].touched);
}

#[test]
fn a_blow_up_is_reported_as_a_physics_error() {
    // A speed limit below the approach speed (40 mm/s) flags the first step as a blow-up:
    // this checks the detection path end to end.
    let model = common::scene_with(
        "box",
        0.1,
        BOX_FC,
        "[trial.tolerance]\nmax_speed_m_s = 0.001\n",
    );
    let grasp = model.grasp.clone().unwrap();
    let r = run_hold_test(&model, &grasp, &mut NoObserver);
    assert_eq!(r.cause, Cause::PhysicsError, "{}", r.detail);
    assert!(r.detail.contains("blow-up"), "{}", r.detail);
}

#[test]
fn every_shipped_object_builds_a_world_with_its_mass() {
    for entry in std::fs::read_dir(common::root().join("assets/objects")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mut model = common::scene_with("box", 0.1, BOX_FC, "");
        model.object.asset = grasplab::model::ObjectAsset::load(&path).unwrap();
        model.object.pose.translation = Vector2::new(1.0, 1.0);
        let q = common::preshape(&common::scene_with("box", 0.1, BOX_FC, ""));
        let world =
            World::build(&model, &model.object.pose, &q).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mass_kg = world.object_mass_kg();
        assert!(
            (mass_kg - 0.1).abs() < 1e-4,
            "{name}: mass {mass_kg} (convex pieces must cover the polygon exactly once)"
        );
        let com = world.object_com_in_world();
        let want = model.object.polygon_in_world().centroid();
        assert!((com - want).norm() < 1e-5, "{name}: com {com} vs {want}");
    }
}

/// The object's displacement after `seconds` of a constant push `force_n` (along +x) on the
/// table support.
fn pushed_on_table(force_n: f64, seconds: f64) -> f64 {
    let mut model = common::scene_with("box", 0.1, BOX_FC, "");
    // Fingers far away: only the table acts.
    model.object.pose.translation = Vector2::new(1.0, 1.0);
    let q = common::preshape(&model);
    let mut world = World::build(&model, &model.object.pose, &q).unwrap();
    let start = world.object_com_in_world();
    world.set_disturbance(Vector2::new(force_n, 0.0), 0.0);
    let steps = (seconds / world.dt_s()).round() as usize;
    for _ in 0..steps {
        world.step();
    }
    (world.object_com_in_world() - start).norm()
}

#[test]
fn the_table_holds_pushes_below_its_friction_and_yields_above() {
    // μ m g = 0.3 · 0.1 kg · 9.81 m/s² = 0.294 N (the scene default friction 0.3).
    let below = pushed_on_table(0.2, 1.0);
    let above = pushed_on_table(0.6, 1.0);
    assert!(
        below < 1e-5,
        "a 0.2 N push moved the object {:.4} mm",
        below * 1e3
    );
    // Above the limit the object slides against the remaining viscous support.
    assert!(
        above > 1e-3,
        "a 0.6 N push moved the object only {:.4} mm",
        above * 1e3
    );
}

/// The joint limits hold although rapier gets their rows only near a limit
/// (`World::guard_limits`): a servo commanded 1 rad past the proximal joint's limit ends
/// at a limit instead of at its target (rapier's servo takes the wrapped, shorter way
/// round, so it may meet the other limit; its limits are soft by a few degrees, the same
/// with the rows always in place), and the joint comes back when commanded.
#[test]
fn a_joint_driven_past_its_limit_stops_at_it_and_comes_back() {
    let mut model = common::scene_with("box", 0.1, BOX_FC, "");
    model.object.pose.translation = Vector2::new(1.0, 1.0);
    let q = common::preshape(&model);
    let mut world = World::build(&model, &model.object.pose, &q).unwrap();
    let [lo, hi] = model.hand.model.fingers[0].links[0].limits_rad;
    let mut target = q[0];
    target[0] = hi + 1.0;
    world.set_joint_targets(0, &target);
    let (mut low, mut high) = (f64::MAX, f64::MIN);
    for _ in 0..1500 {
        world.step();
        let a = world.joint_angles(0)[0];
        low = low.min(a);
        high = high.max(a);
    }
    let at = world.joint_angles(0)[0];
    let slack = 0.15; // rad: the soft limit's give under the servo's full torque
    assert!(
        (at - lo).abs() < slack || (at - hi).abs() < slack,
        "the joint ended at {:.1}°, at neither limit ({:.0}°, {:.0}°)",
        at.to_degrees(),
        lo.to_degrees(),
        hi.to_degrees()
    );
    assert!(
        low > lo - slack && high < hi + slack,
        "the joint left its range: {:.1}°..{:.1}°",
        low.to_degrees(),
        high.to_degrees()
    );
    world.set_joint_targets(0, &q[0]);
    for _ in 0..1500 {
        world.step();
    }
    let back = world.joint_angles(0)[0];
    assert!(
        (back - q[0][0]).abs() < 0.01,
        "the joint did not come back: {:.2}° for {:.2}°",
        back.to_degrees(),
        q[0][0].to_degrees()
    );
}
