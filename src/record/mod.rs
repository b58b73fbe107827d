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
//! Also recorded: the tactile pads (`tactile/f{1,2,3}/{frame,peak_pa,force_n}`, at their
//! frame rate, seeded like the trial's own sensor), each match of the closed loop
//! (`matcher/…`, `coding/…`) and the positioning before and after the correction
//! (`trial/positioning/…`). New stages add a hook to [`Recorder`].
//!
//! Files by what they write: `steps` (the per-step world, drift and pads), `stages` (the
//! camera, vision and planner at t = 0), `matching` (matches and coding), `summary` (the
//! result).

mod blueprint;
mod matching;
mod stages;
mod steps;
mod summary;

use std::path::Path;

use steps::StepColumns;

use nalgebra::{Point2, Vector2};
use rerun::RecordingStream;

use crate::model::{FINGER_COUNT, Model};
use crate::trial::{
    CameraPlan, MatchSnapshot, NoObserver, Phase, RunConfig, TrialError, TrialObserver,
    TrialResult, TrialSetup,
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
    /// The finished recording could not be renamed into place.
    #[error("{path}: {cause}")]
    Commit {
        /// The recording's path.
        path: String,
        /// The file-system error.
        cause: std::io::Error,
    },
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
            // Built when the trial starts, with that trial's sensor seed.
            tactile: None,
            tactile_pixels: Vec::new(),
            last_step: 0,
        };
        r.log_styles()?;
        blueprint::trial_blueprint().send(&r.rec, blueprint::activation())?;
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
        // The force plot's lines in the fingers' colours (the viewer's own palette gave two
        // fingers the same green).
        for (name, c) in FINGER_PATHS.iter().zip(FINGER_COLORS) {
            rec.log_static(
                format!("trial/contact_force_n/{name}"),
                &rerun::SeriesLines::new()
                    .with_colors([color(c)])
                    .with_names([format!("{name} force [N]")]),
            )?;
        }
        for (path, c, label) in [
            ("trial/drift_mm", [120, 80, 160], "drift [mm]"),
            ("trial/drift_deg", [200, 140, 40], "drift [deg]"),
            ("trial/phase", [110, 110, 110], "phase"),
        ] {
            rec.log_static(
                path,
                &rerun::SeriesLines::new()
                    .with_colors([color(c)])
                    .with_names([label]),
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
}

impl TrialObserver for RerunRecorder {
    fn on_trial_start(&mut self, model: &Model, setup: &TrialSetup) {
        // The pads as the trial's own sensor is seeded (a hand whose tactile model is
        // invalid records without pads; the model validates it when loading).
        let mut tactile = model.hand.model.tactile;
        tactile.seed = setup.tactile_seed;
        self.tactile =
            crate::tactile::TactileSensor::new(&tactile, model.object.asset.polygon.clone()).ok();
    }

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
        self.last_step = world.steps();
        let changed = self.last_phase != Some(phase);
        if changed && phase == Phase::Settle && self.lift_reference.is_none() {
            // The lift: drift is measured from here on, as in the hold test.
            self.lift_reference = Some(world.object_in_palm());
        }
        self.last_phase = Some(phase);
        if let Some(mut sensor) = self.tactile.take() {
            if sensor.update(&world.pad_inputs()) {
                let r = self.log_tactile(&sensor, world);
                self.keep(r);
            }
            self.tactile = Some(sensor);
        }
        if !changed && !world.steps().is_multiple_of(self.every) {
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
    run: &RunConfig,
    recorder: &mut dyn Recorder,
) -> Result<TrialResult, TrialError> {
    let result = crate::trial::run_trial(model, run, recorder)?;
    recorder.on_result(&result);
    Ok(result)
}

/// Records one trial of `model` into the `.rrd` file at `path`.
///
/// The recording goes to a temporary file beside `path`, renamed to `path` once the trial
/// ran and the stream is flushed: a trial that fails leaves no partial recording.
pub fn record_trial_to_file(
    model: &Model,
    run: &RunConfig,
    path: &Path,
    options: RecordOptions,
) -> Result<(TrialResult, RecordStats), RecordError> {
    let file = crate::fsio::AtomicFile::new(path);
    let mut rec = RerunRecorder::to_file(file.temp_path(), model, options)?;
    let result = run_recorded_trial(model, run, &mut rec)?;
    let stats = rec.finish()?;
    file.commit().map_err(|cause| RecordError::Commit {
        path: path.display().to_string(),
        cause,
    })?;
    Ok((result, stats))
}

/// Runs `jobs` like [`crate::trial::run_jobs`], each recorded into `dir` as
/// `<scene>_<loop>_<seed>.rrd`; a trial that cannot run (or be recorded) is recorded as a
/// failed entry and the batch goes on. The entries equal an unrecorded run's.
pub fn record_jobs(
    jobs: &[crate::trial::Job],
    dir: &Path,
    options: RecordOptions,
    parallel: bool,
    on_done: &(dyn Fn() + Sync),
) -> Vec<crate::trial::BatchEntry> {
    crate::trial::map_jobs(jobs, parallel, on_done, |job| record_job(job, dir, options))
}

/// One job of [`record_jobs`]: the trial recorded into `dir` as
/// `<scene>_<loop>_<seed>.rrd` (the scene name is a file-name-safe identifier, checked at
/// load), or the failed entry.
pub fn record_job(
    job: &crate::trial::Job,
    dir: &Path,
    options: RecordOptions,
) -> crate::trial::BatchEntry {
    use crate::trial::BatchEntry;
    let path = dir.join(format!(
        "{}_{}_{}.rrd",
        job.model.name,
        job.run.loop_mode.as_str(),
        job.run.seed
    ));
    match record_trial_to_file(job.model, &job.run, &path, options) {
        Ok((r, _)) => BatchEntry::Ran(Box::new(r)),
        Err(e) => BatchEntry::failed(job, e),
    }
}
