//! The uncertainty a trial is run under (`[errors]`) and the tactile correction loop that
//! fights it (`[closed_loop]`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::ModelError;
use super::check::Check;

/// Positioning uncertainty, drawn afresh for every trial from its seed (SI). Every σ is per
/// axis of a zero-mean Gaussian; all zero (the default) is ideal positioning.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ErrorModel {
    /// Per-finger calibration error: each fingertip lands this far (a fixed 2-D offset per
    /// finger and trial) from where the hand's kinematics put it, metres.
    pub finger_sigma_m: f64,
    /// The object is displaced after the camera frame was taken (translation), metres.
    pub object_sigma_m: f64,
    /// ... and turned, radians.
    pub object_sigma_rad: f64,
    /// Camera calibration error drawn per trial (added to `[camera].calibration_error`):
    /// offset of the true view centre, metres.
    pub camera_sigma_m: f64,
    /// ... and of the true camera rotation, radians.
    pub camera_sigma_rad: f64,
}

impl ErrorModel {
    /// Whether every error is off.
    pub fn is_ideal(&self) -> bool {
        *self == Self::default()
    }
}

/// The tactile correction loop (seed §5): after touch, each finger's tactile frame is
/// matched against the camera block at its planned contact and the finger is moved to
/// cancel the observable error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ClosedLoopParams {
    /// Run the correction (`false`: open loop, the same trial without it).
    pub enabled: bool,
    /// Tangential errors below this are left alone, metres.
    pub margin_m: f64,
    /// Correction moves per finger at most (K).
    pub max_iterations: usize,
    /// MAD search range p, tactels (the block is the tactile frame, N = its side).
    pub search_range_px: usize,
    /// Window re-centrings per measurement when the match lies at the search border.
    pub max_remeasures: usize,
    /// How far a finger backs off its contact before it moves along the surface, metres.
    pub retract_m: f64,
    /// Touches near a vertex of the edge at most, when the planned contact's match leaves
    /// the tangential offset undetermined (0: never probe).
    pub probe_attempts: usize,
    /// Distance of the first probe from the vertex along the edge, metres.
    pub probe_inset_m: f64,
    /// Step between probe touches until they bracket the vertex (then they bisect), metres.
    pub probe_step_m: f64,
    /// JPEG quality of the image difference coding of each G_e (1..=100).
    pub coding_quality: u8,
}

impl Default for ClosedLoopParams {
    fn default() -> Self {
        Self {
            enabled: true,
            margin_m: 0.5e-3,
            max_iterations: 3,
            search_range_px: 6,
            max_remeasures: 2,
            retract_m: 2.0e-3,
            // Five touches 2.5 mm apart from 3 mm sweep the vertex's neighbourhood over
            // about ±2σ of a 3 mm positioning error. With three, 113 of the 362 fingers
            // more than 3.75 mm off never saw the vertex; with five, 83 (development
            // half, σ = 3 mm, seeds 3–4; README "Measured on the corpus").
            probe_attempts: 5,
            probe_inset_m: 3.0e-3,
            probe_step_m: 2.5e-3,
            coding_quality: 75,
        }
    }
}

/// `[errors]` as written (mm, degrees).
#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct ErrorsSection {
    finger_sigma_mm: f64,
    object_sigma_mm: f64,
    object_sigma_deg: f64,
    camera_sigma_mm: f64,
    camera_sigma_deg: f64,
}

/// `[closed_loop]` as written (mm).
#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct ClosedLoopSection {
    enabled: bool,
    margin_mm: f64,
    max_iterations: usize,
    search_range_px: usize,
    max_remeasures: usize,
    retract_mm: f64,
    probe_attempts: usize,
    probe_inset_mm: f64,
    probe_step_mm: f64,
    coding_quality: u8,
}

impl Default for ClosedLoopSection {
    fn default() -> Self {
        let d = ClosedLoopParams::default();
        Self {
            enabled: d.enabled,
            margin_mm: d.margin_m * 1e3,
            max_iterations: d.max_iterations,
            search_range_px: d.search_range_px,
            max_remeasures: d.max_remeasures,
            retract_mm: d.retract_m * 1e3,
            probe_attempts: d.probe_attempts,
            probe_inset_mm: d.probe_inset_m * 1e3,
            probe_step_mm: d.probe_step_m * 1e3,
            coding_quality: d.coding_quality,
        }
    }
}

pub(super) fn validate_errors(path: &Path, e: &ErrorsSection) -> Result<ErrorModel, ModelError> {
    let c = Check::new(path, "errors");
    Ok(ErrorModel {
        finger_sigma_m: c.range("finger_sigma_mm", e.finger_sigma_mm, 0.0, 50.0, "mm")? * 1e-3,
        object_sigma_m: c.range("object_sigma_mm", e.object_sigma_mm, 0.0, 50.0, "mm")? * 1e-3,
        object_sigma_rad: c
            .range("object_sigma_deg", e.object_sigma_deg, 0.0, 45.0, "deg")?
            .to_radians(),
        camera_sigma_m: c.range("camera_sigma_mm", e.camera_sigma_mm, 0.0, 50.0, "mm")? * 1e-3,
        camera_sigma_rad: c
            .range("camera_sigma_deg", e.camera_sigma_deg, 0.0, 45.0, "deg")?
            .to_radians(),
    })
}

pub(super) fn validate_closed_loop(
    path: &Path,
    s: &ClosedLoopSection,
    tactile: &crate::tactile::TactileModel,
) -> Result<ClosedLoopParams, ModelError> {
    let c = Check::new(path, "closed_loop");
    c.count("max_iterations", s.max_iterations, 0, 20)?;
    c.count("max_remeasures", s.max_remeasures, 0, 10)?;
    c.count(
        "search_range_px",
        s.search_range_px,
        1,
        crate::matcher::MAX_SEARCH_RANGE_PX,
    )?;
    let square = tactile.rows == tactile.cols
        && (tactile.pitch_u_m() - tactile.pitch_v_m()).abs() <= 1e-9 * tactile.pitch_u_m();
    if s.enabled && !square {
        return Err(c.err(
            "enabled",
            format!(
                "block matching needs square pads with square tactels; the hand's pads have \
                 {} x {} tactels over {:.2} x {:.2} mm",
                tactile.rows,
                tactile.cols,
                tactile.width_m * 1e3,
                tactile.height_m * 1e3
            ),
        ));
    }
    c.count("probe_attempts", s.probe_attempts, 0, 10)?;
    c.count("coding_quality", usize::from(s.coding_quality), 1, 100)?;
    Ok(ClosedLoopParams {
        enabled: s.enabled,
        margin_m: c.range("margin_mm", s.margin_mm, 0.0, 50.0, "mm")? * 1e-3,
        max_iterations: s.max_iterations,
        search_range_px: s.search_range_px,
        max_remeasures: s.max_remeasures,
        retract_m: c.range("retract_mm", s.retract_mm, 0.1, 50.0, "mm")? * 1e-3,
        probe_attempts: s.probe_attempts,
        probe_inset_m: c.range("probe_inset_mm", s.probe_inset_mm, -20.0, 50.0, "mm")? * 1e-3,
        probe_step_m: c.range("probe_step_mm", s.probe_step_mm, 0.0, 50.0, "mm")? * 1e-3,
        coding_quality: s.coding_quality,
    })
}
