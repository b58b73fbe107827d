//! Robust grasp quality: how a grasp fares when every finger lands off its planned contact.
//!
//! The hand's positioning error is a 2-D offset per fingertip (`[errors] finger_sigma_mm`).
//! Its tangential part shifts the finger's approach line along the contact's tangent, and
//! the finger touches wherever that line first meets the object: near a convex vertex the
//! line may miss the object (the finger slides off); near a concave corner it may meet
//! another edge first, with another normal. The whole offset decides whether the finger
//! can start: the trial plans its approach from the displaced contact and refuses the
//! trial when the hand cannot. Each Monte-Carlo sample casts the three shifted lines,
//! takes the contacts they hit, evaluates them with the planner's own tests, and asks the
//! hand whether every finger can plan its displaced approach
//! ([`GraspFeasibility::approach_feasible`], cached per finger, contact and sample, and
//! asked only of force-closure samples) and, when asked, whether it can reach the shifted
//! contacts together.
//!
//! A sample succeeds when it is reachable, force closure, and its ε resists the trial's
//! load ([`HoldRequirement`]); grasps rank by the share of successes, then by the expected
//! ε: an unreachable or too weak sample fails the trial outright, where a lower ε that
//! still covers the load does not. The other figures are those of Dex-Net's robust
//! metrics: the probability of force closure and the expected ε (with ε = 0 for a sample
//! that fails). The draws come from seeded streams, the same for every grasp (common
//! random numbers), so two grasps are compared on the same offsets and the ranking is
//! reproducible.

use std::collections::HashMap;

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
    /// Positioning σ per finger and axis, metres; absent: the trial's per-finger σ
    /// (`[errors] finger_sigma_mm`, at least a camera pixel: `trial::camera_ranking`), which
    /// the trial fills in before planning.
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
    /// What a sample must resist to count as a success. Not a scene key: the trial fills
    /// it in from its disturbance protocol and squeeze before planning; absent, every
    /// force-closure sample counts.
    #[serde(skip)]
    pub requirement: Option<HoldRequirement>,
    /// What orders grasps of equal chance to hold. Not a scene key: the trial chooses it
    /// (`trial::camera_ranking`).
    #[serde(skip)]
    pub among_equals: AmongEquals,
}

/// The second key of the robust order, among grasps of equal chance to hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AmongEquals {
    /// The expected ε under the samples: what a positioning error leaves of the grasp.
    #[default]
    ExpectedEpsilon,
    /// The seed's score (the map's preselection order): with perfect fingers the samples
    /// stand only for the camera's pixel, and they decide whether a grasp holds at all,
    /// not which of the grasps that hold is best.
    SeedScore,
}

/// The load a grasp must resist and the squeeze that resists it: a sample succeeds when
/// its ε (L1: wrenches per unit total normal force, torque over ρ) times the total normal
/// force covers the larger of the force and the torque over ρ, the rule of the trial's
/// hold prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldRequirement {
    /// The disturbance force, newtons.
    pub force_n: f64,
    /// The disturbance torque, newton-metres.
    pub torque_nm: f64,
    /// The sum of the fingers' squeeze forces, newtons.
    pub total_normal_n: f64,
}

impl HoldRequirement {
    /// The ε a grasp of torque scale `rho_m` needs.
    pub fn epsilon_needed(&self, rho_m: f64) -> f64 {
        self.force_n.max(self.torque_nm / rho_m.max(1e-9)) / self.total_normal_n.max(1e-12)
    }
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
            requirement: None,
            among_equals: AmongEquals::ExpectedEpsilon,
        }
    }
}

impl RobustParams {
    /// The σ the planner ranks under, when it ranks robustly at all (samples drawn and a
    /// positive σ); `None` leaves the seed's ranking.
    pub fn active_sigma_m(&self) -> Option<f64> {
        let sigma_m = self.sigma_m.unwrap_or(0.0);
        (self.samples > 0 && sigma_m > 0.0).then_some(sigma_m)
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
    /// Share of samples that are force closure, reachable (when the hand was asked) and
    /// resist the [`HoldRequirement`]: the grasp's chance to hold, and the ranking's first
    /// key (an unreachable or too weak sample fails the trial outright, where a lower ε
    /// that still covers the load does not).
    pub p_success: f64,
    /// The second key of the order ([`AmongEquals`]): the expected ε, or the grasp's seed
    /// score when the map ranks so (set by the map).
    #[serde(skip)]
    pub among_equals_key: f64,
}

impl RobustQuality {
    /// This quality with its second rank key set for `order`: the expected ε, or the
    /// grasp's seed score `seed_score` (`None`, no focus: ranked last among equals).
    pub fn ordered_by(mut self, order: AmongEquals, seed_score: Option<f64>) -> Self {
        self.among_equals_key = match order {
            AmongEquals::ExpectedEpsilon => self.expected_epsilon,
            AmongEquals::SeedScore => seed_score.unwrap_or(f64::NEG_INFINITY),
        };
        self
    }

    /// The planner's robust order, higher first: the chance to hold, then (among equals)
    /// the expected ε or the seed's score ([`AmongEquals`]).
    pub fn rank_key(&self) -> (f64, f64) {
        (self.p_success, self.among_equals_key)
    }
}

/// The offsets of a robust evaluation, drawn once: `samples` × 3 fingers, each a
/// tangential shift and a normal one.
#[derive(Debug, Clone)]
pub struct RobustSampler {
    offsets_m: Vec<[f64; 3]>,
    normal_offsets_m: Vec<[f64; 3]>,
    sigma_m: f64,
    /// The offsets' seed ([`RobustParams::seed`]).
    seed: u64,
    overtravel_m: f64,
    requirement: Option<HoldRequirement>,
    eps: Vec<f64>,
    /// Row of [`Self::reach_state`] for finger i and a contact, by (finger, the contact's
    /// bits): grasps share their contacts, and the approach plan is the costly part.
    reach_rows: HashMap<(usize, [u64; 4]), usize>,
    /// Whether the finger of a row can plan its approach under each sample's offset
    /// ([`REACH_UNKNOWN`] until a grasp needs it), one row of `samples` entries per
    /// (finger, contact).
    reach_state: Vec<u8>,
    /// The samples' hand-independent results, shared with later maps of the same object.
    samples: SampleCache,
}

/// What a robust evaluation finds under one sample before it asks the hand: whether the
/// shifted lines all meet the object in a force-closure grasp, its ε and the contacts hit.
#[derive(Debug, Clone, Copy)]
struct SampleRecord {
    closed: bool,
    epsilon: f64,
    hits: [Contact; 3],
}

/// The hand-independent part of robust evaluations (each sample's casts, force closure
/// and ε) by contact triple: maps planned for one object with one set of robust
/// parameters but other hands (the palm placed elsewhere) share it, as the grasp's
/// leaders do when evaluated again with the hand. It remembers what it was computed for
/// and starts over when asked about anything else, so a stale entry is never used.
#[derive(Debug, Clone, Default)]
pub struct SampleCache {
    /// What the entries were computed for: the offsets (samples, seed, σ), overtravel,
    /// centre of mass (x, y), torque scale and friction half-angle, as bits.
    fingerprint: Option<[u64; 8]>,
    /// ... and the polygon's vertices, as bits (x, y of each): kept whole, not hashed, so
    /// that two outlines can never pass for one.
    polygon_bits: Vec<u64>,
    /// First record of each triple's row, by the triple's contact bits (finger order).
    rows: HashMap<[u64; 12], usize>,
    records: Vec<SampleRecord>,
}

impl SampleCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Entries held (triples × samples).
    pub fn len(&self) -> usize {
        self.records.len()
    }

    /// Whether it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }
}

/// Whether `bits` are `polygon`'s vertices, bit for bit (see [`SampleCache`]).
fn is_polygon(bits: &[u64], polygon: &Polygon) -> bool {
    let v = polygon.vertices();
    bits.len() == 2 * v.len()
        && v.iter()
            .zip(bits.chunks_exact(2))
            .all(|(p, b)| p.x.to_bits() == b[0] && p.y.to_bits() == b[1])
}

/// A [`RobustSampler::reach_state`] entry not computed yet: only force-closure samples ask
/// the hand, and a sample stops at its first finger that cannot approach.
const REACH_UNKNOWN: u8 = 2;

impl RobustSampler {
    /// Draws the offsets for σ `sigma_m`.
    pub fn new(params: &RobustParams, sigma_m: f64) -> Self {
        Self::with_cache(params, sigma_m, SampleCache::new())
    }

    /// [`Self::new`] reusing the hand-independent results of `cache` where they apply
    /// (the same object and parameters); [`Self::into_cache`] hands them on.
    pub fn with_cache(params: &RobustParams, sigma_m: f64, cache: SampleCache) -> Self {
        let mut rng = SplitMix64::new(params.seed);
        let offsets_m = (0..params.samples)
            .map(|_| std::array::from_fn(|_| rng.next_gaussian() * sigma_m))
            .collect();
        // A stream of its own, so the tangential shifts are those of before.
        let mut rng = SplitMix64::new(params.seed ^ 0x6e6f_726d_616c_0000);
        let normal_offsets_m = (0..params.samples)
            .map(|_| std::array::from_fn(|_| rng.next_gaussian() * sigma_m))
            .collect();
        Self {
            offsets_m,
            normal_offsets_m,
            sigma_m,
            seed: params.seed,
            overtravel_m: params.overtravel_m,
            requirement: params.requirement,
            eps: Vec::with_capacity(params.samples),
            reach_rows: HashMap::new(),
            reach_state: Vec::new(),
            samples: cache,
        }
    }

    /// The hand-independent results computed so far, for the next map of the object.
    pub fn into_cache(self) -> SampleCache {
        self.samples
    }

    /// The first of `contacts`' records in [`Self::samples`], computed on first use.
    fn sample_row(
        &mut self,
        polygon: &Polygon,
        contacts: &[Contact; 3],
        com: Point2<f64>,
        rho_m: f64,
        alpha_rad: f64,
    ) -> usize {
        let n = self.offsets_m.len();
        let fingerprint = [
            n as u64,
            self.seed,
            self.sigma_m.to_bits(),
            self.overtravel_m.to_bits(),
            com.x.to_bits(),
            com.y.to_bits(),
            rho_m.to_bits(),
            alpha_rad.to_bits(),
        ];
        let cache = &mut self.samples;
        if cache.fingerprint != Some(fingerprint) || !is_polygon(&cache.polygon_bits, polygon) {
            *cache = SampleCache {
                fingerprint: Some(fingerprint),
                polygon_bits: polygon
                    .vertices()
                    .iter()
                    .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
                    .collect(),
                ..SampleCache::default()
            };
        }
        let mut key = [0u64; 12];
        for (k, c) in key.chunks_exact_mut(4).zip(contacts) {
            k.copy_from_slice(&c.bits());
        }
        if let Some(&row) = cache.rows.get(&key) {
            return row;
        }
        let row = cache.records.len();
        let (sin_a, cos_a) = alpha_rad.sin_cos();
        for shift in &self.offsets_m {
            let mut hit = [None; 3];
            for (i, c) in contacts.iter().enumerate() {
                hit[i] = cast(polygon, c, shift[i], self.overtravel_m);
            }
            let record = match hit {
                [Some(a), Some(b), Some(c)] => {
                    let tri = [a, b, c].map(|k| PreparedContact::new(&k, com, rho_m, cos_a, sin_a));
                    let closed = force_closure_wrench(&tri);
                    SampleRecord {
                        closed,
                        epsilon: if closed {
                            epsilon_l1(&tri, alpha_rad).max(0.0)
                        } else {
                            0.0
                        },
                        hits: [a, b, c],
                    }
                }
                _ => SampleRecord {
                    closed: false,
                    epsilon: 0.0,
                    hits: *contacts,
                },
            };
            cache.records.push(record);
        }
        cache.rows.insert(key, row);
        row
    }

    /// The [`Self::reach_state`] row of finger `finger` at `contact`, added (unknown) on
    /// first use.
    fn reach_row(&mut self, finger: usize, contact: &Contact) -> usize {
        let key = (finger, contact.bits());
        let samples = self.offsets_m.len();
        let rows = self.reach_rows.len();
        *self.reach_rows.entry(key).or_insert_with(|| {
            self.reach_state.resize((rows + 1) * samples, REACH_UNKNOWN);
            rows
        })
    }

    /// Whether finger `finger` can plan its approach to `contact` under sample `j`'s 2-D
    /// offset (the trial's test, which the full offset decides, not the cast), computed
    /// once per row and sample.
    fn approaches<H: GraspFeasibility + ?Sized>(
        &mut self,
        row: usize,
        j: usize,
        finger: usize,
        contact: &Contact,
        hand: &H,
    ) -> bool {
        let state = &mut self.reach_state[row * self.offsets_m.len() + j];
        if *state == REACH_UNKNOWN {
            let n = contact.inward_normal;
            let t = Vector2::new(-n.y, n.x);
            let offset_m = t * self.offsets_m[j][finger] + n * self.normal_offsets_m[j][finger];
            *state = u8::from(hand.approach_feasible(finger, contact, offset_m));
        }
        *state == 1
    }

    /// The robust quality of the grasp with contacts `contacts` (finger order) on
    /// `polygon` (the planner's, CCW), com `com`, torque scale `rho_m`, friction
    /// half-angle `alpha_rad`. `hand` plans every finger's approach under each sample's
    /// offset; with `check_contacts` it is also asked to reach the shifted contacts
    /// together (fingertip collisions included).
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate<H: GraspFeasibility + ?Sized>(
        &mut self,
        polygon: &Polygon,
        contacts: &[Contact; 3],
        com: Point2<f64>,
        rho_m: f64,
        alpha_rad: f64,
        hand: &H,
        check_contacts: bool,
    ) -> RobustQuality {
        let rows: [usize; 3] = std::array::from_fn(|i| self.reach_row(i, &contacts[i]));
        let first = self.sample_row(polygon, contacts, com, rho_m, alpha_rad);
        let needed = self.requirement.map_or(0.0, |r| r.epsilon_needed(rho_m));
        self.eps.clear();
        let mut closed = 0usize;
        let mut feasible = 0usize;
        let mut succeeded = 0usize;
        for j in 0..self.offsets_m.len() {
            let record = self.samples.records[first + j];
            let (eps, reach) = if record.closed {
                // The hand is asked only for force-closure samples (the costlier tests),
                // finger by finger until one cannot approach.
                let approaches = (0..3).all(|i| self.approaches(rows[i], j, i, &contacts[i], hand));
                (
                    record.epsilon,
                    approaches && (!check_contacts || hand.check(&record.hits).is_ok()),
                )
            } else {
                (0.0, false)
            };
            closed += usize::from(eps > 0.0);
            feasible += usize::from(eps > 0.0 && reach);
            succeeded += usize::from(eps > 0.0 && reach && eps >= needed);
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
                p_success: f64::NAN,
                among_equals_key: f64::NAN,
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
            p_success: succeeded as f64 / n as f64,
            among_equals_key: mean,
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

    /// An opposed pair on the square's sides with a third finger on top: force closure.
    fn opposed_pair_and_top() -> [Contact; 3] {
        [
            Contact::new(Point2::new(-0.02, 0.0), Vector2::new(1.0, 0.0)),
            Contact::new(Point2::new(0.02, 0.005), Vector2::new(-1.0, 0.0)),
            Contact::new(Point2::new(0.0, 0.02), Vector2::new(0.0, -1.0)),
        ]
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
        let contacts = opposed_pair_and_top();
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
            true,
        );
        let large = RobustSampler::new(&params, 0.03).evaluate(
            &sq,
            &contacts,
            Point2::origin(),
            rho,
            alpha,
            &AlwaysFeasible,
            true,
        );
        assert_eq!(small.p_force_closure, 1.0, "{small:?}");
        // σ = 30 mm throws most lines off a 40 mm square.
        assert!(large.p_force_closure < 0.5, "{large:?}");
        assert!(large.expected_epsilon < small.expected_epsilon);
    }

    /// A hand that can plan an approach only when the finger lands less than `limit_m`
    /// off along the normal (outwards or in).
    struct NormalLimit {
        limit_m: f64,
    }

    impl GraspFeasibility for NormalLimit {
        fn check(&self, _: &[Contact; 3]) -> Result<(), super::super::RejectReason> {
            Ok(())
        }

        fn approach_feasible(&self, _: usize, c: &Contact, offset_m: Vector2<f64>) -> bool {
            offset_m.dot(&c.inward_normal).abs() < self.limit_m
        }
    }

    #[test]
    fn success_needs_the_approach_under_the_full_offset_and_enough_epsilon() {
        let sq = square();
        let contacts = opposed_pair_and_top();
        let rho = 0.02 * 2f64.sqrt();
        let alpha = 17f64.to_radians();
        let eval = |params: &RobustParams, hand: &dyn GraspFeasibility| {
            RobustSampler::new(params, 0.001).evaluate(
                &sq,
                &contacts,
                Point2::origin(),
                rho,
                alpha,
                hand,
                true,
            )
        };
        let params = RobustParams {
            samples: 256,
            ..RobustParams::default()
        };
        let free = eval(&params, &AlwaysFeasible);
        assert_eq!(free.p_force_closure, 1.0);
        // No requirement: every feasible sample succeeds.
        assert_eq!(free.p_success, free.p_feasible);
        // The normal part of the offset decides the approach: with a 1 mm σ and a 1 mm
        // limit, each finger passes with P(|N(0,1)| < 1) ≈ 0.68, all three ≈ 0.32.
        let tight = eval(&params, &NormalLimit { limit_m: 0.001 });
        assert_eq!(tight.p_force_closure, 1.0, "the casts are the same");
        assert!(
            (0.2..0.45).contains(&tight.p_success),
            "{tight:?}: expected about 0.68³"
        );
        assert!(tight.expected_epsilon < free.expected_epsilon);
        // A load the grasp's ε cannot carry with this squeeze: nothing succeeds, though
        // every sample is force closure.
        let heavy = RobustParams {
            requirement: Some(HoldRequirement {
                force_n: 100.0,
                torque_nm: 0.0,
                total_normal_n: 12.0,
            }),
            ..params
        };
        let h = eval(&heavy, &AlwaysFeasible);
        assert_eq!((h.p_force_closure, h.p_success), (1.0, 0.0));
        // A light one: all succeed.
        let light = RobustParams {
            requirement: Some(HoldRequirement {
                force_n: 0.01,
                torque_nm: 0.0,
                total_normal_n: 12.0,
            }),
            ..params
        };
        assert_eq!(eval(&light, &AlwaysFeasible).p_success, 1.0);
    }

    #[test]
    fn a_shared_sample_cache_gives_the_evaluations_of_a_fresh_one() {
        // Two hands (as two palm poses are) and two σ: a sampler reusing another's cache
        // answers exactly as a fresh one, for the same σ (the entries are reused) and for
        // another σ or polygon (the cache starts over).
        let sq = square();
        let wide = Polygon::new(vec![
            Point2::new(-0.03, -0.02),
            Point2::new(0.03, -0.02),
            Point2::new(0.03, 0.02),
            Point2::new(-0.03, 0.02),
        ])
        .unwrap();
        let contacts = opposed_pair_and_top();
        let params = RobustParams {
            samples: 128,
            ..RobustParams::default()
        };
        let (rho, alpha) = (0.02 * 2f64.sqrt(), 17f64.to_radians());
        let tight = NormalLimit { limit_m: 0.001 };
        let hands: [&dyn GraspFeasibility; 2] = [&AlwaysFeasible, &tight];
        let mut cache = SampleCache::new();
        for (sigma_m, poly) in [(0.002, &sq), (0.002, &sq), (0.004, &sq), (0.004, &wide)] {
            for hand in hands {
                let mut shared = RobustSampler::with_cache(&params, sigma_m, cache);
                let a = shared.evaluate(poly, &contacts, Point2::origin(), rho, alpha, hand, true);
                cache = shared.into_cache();
                let b = RobustSampler::new(&params, sigma_m).evaluate(
                    poly,
                    &contacts,
                    Point2::origin(),
                    rho,
                    alpha,
                    hand,
                    true,
                );
                assert_eq!(format!("{a:?}"), format!("{b:?}"), "σ {sigma_m}");
            }
            // One triple's samples, whatever was asked before.
            assert_eq!(cache.len(), params.samples);
        }
    }
}
