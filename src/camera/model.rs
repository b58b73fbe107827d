//! The camera model: resolution, pixel pitch, pose, calibration error, sensor
//! effects and scene intensities, plus the world <-> pixel mappings.
//!
//! # Pixel frame
//! Continuous pixel coordinates `(u, v)`: `u` grows along image columns
//! (rightwards), `v` along image rows (downwards). Pixel `(col i, row j)`
//! covers `[i, i+1) x [j, j+1)`, so its centre is at `(i + 0.5, j + 0.5)`; this
//! is also tiny-skia's convention. The view centre (`pose.centre_m`) maps to the
//! frame centre `(width/2, height/2)`.
//!
//! # World -> pixel (top-down orthographic)
//! With `theta` the camera rotation (the direction of the image `+u` axis in the
//! world, counter-clockwise from world `+x`), `p` the pixel pitch in metres and
//! `c` the view centre:
//! ```text
//! d  = R(-theta) (P - c)          camera-frame offset in metres
//! u  = width/2  + d.x / p
//! v  = height/2 - d.y / p         world "up" (+y at theta = 0) is image rows going down
//! ```
//! The frame shows the table as a person looking down sees it (world `+y` up
//! the screen at `theta = 0`), so shapes keep their handedness on screen; only
//! the coordinates are reflected (a counter-clockwise world polygon has a
//! negative shoelace area in `(u, v)`).
//!
//! # Calibration error
//! The optional [`CalibrationError`] moves the *true* camera: its view centre is
//! `centre_m + (dx, dy)` (world axes) and its rotation `rotation + dθ`. The
//! renderer uses the true pose; the planner's [`CameraModel::px_to_world`] uses
//! the nominal pose, so a calibrated-looking frame carries an unknown offset.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A camera parameter that failed validation: which field and why.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("camera.{field}: {reason}")]
pub struct CameraModelError {
    /// Dotted path of the offending field, e.g. `sensor.blur_sigma_px`.
    pub field: &'static str,
    /// What is wrong with it.
    pub reason: String,
}

fn invalid(field: &'static str, reason: impl Into<String>) -> CameraModelError {
    CameraModelError {
        field,
        reason: reason.into(),
    }
}

/// Nominal camera pose: the world point at the centre of the view and the yaw.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraPose {
    /// World point (metres) seen at the centre of the frame.
    #[serde(deserialize_with = "crate::strict::array")]
    pub centre_m: [f64; 2],
    /// Direction of the image `+u` axis, counter-clockwise from world `+x`, degrees.
    pub rotation_deg: f64,
}

impl Default for CameraPose {
    fn default() -> Self {
        Self {
            centre_m: [0.0, 0.0],
            rotation_deg: 0.0,
        }
    }
}

/// A pose offset of the real camera that the planner does not know about.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationError {
    /// Offset of the true view centre along world `x`, millimetres.
    pub dx_mm: f64,
    /// Offset of the true view centre along world `y`, millimetres.
    pub dy_mm: f64,
    /// Offset of the true camera rotation, degrees.
    pub dtheta_deg: f64,
}

/// Sensor imperfections applied after the ideal anti-aliased render.
///
/// Order: lighting gradient, blur (optics), Gaussian noise (electronics),
/// quantisation to 8 bits, then salt-and-pepper (dead / hot pixels).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorEffects {
    /// Standard deviation of additive Gaussian noise, grey levels.
    pub noise_sigma_grey: f64,
    /// Fraction of pixels forced to 0 or 255 (half each), in `[0, 0.5]`.
    pub salt_pepper_fraction: f64,
    /// Standard deviation of the Gaussian blur (point-spread function), pixels.
    pub blur_sigma_px: f64,
    /// Total change of brightness across the frame along `lighting_direction_deg`, grey levels.
    pub lighting_gradient_grey: f64,
    /// Direction in which the lighting brightens, in the image (0 = towards `+u`,
    /// 90 = towards `+v`), degrees.
    pub lighting_direction_deg: f64,
}

/// Grey levels of the three kinds of surface in the ideal render.
///
/// The defaults put the fingers *darker* than the table and the object
/// brighter, so Otsu's threshold between table and object never lets the
/// fingers merge with the object.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Intensities {
    /// The table.
    pub background: u8,
    /// Objects.
    pub object: u8,
    /// Finger links and fingertips (drawn over objects: they are above the table).
    pub fingers: u8,
}

impl Default for Intensities {
    fn default() -> Self {
        Self {
            background: 60,
            object: 210,
            fingers: 15,
        }
    }
}

/// The camera: static model parameters, deserialised from the scene.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraModel {
    /// Frame width in pixels (default 176, QCIF).
    pub width_px: u32,
    /// Frame height in pixels (default 144, QCIF).
    pub height_px: u32,
    /// Size of one pixel on the table, millimetres (default 0.625 = the tactel pitch).
    pub pixel_pitch_mm: f64,
    /// Nominal pose (what the planner believes).
    pub pose: CameraPose,
    /// Optional unknown pose offset of the real camera.
    pub calibration_error: Option<CalibrationError>,
    /// Sensor effects (all off by default).
    pub sensor: SensorEffects,
    /// Surface grey levels.
    pub intensities: Intensities,
}

impl Default for CameraModel {
    fn default() -> Self {
        Self {
            width_px: 176,
            height_px: 144,
            pixel_pitch_mm: 0.625,
            pose: CameraPose::default(),
            calibration_error: None,
            sensor: SensorEffects::default(),
            intensities: Intensities::default(),
        }
    }
}

/// Smallest contrast between object and background that vision can rely on.
pub const MIN_OBJECT_CONTRAST_GREY: u8 = 16;
/// Largest frame side accepted (keeps buffers and tiny-skia's fixed point in range).
pub const MAX_FRAME_SIDE_PX: u32 = 4096;
/// Smallest frame side accepted (the contour windows need a few pixels).
pub const MIN_FRAME_SIDE_PX: u32 = 8;

fn finite(field: &'static str, v: f64) -> Result<f64, CameraModelError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be finite, got {v}")))
    }
}

/// Largest frame accepted in pixels (2048 x 2048): vision holds several planes of it.
pub const MAX_FRAME_PIXELS: u64 = 1 << 22;

fn in_range(
    field: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), CameraModelError> {
    crate::model::note_range(
        || format!("camera.{field}"),
        || format!("[{lo}, {hi}]{unit}"),
    );
    finite(field, v)?;
    if v < lo || v > hi {
        return Err(invalid(
            field,
            format!("must lie in [{lo}, {hi}]{unit}, got {v}"),
        ));
    }
    Ok(())
}

impl CameraModel {
    /// Checks every field; the error names the first bad field and why.
    pub fn validate(&self) -> Result<(), CameraModelError> {
        for (field, v) in [("width_px", self.width_px), ("height_px", self.height_px)] {
            crate::model::note_range(
                || format!("camera.{field}"),
                || {
                    format!(
                        "integer in [{MIN_FRAME_SIDE_PX}, {MAX_FRAME_SIDE_PX}] px, at most \
                         {MAX_FRAME_PIXELS} px in all"
                    )
                },
            );
            if !(MIN_FRAME_SIDE_PX..=MAX_FRAME_SIDE_PX).contains(&v) {
                return Err(invalid(
                    field,
                    format!("must lie in [{MIN_FRAME_SIDE_PX}, {MAX_FRAME_SIDE_PX}], got {v}"),
                ));
            }
        }
        let pixels = u64::from(self.width_px) * u64::from(self.height_px);
        if pixels > MAX_FRAME_PIXELS {
            return Err(invalid(
                "width_px",
                format!(
                    "the frame is {}x{} = {pixels} px; at most {MAX_FRAME_PIXELS} px in all",
                    self.width_px, self.height_px
                ),
            ));
        }
        crate::model::note_range(
            || "camera.pixel_pitch_mm".into(),
            || "[0.001, 100] mm".into(),
        );
        finite("pixel_pitch_mm", self.pixel_pitch_mm)?;
        if !(self.pixel_pitch_mm >= 1e-3 && self.pixel_pitch_mm <= 100.0) {
            return Err(invalid(
                "pixel_pitch_mm",
                format!("must lie in [0.001, 100] mm, got {}", self.pixel_pitch_mm),
            ));
        }
        // The view centre on the table the hand works on (±1 m).
        in_range("pose.centre_m[0]", self.pose.centre_m[0], -1.0, 1.0, " m")?;
        in_range("pose.centre_m[1]", self.pose.centre_m[1], -1.0, 1.0, " m")?;
        in_range(
            "pose.rotation_deg",
            self.pose.rotation_deg,
            -360.0,
            360.0,
            " deg",
        )?;
        if let Some(c) = &self.calibration_error {
            in_range("calibration_error.dx_mm", c.dx_mm, -1000.0, 1000.0, " mm")?;
            in_range("calibration_error.dy_mm", c.dy_mm, -1000.0, 1000.0, " mm")?;
            in_range(
                "calibration_error.dtheta_deg",
                c.dtheta_deg,
                -180.0,
                180.0,
                " deg",
            )?;
        }
        let s = &self.sensor;
        in_range(
            "sensor.noise_sigma_grey",
            s.noise_sigma_grey,
            0.0,
            128.0,
            " grey levels",
        )?;
        in_range(
            "sensor.salt_pepper_fraction",
            s.salt_pepper_fraction,
            0.0,
            0.5,
            "",
        )?;
        in_range("sensor.blur_sigma_px", s.blur_sigma_px, 0.0, 10.0, " px")?;
        in_range(
            "sensor.lighting_gradient_grey",
            s.lighting_gradient_grey,
            -255.0,
            255.0,
            " grey levels",
        )?;
        in_range(
            "sensor.lighting_direction_deg",
            s.lighting_direction_deg,
            -360.0,
            360.0,
            " deg",
        )?;
        let i = &self.intensities;
        for field in ["background", "object", "fingers"] {
            crate::model::note_range(
                || format!("camera.intensities.{field}"),
                || {
                    format!(
                        "integer in [0, 255] grey levels; object and background differ by \
                         at least {MIN_OBJECT_CONTRAST_GREY}"
                    )
                },
            );
        }
        if i.object.abs_diff(i.background) < MIN_OBJECT_CONTRAST_GREY {
            return Err(invalid(
                "intensities.object",
                format!(
                    "must differ from intensities.background ({}) by at least {MIN_OBJECT_CONTRAST_GREY} grey levels, got {}",
                    i.background, i.object
                ),
            ));
        }
        Ok(())
    }

    /// Pixel pitch in metres.
    pub fn pixel_pitch_m(&self) -> f64 {
        self.pixel_pitch_mm * 1e-3
    }

    /// The mapping the planner uses: the nominal pose, without the calibration error.
    pub fn nominal_mapping(&self) -> PixelMapping {
        PixelMapping::new(
            self.width_px,
            self.height_px,
            self.pixel_pitch_m(),
            Point2::new(self.pose.centre_m[0], self.pose.centre_m[1]),
            self.pose.rotation_deg.to_radians(),
        )
    }

    /// The mapping the renderer uses: the nominal pose plus the calibration error.
    pub fn true_mapping(&self) -> PixelMapping {
        let c = self.calibration_error.unwrap_or_default();
        PixelMapping::new(
            self.width_px,
            self.height_px,
            self.pixel_pitch_m(),
            Point2::new(
                self.pose.centre_m[0] + c.dx_mm * 1e-3,
                self.pose.centre_m[1] + c.dy_mm * 1e-3,
            ),
            (self.pose.rotation_deg + c.dtheta_deg).to_radians(),
        )
    }

    /// World point (m) to pixel coordinates with the nominal pose.
    pub fn world_to_px(&self, p_m: Point2<f64>) -> Point2<f64> {
        self.nominal_mapping().world_to_px(p_m)
    }

    /// Pixel coordinates to world point (m) with the nominal pose (what the planner can know).
    pub fn px_to_world(&self, q_px: Point2<f64>) -> Point2<f64> {
        self.nominal_mapping().px_to_world(q_px)
    }

    /// World point (m) to pixel coordinates with the true pose (where it is actually imaged).
    pub fn world_to_px_true(&self, p_m: Point2<f64>) -> Point2<f64> {
        self.true_mapping().world_to_px(p_m)
    }

    /// Pixel coordinates to world point (m) with the true pose.
    pub fn px_to_world_true(&self, q_px: Point2<f64>) -> Point2<f64> {
        self.true_mapping().px_to_world(q_px)
    }
}

/// A precomputed top-down orthographic world <-> pixel mapping (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelMapping {
    centre_m: Point2<f64>,
    cos: f64,
    sin: f64,
    pitch_m: f64,
    half_w_px: f64,
    half_h_px: f64,
    rotation_rad: f64,
}

impl PixelMapping {
    /// A mapping for a `width_px` x `height_px` frame whose centre sees `centre_m`,
    /// with `+u` pointing along world angle `rotation_rad` and `pitch_m` metres per pixel.
    pub fn new(
        width_px: u32,
        height_px: u32,
        pitch_m: f64,
        centre_m: Point2<f64>,
        rotation_rad: f64,
    ) -> Self {
        let (sin, cos) = rotation_rad.sin_cos();
        Self {
            centre_m,
            cos,
            sin,
            pitch_m,
            half_w_px: f64::from(width_px) * 0.5,
            half_h_px: f64::from(height_px) * 0.5,
            rotation_rad,
        }
    }

    /// Metres per pixel.
    pub fn pitch_m(&self) -> f64 {
        self.pitch_m
    }

    /// Direction of the image `+u` axis in the world, radians.
    pub fn rotation_rad(&self) -> f64 {
        self.rotation_rad
    }

    /// World point (m) to continuous pixel coordinates.
    pub fn world_to_px(&self, p_m: Point2<f64>) -> Point2<f64> {
        let d = p_m - self.centre_m;
        let xc = self.cos * d.x + self.sin * d.y;
        let yc = -self.sin * d.x + self.cos * d.y;
        Point2::new(
            self.half_w_px + xc / self.pitch_m,
            self.half_h_px - yc / self.pitch_m,
        )
    }

    /// Continuous pixel coordinates to world point (m).
    pub fn px_to_world(&self, q_px: Point2<f64>) -> Point2<f64> {
        let xc = (q_px.x - self.half_w_px) * self.pitch_m;
        let yc = (self.half_h_px - q_px.y) * self.pitch_m;
        self.centre_m + Vector2::new(self.cos * xc - self.sin * yc, self.sin * xc + self.cos * yc)
    }

    /// A pixel-frame direction (not a point) to a world direction, same length in metres.
    pub fn px_vector_to_world(&self, v_px: Vector2<f64>) -> Vector2<f64> {
        let xc = v_px.x * self.pitch_m;
        let yc = -v_px.y * self.pitch_m;
        Vector2::new(self.cos * xc - self.sin * yc, self.sin * xc + self.cos * yc)
    }
}
