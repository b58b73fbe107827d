//! Throughput (issue 14): how many trials a core runs per second, and how many simulated
//! seconds per wall second, for the default closed-loop trial and the suite, with where
//! rapier's step goes and the MuJoCo peer measured in the same run.
//!
//! Prints, as medians over interleaved rounds (so machine load hits every row alike):
//! - default scene, closed loop, one thread: trials/s, simulated s per wall s, steps/s;
//! - the suite (`scenes/*.toml`, each scene's own loop), one thread: the same;
//! - rapier's stage shares of a profiled pass, with `--features rapier-profiler` (its timers
//!   read the clock on every step even while disabled, so throughput rows are compared
//!   between builds without the feature);
//! - the peer `../shared/peers/mujoco_planar_grasp.py` (or `$GRASPLAB_PEERS/...`) when
//!   `python3` can import `mujoco`: its simulated s per wall s and our ratio to it.
//!
//! `cargo bench --bench throughput [--features rapier-profiler]`; `-- --test` runs one
//! short round.
// criterion_group! generates a public function without a doc comment.
#![allow(missing_docs)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use grasplab::model::Model;
use grasplab::trial::{LoopMode, NoObserver, Phase, RunConfig, TrialObserver, run_trial};
use grasplab::world::{PhysicsProfile, World};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(path: &Path) -> Model {
    Model::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// One batch's figures: trials, simulated seconds, physics steps, wall seconds.
#[derive(Default, Clone, Copy)]
struct Rate {
    trials: f64,
    sim_s: f64,
    steps: f64,
    wall_s: f64,
}

impl Rate {
    fn trials_per_s(&self) -> f64 {
        self.trials / self.wall_s
    }
    fn sim_per_wall(&self) -> f64 {
        self.sim_s / self.wall_s
    }
    fn steps_per_s(&self) -> f64 {
        self.steps / self.wall_s
    }
}

/// Runs every (model, run) once, sequentially on this thread.
fn run_all(jobs: &[(&Model, RunConfig)]) -> Rate {
    let t = Instant::now();
    let mut r = Rate::default();
    for (model, run) in jobs {
        let out = run_trial(model, run, &mut NoObserver).expect("trial runs");
        r.trials += 1.0;
        r.sim_s += out.hold.sim_time_s;
        r.steps += (out.hold.sim_time_s / model.trial.dt_s).round();
    }
    r.wall_s = t.elapsed().as_secs_f64();
    r
}

/// Runs every (model, run) once as one batch over rayon's pool (all cores), as `sim
/// --trials` does: trials per wall second.
fn run_parallel(jobs: &[(&Model, RunConfig)]) -> f64 {
    let jobs: Vec<grasplab::trial::Job> = jobs
        .iter()
        .map(|&(model, run)| grasplab::trial::Job { model, run })
        .collect();
    let t = Instant::now();
    let entries = grasplab::trial::run_jobs(&jobs, true, &|| ());
    assert!(
        entries
            .iter()
            .all(|e| matches!(e, grasplab::trial::BatchEntry::Ran(_)))
    );
    entries.len() as f64 / t.elapsed().as_secs_f64()
}

/// Sums rapier's stage timers over every step of a trial.
#[derive(Default)]
struct Profiler(PhysicsProfile);

impl TrialObserver for Profiler {
    fn wants_physics_profile(&self) -> bool {
        true
    }
    fn on_step(&mut self, world: &World, _phase: Phase) {
        world.add_step_profile(&mut self.0);
    }
}

/// The peer's simulated seconds per wall second, from its "µs/step" at 240 Hz.
fn run_peer(script: &Path, trials: usize) -> Result<(f64, String), String> {
    let out = Command::new("python3")
        .arg(script)
        .arg(trials.to_string())
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(err.lines().last().unwrap_or("failed").to_string());
    }
    let line = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let us_per_step: f64 = line
        .split(',')
        .find_map(|f| f.trim().strip_suffix(" us/step"))
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| format!("no \"us/step\" in {line:?}"))?;
    Ok(((1.0 / 240.0) / (us_per_step * 1e-6), line))
}

fn bench_throughput(c: &mut Criterion) {
    let quick = std::env::args().any(|a| a == "--test");
    let default = load(&root().join("scenes/default.toml"));
    let mut suite_paths: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .expect("scenes/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    suite_paths.sort();
    let suite: Vec<Model> = suite_paths.iter().map(|p| load(p)).collect();

    let closed = RunConfig::of(&default).with_loop(LoopMode::Closed);
    let mut group = c.benchmark_group("throughput");
    group.sample_size(10);
    group.bench_function("default_closed_loop_trial", |b| {
        b.iter(|| run_trial(&default, &closed, &mut NoObserver).expect("trial"));
    });
    group.finish();

    let per_round = if quick { 2 } else { 10 };
    let rounds = if quick { 1 } else { 5 };
    let default_jobs: Vec<(&Model, RunConfig)> = (0..per_round)
        .map(|k| (&default, closed.with_seed(default.seed + k as u64)))
        .collect();
    let suite_jobs: Vec<(&Model, RunConfig)> = suite
        .iter()
        .map(|m| (m, RunConfig::of(m).with_loop(LoopMode::Closed)))
        .collect();
    let peers = std::env::var_os("GRASPLAB_PEERS")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("../shared/peers"));
    let script = peers.join("mujoco_planar_grasp.py");
    let has_mujoco = script.is_file()
        && Command::new("python3")
            .args(["-c", "import mujoco"])
            .output()
            .is_ok_and(|o| o.status.success());

    // The scaling batch: twice the seeds, so every thread has work to the end.
    let threads = rayon::current_num_threads();
    let scaling_jobs: Vec<(&Model, RunConfig)> = (0..per_round * threads)
        .map(|k| (&default, closed.with_seed(default.seed + k as u64)))
        .collect();
    let (mut d, mut s, mut p, mut par) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut peer_line = String::new();
    for _ in 0..rounds {
        d.push(run_all(&default_jobs));
        par.push(run_parallel(&scaling_jobs));
        s.push(run_all(&suite_jobs));
        if has_mujoco {
            match run_peer(&script, per_round * 2) {
                Ok((rate, line)) => {
                    p.push(rate);
                    peer_line = line;
                }
                Err(e) => println!("throughput: peer failed: {e}"),
            }
        }
    }
    let report = |name: &str, v: &[Rate]| {
        let pick = |f: fn(&Rate) -> f64| median(v.iter().map(f).collect());
        println!(
            "throughput: {name}: {:.2} trials/s per core, {:.1} simulated s per wall s, {:.0} steps/s \
             ({:.2} s simulated per trial; median of {} rounds)",
            pick(Rate::trials_per_s),
            pick(Rate::sim_per_wall),
            pick(Rate::steps_per_s),
            v[0].sim_s / v[0].trials,
            v.len()
        );
        pick(Rate::sim_per_wall)
    };
    let ours = report(
        &format!("default scene, closed loop, {per_round} seeds"),
        &d,
    );
    report(
        &format!("suite, {} scenes, closed loop", suite_jobs.len()),
        &s,
    );
    // Against the one-thread rate of the same rounds (medians of each).
    let one = median(d.iter().map(Rate::trials_per_s).collect());
    let many = median(par);
    println!(
        "throughput: scaling: {} trials on {threads} threads: {many:.2} trials/s against \
         {one:.2} on one thread, {:.2}x (goal >= 1.9x on 2 threads; median of {} rounds)",
        scaling_jobs.len(),
        many / one,
        rounds
    );
    if p.is_empty() {
        println!(
            "throughput: peer: skipped ({} not found or python3 cannot import mujoco)",
            script.display()
        );
    } else {
        let peer = median(p);
        println!("throughput: peer: {peer_line}");
        println!(
            "throughput: peer {peer:.1} simulated s per wall s; grasplab/peer = {:.2} \
             (goal >= 3x the 64 of issue 14, i.e. >= 190; stretch >= the peer)",
            ours / peer
        );
    }

    // Where the step goes: a separate, profiled pass (timers on).
    let mut total_s = 0.0;
    let mut profile = PhysicsProfile::default();
    for (model, run) in &default_jobs {
        let mut obs = Profiler::default();
        let t = Instant::now();
        run_trial(model, run, &mut obs).expect("trial runs");
        total_s += t.elapsed().as_secs_f64();
        profile.merge(&obs.0);
    }
    if profile.is_timed() {
        println!(
            "throughput: profiled pass, default scene, {} trials: {:.1} µs per step, rapier {:.1} % of the trial",
            default_jobs.len(),
            1e6 * profile.step_s / profile.steps as f64,
            100.0 * profile.step_s / total_s
        );
        for (name, t) in profile.rows() {
            println!(
                "  {name:<22} {:>7.2} µs/step  {:>5.1} % of the trial",
                1e6 * t / profile.steps as f64,
                100.0 * t / total_s
            );
        }
        println!(
            "  {:<22} {:>7.2} µs/step  {:>5.1} % of the trial",
            "outside rapier",
            1e6 * (total_s - profile.step_s) / profile.steps as f64,
            100.0 * (total_s - profile.step_s) / total_s
        );
    } else {
        println!(
            "throughput: rapier's stage shares: run with `--features rapier-profiler` (off by \
             default: its timers read the clock on every step even when disabled)"
        );
    }
}

criterion_group!(benches, bench_throughput);
criterion_main!(benches);
