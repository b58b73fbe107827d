//! Rerun recordings of a trial (`.rrd`), stage by stage.
//!
//! Recording sits behind [`Recorder`], an extension of [`TrialObserver`] with the
//! once-per-trial hooks; tests and batches use [`NoObserver`] (every hook a no-op, so they
//! pay nothing). [`RerunRecorder`] logs into a [`rerun::RecordingStream`] (a file from
//! [`RerunRecorder::to_file`], or any stream, e.g. in memory).
//!
//! # Entity paths
//!
//! | path | what | when |
//! |---|---|---|
//! | `world/object` | object polygon at its pose (closed line strip); `world/object/com` | every k-th step |
//! | `world/hand/palm` | the palm's outline through the finger bases (the palm is kinematic and collider-free) | every k-th step |
//! | `world/hand/f{1,2,3}/links` | joint chain from the simulated link bodies, base → fingertip centre | every k-th step |
//! | `world/hand/f{1,2,3}/tip` | fingertip disk (circle of radius f_r) | every k-th step |
//! | `world/contacts/points`, `world/contacts/forces` | contact points, force on the object (arrows, [`FORCE_ARROW_M_PER_N`]) | every k-th step |
//! | `trial/contact_force_n/f{1,2,3}` | normal force per fingertip, N | every k-th step |
//! | `trial/drift_mm`, `trial/drift_deg` | object pose relative to the palm since the lift | every k-th step from the lift |
//! | `trial/phase` | 0 approach, 1 squeeze, 2 settle, 3 disturb | every k-th step |
//! | `trial/summary` | the outcome as text, final figures | at the end of the trial |
//! | `camera/frame` | the camera frame (8-bit grey, pixel space); `camera/frame/{contour,vertices}` the features over it, pixels | once, t = 0 |
//! | `vision/contour`, `vision/vertices`, `vision/segments`, `vision/normals`, `vision/com` | visual features V, world metres | once, t = 0 |
//! | `planner/regions` | grasp regions | once, t = 0 |
//! | `planner/grasps/g{k}/{contacts,cones,focus,ball}` | the best [`GRASPS_SHOWN`] grasps of G_b (k = 0 is the one a trial without a scene grasp executes): contacts, friction cones as wedges, focus point F and the ball of radius R | once, t = 0 |
//! | `planner/executed/{contacts,cones}` | the scene's own grasp, when it gives one (that is what the trial executes) | once, t = 0 |
//!
//! Timelines: `sim_time` (a duration, the world's simulated seconds) and `step` (physics
//! steps). The once-per-trial stages are logged at t = 0 and step 0, so the viewer shows
//! them for the whole trial.
//!
//! # Axes
//!
//! rerun's 2D view has x right and y down. The world (and vision and planner, which are in
//! world metres) is y up, so every world point is logged as (x, −y): the viewer shows the
//! scene as a person looking at the table from above with y up sees it (a view-coordinates
//! annotation does not exist for 2D views in rerun 0.36). Hover read-outs therefore show
//! −y. The camera frame stays in pixel space (rows down, as rendered); the camera maps
//! world +y to rows going down, so the frame appears mirrored top-to-bottom relative to
//! the world view.
//!
//! Not recorded, because a trial does not produce them yet: tactile frames (`tactile/…`,
//! no tactile stage), MAD cost surfaces and motion vectors (`matcher/…`) and DCT blocks
//! (`coding/…`) — those modules exist but the trial does not run them (no closed loop) —
//! and positioning error before/after correction. New stages add a hook to [`Recorder`].

use std::path::Path;

use nalgebra::{Point2, Vector2};
use rerun::RecordingStream;

use crate::model::{FINGER_COUNT, Model};
use crate::trial::{
    CameraPlan, MatchSnapshot, NoObserver, Phase, TrialError, TrialObserver, TrialResult,
};
use crate::world::World;

/// Length of a force arrow per newton, metres (4 N → 20 mm, half the default box).
pub const FORCE_ARROW_M_PER_N: f64 = 0.005;

/// How many of the best grasps get cones, focus and ball drawn.
pub const GRASPS_SHOWN: usize = 4;

/// Why a recording failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The recording stream could not be created or refused a message.
    #[error("rerun: {0}")]
    Stream(#[from] rerun::RecordingStreamError),
    /// Flushing the recording to its sink failed.
    #[error("rerun flush: {0}")]
    Flush(#[from] rerun::sink::SinkFlushError),
    /// The trial could not be run.
    #[error(transparent)]
    Trial(#[from] TrialError),
    /// `every_k_steps` was zero.
    #[error("record every k-th step needs k >= 1")]
    ZeroStride,
}

/// A trial observer that also sees the once-per-trial stages.
///
/// Every hook defaults to doing nothing, so [`NoObserver`] is a free `Recorder`.
pub trait Recorder: TrialObserver {
    /// The trial's result, after its last step.
    fn on_result(&mut self, _result: &TrialResult) {}
}

impl Recorder for NoObserver {}

/// Options of a [`RerunRecorder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordOptions {
    /// Log the world every k-th physics step (phase changes are always logged).
    pub every_k_steps: u64,
}

impl Default for RecordOptions {
    /// Every 5th step: 100 frames per simulated second at the default 2 ms step, smooth
    /// in the viewer. Measured on the default trial (3700 steps, ~90 ms; `tests/record.rs`,
    /// `benches/record.rs`): every 5th step adds about 7–18 % of the trial's time and a
    /// 0.6 MB file, every step about 18–28 % and 2.3 MB.
    fn default() -> Self {
        Self { every_k_steps: 5 }
    }
}

/// Counts of what a recorder logged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RecordStats {
    /// Physics steps seen.
    pub steps_seen: u64,
    /// Steps whose world state was logged.
    pub steps_logged: u64,
}

/// The per-step world state, buffered as columns and sent as one chunk per entity
/// (`send_columns`): a per-step `log` call costs microseconds of serialisation and
/// batching each, which made row-by-row logging cost several times the trial itself
/// (measured: 8x the trial's wall time at every step, 2.3x at every 5th step).
#[derive(Default)]
struct StepColumns {
    time_s: Vec<f64>,
    step: Vec<i64>,
    phase: Vec<f64>,
    /// Closed object outline, `object_len` points per row.
    object: Vec<[f32; 2]>,
    object_len: usize,
    com: Vec<[f32; 2]>,
    /// Closed palm outline, `palm_len` points per row.
    palm: Vec<[f32; 2]>,
    palm_len: usize,
    /// Base → fingertip centre, `links_len[i]` points per row.
    links: [Vec<[f32; 2]>; FINGER_COUNT],
    links_len: [usize; FINGER_COUNT],
    tips: [Vec<[f32; 2]>; FINGER_COUNT],
    force_n: [Vec<f64>; FINGER_COUNT],
    /// Contact points and force arrows of all fingers, `contact_counts` per row.
    contact_points: Vec<[f32; 2]>,
    contact_vectors: Vec<[f32; 2]>,
    contact_counts: Vec<usize>,
    /// Drift rows exist from the lift on only.
    drift_time_s: Vec<f64>,
    drift_step: Vec<i64>,
    drift_mm: Vec<f64>,
    drift_deg: Vec<f64>,
    /// Tactile samples (the pads' own 10 Hz clock): peak pressure and total force.
    tactile_time_s: Vec<f64>,
    tactile_step: Vec<i64>,
    tactile_peak_pa: [Vec<f64>; FINGER_COUNT],
    tactile_force_n: [Vec<f64>; FINGER_COUNT],
    /// Tactile images (grey levels, row-major) per finger, one per sample.
    tactile_frames: [Vec<Vec<u8>>; FINGER_COUNT],
    tactile_size: [u32; 2],
}

/// Logs a trial into a rerun recording stream.
pub struct RerunRecorder {
    rec: RecordingStream,
    every: u64,
    fingertip_radius_m: f32,
    last_phase: Option<Phase>,
    /// Object centre of mass in the palm frame and relative angle at the lift.
    lift_reference: Option<(Point2<f64>, f64)>,
    /// Object polygon in its body frame.
    object_body: Vec<Point2<f64>>,
    stats: RecordStats,
    first_error: Option<rerun::RecordingStreamError>,
    columns: StepColumns,
    /// The fingertip pads, sampled at their own frame rate and logged as images.
    tactile: Option<crate::tactile::TactileSensor>,
    /// Scratch for one tactile image (grey levels), reused.
    tactile_pixels: Vec<u8>,
    /// The last physics step seen (matches are logged between steps).
    last_step: u64,
}

/// World point (metres, y up) to the viewer's 2D space (metres, y down).
fn view(p: Point2<f64>) -> [f32; 2] {
    [p.x as f32, -p.y as f32]
}

/// World vector to the viewer's 2D space.
fn view_vec(v: Vector2<f64>) -> [f32; 2] {
    [v.x as f32, -v.y as f32]
}

fn phase_index(p: Phase) -> f64 {
    match p {
        Phase::Approach => 0.0,
        Phase::Squeeze => 1.0,
        Phase::Settle => 2.0,
        Phase::Disturb => 3.0,
    }
}

const FINGER_PATHS: [&str; FINGER_COUNT] = ["f1", "f2", "f3"];
const FINGER_COLORS: [[u8; 3]; FINGER_COUNT] = [[230, 80, 60], [60, 160, 230], [90, 200, 90]];

fn color(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

/// A friction cone as a wedge: side, apex at the contact, side; the sides at ± the
/// friction half-angle about the inward normal, `side_m` long.
fn cone_wedge(c: &crate::planner::Contact, half_angle_rad: f64, side_m: f64) -> [[f32; 2]; 3] {
    let n = c.inward_normal;
    let rot = |a: f64| {
        let (s, co) = a.sin_cos();
        Vector2::new(co * n.x - s * n.y, s * n.x + co * n.y)
    };
    [
        view(c.point + rot(half_angle_rad) * side_m),
        view(c.point),
        view(c.point + rot(-half_angle_rad) * side_m),
    ]
}

/// Splits a flat point buffer into rows of `len` points (one strip per row).
fn strips(flat: &[[f32; 2]], len: usize) -> impl Iterator<Item = &[[f32; 2]]> {
    flat.chunks_exact(len.max(1))
}

impl RerunRecorder {
    /// A recorder logging into `rec`.
    pub fn new(
        rec: RecordingStream,
        model: &Model,
        options: RecordOptions,
    ) -> Result<Self, RecordError> {
        if options.every_k_steps == 0 {
            return Err(RecordError::ZeroStride);
        }
        let r = Self {
            rec,
            every: options.every_k_steps,
            fingertip_radius_m: model.hand.model.fingertip_radius_m as f32,
            last_phase: None,
            lift_reference: None,
            object_body: model.object.asset.polygon.vertices().to_vec(),
            stats: RecordStats::default(),
            first_error: None,
            columns: StepColumns::default(),
            // A hand whose tactile model is invalid records without pads (the model
            // validates it when loading, so this is not expected).
            tactile: crate::tactile::TactileSensor::from_model(model).ok(),
            tactile_pixels: Vec::new(),
            last_step: 0,
        };
        r.log_styles()?;
        Ok(r)
    }

    /// A recorder writing the `.rrd` file at `path` (application id `grasplab`).
    pub fn to_file(
        path: &Path,
        model: &Model,
        options: RecordOptions,
    ) -> Result<Self, RecordError> {
        let rec = rerun::RecordingStreamBuilder::new("grasplab").save(path)?;
        Self::new(rec, model, options)
    }

    /// What has been logged so far.
    pub fn stats(&self) -> RecordStats {
        self.stats
    }

    /// The underlying stream.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Sends the buffered steps, flushes everything to the sink, and reports the first
    /// error any hook met.
    pub fn finish(mut self) -> Result<RecordStats, RecordError> {
        let r = self.send_step_columns();
        self.keep(r);
        if let Some(e) = self.first_error.take() {
            return Err(e.into());
        }
        self.rec.flush_blocking()?;
        Ok(self.stats)
    }

    fn keep(&mut self, r: rerun::RecordingStreamResult<()>) {
        if let Err(e) = r
            && self.first_error.is_none()
        {
            self.first_error = Some(e);
        }
    }

    /// Logs each pad's frame as a grey image (full scale = the frame's peak pressure, so
    /// the pattern shows at any squeeze) with the peak and total force as scalars. Pads
    /// sample at 10 Hz, so this runs about 74 times in a default trial.
    fn log_tactile(
        &mut self,
        sensor: &crate::tactile::TactileSensor,
        world: &World,
    ) -> Result<(), rerun::RecordingStreamError> {
        for (i, frame) in sensor.frames().iter().enumerate() {
            let peak = frame.pressure_pa.iter().cloned().fold(0.0, f64::max);
            self.tactile_pixels.clear();
            self.tactile_pixels
                .extend(frame.pressure_pa.iter().map(|&p| {
                    if peak > 0.0 {
                        (p / peak * 255.0).round().clamp(0.0, 255.0) as u8
                    } else {
                        0
                    }
                }));
            // Images, too, go out as one column per finger at the end (a log per image
            // cost about 50 µs, 15 % of a default trial).
            self.columns.tactile_frames[i].push(self.tactile_pixels.clone());
            self.columns.tactile_size = [frame.cols as u32, frame.rows as u32];
            let total: f64 = frame.pressure_pa.iter().sum::<f64>() * frame.tactel_area_m2;
            // Scalars go out as columns with the other buffered rows (cheaper than a log each).
            self.columns.tactile_peak_pa[i].push(peak);
            self.columns.tactile_force_n[i].push(total);
        }
        self.columns.tactile_time_s.push(world.time_s);
        self.columns.tactile_step.push(world.steps as i64);
        Ok(())
    }

    fn set_time(&self, t_s: f64, step: u64) {
        self.rec.set_duration_secs("sim_time", t_s);
        self.rec.set_time_sequence("step", step as i64);
    }

    /// Colours, radii and fingertip sizes: static, so the per-step columns carry
    /// positions only.
    fn log_styles(&self) -> rerun::RecordingStreamResult<()> {
        let rec = &self.rec;
        rec.log_static(
            "world/object",
            &rerun::LineStrips2D::update_fields().with_colors([color([200, 170, 60])]),
        )?;
        rec.log_static(
            "world/object/com",
            &rerun::Points2D::update_fields().with_radii([0.001f32]),
        )?;
        rec.log_static(
            "world/hand/palm",
            &rerun::LineStrips2D::update_fields().with_colors([color([150, 150, 150])]),
        )?;
        let r = self.fingertip_radius_m;
        for (name, c) in FINGER_PATHS.iter().zip(FINGER_COLORS) {
            rec.log_static(
                format!("world/hand/{name}/links"),
                &rerun::LineStrips2D::update_fields()
                    .with_radii([0.0008f32])
                    .with_colors([color(c)]),
            )?;
            rec.log_static(
                format!("world/hand/{name}/tip"),
                &rerun::Ellipses2D::update_fields()
                    .with_half_sizes([[r, r]])
                    .with_colors([color(c)]),
            )?;
        }
        rec.log_static(
            "world/contacts/points",
            &rerun::Points2D::update_fields()
                .with_radii([0.0006f32])
                .with_colors([color([255, 255, 255])]),
        )?;
        rec.log_static(
            "world/contacts/forces",
            &rerun::Arrows2D::update_fields().with_colors([color([255, 60, 200])]),
        )
    }

    /// Appends the world's state to the step columns (no rerun call, no allocation once
    /// the buffers have grown).
    fn buffer_world(&mut self, world: &World, phase: Phase) {
        let c = &mut self.columns;
        c.time_s.push(world.time_s);
        c.step.push(world.steps as i64);
        c.phase.push(phase_index(phase));

        let pose = world.object_pose();
        let before = c.object.len();
        c.object.extend(
            self.object_body
                .iter()
                .map(|&p| view(pose.transform_point(p))),
        );
        c.object.push(c.object[before]);
        c.object_len = c.object.len() - before;
        c.com.push(view(world.object_com_in_world()));

        let before = c.palm.len();
        c.palm
            .extend(world.chains.iter().map(|ch| view(ch.base_in_world)));
        c.palm.push(c.palm[before]);
        c.palm_len = c.palm.len() - before;

        let mut touching = 0;
        for (i, fb) in world.fingers.iter().enumerate() {
            let tip = world.tip_in_world(i);
            let before = c.links[i].len();
            c.links[i].extend(fb.links.iter().map(|&h| {
                let t = world.physics.bodies[h].position().translation;
                [t.x, -t.y]
            }));
            c.links[i].push(view(tip));
            c.links_len[i] = c.links[i].len() - before;
            c.tips[i].push(view(tip));
            let contact = world.tip_contact(i);
            c.force_n[i].push(contact.normal_force_n);
            if let (true, Some(p)) = (contact.touching, contact.point_in_world) {
                c.contact_points.push(view(p));
                c.contact_vectors
                    .push(view_vec(contact.force_on_object_n * FORCE_ARROW_M_PER_N));
                touching += 1;
            }
        }
        c.contact_counts.push(touching);

        if let Some((com0, a0)) = self.lift_reference {
            let (com, a) = world.object_in_palm();
            c.drift_time_s.push(world.time_s);
            c.drift_step.push(world.steps as i64);
            c.drift_mm.push((com - com0).norm() * 1e3);
            c.drift_deg
                .push(crate::hand::wrap_angle(a - a0).abs().to_degrees());
        }
    }

    /// Sends the buffered step columns, one chunk per entity, and clears them.
    fn send_step_columns(&mut self) -> rerun::RecordingStreamResult<()> {
        let c = std::mem::take(&mut self.columns);
        let rec = &self.rec;
        if !c.tactile_time_s.is_empty() {
            let times = || {
                [
                    rerun::TimeColumn::new_duration_secs(
                        "sim_time",
                        c.tactile_time_s.iter().copied(),
                    ),
                    rerun::TimeColumn::new_sequence("step", c.tactile_step.iter().copied()),
                ]
            };
            let format = rerun::components::ImageFormat::from_color_model(
                c.tactile_size,
                rerun::datatypes::ColorModel::L,
                rerun::datatypes::ChannelDatatype::U8,
            );
            for (i, name) in FINGER_PATHS.iter().enumerate() {
                let n = c.tactile_frames[i].len();
                rec.send_columns(
                    format!("tactile/{name}/frame"),
                    times(),
                    rerun::Image::update_fields()
                        .with_many_buffer(c.tactile_frames[i].iter().cloned())
                        .with_many_format(std::iter::repeat_n(format, n))
                        .columns_of_unit_batches()?,
                )?;
                rec.send_columns(
                    format!("tactile/{name}/peak_pa"),
                    times(),
                    rerun::Scalars::new(c.tactile_peak_pa[i].iter().copied())
                        .columns_of_unit_batches()?,
                )?;
                rec.send_columns(
                    format!("tactile/{name}/force_n"),
                    times(),
                    rerun::Scalars::new(c.tactile_force_n[i].iter().copied())
                        .columns_of_unit_batches()?,
                )?;
            }
        }
        if c.time_s.is_empty() {
            return Ok(());
        }
        let rows = c.time_s.len();
        let times = || {
            [
                rerun::TimeColumn::new_duration_secs("sim_time", c.time_s.iter().copied()),
                rerun::TimeColumn::new_sequence("step", c.step.iter().copied()),
            ]
        };
        let ones = || std::iter::repeat_n(1usize, rows);
        rec.send_columns(
            "world/object",
            times(),
            rerun::LineStrips2D::update_fields()
                .with_strips(strips(&c.object, c.object_len))
                .columns(ones())?,
        )?;
        rec.send_columns(
            "world/object/com",
            times(),
            rerun::Points2D::update_fields()
                .with_positions(c.com.iter().copied())
                .columns_of_unit_batches()?,
        )?;
        rec.send_columns(
            "world/hand/palm",
            times(),
            rerun::LineStrips2D::update_fields()
                .with_strips(strips(&c.palm, c.palm_len))
                .columns(ones())?,
        )?;
        for (i, name) in FINGER_PATHS.iter().enumerate() {
            rec.send_columns(
                format!("world/hand/{name}/links"),
                times(),
                rerun::LineStrips2D::update_fields()
                    .with_strips(strips(&c.links[i], c.links_len[i]))
                    .columns(ones())?,
            )?;
            rec.send_columns(
                format!("world/hand/{name}/tip"),
                times(),
                rerun::Ellipses2D::update_fields()
                    .with_centers(c.tips[i].iter().copied())
                    .columns_of_unit_batches()?,
            )?;
            rec.send_columns(
                format!("trial/contact_force_n/{name}"),
                times(),
                rerun::Scalars::new(c.force_n[i].iter().copied()).columns_of_unit_batches()?,
            )?;
        }
        rec.send_columns(
            "world/contacts/points",
            times(),
            rerun::Points2D::update_fields()
                .with_positions(c.contact_points.iter().copied())
                .columns(c.contact_counts.iter().copied())?,
        )?;
        rec.send_columns(
            "world/contacts/forces",
            times(),
            rerun::Arrows2D::update_fields()
                .with_vectors(c.contact_vectors.iter().copied())
                .with_origins(c.contact_points.iter().copied())
                .columns(c.contact_counts.iter().copied())?,
        )?;
        rec.send_columns(
            "trial/phase",
            times(),
            rerun::Scalars::new(c.phase.iter().copied()).columns_of_unit_batches()?,
        )?;
        if !c.drift_time_s.is_empty() {
            let drift_times = || {
                [
                    rerun::TimeColumn::new_duration_secs(
                        "sim_time",
                        c.drift_time_s.iter().copied(),
                    ),
                    rerun::TimeColumn::new_sequence("step", c.drift_step.iter().copied()),
                ]
            };
            rec.send_columns(
                "trial/drift_mm",
                drift_times(),
                rerun::Scalars::new(c.drift_mm.iter().copied()).columns_of_unit_batches()?,
            )?;
            rec.send_columns(
                "trial/drift_deg",
                drift_times(),
                rerun::Scalars::new(c.drift_deg.iter().copied()).columns_of_unit_batches()?,
            )?;
        }
        // Keep the grown buffers for the next trial, emptied.
        self.columns = StepColumns {
            object_len: 0,
            palm_len: 0,
            links_len: [0; FINGER_COUNT],
            ..clear_columns(c)
        };
        Ok(())
    }

    fn log_camera_plan(
        &mut self,
        model: &Model,
        plan: &CameraPlan,
    ) -> rerun::RecordingStreamResult<()> {
        self.set_time(0.0, 0);
        let rec = &self.rec;
        let (w, h) = plan.frame.dimensions();
        rec.log(
            "camera/frame",
            &rerun::Image::from_l8(plan.frame.as_raw().clone(), [w, h]),
        )?;

        let v = &plan.features;
        // The features again in pixels, as children of the frame so that they overlay it.
        let px = |p: Point2<f64>| [p.x as f32, p.y as f32];
        let mut contour_px: Vec<[f32; 2]> = v.contour_px.iter().map(|c| px(c.px)).collect();
        if let Some(&first) = contour_px.first() {
            contour_px.push(first);
        }
        rec.log(
            "camera/frame/contour",
            &rerun::LineStrips2D::new([contour_px]).with_colors([color([120, 220, 255])]),
        )?;
        rec.log(
            "camera/frame/vertices",
            &rerun::Points2D::new(v.vlist.iter().map(|p| px(p.px)))
                .with_radii([1.0f32])
                .with_colors([color([255, 220, 0])]),
        )?;
        let mapping = model.camera.nominal_mapping();
        let mut contour: Vec<[f32; 2]> = v
            .contour_px
            .iter()
            .map(|c| view(mapping.px_to_world(c.px)))
            .collect();
        if let Some(&first) = contour.first() {
            contour.push(first);
        }
        rec.log(
            "vision/contour",
            &rerun::LineStrips2D::new([contour]).with_colors([color([120, 220, 255])]),
        )?;
        rec.log(
            "vision/vertices",
            &rerun::Points2D::new(v.vlist.iter().map(|p| view(p.world_m)))
                .with_radii([0.0008f32])
                .with_labels((0..v.vlist.len()).map(|i| format!("v{i}")))
                .with_colors([color([255, 220, 0])]),
        )?;
        let seg_points = |s: &crate::vision::Segment| {
            [view(v.vlist[s.start].world_m), view(v.vlist[s.end].world_m)]
        };
        rec.log(
            "vision/segments",
            &rerun::LineStrips2D::new(v.slist.iter().map(seg_points))
                .with_labels((0..v.slist.len()).map(|i| format!("s{i}")))
                .with_colors([color([255, 150, 0])]),
        )?;
        // Inward normals at the segment midpoints, 5 mm long.
        let mids = v.slist.iter().map(|s| {
            let (a, b) = (v.vlist[s.start].world_m, v.vlist[s.end].world_m);
            view(nalgebra::center(&a, &b))
        });
        rec.log(
            "vision/normals",
            &rerun::Arrows2D::from_vectors(
                v.llist
                    .iter()
                    .map(|l| view_vec(l.inward_normal_world * 0.005)),
            )
            .with_origins(mids)
            .with_colors([color([255, 150, 0])]),
        )?;
        rec.log(
            "vision/com",
            &rerun::Points2D::new([view(v.com.world_m)]).with_radii([0.001f32]),
        )?;

        let map = &plan.map;
        rec.log(
            "planner/regions",
            &rerun::LineStrips2D::new(map.regions.iter().map(|g| [view(g.start), view(g.end)]))
                .with_radii([0.0006f32])
                .with_labels(map.regions.iter().map(|g| format!("g{}", g.index)))
                .with_colors([color([80, 255, 120])]),
        )?;
        rec.log(
            "planner/com",
            &rerun::Points2D::new([view(map.com)]).with_radii([0.001f32]),
        )?;
        let half = map.friction_half_angle_rad;
        // Cone sides as long as a third of the object, so that the wedges meet inside it.
        let side_m = map.object_size_m / 3.0;
        for (k, g) in map.best_grasps().take(GRASPS_SHOWN).enumerate() {
            let contacts = map.grasp_contacts(g);
            let col = if k == 0 {
                color([255, 60, 60])
            } else {
                color([170, 120, 255])
            };
            let base = format!("planner/grasps/g{k}");
            rec.log(
                format!("{base}/contacts"),
                &rerun::Points2D::new(contacts.iter().map(|c| view(c.point)))
                    .with_radii([0.0008f32])
                    .with_labels(FINGER_PATHS)
                    .with_colors([col]),
            )?;
            let wedges = contacts.iter().map(|c| cone_wedge(c, half, side_m));
            rec.log(
                format!("{base}/cones"),
                &rerun::LineStrips2D::new(wedges).with_colors([col]),
            )?;
            if let Some(f) = g.quality.focus {
                let r = f.radius_m as f32;
                rec.log(
                    format!("{base}/focus"),
                    &rerun::Points2D::new([view(f.point)])
                        .with_radii([0.0008f32])
                        .with_labels([format!("F (eps {:.3})", g.quality.epsilon)])
                        .with_colors([col]),
                )?;
                rec.log(
                    format!("{base}/ball"),
                    &rerun::Ellipses2D::from_centers_and_half_sizes([view(f.point)], [[r, r]])
                        .with_colors([col]),
                )?;
            }
        }
        // The grasp the trial executes when the scene gives one (otherwise it is g0).
        if let Some(grasp) = &model.grasp {
            let pose = model.object.pose;
            let contacts: Vec<crate::planner::Contact> = grasp
                .contacts
                .iter()
                .map(|c| {
                    crate::planner::Contact::new(
                        pose.transform_point(c.point),
                        pose.transform_vector(c.normal),
                    )
                })
                .collect();
            let col = color([255, 255, 255]);
            rec.log(
                "planner/executed/contacts",
                &rerun::Points2D::new(contacts.iter().map(|c| view(c.point)))
                    .with_radii([0.0008f32])
                    .with_labels(FINGER_PATHS)
                    .with_colors([col]),
            )?;
            rec.log(
                "planner/executed/cones",
                &rerun::LineStrips2D::new(contacts.iter().map(|c| cone_wedge(c, half, side_m)))
                    .with_colors([col]),
            )?;
        }
        Ok(())
    }

    /// One tactile–visual match: the tactile reference, the camera window with the motion
    /// vector, the MAD cost surface, G_e, its quantized DCT coefficients and its decoded
    /// reconstruction, and the match's figures as scalars.
    fn log_match(&mut self, m: &MatchSnapshot<'_>) -> rerun::RecordingStreamResult<()> {
        self.set_time(m.time_s, self.last_step);
        let rec = &self.rec;
        let f = FINGER_PATHS[m.finger.min(FINGER_COUNT - 1)];
        let (n, w) = (m.block_px as u32, m.window_px as u32);
        rec.log(
            format!("matcher/{f}/reference"),
            &rerun::Image::from_l8(m.reference.to_vec(), [n, n]),
        )?;
        rec.log(
            format!("matcher/{f}/window"),
            &rerun::Image::from_l8(m.window.to_vec(), [w, w]),
        )?;
        // The motion vector in window pixels, from the window centre, and the matched block.
        let c = 0.5 * w as f32;
        let p = (w - n) as f32 * 0.5;
        let (dx, dy) = (m.matched.motion_px[0] as f32, m.matched.motion_px[1] as f32);
        rec.log(
            format!("matcher/{f}/window/motion"),
            &rerun::Arrows2D::from_vectors([[dx, dy]])
                .with_origins([[c, c]])
                .with_colors([color([255, 60, 60])]),
        )?;
        rec.log(
            format!("matcher/{f}/window/block"),
            &rerun::Boxes2D::from_mins_and_sizes([[p + dx, p + dy]], [[n as f32, n as f32]])
                .with_colors([color([255, 60, 60])]),
        )?;
        // The SAD surface as an image, darkest at the minimum.
        let side = (m.costs.len() as f64).sqrt().round() as u32;
        if side > 0 && (side * side) as usize == m.costs.len() {
            let (lo, hi) = m
                .costs
                .iter()
                .fold((u32::MAX, 0u32), |(lo, hi), &c| (lo.min(c), hi.max(c)));
            let span = (hi - lo).max(1) as f64;
            let px: Vec<u8> = m
                .costs
                .iter()
                .map(|&c| (255.0 * (c - lo) as f64 / span).round() as u8)
                .collect();
            rec.log(
                format!("matcher/{f}/cost"),
                &rerun::Image::from_l8(px, [side, side]),
            )?;
        }
        rec.log(
            format!("matcher/{f}/mad"),
            &rerun::Scalars::single(m.matched.mad),
        )?;
        rec.log(
            format!("matcher/{f}/motion_px"),
            &rerun::Scalars::new([m.matched.motion_px[0], m.matched.motion_px[1]]),
        )?;
        let offset = |v: &[i16]| -> Vec<u8> {
            v.iter()
                .map(|&e| (e as i32 + 128).clamp(0, 255) as u8)
                .collect()
        };
        rec.log(
            format!("coding/{f}/error"),
            &rerun::Image::from_l8(offset(m.error), [n, n]),
        )?;
        rec.log(
            format!("coding/{f}/reconstruction"),
            &rerun::Image::from_l8(offset(m.reconstruction), [n, n]),
        )?;
        // The quantized coefficients of each 8x8 block, laid out as the blocks are (zig-zag
        // order undone), |c| scaled so the largest is white.
        let blocks = n.div_ceil(8);
        let side = blocks * 8;
        let zigzag = crate::coding::ZIGZAG;
        let peak = m
            .dct_coefficients
            .iter()
            .map(|c| c.unsigned_abs())
            .max()
            .unwrap_or(0)
            .max(1);
        let mut px = vec![0u8; (side * side) as usize];
        for (k, block) in m.dct_coefficients.chunks_exact(64).enumerate() {
            let (bx, by) = (k as u32 % blocks, k as u32 / blocks);
            for (z, &c) in block.iter().enumerate() {
                let natural = zigzag[z] as u32;
                let (x, y) = (bx * 8 + natural % 8, by * 8 + natural / 8);
                px[(y * side + x) as usize] =
                    (255.0 * c.unsigned_abs() as f64 / peak as f64).round() as u8;
            }
        }
        rec.log(
            format!("coding/{f}/dct"),
            &rerun::Image::from_l8(px, [side, side]),
        )?;
        rec.log(
            format!("coding/{f}/bits"),
            &rerun::Scalars::single(m.matched.coding.bits as f64),
        )?;
        if let Some(psnr) = m.matched.coding.psnr_db {
            rec.log(format!("coding/{f}/psnr_db"), &rerun::Scalars::single(psnr))?;
        }
        rec.log(
            format!("trial/positioning/{f}/estimated_tangential_mm"),
            &rerun::Scalars::single(m.estimated_error_mm[0]),
        )?;
        Ok(())
    }

    fn log_result(&mut self, result: &TrialResult) -> rerun::RecordingStreamResult<()> {
        // The true positioning error at the first touch and when the squeeze starts.
        for (i, p) in result.positioning.iter().enumerate().take(FINGER_COUNT) {
            let f = FINGER_PATHS[i];
            let (Some(first), Some(last)) = (p.steps.first(), p.steps.last()) else {
                continue;
            };
            for (t, e) in [
                (first.time_s, p.error_before_mm[0]),
                (last.time_s, p.error_after_mm[0]),
            ] {
                self.rec.set_duration_secs("sim_time", t);
                self.rec.log(
                    format!("trial/positioning/{f}/true_tangential_mm"),
                    &rerun::Scalars::single(e),
                )?;
            }
        }
        let hold = &result.hold;
        self.set_time(hold.sim_time_s, hold.steps);
        let rec = &self.rec;
        rec.log(
            "trial/summary",
            &rerun::TextDocument::new(crate::report::trial_summary(result)),
        )?;
        if self.lift_reference.is_some() {
            rec.log(
                "trial/drift_mm",
                &rerun::Scalars::single(hold.final_drift_mm),
            )?;
            rec.log(
                "trial/drift_deg",
                &rerun::Scalars::single(hold.final_drift_deg),
            )?;
        }
        for (i, f) in hold
            .final_contact_force_n
            .iter()
            .enumerate()
            .take(FINGER_COUNT)
        {
            rec.log(
                format!("trial/contact_force_n/{}", FINGER_PATHS[i]),
                &rerun::Scalars::single(*f),
            )?;
        }
        Ok(())
    }
}

impl TrialObserver for RerunRecorder {
    fn on_camera_plan(&mut self, model: &Model, plan: &CameraPlan) {
        let r = self.log_camera_plan(model, plan);
        self.keep(r);
    }

    fn wants_camera_plan(&self) -> bool {
        true
    }

    fn on_match(&mut self, snapshot: &MatchSnapshot<'_>) {
        let r = self.log_match(snapshot);
        self.keep(r);
    }

    fn on_step(&mut self, world: &World, phase: Phase) {
        self.stats.steps_seen += 1;
        self.last_step = world.steps;
        let changed = self.last_phase != Some(phase);
        if changed && phase == Phase::Settle && self.lift_reference.is_none() {
            // The lift: drift is measured from here on, as in the hold test.
            self.lift_reference = Some(world.object_in_palm());
        }
        self.last_phase = Some(phase);
        if let Some(mut sensor) = self.tactile.take() {
            if sensor.update(world) {
                let r = self.log_tactile(&sensor, world);
                self.keep(r);
            }
            self.tactile = Some(sensor);
        }
        if !changed && !world.steps.is_multiple_of(self.every) {
            return;
        }
        self.stats.steps_logged += 1;
        self.buffer_world(world, phase);
    }
}

impl Recorder for RerunRecorder {
    fn on_result(&mut self, result: &TrialResult) {
        let r = self.send_step_columns();
        self.keep(r);
        let r = self.log_result(result);
        self.keep(r);
    }
}

/// Runs a trial and shows every stage to `recorder`: the camera plan (when the scene's
/// camera pipeline yields one; a scene with a given grasp that the camera cannot see is
/// still run), then each step, then the result.
pub fn run_recorded_trial(
    model: &Model,
    seed: u64,
    recorder: &mut dyn Recorder,
) -> Result<TrialResult, TrialError> {
    let result = crate::trial::run_trial(model, seed, recorder)?;
    recorder.on_result(&result);
    Ok(result)
}

/// Records one trial of `model` into the `.rrd` file at `path`.
pub fn record_trial_to_file(
    model: &Model,
    seed: u64,
    path: &Path,
    options: RecordOptions,
) -> Result<(TrialResult, RecordStats), RecordError> {
    let mut rec = RerunRecorder::to_file(path, model, options)?;
    let result = run_recorded_trial(model, seed, &mut rec)?;
    let stats = rec.finish()?;
    Ok((result, stats))
}

/// The same buffers, emptied (their capacity kept).
fn clear_columns(mut c: StepColumns) -> StepColumns {
    c.time_s.clear();
    c.step.clear();
    c.phase.clear();
    c.object.clear();
    c.com.clear();
    c.palm.clear();
    for v in &mut c.links {
        v.clear();
    }
    for v in &mut c.tips {
        v.clear();
    }
    for v in &mut c.force_n {
        v.clear();
    }
    c.contact_points.clear();
    c.contact_vectors.clear();
    c.contact_counts.clear();
    c.drift_time_s.clear();
    c.drift_step.clear();
    c.drift_mm.clear();
    c.drift_deg.clear();
    c
}
