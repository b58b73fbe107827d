//! The static description of a fingertip tactile pad and its sensor model (per hand asset).
//!
//! Pressure law (documented penalty law, TacSL style): the pad is a compliant layer whose
//! indentation at a tactel centre at distance r from the pad origin (the contact point) is
//! d(r) = max(0, δ − r² / (2 R)), the profile of a layer of curvature radius R pressed δ
//! into a flat face; the tactel pressure is p = c · k · dⁿ, with c ∈ [0, 1] the fraction of
//! the tactel the object covers. The frame is then rescaled so that Σ p·A equals the
//! physics normal force of the fingertip (k and δ set only the shape of the profile, the
//! magnitude always comes from the contact force).

/// Pressure law parameters (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PressureLaw {
    /// Penalty stiffness k in Pa / mⁿ (cancels in the rescaling; kept for unscaled use).
    pub stiffness_pa_per_m_n: f64,
    /// Penalty exponent n (1 linear, 1.5 Hertz-like).
    pub exponent: f64,
    /// Indentation δ of the layer at the pad origin, metres.
    pub indentation_m: f64,
    /// Curvature radius R of the compliant layer, metres.
    pub layer_radius_m: f64,
}

impl Default for PressureLaw {
    fn default() -> Self {
        // δ = 1 mm, R = 50 mm: the layer is loaded over the whole 10 mm pad (d > 0 up to
        // r = √(2Rδ) = 10 mm), falling to 75 % of δ at the pad's side midpoints.
        Self {
            stiffness_pa_per_m_n: 1.0e9,
            exponent: 1.5,
            indentation_m: 1.0e-3,
            layer_radius_m: 0.05,
        }
    }
}

/// The non-ideal parts of the sensor; every field at its default (zero / `None`) is off.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct SensorNoise {
    /// Relative σ of the per-tactel gain (fixed per sensor instance): g = max(0, 1 + σ·N(0,1)).
    pub gain_sigma: f64,
    /// Fraction of each tactel's pressure added to each of its 4 neighbours.
    pub crosstalk: f64,
    /// Gaussian read noise σ per tactel and frame, pascals.
    pub noise_sigma_pa: f64,
    /// Probability that a tactel is dead (reads 0), drawn once per sensor instance.
    pub dead_fraction: f64,
    /// Saturation pressure, pascals (`None`: no saturation).
    pub saturation_pa: Option<f64>,
    /// Quantization to this many bits over [0, full scale] (`None`: continuous).
    pub quantization_bits: Option<u32>,
    /// Full scale of the quantizer, pascals (the saturation pressure when that is set).
    pub full_scale_pa: f64,
}

impl SensorNoise {
    /// Whether every effect is off (the ideal sensor).
    pub fn is_ideal(&self) -> bool {
        self.gain_sigma == 0.0
            && self.crosstalk == 0.0
            && self.noise_sigma_pa == 0.0
            && self.dead_fraction == 0.0
            && self.saturation_pa.is_none()
            && self.quantization_bits.is_none()
    }

    /// The quantizer's full scale: the saturation pressure if set, else `full_scale_pa`.
    pub fn quantizer_full_scale_pa(&self) -> f64 {
        self.saturation_pa.unwrap_or(self.full_scale_pa)
    }
}

/// A fingertip tactile pad: geometry, sampling, pressure law and sensor model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TactileModel {
    /// Tactel rows (along the pad's v axis, the contact normal).
    pub rows: usize,
    /// Tactel columns (along the pad's u axis, the contact tangent).
    pub cols: usize,
    /// Pad extent along u, metres.
    pub width_m: f64,
    /// Pad extent along v, metres.
    pub height_m: f64,
    /// Frames per second of simulated time.
    pub frame_rate_hz: f64,
    /// Scanlines per tactel row for the area coverage (coverage along a scanline is exact).
    pub supersampling: usize,
    /// The pressure law.
    pub pressure: PressureLaw,
    /// The sensor's non-ideal effects.
    pub noise: SensorNoise,
    /// Seed of the sensor's random processes (gain map, dead tactels, read noise).
    pub seed: u64,
}

/// The largest pad the fixed-size scratch buffers accept (rows and columns).
pub const MAX_TACTELS_PER_SIDE: usize = 64;

impl Default for TactileModel {
    /// The seed's sensor (§6): 16x16 tactels over 10x10 mm, 10 frames per second, ideal.
    fn default() -> Self {
        Self {
            rows: 16,
            cols: 16,
            width_m: 0.010,
            height_m: 0.010,
            frame_rate_hz: 10.0,
            supersampling: 4,
            pressure: PressureLaw::default(),
            noise: SensorNoise {
                full_scale_pa: 400e3,
                ..SensorNoise::default()
            },
            seed: 0,
        }
    }
}

impl TactileModel {
    /// Tactel pitch along u, metres.
    pub fn pitch_u_m(&self) -> f64 {
        self.width_m / self.cols as f64
    }

    /// Tactel pitch along v, metres.
    pub fn pitch_v_m(&self) -> f64 {
        self.height_m / self.rows as f64
    }

    /// Area of one tactel, m².
    pub fn tactel_area_m2(&self) -> f64 {
        self.pitch_u_m() * self.pitch_v_m()
    }

    /// Centre of tactel (row, col) in the pad frame (u, v), metres. Row 0 is at the
    /// smallest v (outside the object), column 0 at the smallest u.
    pub fn tactel_centre(&self, row: usize, col: usize) -> (f64, f64) {
        (
            (col as f64 + 0.5) * self.pitch_u_m() - 0.5 * self.width_m,
            (row as f64 + 0.5) * self.pitch_v_m() - 0.5 * self.height_m,
        )
    }

    /// The sample period, seconds.
    pub fn frame_period_s(&self) -> f64 {
        1.0 / self.frame_rate_hz
    }
}
