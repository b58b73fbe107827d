//! The physics' verdicts against a recorded reference (issue 14): a change made for speed
//! (time step, solver iterations, joint model, protocol phases, controllers) must not move
//! what the testbed says about grasps.
//!
//! `tests/data/suite_verdicts_sigma3.csv` holds the hold verdict of every (scene, seed,
//! loop) of the suite (`scenes/*.toml`) at σ = 3 mm, seeds 1–40 of each scene, both loops,
//! as recorded with `dt_s = 0.002`, `solver_iterations = 8`, `pgs_iterations = 8`. This test reruns the first
//! `GRASPLAB_AGREEMENT_SEEDS` seeds of each scene (10 by default, 240 trials; 40 for the
//! full 960) and asserts:
//! - the same held/not-held verdict on at least 98 % of the trials;
//! - each loop's success rate inside the reference rate's 95 % Wilson interval and the
//!   reference inside the new one's;
//! - the squeeze reaching the force it reached before: a trial's squeeze error (the
//!   largest |measured − commanded| normal force over its fingers at the end of the
//!   squeeze, over the grasp's largest commanded force) within 5 points of the recorded
//!   one on at least 98 % of the trials that squeezed in both. (Measured when the
//!   physics was last changed: the position servos reached the commanded force within
//!   5 % on 437 of 944 squeezed trials, median error 5.9 %; with one Gauss–Seidel sweep
//!   per substep it was 190 of 944 and 9 %. The file records the grasps of session 10's
//!   planner: 256 of 948, median 8.5 %. The test guards against a change making the
//!   squeeze worse, and the README says it.)
//!
//! A deliberate change of the physics re-records the file
//! (`GRASPLAB_RECORD_VERDICTS=1 GRASPLAB_AGREEMENT_SEEDS=40 cargo test --release --test
//! verdict_agreement`), with the agreement it had against the old one stated in the
//! commit.

use std::collections::HashMap;
use std::path::PathBuf;

use grasplab::model::Model;
use grasplab::stats::wilson_interval;
use grasplab::trial::{BatchEntry, Job, LoopMode, run_jobs, sweep_jobs};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn suite() -> Vec<Model> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| Model::load(p).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

const HEADER: &str = "scene,seed,loop,held,cause,squeeze_error";

fn reference_path() -> PathBuf {
    root().join("tests/data/suite_verdicts_sigma3.csv")
}

/// What the reference keeps of a trial.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Recorded {
    held: bool,
    /// Largest |measured − commanded| squeeze force over the largest commanded one; None
    /// when the trial never squeezed.
    squeeze_error: Option<f64>,
}

/// (scene, seed, loop) → what was recorded.
fn reference() -> HashMap<(String, u64, String), Recorded> {
    let text = std::fs::read_to_string(reference_path()).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(lines.next(), Some(HEADER));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                (f[0].to_string(), f[1].parse().unwrap(), f[2].to_string()),
                Recorded {
                    held: f[3] == "true",
                    squeeze_error: f[5].parse().ok(),
                },
            )
        })
        .collect()
}

fn squeeze_error(e: &BatchEntry) -> Option<f64> {
    let BatchEntry::Ran(r) = e else { return None };
    let (cmd, got) = (&r.hold.squeeze_force_n, &r.hold.contact_force_n);
    (cmd.len() == got.len() && !cmd.is_empty()).then(|| {
        let scale = cmd.iter().copied().fold(0.0, f64::max);
        cmd.iter()
            .zip(got)
            .map(|(c, g)| (c - g).abs() / scale)
            .fold(0.0, f64::max)
    })
}

fn loop_name(m: LoopMode) -> &'static str {
    match m {
        LoopMode::Open => "open",
        LoopMode::Closed => "closed",
    }
}

#[test]
fn the_suite_keeps_its_recorded_verdicts() {
    let seeds: u64 = std::env::var("GRASPLAB_AGREEMENT_SEEDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10)
        .clamp(1, 40);
    let models = suite();
    // The reference's seeds are 1..=40 of each scene; every suite scene has seed 1.
    let sweep = sweep_jobs(
        &models,
        &[3.0],
        &[LoopMode::Open, LoopMode::Closed],
        Some(1),
        seeds,
    );
    let jobs: Vec<Job> = sweep.iter().map(|s| s.job).collect();
    let entries = run_jobs(&jobs, true, &|| {});
    if std::env::var_os("GRASPLAB_RECORD_VERDICTS").is_some() {
        let mut rows: Vec<String> = entries
            .iter()
            .map(|e| {
                let cause = match e {
                    BatchEntry::Ran(r) => r.hold.cause.as_str().to_string(),
                    BatchEntry::Failed { .. } => "error".into(),
                };
                let se = squeeze_error(e).map_or(String::new(), |v| format!("{v:.4}"));
                format!(
                    "{},{},{},{},{cause},{se}",
                    e.scene(),
                    e.seed(),
                    loop_name(e.loop_mode()),
                    e.held()
                )
            })
            .collect();
        rows.sort();
        // The settings the suite ran with, as its scenes give them (the first scene's;
        // every suite scene takes the defaults).
        let trial = &models[0].trial;
        let text = format!(
            "# The suite's hold verdicts at sigma = 3 mm, seeds 1-{seeds} of each scene, both loops \
             (tests/verdict_agreement.rs).\n# Recorded with [trial] dt_s = {}, solver_iterations = {}, pgs_iterations = {}.\n\
             {HEADER}\n{}\n",
            trial.dt_s,
            trial.solver_iterations,
            trial.pgs_iterations,
            rows.join("\n")
        );
        std::fs::write(reference_path(), text).unwrap();
        return;
    }
    let reference = reference();

    let mut same = 0usize;
    let mut flips = Vec::new();
    let mut held = HashMap::<&str, [usize; 2]>::new(); // loop → [now, reference]
    let mut n_loop = HashMap::<&str, usize>::new();
    let (mut squeezed, mut squeeze_same) = (0usize, 0usize);
    let mut errors_now = Vec::new();
    for e in &entries {
        let lp = loop_name(e.loop_mode());
        let key = (e.scene().to_string(), e.seed(), lp.to_string());
        let was = *reference
            .get(&key)
            .unwrap_or_else(|| panic!("{key:?} is not in the reference"));
        let now = e.held();
        if now == was.held {
            same += 1;
        } else {
            flips.push(format!("{key:?}: {} -> {now}", was.held));
        }
        let h = held.entry(lp).or_default();
        h[0] += usize::from(now);
        h[1] += usize::from(was.held);
        *n_loop.entry(lp).or_default() += 1;
        if let (Some(a), Some(b)) = (squeeze_error(e), was.squeeze_error) {
            squeezed += 1;
            squeeze_same += usize::from((a - b).abs() <= 0.05);
            errors_now.push(a);
        }
    }
    let n = entries.len();
    let agreement = same as f64 / n as f64;
    errors_now.sort_by(f64::total_cmp);
    let within = errors_now.iter().filter(|&&e| e <= 0.05).count();
    eprintln!(
        "verdict agreement: {same}/{n} = {:.1} %; squeeze error as recorded (±5 points) on \
         {squeeze_same}/{squeezed}; now median {:.1} %, within 5 % of the command on {within}/{squeezed}",
        100.0 * agreement,
        100.0
            * errors_now
                .get(errors_now.len() / 2)
                .copied()
                .unwrap_or(f64::NAN)
    );
    assert!(
        agreement >= 0.98,
        "{same}/{n} verdicts as recorded; flips: {flips:#?}"
    );
    for (lp, [now, was]) in &held {
        let m = n_loop[lp];
        let (lo_now, hi_now) = wilson_interval(*now, m, 1.96);
        let (lo_was, hi_was) = wilson_interval(*was, m, 1.96);
        let (p_now, p_was) = (*now as f64 / m as f64, *was as f64 / m as f64);
        assert!(
            (lo_was..=hi_was).contains(&p_now) && (lo_now..=hi_now).contains(&p_was),
            "{lp} loop: held {now}/{m} now, {was}/{m} recorded: outside each other's interval"
        );
    }
    assert!(squeezed > 0, "no trial squeezed");
    assert!(
        squeeze_same as f64 >= 0.98 * squeezed as f64,
        "the squeeze reached its recorded force (±5 points) on only {squeeze_same}/{squeezed} trials"
    );
}
