//! The files the CLI writes against the schemas kept in `schemas/`: `results.json` (a
//! single trial, a batch of two scenes in both loops, and each scene's own file of that
//! batch) and `grasp_map.json` against their JSON Schemas, with an independent validator
//! (the `jsonschema` crate); the `trials.csv` header against the column reference
//! `schemas/trials_csv.md`. A change of what the files hold fails here until the schema
//! says so too.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn out_dir(name: &str) -> common::Scratch {
    common::temp_path(&format!("schemas-{name}"))
}

fn sim(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(args)
        .output()
        .expect("sim runs");
    assert!(
        o.status.success(),
        "sim {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn validator(schema: &str) -> jsonschema::Validator {
    jsonschema::validator_for(&json(&root().join("schemas").join(schema)))
        .unwrap_or_else(|e| panic!("{schema} is not a valid schema: {e}"))
}

fn assert_valid(v: &jsonschema::Validator, path: &Path) {
    let doc = json(path);
    let errors: Vec<String> = v
        .iter_errors(&doc)
        .take(5)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    assert!(errors.is_empty(), "{}: {errors:#?}", path.display());
}

#[test]
fn results_json_of_a_trial_and_a_batch_match_the_schema() {
    let v = validator("results.schema.json");
    let scene = root().join("scenes/default.toml");
    let triangle = root().join("scenes/triangle.toml");

    let single = out_dir("single");
    sim(&[
        scene.to_str().unwrap(),
        "--no-rrd",
        "--out",
        single.to_str().unwrap(),
    ]);
    assert_valid(&v, &single.join("results.json"));

    let batch = out_dir("batch");
    sim(&[
        scene.to_str().unwrap(),
        triangle.to_str().unwrap(),
        "--trials",
        "2",
        "--loop",
        "both",
        "--out",
        batch.to_str().unwrap(),
    ]);
    for f in [
        "results.json",
        "default/results.json",
        "triangle/results.json",
    ] {
        assert_valid(&v, &batch.join(f));
    }

    // The schema is strict: a field it does not know, or a wrong type, is refused.
    let mut doc = json(&batch.join("results.json"));
    doc["trials"][0]["unexpected"] = Value::from(1);
    assert!(
        !v.is_valid(&doc),
        "an unknown trial field passed the schema"
    );
    let mut doc = json(&single.join("results.json"));
    doc["trials"][0]["hold"]["held"] = Value::from("yes");
    assert!(!v.is_valid(&doc), "a string `held` passed the schema");

    // trials.csv: the header is the documented column list, in order.
    let csv = std::fs::read_to_string(batch.join("trials.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let reference = std::fs::read_to_string(root().join("schemas/trials_csv.md")).unwrap();
    let documented: Vec<String> = reference
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells.len() > 3 && cells[1].parse::<usize>().is_ok())
                .then(|| cells[2].trim_matches('`').to_string())
        })
        .collect();
    assert_eq!(
        header, documented,
        "trials.csv header vs schemas/trials_csv.md"
    );

    let _ = std::fs::remove_dir_all(&single);
    let _ = std::fs::remove_dir_all(&batch);
}

#[test]
fn grasp_map_json_matches_the_schema() {
    let v = validator("grasp_map.schema.json");
    for scene in ["default", "l_shape", "triangle"] {
        let dir = out_dir(&format!("plan-{scene}"));
        let path = root().join(format!("scenes/{scene}.toml"));
        sim(&[
            path.to_str().unwrap(),
            "--plan-only",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_valid(&v, &dir.join("grasp_map.json"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
