//! What varies from one trial of a scene to the next: the positioning errors drawn from
//! the scene's `[errors]` and the trial's seed, and the per-trial state they give (the
//! camera with its calibration error, the object's true pose, the sensor's noise seed).

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::LoopMode;
use crate::FINGER_COUNT;
use crate::camera::CameraModel;
use crate::geometry::Pose2;
use crate::model::{ErrorModel, Model};
use crate::rng::{Stream, seed_for_trial};

/// The positioning errors of one trial, drawn from [`ErrorModel`] and the trial's seed (SI;
/// results files write them in mm and degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialErrors {
    /// Calibration offset of each fingertip, world, metres.
    pub finger_offsets_m: [Vector2<f64>; FINGER_COUNT],
    /// Displacement of the object after the camera frame, world, metres.
    pub object_offset_m: Vector2<f64>,
    /// Rotation of the object about its centroid after the camera frame, radians.
    pub object_rotation_rad: f64,
    /// Calibration error of the camera drawn for this trial (view centre), metres.
    pub camera_offset_m: Vector2<f64>,
    /// ... and rotation, radians.
    pub camera_rotation_rad: f64,
}

/// The errors as results files write them: mm and degrees.
#[derive(Serialize)]
struct TrialErrorsFile {
    finger_offsets_mm: [[f64; 2]; FINGER_COUNT],
    object_offset_mm: [f64; 2],
    object_rotation_deg: f64,
    camera_offset_mm: [f64; 2],
    camera_rotation_deg: f64,
}

impl Serialize for TrialErrors {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mm = |v: Vector2<f64>| [v.x * 1e3, v.y * 1e3];
        TrialErrorsFile {
            finger_offsets_mm: self.finger_offsets_m.map(mm),
            object_offset_mm: mm(self.object_offset_m),
            object_rotation_deg: self.object_rotation_rad.to_degrees(),
            camera_offset_mm: mm(self.camera_offset_m),
            camera_rotation_deg: self.camera_rotation_rad.to_degrees(),
        }
        .serialize(s)
    }
}

impl TrialErrors {
    /// Draws the errors of trial `seed`. The draw order is fixed (fingers, object, camera),
    /// so a σ of zero leaves the other draws unchanged.
    pub fn draw(model: &ErrorModel, seed: u64) -> Self {
        let mut rng = Stream::TrialErrors.rng(seed);
        let mut g = |sigma: f64| rng.next_gaussian() * sigma;
        let finger_offsets_m = std::array::from_fn(|_| {
            let x = g(model.finger_sigma_m);
            Vector2::new(x, g(model.finger_sigma_m))
        });
        let x = g(model.object_sigma_m);
        let object_offset_m = Vector2::new(x, g(model.object_sigma_m));
        let object_rotation_rad = g(model.object_sigma_rad);
        let x = g(model.camera_sigma_m);
        let camera_offset_m = Vector2::new(x, g(model.camera_sigma_m));
        let camera_rotation_rad = g(model.camera_sigma_rad);
        Self {
            finger_offsets_m,
            object_offset_m,
            object_rotation_rad,
            camera_offset_m,
            camera_rotation_rad,
        }
    }

    /// Whether the object moved after the frame.
    pub fn moves_object(&self) -> bool {
        self.object_offset_m != Vector2::zeros() || self.object_rotation_rad != 0.0
    }

    /// Whether the camera's calibration error was drawn non-zero.
    pub fn moves_camera(&self) -> bool {
        self.camera_offset_m != Vector2::zeros() || self.camera_rotation_rad != 0.0
    }

    /// The object's true pose when it is grasped: `pose` displaced and turned about the
    /// object's centroid `centroid_in_world`.
    pub fn displaced_object_pose(&self, pose: &Pose2, centroid_in_world: Point2<f64>) -> Pose2 {
        let d = self.object_offset_m;
        let a = self.object_rotation_rad;
        let (s, c) = a.sin_cos();
        let r = pose.translation - centroid_in_world.coords;
        let rotated = Vector2::new(c * r.x - s * r.y, s * r.x + c * r.y);
        Pose2::new(rotated + centroid_in_world.coords + d, pose.angle_rad + a)
    }
}

/// How one trial of a model runs: everything that varies between the trials of one scene.
/// The model itself is never changed (nor cloned) to vary a trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunConfig {
    /// The trial's seed: its positioning errors, camera and sensor noise.
    pub seed: u64,
    /// Open or closed loop.
    pub loop_mode: LoopMode,
    /// The positioning uncertainty the errors are drawn from (by default the scene's
    /// `[errors]`).
    pub errors: ErrorModel,
}

impl RunConfig {
    /// The scene's own run: its seed, its `[closed_loop] enabled` loop mode and its
    /// `[errors]`.
    pub fn of(model: &Model) -> Self {
        Self {
            seed: model.seed,
            loop_mode: LoopMode::of(model),
            errors: model.errors,
        }
    }

    /// The same run with seed `seed`.
    pub fn with_seed(self, seed: u64) -> Self {
        Self { seed, ..self }
    }

    /// The same run in loop mode `mode`.
    pub fn with_loop(self, loop_mode: LoopMode) -> Self {
        Self { loop_mode, ..self }
    }

    /// The same run with per-finger positioning σ `sigma_m` (metres).
    pub fn with_finger_sigma_m(mut self, sigma_m: f64) -> Self {
        self.errors.finger_sigma_m = sigma_m;
        self
    }

    /// The same run with ideal positioning (every error off).
    pub fn ideal(self) -> Self {
        Self {
            errors: ErrorModel::default(),
            ..self
        }
    }
}

/// The per-trial state a run derives from its model and [`RunConfig`]: the drawn errors,
/// the camera as it is this trial, the object's true pose when the hand moves, and the
/// tactile sensor's noise seed.
#[derive(Debug, Clone)]
pub struct TrialSetup {
    /// The positioning errors drawn for this trial.
    pub errors: TrialErrors,
    /// The camera of this trial: the scene's camera with the drawn calibration error added
    /// to its fixed one.
    pub camera: CameraModel,
    /// The object's true pose when the hand moves (it may have moved since the frame).
    pub object_pose: Pose2,
    /// The seed of the tactile sensor's noise in this trial (fresh per trial,
    /// reproducible from the model's and the trial's seeds).
    pub tactile_seed: u64,
}

impl TrialSetup {
    /// The seed of the positioning errors of trial `seed` of `model`'s scene: its name's
    /// key ([`crate::rng::name_key`]) combined with the trial's seed.
    pub fn error_seed(model: &Model, seed: u64) -> u64 {
        seed_for_trial(crate::rng::name_key(&model.name), seed)
    }

    /// Draws the trial's errors and derives its state.
    ///
    /// The errors come from the scene's name and the trial's seed together
    /// ([`TrialSetup::error_seed`]): seed 3 of two scenes draws two independent sets of
    /// errors, so a batch over many scenes samples as many error draws as it has trials (a
    /// corpus figure over 320 scenes and 3 seeds is not 3 draws shared by every scene),
    /// while both loops of one scene and seed still share theirs (the paired comparison).
    pub fn new(model: &Model, run: &RunConfig) -> Self {
        let errors = TrialErrors::draw(&run.errors, Self::error_seed(model, run.seed));
        let mut camera = model.camera.clone();
        if errors.moves_camera() {
            // The camera's calibration speaks mm and degrees (its file's units).
            let mut c = camera.calibration_error.unwrap_or_default();
            c.dx_mm += errors.camera_offset_m.x * 1e3;
            c.dy_mm += errors.camera_offset_m.y * 1e3;
            c.dtheta_deg += errors.camera_rotation_rad.to_degrees();
            camera.calibration_error = Some(c);
        }
        let object_pose = if errors.moves_object() {
            let centroid = model.object.polygon_in_world().centroid();
            errors.displaced_object_pose(&model.object.pose, centroid)
        } else {
            model.object.pose
        };
        Self {
            errors,
            camera,
            object_pose,
            tactile_seed: seed_for_trial(model.hand.model.tactile.seed, run.seed),
        }
    }
}
