//! The physical hold test follows physics: force-closure grasps hold, grasps that are not
//! force closure fail, and any grasp fails when the disturbance exceeds what friction carries.

mod common;

use grasplab::trial::{Cause, NoObserver, RunConfig, run_trial};

fn run(model: &grasplab::model::Model) -> grasplab::trial::HoldReport {
    run_trial(
        model,
        &RunConfig::of(model).with_seed(model.seed),
        &mut NoObserver,
    )
    .unwrap()
    .hold
}

const BOX_FC: &str = "{ edge = 2, at = 0.5 }, { edge = 0, at = 0.25 }, { edge = 0, at = 0.75 }";
const HEX_MID: &str = "{ edge = 1, at = 0.5 }, { edge = 3, at = 0.5 }, { edge = 5, at = 0.5 }";
const TRI_MID: &str = "{ edge = 1, at = 0.5 }, { edge = 2, at = 0.5 }, { edge = 0, at = 0.5 }";

#[test]
fn box_force_closure_grasp_holds_the_protocol() {
    let model = common::scene_with("box", 0.1, BOX_FC, "");
    let r = run(&model);
    assert_eq!(r.cause, Cause::Held, "{}", r.detail);
    assert!(r.held);
    assert_eq!(r.disturbances.len(), 8 + 2);
    assert!(
        r.disturbances
            .iter()
            .all(|d| d.held && d.held_magnitude == d.target)
    );
    assert!(r.max_drift_mm < 2.0);
    // The stiffness model of the squeezed contacts foretells it.
    let p = r.squeeze_prediction.expect("the grasp was squeezed");
    assert!(p.held && p.touching == 3, "{p:?}");
    // The squeeze reaches the commanded force order of magnitude on every finger.
    for f in &r.contact_force_n {
        assert!(*f > 1.0 && *f < 12.0, "contact force {f} N");
    }
}

#[test]
fn triangle_force_closure_grasp_holds_the_protocol() {
    let model = common::scene_with("triangle", 0.08, TRI_MID, "");
    let r = run(&model);
    assert_eq!(r.cause, Cause::Held, "{}", r.detail);
}

#[test]
fn frictionless_box_grasp_with_parallel_normals_fails() {
    // Normals (0,-1), (0,1), (0,1) lie in a closed half-plane: without friction nothing
    // resists a sideways force, so this is not force closure.
    let model = common::scene(&format!(
        r#"
[object]
asset = "../assets/objects/box.toml"
mass_kg = 0.1
friction = 0.0
[hand]
asset = "../assets/hands/three_finger.toml"
[grasp]
contacts = [{BOX_FC}]
"#
    ));
    let r = run(&model);
    assert!(
        matches!(r.cause, Cause::Slipped | Cause::Dropped),
        "{:?}: {}",
        r.cause,
        r.detail
    );
    // It fails at the first sideways push (0°), not before the protocol starts.
    let first = &r.disturbances[0];
    assert!(!first.held, "{:?}", r.disturbances);
    let p = r.squeeze_prediction.expect("the grasp was squeezed");
    assert!(!p.held, "{p:?}");
}

#[test]
fn frictionless_hexagon_grasp_cannot_resist_rotation() {
    // Midpoint normals all pass through the centre: forces balance, torque does not.
    let model = common::scene(&format!(
        r#"
[object]
asset = "../assets/objects/hexagon.toml"
mass_kg = 0.1
friction = 0.0
[hand]
asset = "../assets/hands/three_finger.toml"
[grasp]
contacts = [{HEX_MID}]
"#
    ));
    let r = run(&model);
    assert!(!r.held, "{}", r.detail);
    // Concurrent frictionless normals leave rotation about the centre unresisted: the
    // grasp fails by turning (beyond the 3° tolerance) while the centre stays put
    // (well inside the 2 mm tolerance).
    let failed = r.disturbances.iter().find(|d| !d.held).unwrap();
    assert!(failed.peak_drift_deg > 3.0, "{:?}", r.disturbances);
    assert!(failed.peak_drift_mm < 2.0, "{:?}", r.disturbances);
    let p = r.squeeze_prediction.expect("the grasp was squeezed");
    assert!(!p.held, "{p:?}");
    // The same grasp with friction resists the torque.
    let with_friction = common::scene_with("hexagon", 0.1, HEX_MID, "");
    let r = run(&with_friction);
    assert_eq!(r.cause, Cause::Held, "{}", r.detail);
    let p = r.squeeze_prediction.expect("the grasp was squeezed");
    assert!(p.held, "{p:?}");
}

#[test]
fn force_closure_grasp_fails_far_beyond_friction() {
    // Three fingers at about 4 N with μ ≈ 0.31 carry a few newtons sideways; 40 N is far beyond.
    let model = common::scene_with(
        "box",
        0.1,
        BOX_FC,
        "[trial.disturbance]\nforce_n = 40.0\ntorque_nm = 0.01\n",
    );
    let r = run(&model);
    assert!(
        matches!(r.cause, Cause::Slipped | Cause::Dropped),
        "{:?}: {}",
        r.cause,
        r.detail
    );
    let failed = r.disturbances.iter().find(|d| !d.held).unwrap();
    assert!(failed.held_magnitude < 40.0);
    let p = r.squeeze_prediction.expect("the grasp was squeezed");
    assert!(!p.held, "{p:?}");
}

#[test]
fn unreachable_contact_is_reported() {
    // f1 sits above the object; the bottom edge faces away from it.
    let model = common::scene_with(
        "box",
        0.1,
        "{ edge = 0, at = 0.5 }, { edge = 0, at = 0.25 }, { edge = 0, at = 0.75 }",
        "",
    );
    let r = run(&model);
    assert_eq!(r.cause, Cause::Unreachable, "{}", r.detail);
    assert!(r.detail.contains("f1"), "{}", r.detail);
}

#[test]
fn same_scene_and_seed_give_identical_results() {
    let model = common::scene_with("box", 0.1, BOX_FC, "");
    let a = serde_json::to_string(
        &run_trial(&model, &RunConfig::of(&model).with_seed(3), &mut NoObserver).unwrap(),
    )
    .unwrap();
    let b = serde_json::to_string(
        &run_trial(&model, &RunConfig::of(&model).with_seed(3), &mut NoObserver).unwrap(),
    )
    .unwrap();
    assert_eq!(a, b);
}

#[test]
fn the_squeeze_totals_what_the_planner_counts_however_uneven_the_grasp() {
    use grasplab::trial::{PlannedContact, squeeze_forces_for};
    use nalgebra::{Point2, Vector2};
    let model = common::scene_with("box", 0.1, BOX_FC, "");
    let r_tip = model.hand.model.fingertip_radius_m;
    let f = model.trial.squeeze_force_n;
    let at = |x: f64, y: f64, nx: f64, ny: f64| {
        let n = Vector2::new(nx, ny);
        PlannedContact {
            tip_at_contact: Point2::new(x, y) - n * r_tip,
            normal: n,
        }
    };
    // Two fingers on one face against a third: the balance needs the single finger to
    // push as hard as the pair together, so the forces are uneven.
    let uneven = [
        at(-0.02, 0.0, 1.0, 0.0),
        at(0.02, 0.01, -1.0, 0.0),
        at(0.02, -0.01, -1.0, 0.0),
    ];
    let forces = squeeze_forces_for(&model, &uneven, Point2::origin());
    let total: f64 = forces.iter().sum();
    assert!((total - 3.0 * f).abs() < 1e-9, "{forces:?}");
    assert!(
        (forces[0] - (forces[1] + forces[2])).abs() < 1e-3 * f,
        "unbalanced: {forces:?}"
    );
    assert!(forces[0] > 1.2 * f, "the single finger at {forces:?}");
    // Three normals 120° apart: the even squeeze, every finger at the scene's force.
    let even: [PlannedContact; 3] = std::array::from_fn(|i| {
        let a = std::f64::consts::TAU * i as f64 / 3.0;
        let (s, c) = a.sin_cos();
        at(-0.02 * c, -0.02 * s, c, s)
    });
    for x in squeeze_forces_for(&model, &even, Point2::origin()) {
        assert!((x - f).abs() < 1e-3 * f, "even grasp: {x}");
    }
}
