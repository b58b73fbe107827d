//! The tactile–visual measurement of the closed loop on crafted cases: a fingertip with a
//! known calibration offset touches near a vertex (both components determined) and along
//! a straight edge (the tangential one undetermined); the errors drawn per trial are
//! reproducible; a moved object and a shifted camera change what the trial sees.

mod common;

use grasplab::model::{FINGER_COUNT, Model};
use grasplab::tactile::TactileSensor;
use grasplab::trial::{
    Execution, NoObserver, TouchMatcher, TrialErrors, VisualReference, planned_contacts,
    render_scene, run_trial,
};
use nalgebra::{Point2, Vector2};

/// The box with f1 on the top edge `from_vertex_mm` from its left end, f2 and f3 below.
fn box_scene(from_vertex_mm: f64) -> Model {
    let at = from_vertex_mm / 50.0;
    // Edge 2 runs from (25, 20) to (-25, 20): `at` measured from its start (the right end).
    common::scene_with(
        "box",
        0.1,
        &format!(
            "{{ edge = 2, at = {} }}, {{ edge = 0, at = 0.25 }}, {{ edge = 0, at = 0.75 }}",
            at
        ),
        "",
    )
}

/// Touches with `offsets_m` (f1 only) and returns f1's measured offset estimate (motion
/// vector in metres, world frame) and whether the tangential part was determined.
fn measure_f1(model: &Model, offset_m: Vector2<f64>) -> (Vector2<f64>, bool) {
    let grasp = model.grasp.as_ref().unwrap();
    let planned = planned_contacts(model, grasp);
    let mut offsets = [Vector2::zeros(); FINGER_COUNT];
    offsets[0] = offset_m;
    let mut ex =
        Execution::start(model, planned, offsets).unwrap_or_else(|r| panic!("{}", r.detail));
    let r_tip = model.hand.model.fingertip_radius_m;
    ex.attach_sensor(
        TactileSensor::new(
            &model.hand.model.tactile,
            r_tip,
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
    let touch = ex.touch_frame(0).unwrap();
    let pad = touch.world_from_pad;
    let believed = grasplab::model::Pose2::new(pad.translation - offset_m, pad.angle_rad);
    let expected: Point2<f64> = planned[0].contact_point(r_tip);
    let m = matcher
        .measure(touch, &believed, expected, &visual)
        .unwrap()
        .expect("a loaded frame");
    let motion =
        believed.transform_vector(Vector2::new(m.motion_px[0], m.motion_px[1]) * matcher.pitch_m());
    (motion, m.tangent_observable && !m.weak && !m.out_of_range)
}

#[test]
fn near_a_vertex_the_match_recovers_the_fingertips_offset() {
    // f1 aims 2 mm from the top-right vertex and lands 1.2 mm to either side along the
    // edge (and 1 mm high, which the guarded approach absorbs): the vertex stays at least
    // 1.5 mm inside the 5 mm half-pad. (With it 0.5 mm inside, the frame barely shows it
    // and the tangent is rightly left undetermined; the closed loop then probes closer.)
    let model = box_scene(2.0);
    for dx in [-1.2e-3, 1.2e-3] {
        let (motion, determined) = measure_f1(&model, Vector2::new(dx, 1e-3));
        assert!(determined, "the vertex fixes the tangent");
        // Measured when written: 0.026 and 0.016 mm off; the bound is half a tactel.
        assert!(
            (motion.x - dx).abs() < 0.3e-3,
            "offset {dx}: motion {motion:?}"
        );
    }
}

#[test]
fn along_a_straight_edge_the_tangent_is_left_undetermined() {
    let model = box_scene(25.0);
    let (motion, determined) = measure_f1(&model, Vector2::new(2e-3, 0.0));
    assert!(
        !determined,
        "a straight edge cannot tell where along it the finger is: {motion:?}"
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
    assert_eq!(d.finger_offsets_mm, a.finger_offsets_mm);
    assert_eq!(d.camera_rotation_deg, a.camera_rotation_deg);
    assert_eq!(d.object_offset_mm, [0.0, 0.0]);
    // Over many seeds the finger offsets have the configured spread.
    let xs: Vec<f64> = (0..4000)
        .map(|s| TrialErrors::draw(&e, s).finger_offsets_mm[1][0])
        .collect();
    let sd = (xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64).sqrt();
    assert!((sd - 3.0).abs() < 0.15, "σ {sd} mm");
}

#[test]
fn a_moved_object_and_a_shifted_camera_change_what_the_trial_sees() {
    let path = common::root().join("scenes/box.toml");
    let mut model = Model::load(&path).unwrap();
    model.errors = Default::default();
    let still = run_trial(&model, 2, &mut NoObserver).unwrap();
    let mut moved = model.clone();
    moved.errors.object_sigma_m = 3e-3;
    let r = run_trial(&moved, 2, &mut NoObserver).unwrap();
    let d = r.errors.object_offset_mm;
    assert!(d[0].abs() + d[1].abs() > 0.0);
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
    let mut shifted = model.clone();
    shifted.errors.camera_sigma_m = 3e-3;
    let s = run_trial(&shifted, 2, &mut NoObserver).unwrap();
    assert_ne!(planned(&still), planned(&s));
}
