//! The default scene's rerun recording: written to a file, read back with the rerun
//! crate's own decoder, every stage's entities present with enough rows, and the
//! `sim_time` timeline spanning the whole trial. Also prints the cost of recording.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use grasplab::model::Model;
use grasplab::record::{RecordOptions, RerunRecorder, record_trial_to_file, run_recorded_trial};
use grasplab::trial::{NoObserver, run_trial};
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
}

fn read_back(path: &Path) -> Contents {
    let file = std::fs::File::open(path).expect("recording exists");
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("an rrd stream");
    let mut rows = HashMap::new();
    let mut sim_time_ns = (i64::MAX, i64::MIN);
    let mut step = (i64::MAX, i64::MIN);
    for msg in decoder {
        let LogMsg::ArrowMsg(_, arrow) = msg.expect("message decodes") else {
            continue;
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
    Contents {
        rows,
        sim_time_ns,
        step,
    }
}

#[test]
fn default_scene_recording_has_every_stage_and_spans_the_trial() {
    let model = default_scene();
    let path = temp_rrd("default");
    let options = RecordOptions::default();
    let (result, stats) =
        record_trial_to_file(&model, model.seed, &path, options).expect("recording");
    let contents = read_back(&path);
    std::fs::remove_file(&path).ok();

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
    // Drift is logged from the lift on: the hold test is most of the default trial.
    for path in ["trial/drift_mm", "trial/drift_deg"] {
        let n = contents.rows.get(path).copied().unwrap_or(0);
        assert!(n >= per_step_min / 2, "{path}: {n} rows");
    }
    // Once-per-trial stages: present (one row each).
    for path in [
        "camera/frame",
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
        "planner/executed/contacts",
        "planner/executed/cones",
        "trial/summary",
    ] {
        assert!(
            contents.rows.get(path).copied().unwrap_or(0) >= 1,
            "{path} missing; have {:?}",
            contents.rows.keys().collect::<Vec<_>>()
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

/// Wall time of the default trial without and with recording (to a file), every step and
/// every 5th step. Printed, not asserted: wall time on a shared 2-core machine is noise-prone;
/// the target is a share under 20 %.
#[test]
fn recording_cost_share_of_the_trial() {
    let model = default_scene();
    let reps = 3;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let plain = median(
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                run_trial(&model, model.seed, &mut NoObserver).expect("trial");
                t.elapsed().as_secs_f64()
            })
            .collect(),
    );
    for k in [1u64, 5] {
        let path = temp_rrd(&format!("cost{k}"));
        let recorded = median(
            (0..reps)
                .map(|_| {
                    let t = Instant::now();
                    let mut rec =
                        RerunRecorder::to_file(&path, &model, RecordOptions { every_k_steps: k })
                            .expect("recorder");
                    run_recorded_trial(&model, model.seed, &mut rec).expect("trial");
                    rec.finish().expect("flush");
                    t.elapsed().as_secs_f64()
                })
                .collect(),
        );
        let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
        std::fs::remove_file(&path).ok();
        println!(
            "recording cost, every {k} step(s): trial {:.1} ms, recorded {:.1} ms, \
             overhead {:.1} % of the trial (target < 20 %), file {:.0} kB",
            plain * 1e3,
            recorded * 1e3,
            (recorded / plain - 1.0) * 100.0,
            bytes as f64 / 1e3
        );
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
