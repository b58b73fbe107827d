//! Watching a trial: the phases of its steps, the observer hooks (recordings, plots, tactile
//! sampling) and what they are shown. The default hooks do nothing, so a trial without an
//! observer ([`NoObserver`]) pays nothing.

use serde::Serialize;

use crate::model::Model;
use crate::world::World;

use super::closed_loop::TouchMatch;
use super::perturbation::TrialSetup;
use super::plan::CameraPlan;

/// The phase a step belongs to, for observers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Fingers moving towards the object.
    Approach,
    /// Grip force ramping up and held on the support.
    Squeeze,
    /// Support removed, waiting for equilibrium.
    Settle,
    /// A disturbance is applied.
    Disturb,
}

/// Watches a trial step by step (recording, plotting). The default does nothing, so a
/// trial without an observer pays nothing.
pub trait TrialObserver {
    /// Called once when the trial starts, before anything is rendered or simulated, with
    /// the per-trial state it drew (errors, camera, object pose, sensor seed).
    fn on_trial_start(&mut self, _model: &Model, _setup: &TrialSetup) {}

    /// Called after every physics step.
    fn on_step(&mut self, _world: &World, _phase: Phase) {}

    /// The camera frame, the visual features and the grasp map, before the hand moves
    /// (`model` carries this trial's camera).
    fn on_camera_plan(&mut self, _model: &Model, _plan: &CameraPlan) {}

    /// Whether the trial should plan from the camera for this observer even when the
    /// scene gives its grasp (a recording shows the camera stage either way).
    fn wants_camera_plan(&self) -> bool {
        false
    }

    /// Whether the trial should turn on rapier's stage timers for this observer (read them
    /// in [`TrialObserver::on_step`] with [`World::add_step_profile`]). Off by default: a
    /// profiled trial is slower than a measured one.
    fn wants_physics_profile(&self) -> bool {
        false
    }

    /// The wall time of each stage of the trial, once at its end.
    fn on_stage_times(&mut self, _times: &StageTimes) {}

    /// Called after every tactile–visual match of the closed loop.
    fn on_match(&mut self, _snapshot: &MatchSnapshot<'_>) {}
}

/// The observer that observes nothing.
pub struct NoObserver;

impl TrialObserver for NoObserver {}

/// What the observer is shown of each match (for recordings): borrowed buffers, valid
/// for the call only.
pub struct MatchSnapshot<'a> {
    /// Finger index (0 = f1).
    pub finger: usize,
    /// Correction iteration (0 = the first touch).
    pub iteration: usize,
    /// Simulated time, s.
    pub time_s: f64,
    /// Block side N.
    pub block_px: usize,
    /// Window side N + 2p.
    pub window_px: usize,
    /// The tactile reference, N x N grey (coverage).
    pub reference: &'a [u8],
    /// The camera window, (N + 2p)² grey (coverage).
    pub window: &'a [u8],
    /// The SAD cost surface, (2p + 1)², row-major over (dy, dx).
    pub costs: &'a [u32],
    /// G_e, N x N, signed grey levels.
    pub error: &'a [i16],
    /// The quantized DCT coefficients of G_e's 8x8 blocks, zig-zag order, block after block
    /// (row-major over blocks).
    pub dct_coefficients: &'a [i16],
    /// The decoded G_e (what a receiver reconstructs), N x N.
    pub reconstruction: &'a [i16],
    /// The match.
    pub matched: &'a TouchMatch,
    /// The hand's estimated error after this match, mm (tangential, normal).
    pub estimated_error_mm: [f64; 2],
}

/// Wall time of each stage of one trial, seconds. Physics is the rest: the approach,
/// squeeze and hold-test steps (rapier) with the controllers that drive them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Rendering the camera frame.
    pub render_s: f64,
    /// Vision: features V from the frame.
    pub vision_s: f64,
    /// Planning the grasp map.
    pub plan_s: f64,
    /// Sampling the tactile pads at the touches.
    pub tactile_s: f64,
    /// Tactile–visual matching (reference, window, MAD search, G_e).
    pub match_s: f64,
    /// Image difference coding of each G_e.
    pub coding_s: f64,
    /// The whole trial.
    pub total_s: f64,
}

impl StageTimes {
    /// Everything that is not one of the named stages: the physics and its controllers.
    pub fn physics_s(&self) -> f64 {
        self.total_s
            - (self.render_s
                + self.vision_s
                + self.plan_s
                + self.tactile_s
                + self.match_s
                + self.coding_s)
    }
}
