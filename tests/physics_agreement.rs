//! The planner's force-closure prediction against the physical hold test, on every
//! shipped object: the best grasps (predicted to hold) and sampled rejected grasps that
//! are not force closure (predicted to fail). Prints the confusion matrix.

mod common;

use grasplab::model::Model;
use grasplab::planner::RejectReason;
use grasplab::trial::{
    Cause, NoObserver, assign_fingers, grasp_from_world_contacts, plan_true_polygon,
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
        .map(|e| e.unwrap().path().file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    objects.sort();
    for object in &objects {
        let model = model_for(object);
        let map = plan_true_polygon(&model).unwrap();
        let feas = world_feasibility(&model);
        let mut c = Confusion::default();
        let mut run = |contacts: [grasplab::planner::Contact; 3], predicted_hold: bool, c: &mut Confusion| {
            let grasp = grasp_from_world_contacts(&model, &contacts);
            let r = run_hold_test(&model, &grasp, &mut NoObserver);
            if matches!(r.cause, Cause::Unreachable | Cause::ApproachFailed | Cause::PhysicsError) {
                c.not_executed += 1;
                return;
            }
            if std::env::var("GL_VERBOSE").is_ok() && predicted_hold != r.held {
                println!("  {} pred {predicted_hold}: {:?} {} forces {:?} contacts {:?}", model.object.asset.name, r.cause, r.detail, r.contact_force_n, grasp.contacts.iter().map(|c| (c.point.x*1e3, c.point.y*1e3, c.normal.x, c.normal.y)).collect::<Vec<_>>());
            }
            c.m[usize::from(!predicted_hold)][usize::from(!r.held)] += 1;
        };
        for g in map.best_grasps().take(BEST_PER_OBJECT) {
            run(map.grasp_contacts(g), true, &mut c);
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
                run(ordered, false, &mut c);
            }
        }
        lines.push(format!(
            "{object:>10}: FC→held {} FC→failed {} notFC→held {} notFC→failed {} (not executed {})",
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
        "confusion (rows predicted, columns physical):\n                 held  failed\n  force closure  {:>4}  {:>6}\n  not FC         {:>4}  {:>6}\n  agreement {agree}/{executed} = {:.1}%, not executed {}",
        total.m[0][0],
        total.m[0][1],
        total.m[1][0],
        total.m[1][1],
        100.0 * agree as f64 / executed.max(1) as f64,
        total.not_executed
    );
    // Both classes must be represented, or the agreement figure says nothing.
    assert!(total.m[0][0] + total.m[0][1] >= 20, "too few force-closure trials");
    assert!(total.m[1][0] + total.m[1][1] >= 10, "too few non-force-closure trials");
    assert!(
        agree as f64 >= 0.9 * executed as f64,
        "agreement {agree}/{executed} below 90%"
    );
}
