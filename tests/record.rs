//! The default scene's rerun recording: written to a file, read back with the rerun
//! crate's own decoder, every stage's entities present with enough rows, and the
//! `sim_time` timeline spanning the whole trial; recording leaves the trial unchanged.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use grasplab::model::Model;
use grasplab::record::{RecordOptions, RerunRecorder, record_trial_to_file, run_recorded_trial};
use grasplab::trial::{NoObserver, RunConfig, run_trial};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

fn default_scene() -> Model {
    Model::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/default.toml"
    )))
    .expect("default scene loads")
}

fn temp_rrd(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("grasplab-{}-{name}.rrd", std::process::id()))
}

/// Per entity path: rows, and the `sim_time` range (ns) of its chunks.
struct Contents {
    rows: HashMap<String, usize>,
    sim_time_ns: (i64, i64),
    step: (i64, i64),
    /// Blueprint: views and containers (entity paths `view/<id>`, `container/<id>`), and
    /// whether an activation command made it active and the default.
    views: usize,
    containers: usize,
    blueprint_activated: bool,
}

fn read_back(path: &Path) -> Contents {
    let file = std::fs::File::open(path).expect("recording exists");
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("an rrd stream");
    let mut rows = HashMap::new();
    let mut sim_time_ns = (i64::MAX, i64::MIN);
    let mut step = (i64::MAX, i64::MIN);
    let mut blueprint_activated = false;
    for msg in decoder {
        let arrow = match msg.expect("message decodes") {
            LogMsg::ArrowMsg(_, arrow) => arrow,
            LogMsg::BlueprintActivationCommand(cmd) => {
                blueprint_activated |= cmd.make_active && cmd.make_default;
                continue;
            }
            LogMsg::SetStoreInfo(_) => continue,
        };
        let chunk = Chunk::from_arrow_msg(&arrow).expect("chunk decodes");
        *rows
            .entry(
                chunk
                    .entity_path()
                    .to_string()
                    .trim_start_matches('/')
                    .to_owned(),
            )
            .or_insert(0) += chunk.num_rows();
        for (name, col) in chunk.timelines() {
            let r = col.time_range();
            let span = match name.as_str() {
                "sim_time" => &mut sim_time_ns,
                "step" => &mut step,
                _ => continue,
            };
            span.0 = span.0.min(r.min().as_i64());
            span.1 = span.1.max(r.max().as_i64());
        }
    }
    let count = |prefix: &str| {
        rows.keys()
            .filter(|p| p.strip_prefix(prefix).is_some_and(|id| !id.contains('/')))
            .count()
    };
    let (views, containers) = (count("view/"), count("container/"));
    Contents {
        rows,
        sim_time_ns,
        step,
        views,
        containers,
        blueprint_activated,
    }
}

#[test]
fn default_scene_recording_has_every_stage_and_spans_the_trial() {
    let model = default_scene();
    let path = temp_rrd("default");
    let options = RecordOptions::default();
    let (result, stats) =
        record_trial_to_file(&model, &RunConfig::of(&model), &path, options).expect("recording");
    let contents = read_back(&path);
    std::fs::remove_file(&path).ok();

    // The layout it opens on: world, plots, camera, three pads, three matcher and three
    // coding tabs, the summary; root, two columns, the pads' row and the tabs.
    assert_eq!(contents.views, 13, "views in the blueprint");
    assert_eq!(contents.containers, 5, "containers in the blueprint");
    assert!(
        contents.blueprint_activated,
        "the blueprint is made active and the default"
    );

    let hold = &result.hold;
    assert_eq!(stats.steps_seen, hold.steps, "the recorder saw every step");
    // Per-step entities: one row per logged step (every k-th plus phase changes), so at
    // least steps / k; the last row comes from the result.
    let per_step_min = (hold.steps / options.every_k_steps) as usize;
    let mut per_step = vec![
        "world/object".to_owned(),
        "world/object/com".to_owned(),
        "world/hand/palm".to_owned(),
        "world/contacts/points".to_owned(),
        "world/contacts/forces".to_owned(),
        "trial/phase".to_owned(),
    ];
    for f in ["f1", "f2", "f3"] {
        per_step.push(format!("world/hand/{f}/links"));
        per_step.push(format!("world/hand/{f}/tip"));
        per_step.push(format!("trial/contact_force_n/{f}"));
    }
    for path in &per_step {
        let n = contents.rows.get(path).copied().unwrap_or(0);
        assert!(
            n >= per_step_min,
            "{path}: {n} rows, expected at least {per_step_min}; have {:?}",
            contents.rows.keys().collect::<Vec<_>>()
        );
    }
    // Tactile pads sample at their frame rate (10 Hz): one image per finger per sample.
    let tactile_min = (hold.sim_time_s * 10.0).floor() as usize;
    for f in ["f1", "f2", "f3"] {
        for what in ["frame", "peak_pa", "force_n"] {
            let path = format!("tactile/{f}/{what}");
            let n = contents.rows.get(&path).copied().unwrap_or(0);
            assert!(
                n >= tactile_min,
                "{path}: {n} rows, expected at least {tactile_min}"
            );
        }
    }
    // Drift is logged from the lift on: the hold test is most of the default trial.
    for path in ["trial/drift_mm", "trial/drift_deg"] {
        let n = contents.rows.get(path).copied().unwrap_or(0);
        assert!(n >= per_step_min / 2, "{path}: {n} rows");
    }
    // Once-per-trial stages: present (one row each).
    for path in [
        "camera/frame",
        "camera/frame/contour",
        "camera/frame/vertices",
        "vision/contour",
        "vision/vertices",
        "vision/segments",
        "vision/normals",
        "vision/com",
        "planner/regions",
        "planner/com",
        "planner/grasps/g0/contacts",
        "planner/grasps/g0/cones",
        "planner/grasps/g0/focus",
        "planner/grasps/g0/ball",
        "trial/summary",
    ] {
        assert!(
            contents.rows.get(path).copied().unwrap_or(0) >= 1,
            "{path} missing; have {:?}",
            contents.rows.keys().collect::<Vec<_>>()
        );
    }

    // The closed loop: every touch of every finger is a match (reference, window, cost
    // surface, motion vector), its G_e is coded (error, DCT coefficients, reconstruction),
    // and the positioning error is plotted before and after the correction.
    let touches: Vec<usize> = result.positioning.iter().map(|p| p.steps.len()).collect();
    assert_eq!(
        touches.len(),
        3,
        "the default trial is closed loop and every finger touched"
    );
    for (i, f) in ["f1", "f2", "f3"].iter().enumerate() {
        for what in [
            "matcher/{f}/reference",
            "matcher/{f}/window",
            "matcher/{f}/window/motion",
            "matcher/{f}/window/block",
            "matcher/{f}/cost",
            "matcher/{f}/mad",
            "coding/{f}/error",
            "coding/{f}/dct",
            "coding/{f}/reconstruction",
            "coding/{f}/bits",
            "trial/positioning/{f}/estimated_tangential_mm",
        ] {
            let path = what.replace("{f}", f);
            let n = contents.rows.get(&path).copied().unwrap_or(0);
            assert!(
                n >= touches[i],
                "{path}: {n} rows for {} touches; have {:?}",
                touches[i],
                contents.rows.keys().collect::<Vec<_>>()
            );
        }
        let path = format!("trial/positioning/{f}/true_tangential_mm");
        assert_eq!(
            contents.rows.get(&path).copied().unwrap_or(0),
            2,
            "{path}: before and after"
        );
    }

    // The timelines span the trial: from t = 0 (the camera frame) to the last step.
    let (t0, t1) = contents.sim_time_ns;
    let end_ns = (hold.sim_time_s * 1e9).round() as i64;
    assert_eq!(t0, 0, "sim_time starts at the camera frame");
    assert!(
        (t1 - end_ns).abs() <= 1_000,
        "sim_time ends at {t1} ns, the trial at {end_ns} ns"
    );
    assert_eq!(contents.step, (0, hold.steps as i64));
    println!(
        "recording: {} steps, {} logged, {} entities, sim_time 0 .. {:.3} s",
        stats.steps_seen,
        stats.steps_logged,
        contents.rows.len(),
        t1 as f64 * 1e-9
    );
}

/// An observer must not perturb the physics: on a scene-grasp closed-loop scene (the
/// recorder also asks for the camera plan there, which the plain trial skips) and on a
/// planned scene, at two seeds (the second draws other positioning errors) and two
/// strides, the recorded trial's result serialises byte for byte like the unrecorded
/// one, and the recorder saw exactly the steps the trial simulated. Timing lives in
/// `benches/record.rs`.
#[test]
fn recording_does_not_perturb_the_trial_and_sees_every_step() {
    for scene in ["default", "pentagon"] {
        let model = Model::load(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenes")
                .join(format!("{scene}.toml")),
        )
        .expect("scene loads");
        for seed in [model.seed, model.seed + 2] {
            let run = RunConfig::of(&model).with_seed(seed);
            let plain = run_trial(&model, &run, &mut NoObserver).expect("trial");
            let plain_json = serde_json::to_string(&plain).expect("serialises");
            for k in [1u64, 7] {
                let (stream, _storage) = rerun::RecordingStreamBuilder::new("grasplab")
                    .memory()
                    .expect("memory stream");
                let mut rec =
                    RerunRecorder::new(stream, &model, RecordOptions { every_k_steps: k })
                        .expect("recorder");
                let recorded = run_recorded_trial(&model, &run, &mut rec).expect("trial");
                let stats = rec.finish().expect("flush");
                let what = format!("{scene}, seed {seed}, every {k}");
                assert_eq!(
                    serde_json::to_string(&recorded).expect("serialises"),
                    plain_json,
                    "{what}: recording changed the trial"
                );
                assert!(
                    recorded.hold.steps > 0,
                    "{what}: the trial simulated nothing"
                );
                assert_eq!(stats.steps_seen, recorded.hold.steps, "{what}");
                // Every k-th step is logged, plus phase changes: between steps / k and all.
                assert!(
                    stats.steps_logged >= stats.steps_seen / k
                        && stats.steps_logged <= stats.steps_seen,
                    "{what}: {} of {} steps logged",
                    stats.steps_logged,
                    stats.steps_seen
                );
            }
        }
    }
}

#[test]
fn zero_stride_is_an_error() {
    let model = default_scene();
    let (rec, _storage) = rerun::RecordingStreamBuilder::new("grasplab")
        .memory()
        .expect("memory stream");
    assert!(RerunRecorder::new(rec, &model, RecordOptions { every_k_steps: 0 }).is_err());
}

/// A scene without a grasp executes the planner's best grasp: the recording (here into
/// memory) has the planner's grasps and no separate executed grasp, and the recorder's
/// step columns reach the stream only through `on_result`/`finish`.
#[test]
fn planned_scene_records_into_memory() {
    let model = Model::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/pentagon.toml"
    )))
    .expect("pentagon scene loads");
    assert!(model.grasp.is_none(), "the pentagon scene is planned");
    let (stream, storage) = rerun::RecordingStreamBuilder::new("grasplab")
        .memory()
        .expect("memory stream");
    let mut rec =
        RerunRecorder::new(stream, &model, RecordOptions { every_k_steps: 10 }).expect("recorder");
    let result = run_recorded_trial(&model, &RunConfig::of(&model), &mut rec).expect("trial");
    let stats = rec.finish().expect("flush");
    assert!(matches!(
        result.grasp,
        grasplab::trial::GraspOrigin::Planner { .. }
    ));
    let mut rows: HashMap<String, usize> = HashMap::new();
    for msg in storage.take() {
        if let LogMsg::ArrowMsg(_, arrow) = msg {
            let chunk = Chunk::from_arrow_msg(&arrow).expect("chunk decodes");
            *rows
                .entry(
                    chunk
                        .entity_path()
                        .to_string()
                        .trim_start_matches('/')
                        .to_owned(),
                )
                .or_insert(0) += chunk.num_rows();
        }
    }
    assert!(rows.contains_key("planner/grasps/g0/cones"), "{rows:?}");
    assert!(!rows.contains_key("planner/executed/contacts"));
    // One row per logged step, the result's final row and the static line style.
    assert_eq!(
        rows.get("trial/contact_force_n/f1").copied(),
        Some(stats.steps_logged as usize + 2)
    );
    assert!(stats.steps_logged >= result.hold.steps / 10);
}

/// `sim SCENE` writes `<out>/recording.rrd` next to `results.json` by default, `--rrd`
/// moves it, `--no-rrd` skips it, and `--spawn` without a viewer says so and still succeeds.
#[test]
fn sim_writes_the_recording_by_default() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/default.toml");
    let base = std::env::temp_dir().join(format!("grasplab-sim-rrd-{}", std::process::id()));
    let run = |extra: &[&str], out: &Path| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_sim"))
            .arg(scene)
            .arg("--out")
            .arg(out)
            .args(extra)
            // No viewer on this PATH, whatever the machine has installed.
            .env("PATH", "")
            .output()
            .expect("sim runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let out = base.join("default");
    let stdout = run(&["--spawn"], &out);
    assert!(out.join("results.json").is_file());
    assert!(out.join("recording.rrd").is_file(), "{stdout}");
    assert!(stdout.contains("no `rerun` viewer on PATH"), "{stdout}");
    let elsewhere = base.join("chosen.rrd");
    let out2 = base.join("chosen");
    run(&["--rrd", elsewhere.to_str().expect("utf-8 path")], &out2);
    assert!(elsewhere.is_file());
    assert!(!out2.join("recording.rrd").exists());
    let out3 = base.join("none");
    run(&["--no-rrd"], &out3);
    assert!(out3.join("results.json").is_file());
    assert!(!out3.join("recording.rrd").exists());
    std::fs::remove_dir_all(&base).ok();
}
