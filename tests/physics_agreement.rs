//! The planner's analytic prediction against the physical hold test, on every shipped
//! object: its best grasps and sampled rejected grasps that are not force closure. The
//! prediction (`trial::predict_hold`) is force closure with ε·Σf covering the protocol's
//! largest wrench; a grasp that is not force closure is predicted to fail. Prints the
//! confusion matrix.

mod common;

use grasplab::model::Model;
use grasplab::planner::RejectReason;
use grasplab::trial::{
    Cause, NoObserver, assign_fingers, grasp_from_world_contacts, plan_from_camera, predict_hold,
    run_hold_test, world_feasibility,
};

/// Rejected grasps tried per object (deterministic: the planner's seeded sample, in order).
const REJECTED_PER_OBJECT: usize = 4;
/// Best grasps tried per object.
const BEST_PER_OBJECT: usize = 4;

#[derive(Default)]
struct Confusion {
    // [predicted][physical]: index 0 = holds, 1 = fails.
    m: [[usize; 2]; 2],
    not_executed: usize,
}

fn model_for(object: &str) -> Model {
    // A scene with no grasp: the planner supplies them.
    common::scene(&format!(
        r#"
seed = 11
[object]
asset = "../assets/objects/{object}.toml"
mass_kg = 0.1
[hand]
asset = "../assets/hands/three_finger.toml"
"#
    ))
}

#[test]
fn planner_predictions_match_physical_outcomes() {
    let mut total = Confusion::default();
    let mut lines = Vec::new();
    let mut objects: Vec<String> = std::fs::read_dir(common::root().join("assets/objects"))
        .unwrap()
        .map(|e| {
            e.unwrap()
                .path()
                .file_stem()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    objects.sort();
    for object in &objects {
        let model = model_for(object);
        // The whole perception path: render, vision, plan on V.
        let map = plan_from_camera(&model, model.seed).unwrap().map;
        let feas = world_feasibility(&model);
        let mut c = Confusion::default();
        // `epsilon` is None for grasps that are not force closure.
        let run =
            |contacts: [grasplab::planner::Contact; 3], epsilon: Option<f64>, c: &mut Confusion| {
                let grasp = grasp_from_world_contacts(&model, &contacts);
                let r = run_hold_test(&model, &grasp, &mut NoObserver);
                let total_n: f64 = r.squeeze_force_n.iter().sum();
                let predicted_hold = epsilon.is_some_and(|e| predict_hold(e, total_n, &model));
                if matches!(
                    r.cause,
                    Cause::Unreachable | Cause::ApproachFailed | Cause::PhysicsError
                ) {
                    c.not_executed += 1;
                    return;
                }
                c.m[usize::from(!predicted_hold)][usize::from(!r.held)] += 1;
            };
        for g in map.best_grasps().take(BEST_PER_OBJECT) {
            run(map.grasp_contacts(g), Some(g.quality.epsilon), &mut c);
        }
        let mut tried = 0;
        for rej in map
            .rejected_sample
            .iter()
            .filter(|r| r.reason == RejectReason::NotForceClosure)
        {
            if tried == REJECTED_PER_OBJECT {
                break;
            }
            let contacts = rej.contacts.map(|i| map.contact_points[i].contact);
            if let Some(ordered) = assign_fingers(&feas, contacts) {
                tried += 1;
                run(ordered, None, &mut c);
            }
        }
        lines.push(format!(
            "{object:>10}: hold→held {} hold→failed {} fail→held {} fail→failed {} (not executed {})",
            c.m[0][0], c.m[0][1], c.m[1][0], c.m[1][1], c.not_executed
        ));
        for p in 0..2 {
            for q in 0..2 {
                total.m[p][q] += c.m[p][q];
            }
        }
        total.not_executed += c.not_executed;
    }
    let executed: usize = total.m.iter().flatten().sum();
    let agree = total.m[0][0] + total.m[1][1];
    println!("per object:\n{}", lines.join("\n"));
    println!(
        "confusion (rows predicted, columns physical):\n                   held  failed\n  predicted hold   {:>4}  {:>6}\n  predicted fail   {:>4}  {:>6}\n  agreement {agree}/{executed} = {:.1}%, not executed {}",
        total.m[0][0],
        total.m[0][1],
        total.m[1][0],
        total.m[1][1],
        100.0 * agree as f64 / executed.max(1) as f64,
        total.not_executed
    );
    // Both classes must be represented, or the agreement figure says nothing.
    assert!(
        total.m[0][0] + total.m[0][1] >= 20,
        "too few predicted-hold trials"
    );
    assert!(
        total.m[1][0] + total.m[1][1] >= 10,
        "too few predicted-fail trials"
    );
    assert!(
        agree as f64 >= 0.9 * executed as f64,
        "agreement {agree}/{executed} below 90%"
    );
}
