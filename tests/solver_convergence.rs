//! The physics' solver settings against a converged solver on a grasp that creeps
//! (`ARCHITECTURE.md`, "The grasp creeps in the solver").
//!
//! Corpus seed 3's `notched_022` (development half) is held by two fingers pressing about
//! 6 N against a third at 0.4 N. An unconverged projected Gauss–Seidel solution lets the
//! object turn a little under every load and never turn back: with four sweeps per
//! substep it turned 3° under σ = 3 mm and dropped where a converged solver (2 ms × 32
//! substeps × 4 sweeps) held it within 0.25°. This test runs the planned grasp exactly
//! (σ = 0) with the default settings and with the converged ones and asserts that both
//! hold and that the default's largest rotation after the lift is within 1° of the
//! converged one's (the 1° the project counts as pushing an object). Measured when
//! written: converged 0.07°, eight sweeps (the default) 0.69°, four sweeps 1.84° (this
//! test fails there).

mod common;

use grasplab::corpus::{self, Family, WriteOptions};
use grasplab::model::Model;
use grasplab::trial::{LoopMode, NoObserver, RunConfig, run_trial};

fn notched_022() -> Model {
    let dir = common::temp_dir("solver-convergence");
    let outline = corpus::generate_one(3, Family::Notched, 22).expect("corpus outline");
    let files = corpus::write(
        &dir.join("corpus"),
        &[outline],
        &WriteOptions::new(common::root().join("assets/hands/three_finger.toml")),
    )
    .expect("corpus written");
    let scene = &files.outlines[0].scene;
    Model::load(scene).unwrap_or_else(|e| panic!("{e}"))
}

/// (held, largest rotation after the lift in degrees) of the planned grasp, open loop,
/// no positioning error, with the given solver settings.
fn hold(model: &Model, solver_iterations: usize, pgs_iterations: usize) -> (bool, f64) {
    let mut m = model.clone();
    m.errors.finger_sigma_m = 0.0;
    m.trial.solver_iterations = solver_iterations;
    m.trial.pgs_iterations = pgs_iterations;
    let run = RunConfig::of(&m).with_loop(LoopMode::Open).with_seed(1);
    let r = run_trial(&m, &run, &mut NoObserver).unwrap_or_else(|e| panic!("{e}"));
    (r.held(), r.hold.max_drift_deg)
}

#[test]
fn the_default_solver_turns_a_creeping_grasp_within_a_degree_of_a_converged_one() {
    let model = notched_022();
    let t = &model.trial;
    let (default_held, default_deg) = hold(&model, t.solver_iterations, t.pgs_iterations);
    let (converged_held, converged_deg) = hold(&model, 32, 4);
    println!(
        "notched_022, σ = 0: default ({} × {}) held {default_held}, {default_deg:.3}°; \
         converged (32 × 4) held {converged_held}, {converged_deg:.3}°",
        t.solver_iterations, t.pgs_iterations
    );
    assert!(converged_held, "the converged solver drops the grasp");
    assert!(
        default_held,
        "the default solver drops a grasp the converged one holds"
    );
    assert!(
        (default_deg - converged_deg).abs() < 1.0,
        "the default solver turns the object {default_deg:.3}°, the converged one \
         {converged_deg:.3}°"
    );
}
