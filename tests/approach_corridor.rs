//! The fingertip's way in (`HandFeasibility::with_object`): a contact whose fingertip
//! cannot travel from its start to the contact without cutting the object's outline is a
//! collision, and a displaced start on the object cannot be approached from.

mod common;

use grasplab::geometry::Pose2;
use grasplab::hand::HandFeasibility;
use grasplab::planner::{Contact, GraspFeasibility, RejectReason};
use nalgebra::{Point2, Vector2};

fn pt(x_mm: f64, y_mm: f64) -> Point2<f64> {
    Point2::new(x_mm * 1e-3, y_mm * 1e-3)
}

/// An L: a 40 × 40 mm square less its 30 × 30 mm upper right part (CCW).
fn l_shape() -> Vec<Point2<f64>> {
    [
        (0., 0.),
        (40., 0.),
        (40., 10.),
        (10., 10.),
        (10., 40.),
        (0., 40.),
    ]
    .map(|(x, y)| pt(x, y))
    .to_vec()
}

fn hand() -> HandFeasibility {
    let model = common::scene(
        r#"
[object]
asset = "../assets/objects/box.toml"
mass_kg = 0.1
[hand]
asset = "../assets/hands/three_finger.toml"
"#,
    );
    HandFeasibility::new(
        &model.hand,
        Pose2::identity(),
        model.trial.approach_clearance_m,
        model.trial.approach_overtravel_m,
    )
}

/// A grasp whose first contact is `first` and whose other two sit far apart on the L's
/// outer edges, so only `first` can be in the way.
fn grasp(first: Contact) -> [Contact; 3] {
    [
        first,
        Contact::new(pt(20.0, 0.0), Vector2::new(0.0, 1.0)),
        Contact::new(pt(0.0, 25.0), Vector2::new(1.0, 0.0)),
    ]
}

fn blocked(h: &HandFeasibility, c: Contact) -> bool {
    h.check(&grasp(c)) == Err(RejectReason::Collision)
}

#[test]
fn a_fingertip_that_does_not_fit_next_to_an_inner_wall_is_a_collision() {
    let h = hand().with_object(&l_shape());
    // On the inner edge y = 10, 3 mm from the inner wall x = 10: the 5 mm fingertip's
    // centre would sit 3 mm from the wall.
    let near_wall = Contact::new(pt(13.0, 10.0), Vector2::new(0.0, -1.0));
    assert!(blocked(&h, near_wall));
    // 6 mm from the wall it fits and its way in is clear.
    let clear = Contact::new(pt(16.0, 10.0), Vector2::new(0.0, -1.0));
    assert!(!blocked(&h, clear));
    // Without the object the same contacts are judged by the hand alone.
    assert!(!blocked(&hand(), near_wall));
}

#[test]
fn an_approach_through_the_object_is_a_collision() {
    let h = hand().with_object(&l_shape());
    // The inner wall x = 10 approached from its open side (moving along −x): clear.
    let open_side = Contact::new(pt(10.0, 25.0), Vector2::new(-1.0, 0.0));
    assert!(!blocked(&h, open_side));
    // The outer edge x = 0 with its normal reversed: the fingertip would come from inside,
    // its path crossing the inner wall.
    let from_inside = Contact::new(pt(0.0, 25.0), Vector2::new(-1.0, 0.0));
    assert!(blocked(&h, from_inside));
}

#[test]
fn a_displaced_start_on_the_object_cannot_be_approached_from() {
    let h = hand().with_object(&l_shape());
    let c = Contact::new(pt(40.0, 5.0), Vector2::new(-1.0, 0.0));
    // The start is 12 mm + f_r off the edge x = 40; 15 mm towards the object puts the
    // fingertip's centre 2 mm off the edge, overlapping it.
    let onto_object = Vector2::new(-15e-3, 0.0);
    for finger in 0..3 {
        assert!(!h.approach_feasible(finger, &c, onto_object));
    }
}
