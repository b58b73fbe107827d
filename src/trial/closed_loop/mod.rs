//! The closed loop (seed §5): positioning errors drawn per trial, and the tactile
//! correction that matches each fingertip's tactile frame against the camera's view of the
//! planned contact and moves the finger to cancel the error it observes.
//!
//! How a measurement works, for one finger in touch:
//! - **Reference** (N x N, the tactile frame): pressures divided by the compliant layer's
//!   dome ([`crate::tactile::PadRasterizer::law_weights`]) and normalised by the pad's
//!   fully loaded level: the object's coverage of each tactel, 0..255.
//! - **Window** ((N + 2p)², the camera): the pre-grasp frame resampled (bilinear) on the
//!   tactel grid of the pad where the hand *believes* it is (its kinematics, without the
//!   unknown calibration offset), grey mapped to coverage with the camera's photometric
//!   calibration (table and object levels).
//! - **Match**: MAD full search. The motion vector is where the tactile content sits in the
//!   window, i.e. the actual contact relative to the believed one, in pad axes. A minimum
//!   on the window border re-centres the window by p along that axis and matches again
//!   (the seed's "launch a new measurement"), up to `max_remeasures` times.
//! - **Observability**: along a straight edge the tangential offset is undetermined (the
//!   aperture problem); the matcher flags it and only the determined part is used. Near a
//!   vertex both components are determined.
//! - **Correction**: the estimated contact minus the planned contact, along the planned
//!   tangent; the finger backs off, moves by its negative and touches again, while it
//!   exceeds the margin (up to K moves). The normal component needs no move: the guarded
//!   approach stops at the surface wherever it is.
//! - **Coding**: each match's G_e (eq. 10) is DCT-coded (baseline JPEG) and decoded; the
//!   bits and the PSNR of the reconstruction go into the result.

mod correct;
mod measure;

pub use correct::{
    Next, Offsets, Probe, ProbeSite, after_miss, after_touch, correct, decide_at_contact,
    measure_touch, probe_sites,
};
pub use measure::{TouchMatcher, VisualReference};

use nalgebra::Vector2;
use serde::Serialize;

use super::execution::{Execution, PlannedContact};
use super::outcome::HoldReport;
use crate::FINGER_COUNT;

/// The image difference coding of one G_e.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CodingFigures {
    /// Size of the coded G_e (baseline JPEG, headers included), bits.
    pub bits: usize,
    /// Entropy-coded part only, bits.
    pub entropy_bits: usize,
    /// PSNR of the decoded G_e against the original (offset-128 planes), dB; `null` when
    /// the reconstruction is exact.
    pub psnr_db: Option<f64>,
    /// Mean |G_e|, grey levels (the MAD at the match).
    pub mean_abs_error: f64,
}

/// One tactile–visual match of one finger.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TouchMatch {
    /// Motion vector (sub-pixel, including window re-centrings), tactels: (along the pad's
    /// tangent u, along its inward normal v).
    pub motion_px: [f64; 2],
    /// Window re-centrings before the minimum left the border.
    pub recentred: usize,
    /// Whether the tangential component is determined (false along a straight edge).
    pub tangent_observable: bool,
    /// Whether the normal component is determined.
    pub normal_observable: bool,
    /// The match is weak (hardly better than a typical offset).
    pub weak: bool,
    /// The minimum was still on the border after the last re-centring.
    pub out_of_range: bool,
    /// MAD at the minimum, grey levels.
    pub mad: f64,
    /// The image difference coding of this match's G_e.
    pub coding: CodingFigures,
}

/// Where a finger touched for a measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TouchSite {
    /// At the planned contact (the first touch).
    Planned,
    /// Near a vertex of its edge, to localise itself along the edge.
    Probe,
    /// At a corrected target.
    Corrected,
}

/// One measurement of a finger's correction: where it touched, what the match said and
/// what the finger does next.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CorrectionStep {
    /// Simulated time of the tactile frame, s.
    pub time_s: f64,
    /// Where the finger touched.
    pub site: TouchSite,
    /// The match (absent when the frame showed no contact).
    pub matched: Option<TouchMatch>,
    /// The hand's estimate of its contact's error against the point it aimed at, mm:
    /// (tangential, normal); the undetermined parts are taken from its kinematics.
    pub estimated_error_mm: [f64; 2],
    /// The next move's target, as a tangential offset from the planned contact, mm
    /// (absent when the next touch is a probe or there is none).
    pub next_target_mm: Option<f64>,
}

/// One finger's positioning before and after the correction (simulation truth).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FingerPositioning {
    /// Finger name.
    pub finger: String,
    /// Actual contact minus planned contact at first touch, mm: (tangential, normal) along
    /// the planned contact's tangent and inward normal.
    pub error_before_mm: [f64; 2],
    /// The same when the squeeze starts (after the correction; equal to before in open loop).
    pub error_after_mm: [f64; 2],
    /// Total tangential move commanded by the correction, mm.
    pub correction_mm: f64,
    /// The measurements and moves, in order (empty in open loop).
    pub steps: Vec<CorrectionStep>,
}

impl FingerPositioning {
    /// |tangential error| before, mm.
    pub fn tangential_before_mm(&self) -> f64 {
        self.error_before_mm[0].abs()
    }

    /// |tangential error| after, mm.
    pub fn tangential_after_mm(&self) -> f64 {
        self.error_after_mm[0].abs()
    }
}

/// Why the tactile correction could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum ClosedLoopError {
    /// The matcher refused the configuration.
    #[error("matcher: {0}")]
    Matcher(#[from] crate::matcher::MatchError),
    /// The coder refused the configuration.
    #[error("coding: {0}")]
    Coding(#[from] crate::coding::CodingError),
    /// A buffer did not fit its image view.
    #[error("view: {0}")]
    View(#[from] crate::matcher::ViewError),
    /// The tactile sensor could not be built.
    #[error("tactile: {0}")]
    Tactile(#[from] crate::tactile::TactileError),
}

/// Why the correction stopped before the squeeze.
#[derive(Debug)]
pub enum CorrectionStop {
    /// A move ended the trial (unreachable, approach failed, physics): its report.
    Ended(Box<HoldReport>),
    /// The matcher or the coder failed: not a trial outcome, the trial cannot run.
    Failed(ClosedLoopError),
}

impl From<Box<HoldReport>> for CorrectionStop {
    fn from(report: Box<HoldReport>) -> Self {
        CorrectionStop::Ended(report)
    }
}

impl From<ClosedLoopError> for CorrectionStop {
    fn from(e: ClosedLoopError) -> Self {
        CorrectionStop::Failed(e)
    }
}

/// (tangential, normal) components of `d` against a planned contact's frame.
pub fn in_contact_frame(d: Vector2<f64>, normal: Vector2<f64>) -> [f64; 2] {
    let tangent = Vector2::new(-normal.y, normal.x);
    [d.dot(&tangent), d.dot(&normal)]
}

/// The true positioning error of every finger now: actual contact (or, without contact,
/// the fingertip's point nearest the surface along the plan) minus the planned contact.
pub fn true_errors(
    ex: &Execution,
    planned: &[PlannedContact; FINGER_COUNT],
    r_tip: f64,
) -> [[f64; 2]; FINGER_COUNT] {
    std::array::from_fn(|i| {
        let c = ex.world().tip_contact(i);
        let actual = match c.point_in_world {
            Some(p) if c.touching => p,
            _ => ex.world().tip_in_world(i) + planned[i].normal * r_tip,
        };
        let d = actual - planned[i].contact_point(r_tip);
        let e = in_contact_frame(d, planned[i].normal);
        [e[0] * 1e3, e[1] * 1e3]
    })
}
