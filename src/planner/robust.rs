//! Robust grasp quality: how a grasp fares when every finger lands off its planned contact.
//!
//! The hand's positioning error is a 2-D offset per fingertip (`[errors] finger_sigma_mm`).
//! A guarded approach along the planned inward normal absorbs its normal part, so what
//! changes the grasp is the tangential part: the finger's approach line is shifted by
//! δ ~ N(0, σ²) along the contact's tangent, and it touches wherever that line first meets
//! the object. Near a convex vertex the line may miss the object (the finger slides off);
//! near a concave corner it may meet another edge first, with another normal. Each
//! Monte-Carlo sample casts the three shifted lines, takes the contacts they hit and
//! evaluates the grasp with the planner's own tests and asks the hand whether it can still
//! reach the shifted contacts; a miss or an unreachable sample is a failed sample.
//!
//! Tried and measured on the corpus's development half: drawing the normal part too and
//! asking the hand to follow the approach paths displaced by the full 2-D offsets did not
//! help (held 70.7 → 70.5 % open, 77.8 → 76.8 % closed, objects pushed 30 → 55 of 883), so
//! the sampler stays tangential.
//!
//! The figures are those of Dex-Net's robust metrics: the probability of force closure
//! and the expected ε (with ε = 0 for a sample that is not force closure). The draws come
//! from one seeded stream, the same for every grasp (common random numbers), so two grasps
//! are compared on the same offsets and the ranking is reproducible.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use super::closure::force_closure_wrench;
use super::contact::{Contact, PreparedContact};
use super::feasibility::GraspFeasibility;
use super::quality::epsilon_l1;
use crate::geometry::Polygon;
use crate::rng::SplitMix64;

/// How grasps are ranked under positioning error (`[planner.robust]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobustParams {
    /// Monte-Carlo samples per grasp (0: rank by the seed's score only). Ranking runs only
    /// when the σ is positive.
    pub samples: usize,
    /// Tangential positioning σ per finger, metres; absent: the trial's per-finger σ
    /// (`[errors] finger_sigma_mm`), which the trial fills in before planning.
    pub sigma_m: Option<f64>,
    /// How far past the planned contact depth a finger searches before it counts as a
    /// miss, metres (the approach's overtravel).
    pub overtravel_m: f64,
    /// Seed of the offsets (the same offsets for every grasp).
    pub seed: u64,
    /// How many of the seed's best-ranked grasps are evaluated and re-ranked.
    pub candidates: usize,
    /// How many of the robust leaders are evaluated again with the hand asked to reach
    /// every shifted grasp, and re-ranked by that (the hand's test costs about as much as
    /// the rest of the plan).
    pub hand_checked: usize,
}

impl Default for RobustParams {
    fn default() -> Self {
        Self {
            samples: 64,
            sigma_m: None,
            overtravel_m: 0.005,
            seed: 0x0072_6f62_7573_7421,
            candidates: 200,
            hand_checked: 10,
        }
    }
}

/// A grasp's quality under positioning error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobustQuality {
    /// Samples drawn.
    pub samples: usize,
    /// The σ they were drawn with, metres.
    pub sigma_m: f64,
    /// Share of samples whose three lines all hit the object and are force closure.
    pub p_force_closure: f64,
    /// Share of samples whose contacts the hand can also reach (and that are force
    /// closure): what the grasp keeps when the shifted contacts must still be executable.
    pub p_feasible: f64,
    /// Mean ε over the samples (0 for a sample that is not force closure).
    pub expected_epsilon: f64,
    /// The 10th percentile of ε over the samples: what the grasp keeps in a bad case.
    pub epsilon_p10: f64,
    /// The median of ε over the samples: the ε the grasp has more likely than not.
    pub epsilon_p50: f64,
}

/// The offsets of a robust evaluation, drawn once: `samples` × 3 tangential shifts.
#[derive(Debug, Clone)]
pub struct RobustSampler {
    offsets_m: Vec<[f64; 3]>,
    sigma_m: f64,
    overtravel_m: f64,
    eps: Vec<f64>,
}

impl RobustSampler {
    /// Draws the offsets for σ `sigma_m`.
    pub fn new(params: &RobustParams, sigma_m: f64) -> Self {
        let mut rng = SplitMix64::new(params.seed);
        let offsets_m = (0..params.samples)
            .map(|_| std::array::from_fn(|_| rng.next_gaussian() * sigma_m))
            .collect();
        Self {
            offsets_m,
            sigma_m,
            overtravel_m: params.overtravel_m,
            eps: Vec::with_capacity(params.samples),
        }
    }

    /// The robust quality of the grasp with contacts `contacts` (finger order) on
    /// `polygon` (the planner's, CCW), com `com`, torque scale `rho_m`, friction
    /// half-angle `alpha_rad`.
    pub fn evaluate<H: GraspFeasibility + ?Sized>(
        &mut self,
        polygon: &Polygon,
        contacts: &[Contact; 3],
        com: Point2<f64>,
        rho_m: f64,
        alpha_rad: f64,
        hand: &H,
    ) -> RobustQuality {
        let (sin_a, cos_a) = alpha_rad.sin_cos();
        self.eps.clear();
        let mut closed = 0usize;
        let mut feasible = 0usize;
        for shift in &self.offsets_m {
            let mut hit = [None; 3];
            for (i, c) in contacts.iter().enumerate() {
                hit[i] = cast(polygon, c, shift[i], self.overtravel_m);
            }
            let (eps, reach) = match hit {
                [Some(a), Some(b), Some(c)] => {
                    let tri = [a, b, c].map(|k| PreparedContact::new(&k, com, rho_m, cos_a, sin_a));
                    if force_closure_wrench(&tri) {
                        // The hand is asked only for force-closure samples (the costlier test).
                        (
                            epsilon_l1(&tri, alpha_rad).max(0.0),
                            hand.check(&[a, b, c]).is_ok(),
                        )
                    } else {
                        (0.0, false)
                    }
                }
                _ => (0.0, false),
            };
            closed += usize::from(eps > 0.0);
            feasible += usize::from(eps > 0.0 && reach);
            // A shifted grasp the hand cannot execute holds nothing.
            self.eps.push(if reach { eps } else { 0.0 });
        }
        let n = self.eps.len();
        if n == 0 {
            return RobustQuality {
                samples: 0,
                sigma_m: self.sigma_m,
                p_force_closure: f64::NAN,
                p_feasible: f64::NAN,
                expected_epsilon: f64::NAN,
                epsilon_p10: f64::NAN,
                epsilon_p50: f64::NAN,
            };
        }
        let mean = self.eps.iter().sum::<f64>() / n as f64;
        self.eps.sort_unstable_by(f64::total_cmp);
        RobustQuality {
            samples: n,
            sigma_m: self.sigma_m,
            p_force_closure: closed as f64 / n as f64,
            p_feasible: feasible as f64 / n as f64,
            expected_epsilon: mean,
            epsilon_p10: self.eps[n / 10],
            epsilon_p50: self.eps[n / 2],
        }
    }
}

/// Where a finger planned at `contact`, its approach line shifted by `shift_m` along the
/// tangent, first meets the object: the contact there (point, inward normal of the edge
/// hit), or `None` when the line passes the object or meets it more than `overtravel_m`
/// past the planned depth.
pub fn cast(
    polygon: &Polygon,
    contact: &Contact,
    shift_m: f64,
    overtravel_m: f64,
) -> Option<Contact> {
    let n = contact.inward_normal;
    let t = Vector2::new(-n.y, n.x);
    // The line p0 + λ n, λ measured from the planned depth.
    let p0 = contact.point + t * shift_m;
    let v = polygon.vertices();
    let k = v.len();
    let mut best: Option<(f64, usize)> = None;
    for i in 0..k {
        let (a, b) = (v[i], v[(i + 1) % k]);
        let e = b - a;
        // Entering edges only: the approach direction points into the object, against
        // the edge's outward normal (CCW polygon: outward = (e.y, −e.x)).
        let outward = Vector2::new(e.y, -e.x);
        let denom = n.dot(&outward);
        if denom >= 0.0 {
            continue;
        }
        // Solve p0 + λ n = a + μ e, μ in [0, 1].
        let cross = |u: Vector2<f64>, w: Vector2<f64>| u.x * w.y - u.y * w.x;
        let d = cross(n, e);
        if d.abs() < 1e-15 {
            continue;
        }
        let ap = a - p0;
        let lambda = cross(ap, e) / d;
        let mu = cross(ap, n) / d;
        if !(0.0..=1.0).contains(&mu) {
            continue;
        }
        if best.is_none_or(|(l, _)| lambda < l) {
            best = Some((lambda, i));
        }
    }
    let (lambda, i) = best?;
    if lambda > overtravel_m {
        return None;
    }
    let (a, b) = (v[i], v[(i + 1) % k]);
    let e = b - a;
    let inward = Vector2::new(-e.y, e.x);
    Some(Contact::new(Point2::from(p0.coords + n * lambda), inward))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::AlwaysFeasible;

    fn square() -> Polygon {
        Polygon::new(vec![
            Point2::new(-0.02, -0.02),
            Point2::new(0.02, -0.02),
            Point2::new(0.02, 0.02),
            Point2::new(-0.02, 0.02),
        ])
        .unwrap()
    }

    #[test]
    fn a_shifted_line_slides_along_the_edge_and_misses_past_the_vertex() {
        let sq = square();
        // On the top edge, pointing down (inward −y); tangent (−n.y, n.x) = (1, 0).
        let c = Contact::new(Point2::new(0.0, 0.02), Vector2::new(0.0, -1.0));
        let hit = cast(&sq, &c, 0.005, 0.005).expect("on the edge");
        assert!((hit.point - Point2::new(0.005, 0.02)).norm() < 1e-12);
        assert!((hit.inward_normal - Vector2::new(0.0, -1.0)).norm() < 1e-12);
        // 25 mm along: beyond the right vertex at 20 mm; the line passes the square.
        assert!(cast(&sq, &c, 0.025, 0.005).is_none());
    }

    #[test]
    fn an_opposed_pair_with_a_third_finger_stays_closed_under_small_errors() {
        let sq = square();
        let contacts = [
            Contact::new(Point2::new(-0.02, 0.0), Vector2::new(1.0, 0.0)),
            Contact::new(Point2::new(0.02, 0.005), Vector2::new(-1.0, 0.0)),
            Contact::new(Point2::new(0.0, 0.02), Vector2::new(0.0, -1.0)),
        ];
        let params = RobustParams {
            samples: 200,
            ..RobustParams::default()
        };
        let rho = 0.02 * 2f64.sqrt();
        let alpha = 17f64.to_radians();
        let small = RobustSampler::new(&params, 0.0005).evaluate(
            &sq,
            &contacts,
            Point2::origin(),
            rho,
            alpha,
            &AlwaysFeasible,
        );
        let large = RobustSampler::new(&params, 0.03).evaluate(
            &sq,
            &contacts,
            Point2::origin(),
            rho,
            alpha,
            &AlwaysFeasible,
        );
        assert_eq!(small.p_force_closure, 1.0, "{small:?}");
        // σ = 30 mm throws most lines off a 40 mm square.
        assert!(large.p_force_closure < 0.5, "{large:?}");
        assert!(large.expected_epsilon < small.expected_epsilon);
    }
}
