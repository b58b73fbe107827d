//! The tactile–visual measurement of the closed loop on crafted cases: a fingertip with a
//! known calibration offset touches near a vertex (both components determined) and along
//! a straight edge (the tangential one undetermined); the errors drawn per trial are
//! reproducible; a moved object and a shifted camera change what the trial sees.

mod common;

use grasplab::model::{FINGER_COUNT, Model};
use grasplab::tactile::TactileSensor;
use grasplab::trial::{
    Execution, NoObserver, RunConfig, TouchMatcher, TouchSite, TrialErrors, VisualReference,
    measure_touch, planned_contacts, render_scene, run_trial,
};
use nalgebra::Vector2;

/// The box with f1 on the top edge `from_vertex_mm` from its left end, f2 and f3 below.
fn box_scene(from_vertex_mm: f64) -> Model {
    let at = from_vertex_mm / 50.0;
    // Edge 2 runs from (25, 20) to (-25, 20): `at` measured from its start (the right end).
    common::scene_with(
        "box",
        0.1,
        &format!("{{ edge = 2, at = {at} }}, {{ edge = 0, at = 0.25 }}, {{ edge = 0, at = 0.75 }}"),
        "",
    )
}

/// Touches with f1 offset by `offset_m` and returns what the closed loop's own measurement
/// (`measure_touch`, the step `correct` takes at every touch) makes of f1's first touch:
/// its tangential offset estimate, when the match determines it.
fn measure_f1(model: &Model, offset_m: Vector2<f64>) -> Option<f64> {
    let grasp = model.grasp.as_ref().unwrap();
    let planned = planned_contacts(model, grasp);
    let mut offsets = [Vector2::zeros(); FINGER_COUNT];
    offsets[0] = offset_m;
    let mut ex = Execution::start(model, &model.object.pose, planned, offsets)
        .unwrap_or_else(|r| panic!("{}", r.detail));
    let r_tip = model.hand.model.fingertip_radius_m;
    ex.attach_sensor(
        TactileSensor::new(
            &model.hand.model.tactile,
            model.object.asset.polygon.clone(),
        )
        .unwrap(),
    );
    ex.approach(&mut NoObserver)
        .unwrap_or_else(|r| panic!("{}", r.detail));
    let mut frame = image::GrayImage::new(1, 1);
    grasplab::camera::render(&model.camera, &render_scene(model), 1, &mut frame).unwrap();
    let visual = VisualReference::new(model, &frame);
    let mut matcher = TouchMatcher::new(model).unwrap();
    let (step, found) = measure_touch(
        &ex,
        0,
        &planned[0],
        planned[0].tip_at_contact,
        TouchSite::Planned,
        &visual,
        &mut matcher,
        r_tip,
    )
    .unwrap();
    assert!(step.matched.is_some(), "a loaded frame");
    found.tangential
}

#[test]
fn near_a_vertex_the_match_recovers_the_fingertips_offset() {
    // f1 aims 2 mm from the top-right vertex and lands 1.2 mm to either side along the
    // edge (and 1 mm high, which the guarded approach absorbs): the vertex stays at least
    // 1.5 mm inside the 5 mm half-pad. (With it 0.5 mm inside, the frame barely shows it
    // and the tangent is rightly left undetermined; the closed loop then probes closer.)
    let model = box_scene(2.0);
    for dx in [-1.2e-3, 1.2e-3] {
        // The top edge's inward normal is −y, so its tangent (−n.y, n.x) is +x.
        let tangential = measure_f1(&model, Vector2::new(dx, 1e-3))
            .unwrap_or_else(|| panic!("offset {dx}: the vertex fixes the tangent"));
        // Measured when written: 0.026 and 0.016 mm off; the bound is half a tactel.
        assert!(
            (tangential - dx).abs() < 0.3e-3,
            "offset {dx}: estimate {tangential}"
        );
    }
}

#[test]
fn along_a_straight_edge_the_tangent_is_left_undetermined() {
    let model = box_scene(25.0);
    let tangential = measure_f1(&model, Vector2::new(2e-3, 0.0));
    assert!(
        tangential.is_none(),
        "a straight edge cannot tell where along it the finger is: {tangential:?}"
    );
}

#[test]
fn each_scene_draws_its_own_errors_and_both_loops_share_them() {
    use grasplab::trial::{LoopMode, RunConfig, TrialSetup};
    let a = common::scene_with(
        "box",
        0.1,
        "{ edge = 2, at = 0.5 }, { edge = 0, at = 0.25 }, { edge = 0, at = 0.75 }",
        "[errors]\nfinger_sigma_mm = 3.0\n",
    );
    let mut b = a.clone();
    b.name = format!("{}_copy", a.name);
    let run = RunConfig::of(&a).with_seed(7);
    let errors = |m: &Model, run: &RunConfig| TrialSetup::new(m, run).errors;
    assert_eq!(errors(&a, &run), errors(&a, &run));
    assert_eq!(
        errors(&a, &run.with_loop(LoopMode::Open)),
        errors(&a, &run.with_loop(LoopMode::Closed))
    );
    // Another scene at the same seed: an independent draw, not the same one.
    assert_ne!(
        errors(&a, &run).finger_offsets_m,
        errors(&b, &run).finger_offsets_m
    );
}

#[test]
fn the_errors_of_a_trial_are_drawn_from_its_seed() {
    let e = grasplab::model::ErrorModel {
        finger_sigma_m: 3e-3,
        object_sigma_m: 1e-3,
        camera_sigma_rad: 0.5f64.to_radians(),
        ..Default::default()
    };
    let (a, b, c) = (
        TrialErrors::draw(&e, 4),
        TrialErrors::draw(&e, 4),
        TrialErrors::draw(&e, 5),
    );
    assert_eq!(a, b);
    assert_ne!(a, c);
    // σ = 0 leaves the other draws alone (fixed order, every draw taken).
    let mut no_object = e;
    no_object.object_sigma_m = 0.0;
    let d = TrialErrors::draw(&no_object, 4);
    assert_eq!(d.finger_offsets_m, a.finger_offsets_m);
    assert_eq!(d.camera_rotation_rad, a.camera_rotation_rad);
    assert_eq!(d.object_offset_m, Vector2::zeros());
    // Over many seeds the finger offsets have the configured spread.
    let xs: Vec<f64> = (0..4000)
        .map(|s| TrialErrors::draw(&e, s).finger_offsets_m[1].x * 1e3)
        .collect();
    let sd = (xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64).sqrt();
    assert!((sd - 3.0).abs() < 0.15, "σ {sd} mm");
}

#[test]
fn a_moved_object_and_a_shifted_camera_change_what_the_trial_sees() {
    let path = common::root().join("scenes/box.toml");
    let model = Model::load(&path).unwrap();
    let ideal = RunConfig::of(&model).with_seed(2).ideal();
    let still = run_trial(&model, &ideal, &mut NoObserver).unwrap();
    let mut moved = ideal;
    moved.errors.object_sigma_m = 3e-3;
    let r = run_trial(&model, &moved, &mut NoObserver).unwrap();
    assert!(r.errors.moves_object());
    // The plan is the same (the camera saw the object before it moved); the contacts land
    // elsewhere on the object, which the positioning error at touch shows.
    let planned = |r: &grasplab::trial::TrialResult| match &r.grasp {
        grasplab::trial::GraspOrigin::Planner { contacts_mm, .. } => *contacts_mm,
        _ => panic!("planned"),
    };
    assert_eq!(planned(&still), planned(&r));
    let before = |r: &grasplab::trial::TrialResult| -> f64 {
        r.positioning
            .iter()
            .map(|p| p.error_before_mm[0].abs() + p.error_before_mm[1].abs())
            .sum()
    };
    assert!(
        before(&r) > before(&still) + 0.5,
        "{} vs {}",
        before(&r),
        before(&still)
    );
    // A camera calibration error moves the plan itself.
    let mut shifted = ideal;
    shifted.errors.camera_sigma_m = 3e-3;
    let s = run_trial(&model, &shifted, &mut NoObserver).unwrap();
    assert_ne!(planned(&still), planned(&s));
}
