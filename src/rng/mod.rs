//! The crate's one deterministic random number generator (SplitMix64), its normal
//! samplers, and the named streams every purpose draws from.
//!
//! Two normal samplers, for two volumes: [`SplitMix64::next_gaussian`] (Box–Muller, exact)
//! for everything drawn a few times per trial or frame, and [`NormalTable`] (a 16-bit
//! inverse-CDF table, tails cut at ±4.3σ) for per-pixel camera noise, 25 k deviates a
//! frame. Measured when unifying them: with exact Gaussian camera noise at σ = 8 grey
//! levels, vision found a spurious vertex in 2 of the bar's 40 noisy frames of
//! `tests/vision.rs` (the table's frames give none), so the camera keeps the table: the
//! change would not preserve behaviour, and vision's robustness to noise tails is its own
//! work.
//!
//! The crate has no `rand` dependency: every stage that needs randomness (the trial's
//! positioning errors, camera and tactile sensor noise, the planner's reproducible
//! samples, synthetic test frames) draws from this generator. SplitMix64 passes BigCrush
//! and is a few instructions per draw, which is all that is needed here.
//!
//! Each purpose draws from its own [`Stream`] of a seed, so switching one effect on (say
//! camera noise) does not change the numbers another draws (say the finger offsets), and
//! no module salts seeds of its own.

mod table;

pub use table::{NormalTable, inverse_normal_cdf};

/// The golden-ratio increment of SplitMix64, also used to spread per-index seeds.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// What a stream of random numbers is for; each has its own salt, fixed forever (results
/// files and regression tests depend on them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The trial's positioning errors (fingers, object, camera calibration).
    TrialErrors,
    /// Camera read noise (hashed once more: see [`Stream::hashed_seed`]).
    CameraNoise,
    /// Camera salt-and-pepper pixels (hashed once more).
    CameraSaltPepper,
    /// A tactile pad's fixed pattern: per-tactel gains and dead tactels.
    TactileFixedPattern,
    /// A tactile pad's read noise, frame after frame.
    TactileReadNoise,
}

impl Stream {
    const fn salt(self) -> u64 {
        match self {
            Stream::TrialErrors => 0x5EED_E770_75A1_0C11,
            Stream::CameraNoise => 0x6E6F_6973_655F_7631,
            Stream::CameraSaltPepper => 0x7361_6C74_5F76_3100,
            Stream::TactileFixedPattern => 0x5EED_6A1D_0000_0001,
            Stream::TactileReadNoise => 0x0015_E000_0000_0002,
        }
    }

    /// The generator of this stream of `seed`.
    pub fn rng(self, seed: u64) -> SplitMix64 {
        SplitMix64::new(seed ^ self.salt())
    }

    /// A seed for this stream of `seed`, passed once through the generator (the camera's
    /// streams: nearby seeds give unrelated noise fields).
    pub fn hashed_seed(self, seed: u64) -> u64 {
        self.rng(seed).next_u64()
    }
}

/// The seed of item `index` (a finger, a pad) of a family seeded with `seed`.
pub fn seed_for_index(seed: u64, index: usize) -> u64 {
    seed.wrapping_add((index as u64 + 1).wrapping_mul(GOLDEN))
}

/// A stable 64-bit key of a name (FNV-1a): the same bytes give the same key on every
/// platform and build, so a scene's name can seed its own streams.
pub fn name_key(name: &str) -> u64 {
    name.bytes().fold(0xCBF2_9CE4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3)
    })
}

/// A model's fixed seed (a sensor's, say) combined with a trial's seed: fresh draws per
/// trial, reproducible from both.
pub fn seed_for_trial(model_seed: u64, trial_seed: u64) -> u64 {
    model_seed ^ trial_seed.wrapping_mul(GOLDEN)
}

/// SplitMix64 (Steele, Lea, Flood 2014): a 64-bit state, one draw per step.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`; equal seeds give equal sequences.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), with 53 random bits.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Uniform integer in 0..n (n > 0), by Lemire's multiply-shift (bias < n / 2⁶⁴).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }

    /// Uniform integer in `[lo, hi]` (inclusive); returns `lo` if `hi < lo`.
    pub fn range_i32(&mut self, lo: i32, hi: i32) -> i32 {
        if hi <= lo {
            return lo;
        }
        let span = (hi as i64 - lo as i64 + 1) as u64;
        (lo as i64 + (self.next_u64() % span) as i64) as i32
    }

    /// A standard normal deviate: the crate's one normal sampler (Box–Muller, exact up to
    /// rounding; the second of the pair is discarded so that every deviate costs two
    /// uniform draws and streams stay aligned whatever is drawn between them).
    pub fn next_gaussian(&mut self) -> f64 {
        // 1 - u lies in (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.next_f64();
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_sequence_and_range() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        for _ in 0..1000 {
            let x = a.next_f64();
            assert_eq!(x, b.next_f64());
            assert!((0.0..1.0).contains(&x));
            assert!(a.below(5) < 5);
            b.below(5);
        }
        // The first output for seed 0 is the published SplitMix64 reference value.
        assert_eq!(SplitMix64::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
    }
}
