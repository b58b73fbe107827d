//! Planner tunables (`[planner]` in a scene file) and their validation.
//!
//! Lengths are metres; the friction half-angle is given in degrees because the
//! scene file is an edge that people write by hand (the seed quotes α = 17°).

use serde::{Deserialize, Serialize};

use super::robust::RobustParams;
use thiserror::Error;

/// Why a [`PlannerParams`] value is unusable. Every variant names the field.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlannerParamsError {
    /// A real-valued field is NaN, infinite or outside its range.
    #[error("planner.{field} = {value}: expected {expected}")]
    OutOfRange {
        /// Dotted field name, as written in the scene file.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// An integer field is outside its range.
    #[error("planner.{field} = {value}: expected {expected}")]
    BadCount {
        /// Dotted field name, as written in the scene file.
        field: &'static str,
        /// The offending value.
        value: usize,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// A bound's minimum exceeds its maximum.
    #[error("planner.{field}: min {min} exceeds max {max}")]
    EmptyBound {
        /// Dotted field name of the bound.
        field: &'static str,
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
    },
}

/// Where contact points are placed on each grasp region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ContactSampling {
    /// One contact at the region's midpoint (the seed's Table 1).
    Midpoint,
    /// `per_region` contacts evenly spread over the part of the region where a
    /// fingertip of radius f_r fits (from f_r to length − f_r); 1 gives the midpoint.
    Points {
        /// Contacts per region (1..=64).
        per_region: usize,
    },
}

impl Default for ContactSampling {
    /// Five contacts per region: dense enough that the best grasp is not an artefact of
    /// midpoints (on the corpus's development half, 1 → 5 raised the held share by 8
    /// points with the seed's ranking, and more than that with the robust one).
    fn default() -> Self {
        ContactSampling::Points { per_region: 5 }
    }
}

impl ContactSampling {
    /// Contacts per region.
    pub fn per_region(self) -> usize {
        match self {
            ContactSampling::Midpoint => 1,
            ContactSampling::Points { per_region } => per_region,
        }
    }
}

/// Which finger assignments are offered to the hand for a force-closure contact triple.
///
/// Force closure does not depend on which finger touches which contact, so the
/// planner tests each unordered triple once and only then assigns fingers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FingerOrder {
    /// The three rotations of the contacts' counter-clockwise order about the
    /// focus point (fingers f1, f2, f3 sit counter-clockwise around the palm, so
    /// the other three orders cross two fingers).
    #[default]
    CcwRotations,
    /// All six permutations.
    AllPermutations,
}

/// A closed interval; an absent end is unbounded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// Lower end (inclusive).
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper end (inclusive).
    #[serde(default)]
    pub max: Option<f64>,
}

impl Bound {
    /// Whether `x` lies in the interval.
    pub fn contains(&self, x: f64) -> bool {
        self.min.is_none_or(|m| x >= m) && self.max.is_none_or(|m| x <= m)
    }

    fn validate(&self, field: &'static str) -> Result<(), PlannerParamsError> {
        crate::model::note_range(
            || format!("planner.{field}"),
            || "finite ends, min ≤ max; either may be absent (unbounded)".into(),
        );
        for v in [self.min, self.max].into_iter().flatten() {
            if !v.is_finite() {
                return Err(PlannerParamsError::OutOfRange {
                    field,
                    value: v,
                    expected: "a finite bound",
                });
            }
        }
        if let (Some(min), Some(max)) = (self.min, self.max)
            && min > max
        {
            return Err(PlannerParamsError::EmptyBound { field, min, max });
        }
        Ok(())
    }
}

/// The seed's quality test: the range of acceptable measures for a best grasp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct AcceptanceBounds {
    /// Radius R of the focus ball, metres.
    #[serde(default)]
    pub focus_radius_m: Bound,
    /// Distance d from the focus point to the centre of mass, metres.
    #[serde(default)]
    pub focus_offset_m: Bound,
    /// Ferrari–Canny ε (L1, unit normal forces, torque over the object size ρ).
    #[serde(default)]
    pub epsilon: Bound,
}

/// Weights of the ranking score `w_R·R/ρ − w_d·d/ρ + w_ε·ε` (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RankingWeights {
    /// Weight of the focus radius R (larger is better).
    pub focus_radius: f64,
    /// Weight of the focus offset d (smaller is better).
    pub focus_offset: f64,
    /// Weight of ε (larger is better).
    pub epsilon: f64,
}

impl Default for RankingWeights {
    fn default() -> Self {
        Self {
            focus_radius: 1.0,
            focus_offset: 1.0,
            epsilon: 1.0,
        }
    }
}

/// The default of [`PlannerParams::vertex_max_turn_deg`].
pub const VERTEX_MAX_TURN_DEG: f64 = 60.0;

/// Everything the planner can be tuned with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// Fingertip radius f_r, metres; regions shorter than 2·f_r are rejected (seed eq. 6).
    pub fingertip_radius_m: f64,
    /// Friction half-angle α, degrees (μ = tan α), in (0, 80].
    pub friction_half_angle_deg: f64,
    /// Contact placement on each region.
    pub contact_sampling: ContactSampling,
    /// Convex vertices that turn the contour by at most this, degrees, and touch a
    /// segment shorter than 2·f_r are grasp regions too (one contact at the vertex, on
    /// the bisector normal): what a smooth outline's polygon offers a round fingertip.
    /// With any limit > 0, a segment shorter than 2·f_r but at least f_r long between two
    /// convex vertices is a region too (one contact at its midpoint, on its normal).
    /// 0: none of either, the seed's regions only. In [0, 90).
    pub vertex_max_turn_deg: f64,
    /// Allow two fingers on one region when their contacts are at least 2·f_r
    /// apart (the tips then do not overlap). Three on one region are never
    /// candidates: equal normals cannot give force closure.
    pub allow_shared_region: bool,
    /// Finger assignments offered to the feasibility check.
    pub finger_order: FingerOrder,
    /// Half-size of the square window around the centre of mass, in units of
    /// the object size ρ, inside which the focus ball is sought. The set of
    /// focus points can be unbounded (nearly parallel forces); a focus far from
    /// the object is of no use, and the window keeps R finite.
    pub focus_window_rho: f64,
    /// Acceptance bounds of the quality test.
    pub acceptance: AcceptanceBounds,
    /// Ranking weights.
    pub ranking: RankingWeights,
    /// How many best grasps G_b to keep (≥ 1).
    pub best_count: usize,
    /// How many rejected contact triples to keep per reason (a reproducible
    /// reservoir sample; the counts are always complete).
    pub rejected_sample_per_reason: usize,
    /// Seed of that sample.
    pub sample_seed: u64,
    /// Ranking under positioning error (`[planner.robust]`).
    pub robust: RobustParams,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            fingertip_radius_m: 0.005,
            friction_half_angle_deg: 17.0,
            contact_sampling: ContactSampling::default(),
            vertex_max_turn_deg: VERTEX_MAX_TURN_DEG,
            allow_shared_region: true,
            finger_order: FingerOrder::CcwRotations,
            focus_window_rho: 2.0,
            acceptance: AcceptanceBounds::default(),
            ranking: RankingWeights::default(),
            best_count: 5,
            rejected_sample_per_reason: 64,
            sample_seed: 0x0067_7261_7370,
            robust: RobustParams::default(),
        }
    }
}

fn check_real(
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), PlannerParamsError> {
    crate::model::note_range(|| format!("planner.{field}"), || expected.to_string());
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(PlannerParamsError::OutOfRange {
            field,
            value,
            expected,
        })
    }
}

impl PlannerParams {
    /// The seed paper's planner: one contact at each region's midpoint, ranked by the
    /// focus ball and ε alone (no robust ranking) — the grasp map of its Table 1.
    pub fn seed_paper() -> Self {
        Self {
            contact_sampling: ContactSampling::Midpoint,
            vertex_max_turn_deg: 0.0,
            robust: RobustParams {
                samples: 0,
                ..RobustParams::default()
            },
            ..Self::default()
        }
    }

    /// The friction half-angle in radians.
    pub fn friction_half_angle_rad(&self) -> f64 {
        self.friction_half_angle_deg.to_radians()
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), PlannerParamsError> {
        let f = self.fingertip_radius_m;
        check_real(
            "fingertip_radius_m",
            f,
            f > 0.0,
            "a positive length in metres",
        )?;
        let a = self.friction_half_angle_deg;
        check_real(
            "friction_half_angle_deg",
            a,
            a > 0.0 && a <= 80.0,
            "degrees in (0, 80]",
        )?;
        crate::model::note_range(
            || "planner.contact_sampling".into(),
            || {
                "\"midpoint\" or { points = { per_region = K } } with K an integer in [1, 64]"
                    .into()
            },
        );
        let k = self.contact_sampling.per_region();
        if !(1..=64).contains(&k) {
            return Err(PlannerParamsError::BadCount {
                field: "contact_sampling.points.per_region",
                value: k,
                expected: "1..=64",
            });
        }
        let v = self.vertex_max_turn_deg;
        check_real(
            "vertex_max_turn_deg",
            v,
            (0.0..90.0).contains(&v),
            "degrees in [0, 90)",
        )?;
        let w = self.focus_window_rho;
        check_real(
            "focus_window_rho",
            w,
            w > 0.0 && w <= 1e3,
            "a multiple of the object size in (0, 1000]",
        )?;
        self.acceptance
            .focus_radius_m
            .validate("acceptance.focus_radius_m")?;
        self.acceptance
            .focus_offset_m
            .validate("acceptance.focus_offset_m")?;
        self.acceptance.epsilon.validate("acceptance.epsilon")?;
        let r = &self.ranking;
        check_real(
            "ranking.focus_radius",
            r.focus_radius,
            r.focus_radius >= 0.0,
            "a non-negative weight",
        )?;
        check_real(
            "ranking.focus_offset",
            r.focus_offset,
            r.focus_offset >= 0.0,
            "a non-negative weight",
        )?;
        check_real(
            "ranking.epsilon",
            r.epsilon,
            r.epsilon >= 0.0,
            "a non-negative weight",
        )?;
        let rb = &self.robust;
        crate::model::note_range(
            || "planner.robust.samples".into(),
            || "integer in [0, 100000]".into(),
        );
        if rb.samples > 100_000 {
            return Err(PlannerParamsError::BadCount {
                field: "robust.samples",
                value: rb.samples,
                expected: "0..=100000",
            });
        }
        if rb.candidates == 0 {
            return Err(PlannerParamsError::BadCount {
                field: "robust.candidates",
                value: 0,
                expected: "at least 1",
            });
        }
        crate::model::note_range(
            || "planner.robust.sigma_m".into(),
            || "a length in [0, 0.05] m".into(),
        );
        if let Some(s) = rb.sigma_m {
            check_real(
                "robust.sigma_m",
                s,
                (0.0..=0.05).contains(&s),
                "a length in [0, 0.05] m",
            )?;
        }
        check_real(
            "robust.overtravel_m",
            rb.overtravel_m,
            rb.overtravel_m > 0.0 && rb.overtravel_m <= 0.05,
            "a length in (0, 0.05] m",
        )?;
        if self.best_count == 0 {
            return Err(PlannerParamsError::BadCount {
                field: "best_count",
                value: 0,
                expected: "at least 1",
            });
        }
        Ok(())
    }
}
