//! The palm placed over a planned grasp (`[hand] palm_placement = "grasp"`): moving never
//! gives a plan the planner ranks lower, an object off the palm's centre gets a palm moved
//! towards it and a better chance to hold, a palm turned for a grasp puts each finger's
//! base behind its contact, and the trial executes where the plan put the palm.

mod common;

use grasplab::model::{Model, PalmPlacement};
use grasplab::planner::Contact;
use grasplab::trial::{
    LoopMode, NoObserver, RunConfig, palm_facing, plan_from_camera, ranks_above, run_trial,
};
use nalgebra::{Point2, Vector2};

/// The box at `object_mm` with the palm at the origin, planned under σ = `sigma_mm`.
fn scene(object_mm: [f64; 2], sigma_mm: f64, placement: &str) -> Model {
    common::scene(&format!(
        r#"
seed = 3
[object]
asset = "../assets/objects/box.toml"
position_mm = [{}, {}]
angle_deg = 20.0
mass_kg = 0.1
[hand]
asset = "../assets/hands/three_finger.toml"
palm_placement = "{placement}"
[errors]
finger_sigma_mm = {sigma_mm}
"#,
        object_mm[0], object_mm[1]
    ))
}

fn best_p_success(map: &grasplab::planner::GraspMap) -> f64 {
    map.best_grasps()
        .next()
        .and_then(|g| g.robust)
        .map_or(0.0, |r| r.p_success)
}

#[test]
fn the_placed_palm_never_ranks_below_the_fixed_one() {
    for object_mm in [[0.0, 0.0], [12.0, -6.0], [-18.0, 8.0], [22.0, 14.0]] {
        let fixed = scene(object_mm, 3.0, "fixed");
        let placed = scene(object_mm, 3.0, "grasp");
        assert_eq!(placed.hand.palm_placement, PalmPlacement::Grasp);
        let f = plan_from_camera(&fixed, fixed.seed).unwrap();
        let p = plan_from_camera(&placed, placed.seed).unwrap();
        assert_eq!(f.palm_pose, fixed.hand.palm_pose, "fixed palm moved");
        assert!(
            !ranks_above(&f.map, &p.map),
            "object at {object_mm:?}: the fixed palm's plan ranks above the placed one's"
        );
        if p.palm_pose == placed.hand.palm_pose {
            // Not moved: the plan is the fixed palm's.
            assert_eq!(best_p_success(&p.map), best_p_success(&f.map));
        } else {
            assert!(ranks_above(&p.map, &f.map), "moved for nothing");
        }
    }
}

#[test]
fn an_object_off_the_palm_gets_the_palm_moved_towards_it() {
    let object_mm = [22.0, 14.0];
    let fixed = scene(object_mm, 3.0, "fixed");
    let placed = scene(object_mm, 3.0, "grasp");
    let f = plan_from_camera(&fixed, fixed.seed).unwrap();
    let p = plan_from_camera(&placed, placed.seed).unwrap();
    let moved = p.palm_pose.translation;
    assert!(
        moved.norm() > 5e-3,
        "palm moved only {:.2} mm",
        moved.norm() * 1e3
    );
    // Towards the object: the move points at it within 45°.
    let to_object = Vector2::new(object_mm[0], object_mm[1]).normalize();
    assert!(
        moved.normalize().dot(&to_object) > 45f64.to_radians().cos(),
        "palm moved to {moved:?}, away from the object at {object_mm:?} mm"
    );
    assert!(
        best_p_success(&p.map) > best_p_success(&f.map),
        "chance to hold {} placed vs {} fixed",
        best_p_success(&p.map),
        best_p_success(&f.map)
    );
}

#[test]
fn without_a_positioning_error_the_plan_ranks_under_one_camera_pixel() {
    // Perfect fingers still grasp the outline the camera traced, located to about a pixel:
    // the plan is ranked under that, so the palm still goes over an object it cannot
    // grasp from where it is (here the fixed palm reaches no force-closure grasp at all).
    let placed = scene([22.0, 14.0], 0.0, "grasp");
    let fixed = scene([22.0, 14.0], 0.0, "fixed");
    let p = plan_from_camera(&placed, placed.seed).unwrap();
    let f = plan_from_camera(&fixed, fixed.seed).unwrap();
    let sigma_of = |map: &grasplab::planner::GraspMap| {
        map.best_grasps()
            .next()
            .map(|g| g.robust.map(|r| r.sigma_m))
    };
    assert_eq!(sigma_of(&p.map), Some(Some(placed.camera.pixel_pitch_m())));
    assert_ne!(p.palm_pose, placed.hand.palm_pose, "the palm stayed");
    assert!(
        !ranks_above(&f.map, &p.map),
        "the fixed palm ranks above the placed one"
    );
    if let Some(s) = sigma_of(&f.map) {
        assert_eq!(s, Some(fixed.camera.pixel_pitch_m()));
    }
    // Above a pixel the fingers' own σ is the one ranked under.
    let three = scene([22.0, 14.0], 3.0, "grasp");
    let t = plan_from_camera(&three, three.seed).unwrap();
    assert_eq!(sigma_of(&t.map), Some(Some(3e-3)));
}

#[test]
fn the_trial_executes_where_the_plan_put_the_palm() {
    let placed = scene([22.0, 14.0], 3.0, "grasp");
    let cam = plan_from_camera(&placed, placed.seed).unwrap();
    let run = RunConfig {
        loop_mode: LoopMode::Open,
        ..RunConfig::of(&placed)
    };
    let r = run_trial(&placed, &run, &mut NoObserver).unwrap();
    let json = serde_json::to_value(&r).unwrap();
    let palm_mm: Vec<f64> = serde_json::from_value(json["grasp"]["palm_mm"].clone()).unwrap();
    let want = cam.palm_pose.translation * 1e3;
    assert!(
        (palm_mm[0] - want.x).abs() < 1e-9 && (palm_mm[1] - want.y).abs() < 1e-9,
        "trial palm {palm_mm:?} mm, plan {want:?} mm"
    );
    let palm_deg = json["grasp"]["palm_deg"].as_f64().unwrap();
    assert!(
        (palm_deg - cam.palm_pose.angle_rad.to_degrees()).abs() < 1e-9,
        "trial palm {palm_deg}°, plan {}°",
        cam.palm_pose.angle_rad.to_degrees()
    );
    // The fingers reached the grasp from there: the trial got past the approach.
    assert!(
        !matches!(
            r.hold.cause,
            grasplab::trial::Cause::Unreachable | grasplab::trial::Cause::ApproachFailed
        ),
        "{:?}: {}",
        r.hold.cause,
        r.hold.detail
    );
}

#[test]
fn a_palm_turned_for_a_grasp_puts_each_finger_base_behind_its_contact() {
    let model = scene([0.0, 0.0], 3.0, "grasp");
    let hand = &model.hand.model;
    let base_rad: Vec<f64> = hand
        .fingers
        .iter()
        .map(|f| f.base_in_palm.y.atan2(f.base_in_palm.x))
        .collect();
    let centre = Point2::new(0.004, -0.002);
    for turn_deg in [0.0f64, 25.0, -70.0, 100.0] {
        // Contacts on a circle about `centre`, listed out of the fingers' order, each with
        // its outward normal where a base turned by `turn_deg` points.
        let contacts: [Contact; 3] = [2usize, 0, 1].map(|k| {
            let a = base_rad[k] + turn_deg.to_radians();
            let out = Vector2::new(a.cos(), a.sin());
            Contact::new(centre + out * 0.02, -out)
        });
        let pose = palm_facing(hand, &contacts, 0.3);
        let tips = contacts.map(|c| c.fingertip_centre(hand.fingertip_radius_m).coords);
        let want = (tips[0] + tips[1] + tips[2]) / 3.0;
        assert!((pose.translation - want).norm() < 1e-12, "centre {pose:?}");
        // Every contact's outward normal has a finger base in its direction.
        for c in &contacts {
            let out = -c.inward_normal;
            let best = base_rad
                .iter()
                .map(|b| {
                    let d = Vector2::new((b + pose.angle_rad).cos(), (b + pose.angle_rad).sin());
                    d.dot(&out)
                })
                .fold(f64::MIN, f64::max);
            assert!(best > 1.0 - 1e-9, "turn {turn_deg}°: palm at {pose:?}");
        }
    }
}
