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

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::TrialObserver;
use super::hold::{Execution, PlannedContact};
use crate::camera::PixelMapping;
use crate::coding::{JpegDecoder, JpegEncoder, psnr_db, signed_to_offset_u8};
use crate::geometry::Polygon;
use crate::matcher::{GraspError, GrayView, MatchParams, MatchResult, Matcher};
use crate::model::{ClosedLoopParams, ErrorModel, FINGER_COUNT, Model, Pose2};
use crate::rng::SplitMix64;
use crate::tactile::{PadRasterizer, TactileFrame};

/// The positioning errors of one trial, drawn from [`ErrorModel`] and the trial's seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialErrors {
    /// Calibration offset of each fingertip, world, mm.
    pub finger_offsets_mm: [[f64; 2]; FINGER_COUNT],
    /// Displacement of the object after the camera frame, world, mm.
    pub object_offset_mm: [f64; 2],
    /// Rotation of the object about its centroid after the camera frame, degrees.
    pub object_rotation_deg: f64,
    /// Calibration error of the camera drawn for this trial (view centre), mm.
    pub camera_offset_mm: [f64; 2],
    /// ... and rotation, degrees.
    pub camera_rotation_deg: f64,
}

impl TrialErrors {
    /// Draws the errors of trial `seed`. The draw order is fixed (fingers, object, camera),
    /// so a σ of zero leaves the other draws unchanged.
    pub fn draw(model: &ErrorModel, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed ^ 0x5EED_E770_75A1_0C11);
        let mut g = |sigma: f64| rng.next_gaussian() * sigma;
        let finger_offsets_mm =
            std::array::from_fn(|_| [g(model.finger_sigma_m) * 1e3, g(model.finger_sigma_m) * 1e3]);
        let object_offset_mm = [g(model.object_sigma_m) * 1e3, g(model.object_sigma_m) * 1e3];
        let object_rotation_deg = g(model.object_sigma_rad).to_degrees();
        let camera_offset_mm = [g(model.camera_sigma_m) * 1e3, g(model.camera_sigma_m) * 1e3];
        let camera_rotation_deg = g(model.camera_sigma_rad).to_degrees();
        Self {
            finger_offsets_mm,
            object_offset_mm,
            object_rotation_deg,
            camera_offset_mm,
            camera_rotation_deg,
        }
    }

    /// The finger offsets in metres.
    pub fn finger_offsets_m(&self) -> [Vector2<f64>; FINGER_COUNT] {
        self.finger_offsets_mm
            .map(|o| Vector2::new(o[0] * 1e-3, o[1] * 1e-3))
    }

    /// Whether the object moved after the frame.
    pub fn moves_object(&self) -> bool {
        self.object_offset_mm != [0.0; 2] || self.object_rotation_deg != 0.0
    }

    /// The object's true pose when it is grasped: `pose` displaced and turned about the
    /// object's centroid `centroid_in_world`.
    pub fn displaced_object_pose(&self, pose: &Pose2, centroid_in_world: Point2<f64>) -> Pose2 {
        let d = Vector2::new(self.object_offset_mm[0], self.object_offset_mm[1]) * 1e-3;
        let a = self.object_rotation_deg.to_radians();
        let (s, c) = a.sin_cos();
        let r = pose.translation - centroid_in_world.coords;
        let rotated = Vector2::new(c * r.x - s * r.y, s * r.x + c * r.y);
        Pose2::new(rotated + centroid_in_world.coords + d, pose.angle_rad + a)
    }
}

/// The camera's pre-grasp frame with what is needed to read it as object coverage.
pub struct VisualReference<'a> {
    /// The frame (8-bit grey).
    pub frame: &'a image::GrayImage,
    /// The nominal (planner's) world ↔ pixel mapping.
    pub mapping: PixelMapping,
    /// Grey level of the table.
    pub background_grey: f64,
    /// Grey level of the object.
    pub object_grey: f64,
}

impl<'a> VisualReference<'a> {
    /// The reference of a frame rendered with `model`'s camera.
    pub fn new(model: &Model, frame: &'a image::GrayImage) -> Self {
        let i = model.camera.intensities;
        Self {
            frame,
            mapping: model.camera.nominal_mapping(),
            background_grey: f64::from(i.background),
            object_grey: f64::from(i.object),
        }
    }

    /// Object coverage at continuous pixel coordinates (bilinear; the table outside).
    fn coverage(&self, q_px: Point2<f64>) -> f64 {
        let (w, h) = (self.frame.width() as i64, self.frame.height() as i64);
        // Pixel (i, j) covers [i, i + 1) x [j, j + 1): its centre is at + 0.5.
        let x = q_px.x - 0.5;
        let y = q_px.y - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let raw = self.frame.as_raw();
        let at = |i: i64, j: i64| -> f64 {
            if i < 0 || j < 0 || i >= w || j >= h {
                self.background_grey
            } else {
                f64::from(raw[(j * w + i) as usize])
            }
        };
        let (i, j) = (x0 as i64, y0 as i64);
        let g = (at(i, j) * (1.0 - fx) + at(i + 1, j) * fx) * (1.0 - fy)
            + (at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx) * fy;
        ((g - self.background_grey) / (self.object_grey - self.background_grey)).clamp(0.0, 1.0)
    }
}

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

/// Reusable matching state: the matcher, G_e, coder and every buffer, planned once.
pub struct TouchMatcher {
    params: MatchParams,
    matcher: Matcher,
    grasp_error: GraspError,
    encoder: JpegEncoder,
    decoder: JpegDecoder,
    law_weight: Vec<f64>,
    pitch_m: f64,
    reference: Vec<u8>,
    window: Vec<u8>,
    scratch: Vec<f64>,
    loaded: Vec<f64>,
    coded: Vec<u8>,
    decoded: Vec<i16>,
    offset_plane: Vec<u8>,
    decoded_plane: Vec<u8>,
    coefficients: Vec<i16>,
    costs: Vec<u32>,
    max_remeasures: usize,
    /// Wall time spent matching (reference, window, search, G_e) and coding, seconds.
    match_s: f64,
    coding_s: f64,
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

impl TouchMatcher {
    /// Plans the matcher for the hand's pads (square, validated with the scene) and the
    /// scene's `[closed_loop]` parameters.
    pub fn new(model: &Model) -> Result<Self, ClosedLoopError> {
        let tm = &model.hand.model.tactile;
        let cl = &model.closed_loop;
        let params = MatchParams {
            block_size_px: tm.rows,
            search_range_px: cl.search_range_px,
            ..MatchParams::default()
        };
        let matcher = Matcher::new(params)?;
        let pitch_m = tm.pitch_u_m();
        let grasp_error = GraspError::new(params, pitch_m)?;
        let n = params.block_size_px;
        let w = params.window_size_px();
        let blocks = n.div_ceil(8) * n.div_ceil(8);
        Ok(Self {
            params,
            matcher,
            grasp_error,
            encoder: JpegEncoder::new(cl.coding_quality)?,
            decoder: JpegDecoder::new(),
            law_weight: PadRasterizer::new(tm).law_weights().to_vec(),
            pitch_m,
            reference: vec![0; n * n],
            window: vec![0; w * w],
            scratch: Vec::with_capacity(n * n),
            loaded: Vec::with_capacity(n * n),
            coded: Vec::with_capacity(2048),
            decoded: Vec::with_capacity(n * n),
            offset_plane: vec![0; n * n],
            decoded_plane: vec![0; n * n],
            coefficients: vec![0; blocks * 64],
            costs: Vec::with_capacity(params.shifts() * params.shifts()),
            max_remeasures: cl.max_remeasures,
            match_s: 0.0,
            coding_s: 0.0,
        })
    }

    /// The tactile frame as object coverage, 0..255. Returns false for a frame without load.
    fn load_reference(&mut self, frame: &TactileFrame) -> bool {
        // Flat-field the layer's dome: q = p / w is coverage times the pad's common scale.
        self.scratch.clear();
        let mut q_max = 0.0f64;
        for (&p, &w) in frame.pressure_pa.iter().zip(&self.law_weight) {
            let q = if w > 0.0 { (p / w).max(0.0) } else { 0.0 };
            q_max = q_max.max(q);
            self.scratch.push(q);
        }
        if !(q_max > 0.0 && q_max.is_finite()) {
            return false;
        }
        // The scale: the median of the loaded half (fully covered tactels all read it;
        // partly covered and noisy ones scatter around it).
        self.loaded.clear();
        self.loaded
            .extend(self.scratch.iter().copied().filter(|&q| q >= 0.5 * q_max));
        let mid = self.loaded.len() / 2;
        let (_, &mut scale, _) = self.loaded.select_nth_unstable_by(mid, f64::total_cmp);
        let n = self.reference.len();
        for (r, &q) in self.reference.iter_mut().zip(&self.scratch[..n]) {
            *r = (255.0 * q / scale).round().clamp(0.0, 255.0) as u8;
        }
        true
    }

    /// Whether the reference's columns differ by at least two fully covered tactels: a
    /// vertex (or the object's end) in the pad, not a straight edge across it.
    fn reference_varies_along_u(&self) -> bool {
        let n = self.params.block_size_px;
        let (mut lo, mut hi) = (u32::MAX, 0u32);
        for c in 0..n {
            let sum: u32 = (0..n).map(|r| u32::from(self.reference[r * n + c])).sum();
            lo = lo.min(sum);
            hi = hi.max(sum);
        }
        hi - lo >= 2 * 255
    }

    /// Resamples the camera on the window grid of a pad at `pad_in_world`, its centre moved
    /// by `shift_px` tactels (pad axes).
    fn load_window(&mut self, visual: &VisualReference, pad_in_world: &Pose2, shift_px: [i32; 2]) {
        let w = self.params.window_size_px();
        let half = 0.5 * w as f64;
        for r in 0..w {
            let v = (r as f64 + 0.5 - half + f64::from(shift_px[1])) * self.pitch_m;
            for c in 0..w {
                let u = (c as f64 + 0.5 - half + f64::from(shift_px[0])) * self.pitch_m;
                let p = pad_in_world.transform_point(Point2::new(u, v));
                let cov = visual.coverage(visual.mapping.world_to_px(p));
                self.window[r * w + c] = (255.0 * cov).round() as u8;
            }
        }
    }

    fn search(&mut self) -> Result<MatchResult, ClosedLoopError> {
        let n = self.params.block_size_px;
        let w = self.params.window_size_px();
        let reference = GrayView::packed(&self.reference, n, n)?;
        let window = GrayView::packed(&self.window, w, w)?;
        Ok(self.matcher.full_search(&reference, &window)?)
    }

    /// Matches `frame` (touching) against the camera at the believed pad pose, codes G_e,
    /// and returns the match (None for a frame without load). The buffers then hold this
    /// match's images for [`Self::snapshot`].
    ///
    /// `expected_in_world` is where the hand expected the contact (on the camera's
    /// contour): the window starts centred on it along the pad's normal, since a touch
    /// that came early or late tells the hand its depth error before any matching.
    pub fn measure(
        &mut self,
        frame: &TactileFrame,
        believed_pad_in_world: &Pose2,
        expected_in_world: Point2<f64>,
        visual: &VisualReference,
    ) -> Result<Option<TouchMatch>, ClosedLoopError> {
        let start = std::time::Instant::now();
        if !self.load_reference(frame) {
            self.match_s += start.elapsed().as_secs_f64();
            return Ok(None);
        }
        let p = self.params.search_range_px as i32;
        let lead = believed_pad_in_world.inverse_transform_point(expected_in_world);
        let mut shift = [0i32, (lead.y / self.pitch_m).round() as i32];
        let mut recentred = 0;
        let result = loop {
            self.load_window(visual, believed_pad_in_world, shift);
            let res = self.search()?;
            if !res.out_of_range || res.weak_match || recentred >= self.max_remeasures {
                break res;
            }
            // Re-centre along the axes whose minimum is on the border and determined.
            let mut moved = false;
            if res.on_border_x && !res.ambiguity.ambiguous_x {
                shift[0] += res.motion.dx_px.signum() * p;
                moved = true;
            }
            if res.on_border_y && !res.ambiguity.ambiguous_y {
                shift[1] += res.motion.dy_px.signum() * p;
                moved = true;
            }
            if !moved {
                break res;
            }
            recentred += 1;
        };
        self.costs.clear();
        self.costs
            .extend_from_slice(self.matcher.cost_surface().raw());
        let n = self.params.block_size_px;
        let w = self.params.window_size_px();
        let summary = {
            let reference = GrayView::packed(&self.reference, n, n)?;
            let window = GrayView::packed(&self.window, w, w)?;
            self.grasp_error.compute(&reference, &window, &result)?
        };
        let coded = std::time::Instant::now();
        self.match_s += (coded - start).as_secs_f64();
        let coding = self.code_error(summary.mean_abs)?;
        self.coding_s += coded.elapsed().as_secs_f64();
        let a = &result.ambiguity;
        // Along the pad's tangent the frame itself must show structure: a straight edge
        // reads the same in every column, and then only a bound can come out of the match
        // (the window's vertex on one side), which the cost surface does not flag.
        // An axis is undetermined when nothing is, or when it lies along the weak direction.
        let undetermined =
            |along: f64| a.all_ambiguous || (a.weak_direction_ambiguous && along > 0.5);
        let tangent_observable =
            !undetermined(a.weak_direction.x.abs()) && self.reference_varies_along_u();
        let normal_observable = !undetermined(a.weak_direction.y.abs());
        Ok(Some(TouchMatch {
            motion_px: [
                result.subpixel_px.x + f64::from(shift[0]),
                result.subpixel_px.y + f64::from(shift[1]),
            ],
            recentred,
            tangent_observable,
            normal_observable,
            weak: result.weak_match,
            out_of_range: result.out_of_range,
            mad: result.min_mad,
            coding,
        }))
    }

    /// DCT-codes the current G_e, decodes it, and measures the reconstruction.
    fn code_error(&mut self, mean_abs: f64) -> Result<CodingFigures, ClosedLoopError> {
        let n = self.params.block_size_px;
        let diff = self.grasp_error.difference();
        let stats = self
            .encoder
            .encode_signed_into(diff, n, n, &mut self.coded)?;
        self.decoder
            .decode_signed_into(&self.coded, &mut self.decoded)?;
        signed_to_offset_u8(diff, &mut self.offset_plane);
        signed_to_offset_u8(&self.decoded, &mut self.decoded_plane);
        let a = GrayView::packed(&self.offset_plane, n, n)?;
        let b = GrayView::packed(&self.decoded_plane, n, n)?;
        let psnr = psnr_db(&a, &b)?;
        // The quantized coefficients, for recordings (the same transform the coder ran).
        let blocks_x = n.div_ceil(8);
        for by in 0..n.div_ceil(8) {
            for bx in 0..blocks_x {
                let mut block = [0f32; 64];
                for y in 0..8 {
                    for x in 0..8 {
                        let (i, j) = ((bx * 8 + x).min(n - 1), (by * 8 + y).min(n - 1));
                        block[y * 8 + x] = f32::from(diff[j * n + i].clamp(-128, 127));
                    }
                }
                let k = by * blocks_x + bx;
                let out: &mut [i16; 64] = (&mut self.coefficients[k * 64..k * 64 + 64])
                    .try_into()
                    .expect("64 coefficients per block");
                self.encoder.transform_quantize(&mut block, out);
            }
        }
        Ok(CodingFigures {
            bits: stats.bits_per_frame,
            entropy_bits: stats.entropy_bytes * 8,
            psnr_db: psnr.is_finite().then_some(psnr),
            mean_abs_error: mean_abs,
        })
    }

    fn snapshot<'s>(
        &'s self,
        finger: usize,
        iteration: usize,
        time_s: f64,
        matched: &'s TouchMatch,
        estimated_error_mm: [f64; 2],
    ) -> MatchSnapshot<'s> {
        MatchSnapshot {
            finger,
            iteration,
            time_s,
            block_px: self.params.block_size_px,
            window_px: self.params.window_size_px(),
            reference: &self.reference,
            window: &self.window,
            costs: &self.costs,
            error: self.grasp_error.difference(),
            dct_coefficients: &self.coefficients,
            reconstruction: &self.decoded,
            matched,
            estimated_error_mm,
        }
    }

    /// The pixel (tactel) pitch, metres.
    pub fn pitch_m(&self) -> f64 {
        self.pitch_m
    }

    /// Wall time spent so far matching and coding, seconds: (match, coding).
    pub fn times_s(&self) -> (f64, f64) {
        (self.match_s, self.coding_s)
    }
}

/// (tangential, normal) components of `d` against a planned contact's frame.
pub(crate) fn in_contact_frame(d: Vector2<f64>, normal: Vector2<f64>) -> [f64; 2] {
    let tangent = Vector2::new(-normal.y, normal.x);
    [d.dot(&tangent), d.dot(&normal)]
}

/// The true positioning error of every finger now: actual contact (or, without contact,
/// the fingertip's point nearest the surface along the plan) minus the planned contact.
pub(crate) fn true_errors(
    ex: &Execution,
    planned: &[PlannedContact; FINGER_COUNT],
    r_tip: f64,
) -> [[f64; 2]; FINGER_COUNT] {
    std::array::from_fn(|i| {
        let c = ex.world.tip_contact(i);
        let actual = match c.point_in_world {
            Some(p) if c.touching => p,
            _ => ex.world.tip_in_world(i) + planned[i].normal * r_tip,
        };
        let d = actual - planned[i].contact_point(r_tip);
        let e = in_contact_frame(d, planned[i].normal);
        [e[0] * 1e3, e[1] * 1e3]
    })
}

/// The steps of each finger's correction, or the final report of a move that failed.
pub(crate) type CorrectionOutcome =
    Result<[Vec<CorrectionStep>; FINGER_COUNT], Box<super::HoldReport>>;

/// Where a finger can localise itself along its edge: a convex vertex of the visual
/// polygon at one end of the edge it touches.
#[derive(Debug, Clone, Copy)]
struct ProbeSite {
    vertex: Point2<f64>,
    /// Unit vector from the vertex along the edge towards the planned contact.
    inward: Vector2<f64>,
}

/// The convex ends of the visual edge under `contact` (inward normal `normal`), nearest
/// first: a probe there sees a vertex, which fixes the tangential offset that a straight
/// edge leaves undetermined. Reflex vertices are skipped (the fingertip would hit the
/// other edge).
fn probe_sites(polygon: &Polygon, contact: Point2<f64>, normal: Vector2<f64>) -> Vec<ProbeSite> {
    let v = polygon.vertices();
    let n = v.len();
    let mut best: Option<(f64, usize)> = None;
    for k in 0..n {
        let (a, b) = (v[k], v[(k + 1) % n]);
        let ab = b - a;
        let len = ab.norm();
        if len <= 0.0 || (ab / len).dot(&normal).abs() > 0.5 {
            continue;
        }
        let s = ((contact - a).dot(&ab) / (len * len)).clamp(0.0, 1.0);
        let d = (contact - (a + ab * s)).norm();
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, k));
        }
    }
    let Some((_, k)) = best else {
        return Vec::new();
    };
    let convex = |j: usize| {
        let (p, q, r) = (v[(j + n - 1) % n], v[j], v[(j + 1) % n]);
        let (e1, e2) = (q - p, r - q);
        e1.x * e2.y - e1.y * e2.x > 0.0
    };
    let (a, b) = (k, (k + 1) % n);
    let mut sites: Vec<ProbeSite> = [(a, b), (b, a)]
        .into_iter()
        .filter(|&(j, _)| convex(j))
        .map(|(j, other)| ProbeSite {
            vertex: v[j],
            inward: (v[other] - v[j]).normalize(),
        })
        .collect();
    sites.sort_by(|x, y| {
        (x.vertex - contact)
            .norm()
            .total_cmp(&(y.vertex - contact).norm())
    });
    sites
}

/// `step` with the target of the move that follows it.
fn with_next(mut step: CorrectionStep, next: Next) -> CorrectionStep {
    if let Next::Correct(along) = next {
        step.next_target_mm = Some(along * 1e3);
    }
    step
}

/// What a finger does next in the correction.
#[derive(Debug, Clone, Copy)]
enum Next {
    /// Nothing more: within the margin, or nothing more to learn.
    Done,
    /// Move to the planned contact shifted this far along its tangent (metres) and touch.
    Correct(f64),
    /// Touch at the probe site, this far from the vertex along the edge (metres), on
    /// this attempt.
    Probe(ProbeSite, f64, usize),
}

/// What one touch's match says about a finger's calibration offset (the fingertip's
/// actual place less its believed place), where the match determines it.
#[derive(Debug, Clone, Copy, Default)]
struct Offsets {
    /// Along the planned contact's tangent, metres.
    tangential: Option<f64>,
    /// Along its inward normal, metres.
    normal: Option<f64>,
    /// The contact's normal (the pad's axis) is turned from the planned one: the fingertip
    /// touched a vertex, not the edge's face.
    on_vertex: bool,
}

/// A contact normal more than this far from the planned one is not on the planned face.
const FACE_TOLERANCE_RAD: f64 = 0.17;

/// Runs the tactile correction on a world whose fingers all touch the object (each
/// sampled at its touch): the steps of each finger, or the final report when a move
/// fails. The outer error is a matcher or coder failure (not a trial outcome).
///
/// Per finger: the frame at its touch is matched at the planned contact; the motion
/// vector is the fingertip's offset from where its kinematics put it. When the match
/// determines the tangential offset, the finger moves to cancel it (measured again, up to
/// `max_iterations` moves) while the residual exceeds the margin. When it does not (a
/// straight edge), the finger probes the nearest convex vertex of its edge in the camera's
/// polygon: it touches `probe_inset` from it, where the match determines both components.
/// A probe that does not see the vertex steps `probe_step` closer; one that finds no
/// surface (the finger is beyond the vertex) steps back by twice that; up to
/// `probe_attempts` touches. The offset along the edge found at the vertex is the same at
/// the planned contact, so the finger then goes there corrected. Every new target keeps
/// the finger's measured depth along the normal, so that its approach never starts inside
/// the object. Fingers back off the surface while others move, so that the object is not
/// pushed around, and all touch again before the squeeze.
#[allow(clippy::too_many_arguments)]
pub(crate) fn correct(
    ex: &mut Execution,
    planned: &[PlannedContact; FINGER_COUNT],
    visual: &VisualReference,
    polygon: Option<&Polygon>,
    matcher: &mut TouchMatcher,
    params: &ClosedLoopParams,
    r_tip: f64,
    observer: &mut dyn TrialObserver,
) -> Result<CorrectionOutcome, ClosedLoopError> {
    let mut steps: [Vec<CorrectionStep>; FINGER_COUNT] = Default::default();
    let tangent = |i: usize| Vector2::new(-planned[i].normal.y, planned[i].normal.x);

    // What the frame at finger i's last touch says. `contour_tip` is the fingertip centre
    // at which the touch's target contact lies on the camera's contour; the error reported
    // is the estimated fingertip's against it.
    let mut measure = |ex: &Execution,
                       i: usize,
                       iteration: usize,
                       site: TouchSite,
                       contour_tip: Point2<f64>,
                       observer: &mut dyn TrialObserver|
     -> Result<(CorrectionStep, Offsets), ClosedLoopError> {
        let believed_tip = ex.touched_tip(i);
        let frame = ex.touch_frame(i).filter(|f| f.touching);
        let Some(frame) = frame else {
            let step = CorrectionStep {
                time_s: ex.world.time_s,
                site,
                matched: None,
                estimated_error_mm: [0.0; 2],
                next_target_mm: None,
            };
            return Ok((step, Offsets::default()));
        };
        // Where the hand believes its pad is: the physical pad (its place on the fingertip
        // is sensed) less the calibration offset its kinematics do not know about.
        let pad = frame.world_from_pad;
        let believed_pad = Pose2::new(pad.translation - ex.offset_m(i), pad.angle_rad);
        let expected = contour_tip + planned[i].normal * r_tip;
        let matched = matcher.measure(frame, &believed_pad, expected, visual)?;
        let n = planned[i].normal;
        let mut offset = Vector2::zeros();
        let mut found = Offsets::default();
        let pad_normal = believed_pad.transform_vector(Vector2::y());
        found.on_vertex = pad_normal.dot(&n) < FACE_TOLERANCE_RAD.cos();
        if let Some(m) = matched.as_ref().filter(|_| !found.on_vertex) {
            let du = if m.tangent_observable {
                m.motion_px[0]
            } else {
                0.0
            };
            let dv = if m.normal_observable {
                m.motion_px[1]
            } else {
                0.0
            };
            offset = believed_pad.transform_vector(Vector2::new(du, dv) * matcher.pitch_m());
            let e = in_contact_frame(offset, n);
            // A weak match explains little; one still on the window's border after the
            // re-centrings may have its true minimum outside: neither is used.
            if !m.weak && !m.out_of_range {
                found.tangential = m.tangent_observable.then_some(e[0]);
                found.normal = m.normal_observable.then_some(e[1]);
            }
        }
        let err = in_contact_frame(believed_tip + offset - contour_tip, n);
        let step = CorrectionStep {
            time_s: frame.time_s,
            site,
            matched,
            estimated_error_mm: [err[0] * 1e3, err[1] * 1e3],
            next_target_mm: None,
        };
        if let Some(m) = &step.matched {
            observer.on_match(&matcher.snapshot(
                i,
                iteration,
                frame.time_s,
                m,
                step.estimated_error_mm,
            ));
        }
        Ok((step, found))
    };

    // The believed depth along the normal at which each finger meets the surface: where it
    // touched at the planned contact, then the match's normal offset whenever determined.
    let mut depth: [f64; FINGER_COUNT] = std::array::from_fn(|i| {
        (ex.touched_tip(i) - planned[i].tip_at_contact).dot(&planned[i].normal)
    });
    // A target `along` the tangent from the planned contact (on the contour) and its
    // fingertip at the finger's depth.
    let target = |i: usize, along: f64, depth: f64| PlannedContact {
        tip_at_contact: planned[i].tip_at_contact + tangent(i) * along + planned[i].normal * depth,
        normal: planned[i].normal,
    };
    let along_of =
        |i: usize, p: Point2<f64>| (p - planned[i].contact_point(r_tip)).dot(&tangent(i));
    // Each finger's current aim along the tangent, and where it goes for the squeeze.
    let mut aim_along = [0.0f64; FINGER_COUNT];
    let mut goal_along = [0.0f64; FINGER_COUNT];
    let mut moves = [0usize; FINGER_COUNT];
    let mut next = [Next::Done; FINGER_COUNT];
    let decide_at_contact = |aim: f64, found: &Offsets, moves: usize| -> Next {
        match found.tangential {
            // The residual against the plan: where the fingertip is (aim + offset).
            Some(e) if (aim + e).abs() > params.margin_m && moves < params.max_iterations => {
                Next::Correct(-e)
            }
            _ => Next::Done,
        }
    };

    for i in 0..FINGER_COUNT {
        let (step, found) = measure(
            ex,
            i,
            0,
            TouchSite::Planned,
            planned[i].tip_at_contact,
            observer,
        )?;
        if let Some(e_n) = found.normal {
            depth[i] = -e_n;
        }
        next[i] = if found.tangential.is_some() {
            decide_at_contact(0.0, &found, 0)
        } else if step.matched.is_some() && params.probe_attempts > 0 {
            // The nearest convex end of the edge whose probe the finger can reach.
            let sites = polygon.map_or_else(Vec::new, |p| {
                probe_sites(p, planned[i].contact_point(r_tip), planned[i].normal)
            });
            sites
                .into_iter()
                .find(|site| {
                    let q = site.vertex + site.inward * params.probe_inset_m;
                    ex.can_move_to(i, &target(i, along_of(i, q), depth[i]), params.retract_m)
                })
                .map_or(Next::Done, |site| {
                    Next::Probe(site, params.probe_inset_m, 0)
                })
        } else {
            Next::Done
        };
        steps[i].push(with_next(step, next[i]));
    }

    let mut any_moved = false;
    for round in 1..=(params.max_iterations + params.probe_attempts) {
        let mut targets: [Option<PlannedContact>; FINGER_COUNT] = [None; FINGER_COUNT];
        for i in 0..FINGER_COUNT {
            let along = match next[i] {
                Next::Done => continue,
                Next::Correct(along) => {
                    // A correction the finger cannot follow is not commanded: back to the
                    // plan, or, when even that path is out of reach, stay.
                    if ex.can_move_to(i, &target(i, along, depth[i]), params.retract_m) {
                        along
                    } else if ex.can_move_to(i, &target(i, 0.0, depth[i]), params.retract_m) {
                        0.0
                    } else {
                        next[i] = Next::Done;
                        continue;
                    }
                }
                Next::Probe(site, inset, _) => {
                    let along = along_of(i, site.vertex + site.inward * inset);
                    if !ex.can_move_to(i, &target(i, along, depth[i]), params.retract_m) {
                        // Out of the finger's workspace: no probe there; back to the plan.
                        next[i] = Next::Correct(0.0);
                        0.0
                    } else {
                        along
                    }
                }
            };
            aim_along[i] = along;
            targets[i] = Some(target(i, along, depth[i]));
        }
        if targets.iter().all(Option::is_none) {
            break;
        }
        if !any_moved {
            // Everyone lets go of the surface first: a finger pressing alone would push
            // the object across the table while the others move.
            if let Err(report) = ex.back_off([true; FINGER_COUNT], params.retract_m, observer) {
                return Ok(Err(report));
            }
            any_moved = true;
        }
        let touched = match ex.move_to_touch(targets, params.retract_m, false, observer) {
            Ok(t) => t,
            Err(report) => return Ok(Err(report)),
        };
        for i in 0..FINGER_COUNT {
            if targets[i].is_none() {
                continue;
            }
            let probing = matches!(next[i], Next::Probe(..));
            if !touched[i] {
                next[i] = match next[i] {
                    // No surface: the fingertip is beyond the vertex; step back.
                    Next::Probe(site, inset, attempt) if attempt + 1 < params.probe_attempts => {
                        Next::Probe(site, inset + 2.0 * params.probe_step_m, attempt + 1)
                    }
                    // The squeeze goes to the last goal, and the final approach decides.
                    _ => Next::Done,
                };
                continue;
            }
            let site = if probing {
                TouchSite::Probe
            } else {
                TouchSite::Corrected
            };
            let contour_tip = target(i, aim_along[i], 0.0).tip_at_contact;
            let (step, found) = measure(ex, i, round, site, contour_tip, observer)?;
            if let Some(e_n) = found.normal {
                depth[i] = -e_n;
            }
            next[i] = match (next[i], found.tangential) {
                (Next::Correct(_), Some(_)) => {
                    moves[i] += 1;
                    goal_along[i] = aim_along[i];
                    decide_at_contact(aim_along[i], &found, moves[i])
                }
                (Next::Correct(_), None) => {
                    goal_along[i] = aim_along[i];
                    Next::Done
                }
                // The offset along the edge, seen at the vertex, is the same at the planned
                // contact.
                (Next::Probe(..), Some(e)) if e.abs() > params.margin_m => Next::Correct(-e),
                (Next::Probe(..), Some(_)) => Next::Correct(0.0),
                // On the vertex itself: the fingertip is past the probe point; step back.
                (Next::Probe(site, inset, attempt), None)
                    if found.on_vertex && attempt + 1 < params.probe_attempts =>
                {
                    Next::Probe(site, inset + params.probe_step_m, attempt + 1)
                }
                // The vertex is out of the pad: the fingertip is further from it; step closer.
                (Next::Probe(site, inset, attempt), None)
                    if attempt + 1 < params.probe_attempts =>
                {
                    Next::Probe(site, inset - params.probe_step_m, attempt + 1)
                }
                (Next::Probe(..), None) => Next::Correct(0.0),
                (Next::Done, _) => Next::Done,
            };
            if let Next::Correct(along) = next[i] {
                goal_along[i] = along;
            }
            steps[i].push(with_next(step, next[i]));
        }
        if let Err(report) = ex.back_off(touched, params.retract_m, observer) {
            return Ok(Err(report));
        }
    }
    if any_moved {
        // Every finger touches again at its final target: the goal, else the plan, else
        // where it last touched, whichever path it can follow.
        let targets = std::array::from_fn(|i| {
            let goal = target(i, goal_along[i], depth[i]);
            let plan = target(i, 0.0, depth[i]);
            Some(if ex.can_move_to(i, &goal, params.retract_m) {
                goal
            } else if ex.can_move_to(i, &plan, params.retract_m) {
                plan
            } else {
                target(
                    i,
                    along_of(i, ex.touched_tip(i) + planned[i].normal * r_tip),
                    depth[i],
                )
            })
        });
        if let Err(report) = ex.move_to_touch(targets, params.retract_m, true, observer) {
            return Ok(Err(report));
        }
    }
    Ok(Ok(steps))
}
