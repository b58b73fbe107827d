//! The `sim` binary: exit codes, the summary, result files, `--plan-only`.

mod common;

use std::process::Command;

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim"))
}

#[test]
fn default_scene_runs_and_writes_results_json() {
    let out_dir = common::temp_dir("cli-default");
    let out = sim()
        .arg(common::root().join("scenes/default.toml"))
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("default (object box"), "{stdout}");
    assert!(stdout.contains("results.json"), "{stdout}");
    // The seed's experiment: Table 1, the correction per finger, the recording.
    assert!(stdout.contains("(closed loop)"), "{stdout}");
    assert!(stdout.contains("d1") && stdout.contains("eps"), "{stdout}");
    for f in ["f1: (", "f2: (", "f3: ("] {
        assert!(stdout.contains(f), "{f} missing: {stdout}");
    }
    assert!(stdout.contains("recording.rrd"), "{stdout}");
    assert!(stdout.contains("predicted at the squeeze: "), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("results.json")).unwrap())
            .unwrap();
    assert_eq!(json["schema"], grasplab::report::RESULTS_SCHEMA);
    assert_eq!(json["crate_version"], env!("CARGO_PKG_VERSION"));
    let trial = &json["trials"][0];
    assert_eq!(trial["loop_mode"], "closed");
    assert_eq!(trial["positioning"].as_array().unwrap().len(), 3);
    assert!(trial["hold"]["held"].is_boolean());
    assert!(trial["hold"]["cause"].is_string());
    assert_eq!(trial["hold"]["disturbances"].as_array().unwrap().len(), 10);
}

#[test]
fn bad_input_exits_non_zero_with_one_line_naming_the_file() {
    let dir = common::temp_dir("cli-bad");
    let scene = common::write(&dir, "broken.toml", "[object\nasset = 1\n");
    let out = sim().arg(&scene).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("broken.toml:1:"), "{stderr}");
}

#[test]
fn plan_only_prints_the_table_and_writes_the_grasp_map() {
    let out_dir = common::temp_dir("cli-plan");
    let out = sim()
        .arg("--plan-only")
        .arg(common::root().join("scenes/triangle.toml"))
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    for col in ["f1 f2 f3", "d1", "d2", "d3", "F x1", "F x2", "eps"] {
        assert!(stdout.contains(col), "missing column {col}: {stdout}");
    }
    assert!(
        stdout.contains("scene grasp: force closure true"),
        "{stdout}"
    );
    let map: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("grasp_map.json")).unwrap())
            .unwrap();
    assert!(!map["selected"].as_array().unwrap().is_empty());
}

#[test]
fn frame_flag_writes_the_frame_and_the_feature_overlay() {
    let dir = common::temp_dir("cli-frame");
    let frame = dir.join("view.png");
    let out = sim()
        .arg("--plan-only")
        .arg(common::root().join("scenes/default.toml"))
        .arg("--out")
        .arg(&dir)
        .arg("--frame")
        .arg(&frame)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains("vision: 4 vertices"), "{stdout}");
    let img = image::open(&frame).unwrap();
    assert_eq!((img.width(), img.height()), (176, 144));
    let overlay = image::open(dir.join("view_features.png")).unwrap();
    assert!(overlay.width() > img.width());
}

#[test]
fn a_comparison_batch_writes_both_loops_a_recording_per_trial_and_a_sweep_plot() {
    let out_dir = common::temp_dir("cli-compare");
    let rrd_dir = out_dir.join("rrd");
    let out = sim()
        .arg(common::root().join("scenes/triangle.toml"))
        .args(["--trials", "2", "--loop", "both", "--rrd-all"])
        .arg(&rrd_dir)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("[open loop]") && stdout.contains("[closed loop]"),
        "{stdout}"
    );
    assert!(stdout.contains("McNemar"), "{stdout}");
    let mut rrds: Vec<String> = std::fs::read_dir(&rrd_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    rrds.sort();
    assert_eq!(
        rrds,
        [
            "triangle_closed_1.rrd",
            "triangle_closed_2.rrd",
            "triangle_open_1.rrd",
            "triangle_open_2.rrd"
        ]
    );
    let csv = std::fs::read_to_string(out_dir.join("trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    assert!(csv.lines().nth(1).unwrap().contains(",open,"), "{csv}");

    let sweep_dir = out_dir.join("sweep");
    let out = sim()
        .arg(common::root().join("scenes/triangle.toml"))
        .args(["--sweep", "0,3", "--trials", "2", "--out"])
        .arg(&sweep_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(sweep_dir.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    let png = image::open(sweep_dir.join("sweep.png")).unwrap();
    assert_eq!((png.width(), png.height()), (800, 520));
    // The causes stacked per σ and loop, and the confusion table: one row per σ and loop
    // under its header (2 σ x 2 loops).
    let causes = image::open(sweep_dir.join("sweep_causes.png")).unwrap();
    assert_eq!(causes.height(), 520);
    let table = image::open(sweep_dir.join("sweep_confusion.png")).unwrap();
    assert_eq!(table.height(), 64 + 26 * 5 + 40);
    // Every trial of the sweep, σ first: 2 σ x 2 loops x 2 seeds.
    let trials = std::fs::read_to_string(sweep_dir.join("sweep_trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 9, "{trials}");
    assert!(trials.starts_with("finger_sigma_mm,scene,"), "{trials}");
    assert!(
        trials
            .lines()
            .skip(1)
            .all(|l| l.starts_with("0,") || l.starts_with("3,"))
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(sweep_dir.join("sweep_summary.json")).unwrap(),
    )
    .unwrap();
    let sweep = summary["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 2);
    assert_eq!(sweep[1]["finger_sigma_mm"], 3.0);
    assert_eq!(sweep[1]["summary"]["comparison"]["pairs"], 2);
}
