//! The sensor model applied to ideal frames, and the hand's tactile sensor state with
//! sample-and-hold at the frame rate.
//!
//! Order of effects (each off at its default): per-tactel gain → crosstalk to the 4
//! neighbours → Gaussian read noise → dead tactels (read 0) → clamp at 0 (a tactel cannot
//! read tension) → saturation → quantization to N bits over [0, full scale].

use super::TactileError;
use super::features::{FeatureExtractor, TactileFeatures};
use super::model::{MAX_TACTELS_PER_SIDE, SensorNoise, TactileModel};
use super::pad::{PadRasterizer, TactileFrame, pad_pose};
use crate::geometry::Polygon;
use crate::model::{FINGER_COUNT, Model};
use crate::planner::rng::SplitMix64;
use crate::world::World;

/// A normal deviate source: SplitMix64 through Marsaglia's polar method (both values
/// used; no trigonometry, which measured faster than Box–Muller here).
#[derive(Debug, Clone)]
pub struct Gaussian {
    rng: SplitMix64,
    spare: Option<f64>,
}

impl Gaussian {
    /// A seeded source.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: SplitMix64::new(seed),
            spare: None,
        }
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.rng.next_f64()
    }

    /// A standard normal deviate.
    pub fn standard(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let x = 2.0 * self.rng.next_f64() - 1.0;
            let y = 2.0 * self.rng.next_f64() - 1.0;
            let s = x * x + y * y;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                self.spare = Some(y * f);
                return x * f;
            }
        }
    }
}

/// The fixed imperfections of one pad (drawn once from the seed) and its read-noise source.
#[derive(Debug, Clone)]
pub struct PadSensorModel {
    noise: SensorNoise,
    rows: usize,
    cols: usize,
    gain: Vec<f64>,
    dead: Vec<bool>,
    rng: Gaussian,
    scratch: Vec<f64>,
}

impl PadSensorModel {
    /// Draws the gain map and the dead tactels of a `rows` x `cols` pad from `seed`.
    pub fn new(noise: &SensorNoise, rows: usize, cols: usize, seed: u64) -> Self {
        let n = rows * cols;
        let mut fixed = Gaussian::new(seed ^ 0x5EED_6A1D_0000_0001);
        let gain = (0..n)
            .map(|_| (1.0 + noise.gain_sigma * fixed.standard()).max(0.0))
            .collect();
        let dead = (0..n)
            .map(|_| fixed.uniform() < noise.dead_fraction)
            .collect();
        Self {
            noise: *noise,
            rows,
            cols,
            gain,
            dead,
            rng: Gaussian::new(seed ^ 0x0015_E000_0000_0002),
            scratch: vec![0.0; n],
        }
    }

    /// Which tactels are dead (row-major).
    pub fn dead(&self) -> &[bool] {
        &self.dead
    }

    /// The per-tactel gains (row-major).
    pub fn gain(&self) -> &[f64] {
        &self.gain
    }

    /// Applies the sensor model to `ideal_pa`, writing the reading into `out_pa`
    /// (both `rows * cols` long, else [`TactileError::SizeMismatch`]). Draws fresh read
    /// noise each call.
    pub fn apply(&mut self, ideal_pa: &[f64], out_pa: &mut [f64]) -> Result<(), TactileError> {
        let nz = self.noise;
        let (rows, cols) = (self.rows, self.cols);
        let n = rows * cols;
        if ideal_pa.len() != n || out_pa.len() != n {
            return Err(TactileError::SizeMismatch {
                expected: n,
                ideal: ideal_pa.len(),
                out: out_pa.len(),
            });
        }
        for ((s, &x), &g) in self.scratch.iter_mut().zip(ideal_pa).zip(&self.gain) {
            *s = x * g;
        }
        let c = nz.crosstalk;
        for r in 0..rows {
            for k in 0..cols {
                let i = r * cols + k;
                let mut y = self.scratch[i];
                if c > 0.0 {
                    let mut nb = 0.0;
                    if r > 0 {
                        nb += self.scratch[i - cols];
                    }
                    if r + 1 < rows {
                        nb += self.scratch[i + cols];
                    }
                    if k > 0 {
                        nb += self.scratch[i - 1];
                    }
                    if k + 1 < cols {
                        nb += self.scratch[i + 1];
                    }
                    y += c * nb;
                }
                out_pa[i] = y;
            }
        }
        let levels = nz.quantization_bits.map(|b| ((1u64 << b) - 1) as f64);
        let fs = nz.quantizer_full_scale_pa();
        for (i, y) in out_pa.iter_mut().enumerate() {
            if nz.noise_sigma_pa > 0.0 {
                *y += nz.noise_sigma_pa * self.rng.standard();
            }
            if self.dead[i] {
                *y = 0.0;
            }
            *y = y.max(0.0);
            if let Some(sat) = nz.saturation_pa {
                *y = y.min(sat);
            }
            if let Some(l) = levels {
                *y = (y.min(fs) / fs * l).round() * fs / l;
            }
        }
        Ok(())
    }
}

/// The tactile pads of the three fingertips: ideal frames from the physics, the sensor
/// model, sample-and-hold at the frame rate, and the features S of each held frame.
#[derive(Debug, Clone)]
pub struct TactileSensor {
    model: TactileModel,
    fingertip_radius_m: f64,
    object: Polygon,
    rasterizer: PadRasterizer,
    pads: Vec<PadSensorModel>,
    ideal: Vec<TactileFrame>,
    held: Vec<TactileFrame>,
    features: Vec<TactileFeatures>,
    extractor: FeatureExtractor,
    next_sample_s: f64,
    samples: u64,
}

impl TactileSensor {
    /// A sensor for the hand and object of a scene (the hand asset's `[tactile]` model).
    pub fn from_model(model: &Model) -> Result<Self, TactileError> {
        Self::new(
            &model.hand.model.tactile,
            model.hand.model.fingertip_radius_m,
            model.object.asset.polygon.clone(),
        )
    }

    /// A sensor with the given pad model on fingertips of radius `fingertip_radius_m`
    /// touching `object` (its polygon in the body frame).
    pub fn new(
        model: &TactileModel,
        fingertip_radius_m: f64,
        object: Polygon,
    ) -> Result<Self, TactileError> {
        validate(model)?;
        if !(fingertip_radius_m.is_finite() && fingertip_radius_m > 0.0) {
            return Err(TactileError::InvalidModel(format!(
                "fingertip radius must be > 0 m, got {fingertip_radius_m}"
            )));
        }
        let pads = (0..FINGER_COUNT)
            .map(|i| {
                PadSensorModel::new(
                    &model.noise,
                    model.rows,
                    model.cols,
                    model
                        .seed
                        .wrapping_add((i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)),
                )
            })
            .collect();
        Ok(Self {
            model: *model,
            fingertip_radius_m,
            object,
            rasterizer: PadRasterizer::new(model),
            pads,
            ideal: (0..FINGER_COUNT)
                .map(|_| TactileFrame::zeros(model))
                .collect(),
            held: (0..FINGER_COUNT)
                .map(|_| TactileFrame::zeros(model))
                .collect(),
            features: (0..FINGER_COUNT)
                .map(|_| TactileFeatures::default())
                .collect(),
            extractor: FeatureExtractor::new(model),
            next_sample_s: 0.0,
            samples: 0,
        })
    }

    /// The pad model.
    pub fn model(&self) -> &TactileModel {
        &self.model
    }

    /// Call after every physics step: resamples all pads when a frame period has passed
    /// since the last sample (the first step samples), otherwise holds. Returns whether
    /// a new sample was taken.
    pub fn update(&mut self, world: &World) -> bool {
        // Half a step of slack so that float accumulation of the step time does not skip
        // or double a sample.
        if world.time_s + 0.5 * world.dt_s() < self.next_sample_s {
            return false;
        }
        self.sample_now(world);
        let period = self.model.frame_period_s();
        while self.next_sample_s <= world.time_s + 0.5 * world.dt_s() {
            self.next_sample_s += period;
        }
        true
    }

    /// Samples every pad now (ideal frame, sensor model, features), regardless of the rate.
    pub fn sample_now(&mut self, world: &World) {
        let object_pose = world.object_pose();
        for i in 0..FINGER_COUNT {
            let (pose, touching, force) = pad_pose(world, i, self.fingertip_radius_m);
            self.rasterizer.ideal_frame(
                &self.object,
                &object_pose,
                &pose,
                touching,
                force,
                &mut self.ideal[i],
            );
            self.ideal[i].time_s = world.time_s;
            self.held[i].copy_from(&self.ideal[i]);
            if !self.model.noise.is_ideal() {
                // Sizes match by construction (every frame and pad has the model's size).
                let _ =
                    self.pads[i].apply(&self.ideal[i].pressure_pa, &mut self.held[i].pressure_pa);
            }
            self.extractor.extract(&self.held[i], &mut self.features[i]);
        }
        self.samples += 1;
    }

    /// The held (sensed) frames, f1..f3.
    pub fn frames(&self) -> &[TactileFrame] {
        &self.held
    }

    /// The ideal frames of the last sample, f1..f3.
    pub fn ideal_frames(&self) -> &[TactileFrame] {
        &self.ideal
    }

    /// The features S of the held frames, f1..f3.
    pub fn features(&self) -> &[TactileFeatures] {
        &self.features
    }

    /// The per-pad sensor imperfections, f1..f3.
    pub fn pad_models(&self) -> &[PadSensorModel] {
        &self.pads
    }

    /// Samples taken so far.
    pub fn sample_count(&self) -> u64 {
        self.samples
    }
}

/// Checks a programmatically built model (file models are checked when parsed).
pub fn validate(m: &TactileModel) -> Result<(), TactileError> {
    let bad = |s: String| Err(TactileError::InvalidModel(s));
    let side = 1..=MAX_TACTELS_PER_SIDE;
    if !side.contains(&m.rows) || !side.contains(&m.cols) {
        return bad(format!(
            "rows and cols must lie in 1..={MAX_TACTELS_PER_SIDE}, got {} x {}",
            m.rows, m.cols
        ));
    }
    if !(1..=16).contains(&m.supersampling) {
        return bad(format!(
            "supersampling must lie in 1..=16, got {}",
            m.supersampling
        ));
    }
    let pos = [
        ("width_m", m.width_m),
        ("height_m", m.height_m),
        ("frame_rate_hz", m.frame_rate_hz),
        ("indentation_m", m.pressure.indentation_m),
        ("layer_radius_m", m.pressure.layer_radius_m),
        ("stiffness_pa_per_m_n", m.pressure.stiffness_pa_per_m_n),
        ("full_scale_pa", m.noise.full_scale_pa),
    ];
    for (k, v) in pos {
        if !(v.is_finite() && v > 0.0) {
            return bad(format!("{k} must be > 0, got {v}"));
        }
    }
    let n = m.noise;
    let ok = n.gain_sigma.is_finite()
        && n.gain_sigma >= 0.0
        && (0.0..=0.25).contains(&n.crosstalk)
        && n.noise_sigma_pa.is_finite()
        && n.noise_sigma_pa >= 0.0
        && (0.0..=1.0).contains(&n.dead_fraction)
        && n.saturation_pa.is_none_or(|s| s.is_finite() && s > 0.0)
        && n.quantization_bits.is_none_or(|b| (1..=24).contains(&b))
        && (0.0..=10.0).contains(&m.pressure.exponent);
    if !ok {
        return bad(format!("sensor parameters out of range: {n:?}"));
    }
    Ok(())
}
