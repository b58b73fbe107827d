//! The planner proper: G = f(glist, gparam, com) (seed eq. 7) → the grasp map (eq. 8).

use nalgebra::{Point2, Vector2};
use serde::Serialize;
use thiserror::Error;

use super::closure::{
    FocusPattern, force_closure_geometric, force_closure_wrench, normals_positively_span,
    ponce_faverjon_literal,
};
use super::contact::{Contact, PreparedContact};
use super::feasibility::{GraspFeasibility, RejectReason};
use super::focus::{ClipScratch, best_focus};
use super::map_reference::plan_polygon_reference;
use super::params::{FingerOrder, PlannerParams, PlannerParamsError};
use super::quality::{GraspQuality, contact_distances, epsilon_l1};
use super::regions::{GraspRegion, ShortSegment, grasp_regions};
use super::robust::{RobustQuality, RobustSampler, SampleCache};
use super::serde_util::ser_point;
use super::triples::TripleTables;
use crate::geometry::{Polygon, PolygonError};
use crate::rng::SplitMix64;

/// What the planner needs from vision: the contour and the centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerInput {
    /// Contour polygon vertices, counter-clockwise, metres (a clockwise list is
    /// accepted and reversed; segment indices then refer to the reversed order,
    /// as in [`Polygon::vertices`]).
    pub vertices: Vec<Point2<f64>>,
    /// Centre of mass, metres.
    pub com: Point2<f64>,
}

impl PlannerInput {
    /// From a validated polygon.
    pub fn from_polygon(polygon: &Polygon, com: Point2<f64>) -> Self {
        Self {
            vertices: polygon.vertices().to_vec(),
            com,
        }
    }
}

/// Why the planner could not run.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlannerError {
    /// A parameter is out of range.
    #[error(transparent)]
    Params(#[from] PlannerParamsError),
    /// The contour is not a valid simple polygon.
    #[error("object contour: {0}")]
    Polygon(#[from] PolygonError),
    /// The centre of mass has a non-finite coordinate.
    #[error("the centre of mass is not finite")]
    NonFiniteCom,
    /// A given contact is unusable.
    #[error("contact {index}: {what}")]
    BadContact {
        /// Which contact (0-based, finger order).
        index: usize,
        /// What is wrong with it.
        what: &'static str,
    },
}

/// A contact point on a grasp region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactPoint {
    /// Index of its grasp region in glist.
    pub region: usize,
    /// Index of the polygon segment.
    pub segment: usize,
    /// Arc length from the region's start, metres.
    pub arc_m: f64,
    /// The contact (point and inward normal).
    pub contact: Contact,
    /// Distance from the centre of mass, metres.
    pub com_distance_m: f64,
}

/// Which geometric facts certified a grasp (beyond the two agreeing tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ClosureFlags {
    /// A focus point lies in front of all three contacts inside their triangle
    /// (the seed's forward-cone case).
    pub forward_focus: bool,
    /// The contacts were collinear.
    pub collinear: bool,
    /// The inward normals positively span the plane.
    pub normals_positively_span: bool,
    /// Number of certifying focus patterns.
    pub focus_patterns: u8,
}

/// A selected grasp: force closure, feasible for the hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Grasp {
    /// Contact of finger f1, f2, f3 as indices into [`GraspMap::contact_points`].
    pub contacts: [usize; 3],
    /// Geometric facts.
    pub closure: ClosureFlags,
    /// Quality measures.
    pub quality: GraspQuality,
    /// d1, d2, d3: distance of each finger's contact from the centre of mass, metres.
    pub contact_distances_m: [f64; 3],
    /// Within the acceptance bounds (and with a focus in the window).
    pub accepted: bool,
    /// Ranking score (see [`PlannerParams::ranking`]); `None` without a focus.
    pub score: Option<f64>,
    /// Quality under positioning error (when the planner ranks robustly and this grasp
    /// was a candidate for G_b).
    pub robust: Option<RobustQuality>,
}

/// A rejected contact triple (a member of G_r).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct RejectedGrasp {
    /// Contact indices; finger order f1, f2, f3 of the first assignment tried
    /// when the hand rejected it, ascending for [`RejectReason::NotForceClosure`].
    pub contacts: [usize; 3],
    /// Why.
    pub reason: RejectReason,
}

/// Complete counts of G_r by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct RejectionCounts {
    /// Segments shorter than 2·f_r (these are segments, not triples).
    pub region_too_short: u64,
    /// Candidate triples that are not force closure (all of the next two included).
    pub not_force_closure: u64,
    /// …of which the cone-span prefilter discarded without an exact test.
    pub pruned_by_cone_span: u64,
    /// …of which the two exact tests disagreed (numerically marginal; treated as not force closure).
    pub methods_disagree: u64,
    /// Force-closure triples no assignment of which the hand could reach.
    pub unreachable: u64,
    /// Force-closure triples every assignment of which collided.
    pub collision: u64,
}

/// The grasp map G = {G_s, G_b, G_r} (seed eq. 8) and everything needed to read it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraspMap {
    /// Centre of mass, metres.
    #[serde(serialize_with = "ser_point")]
    pub com: Point2<f64>,
    /// Object size ρ (largest vertex distance from the centre of mass), metres;
    /// the torque scale of the wrench space.
    pub object_size_m: f64,
    /// Friction half-angle α, radians.
    pub friction_half_angle_rad: f64,
    /// Fingertip radius f_r, metres.
    pub fingertip_radius_m: f64,
    /// glist.
    pub regions: Vec<GraspRegion>,
    /// Segments rejected as too short (G_r, reason region too short).
    pub short_segments: Vec<ShortSegment>,
    /// All contact points on the regions.
    pub contact_points: Vec<ContactPoint>,
    /// Candidate contact triples examined (unordered).
    pub candidates: u64,
    /// G_s, sorted by contact indices.
    pub selected: Vec<Grasp>,
    /// G_b: indices into `selected`, best first.
    pub best: Vec<usize>,
    /// A reproducible sample of rejected triples, at most
    /// [`PlannerParams::rejected_sample_per_reason`] per reason.
    pub rejected_sample: Vec<RejectedGrasp>,
    /// Complete rejection counts.
    pub rejected_counts: RejectionCounts,
}

impl GraspMap {
    /// The grasps of G_b, best first.
    pub fn best_grasps(&self) -> impl Iterator<Item = &Grasp> + '_ {
        self.best.iter().map(|&i| &self.selected[i])
    }

    /// The contacts of a grasp in finger order.
    pub fn grasp_contacts(&self, g: &Grasp) -> [Contact; 3] {
        g.contacts.map(|i| self.contact_points[i].contact)
    }

    /// Whether any force-closure, feasible grasp was found.
    pub fn has_force_closure(&self) -> bool {
        !self.selected.is_empty()
    }
}

/// Reservoir sampling (Vitter's algorithm R) with a seeded generator.
struct Reservoir {
    items: Vec<RejectedGrasp>,
    seen: u64,
    cap: usize,
}

impl Reservoir {
    fn new(cap: usize) -> Self {
        Self {
            items: Vec::with_capacity(cap.min(1024)),
            seen: 0,
            cap,
        }
    }

    /// Offers the rejection `make` builds (only when it is kept).
    #[inline]
    fn offer(&mut self, rng: &mut SplitMix64, make: impl FnOnce() -> RejectedGrasp) {
        self.seen += 1;
        if self.items.len() < self.cap {
            self.items.push(make());
        } else if self.cap > 0 {
            let j = rng.below(self.seen as usize);
            if j < self.cap {
                self.items[j] = make();
            }
        }
    }
}

pub(super) fn object_size(polygon: &Polygon, com: Point2<f64>) -> f64 {
    polygon
        .vertices()
        .iter()
        .map(|v| (v - com).norm())
        .fold(0.0, f64::max)
}

/// Plans from vision's plain output. See [`plan_polygon`].
pub fn plan<H: GraspFeasibility + ?Sized>(
    input: &PlannerInput,
    params: &PlannerParams,
    hand: &H,
) -> Result<GraspMap, PlannerError> {
    plan_cached(input, params, hand, &mut SampleCache::new())
}

/// [`plan`] sharing the robust samples' hand-independent results through `cache` with
/// other maps of the same input and parameters (the palm placed elsewhere): the same map
/// as [`plan`], bit for bit, in less time.
pub fn plan_cached<H: GraspFeasibility + ?Sized>(
    input: &PlannerInput,
    params: &PlannerParams,
    hand: &H,
    cache: &mut SampleCache,
) -> Result<GraspMap, PlannerError> {
    params.validate()?;
    let polygon = Polygon::new(input.vertices.clone())?;
    plan_polygon_cached(&polygon, input.com, params, hand, cache)
}

/// Contacts above which the pair tables of the fast enumeration (about 400 bytes a
/// pair, 200 MB at this count) would be too large: the planner then enumerates
/// triple by triple ([`plan_polygon_reference`], the same map). Such a map has
/// more than 1.8·10⁸ candidate triples (and its G_s alone takes gigabytes).
const MAX_TABLED_CONTACTS: usize = 1024;
// A selected grasp's key within its bucket (below n²) is a u32.
const _: () = assert!((MAX_TABLED_CONTACTS as u64).pow(2) < 1 << 32);

/// The grasp map of a polygon.
///
/// 1. glist: edges at least 2·f_r long; contact points on them.
/// 2. Every unordered triple of contact points (two on one region only when
///    allowed and at least 2·f_r apart; never three) is a candidate. Force
///    closure does not depend on the finger assignment, so each triple is
///    tested once: a cheap necessary condition (the cones' directions must
///    positively span the plane), then the wrench test (b), then the geometric
///    test (a); a triple is force closure only when both agree.
/// 3. For force-closure triples: focus F, R, d, ε, d1..d3; then finger
///    assignments (see [`FingerOrder`]) are offered to `hand` until one passes.
/// 4. Acceptance and ranking give G_b (see [`PlannerParams`]).
///
/// The triples are enumerated in order of normal angle. For a pair of contacts,
/// the third contacts that pass the necessary condition form one run of that
/// order, found by binary search, so the others are counted without being
/// visited; per-contact and per-pair parts of the tests are computed once per map.
/// The result is the same, bit for bit, as testing every triple on its own
/// ([`plan_polygon_reference`]; `tests/planner_map_reference.rs`).
pub fn plan_polygon<H: GraspFeasibility + ?Sized>(
    polygon: &Polygon,
    com: Point2<f64>,
    params: &PlannerParams,
    hand: &H,
) -> Result<GraspMap, PlannerError> {
    plan_polygon_cached(polygon, com, params, hand, &mut SampleCache::new())
}

/// [`plan_polygon`] with the robust samples' hand-independent results shared through
/// `cache` (see [`plan_cached`]).
pub fn plan_polygon_cached<H: GraspFeasibility + ?Sized>(
    polygon: &Polygon,
    com: Point2<f64>,
    params: &PlannerParams,
    hand: &H,
    cache: &mut SampleCache,
) -> Result<GraspMap, PlannerError> {
    params.validate()?;
    if !(com.x.is_finite() && com.y.is_finite()) {
        return Err(PlannerError::NonFiniteCom);
    }
    let fr = params.fingertip_radius_m;
    let alpha = params.friction_half_angle_rad();
    let (sin_a, cos_a) = alpha.sin_cos();
    let rho = object_size(polygon, com);
    let (regions, short_segments) =
        grasp_regions(polygon, com, fr, params.vertex_max_turn_deg.to_radians());

    let k = params.contact_sampling.per_region();
    let mut contact_points = Vec::with_capacity(regions.len() * k);
    for r in &regions {
        if r.is_point() {
            contact_points.push(ContactPoint {
                region: r.index,
                segment: r.segment,
                arc_m: 0.0,
                contact: Contact {
                    point: r.start,
                    inward_normal: r.inward_normal,
                },
                com_distance_m: (r.start - com).norm(),
            });
            continue;
        }
        let usable = (r.length_m - 2.0 * fr).max(0.0);
        for j in 0..k {
            let arc_m = fr + usable * (j as f64 + 0.5) / k as f64;
            let point = r.point_at(arc_m);
            contact_points.push(ContactPoint {
                region: r.index,
                segment: r.segment,
                arc_m,
                contact: Contact {
                    point,
                    inward_normal: r.inward_normal,
                },
                com_distance_m: (point - com).norm(),
            });
        }
    }

    // Enumerate in order of normal angle, so the three angles of a triple are
    // sorted and the cone-span prefilter is three subtractions.
    let n = contact_points.len();
    let prepared_all: Vec<PreparedContact> = contact_points
        .iter()
        .map(|c| PreparedContact::new(&c.contact, com, rho, cos_a, sin_a))
        .collect();
    // The binary searches below need finite angles (a NaN would break their order,
    // and their predicates negate comparisons as only finite values allow).
    if n > MAX_TABLED_CONTACTS || !prepared_all.iter().all(|c| c.normal_angle_rad.is_finite()) {
        return plan_polygon_reference(polygon, com, params, hand);
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        prepared_all[a]
            .normal_angle_rad
            .total_cmp(&prepared_all[b].normal_angle_rad)
            .then(a.cmp(&b))
    });
    let sp: Vec<PreparedContact> = order.iter().map(|&i| prepared_all[i]).collect();
    let sreg: Vec<usize> = order.iter().map(|&i| contact_points[i].region).collect();
    let sarc: Vec<f64> = order.iter().map(|&i| contact_points[i].arc_m).collect();
    let theta: Vec<f64> = sp.iter().map(|c| c.normal_angle_rad).collect();
    let svertex: Vec<bool> = order
        .iter()
        .map(|&i| regions[contact_points[i].region].is_point())
        .collect();
    let spoint: Vec<Point2<f64>> = order
        .iter()
        .map(|&i| contact_points[i].contact.point)
        .collect();
    let min_gap = 2.0 * fr * (1.0 - 1e-9);
    // A vertex contact sits between short segments, so its neighbours may be closer
    // than a fingertip's diameter: such pairs would overlap.
    let vertex_clash = |a: usize, b: usize| -> bool {
        (svertex[a] || svertex[b]) && (spoint[a] - spoint[b]).norm() < min_gap
    };
    let pair_ok = |a: usize, b: usize| -> bool {
        if vertex_clash(a, b) {
            return false;
        }
        sreg[a] != sreg[b] || (params.allow_shared_region && (sarc[a] - sarc[b]).abs() >= min_gap)
    };
    // For each enumeration position, the positions that can make a triple with it
    // invalid: its region's (itself included), and the vertex contacts too close to
    // it (or, for a vertex contact, every contact too close).
    let mut region_positions: Vec<Vec<usize>> = vec![Vec::new(); regions.len()];
    for (pos, &r) in sreg.iter().enumerate() {
        region_positions[r].push(pos);
    }
    let vertex_positions: Vec<usize> = (0..n).filter(|&p| svertex[p]).collect();
    let near: Vec<Vec<usize>> = (0..n)
        .map(|p| {
            let mut v = region_positions[sreg[p]].clone();
            if svertex[p] {
                v.extend((0..n).filter(|&q| sreg[q] != sreg[p] && vertex_clash(p, q)));
            } else {
                v.extend(vertex_positions.iter().filter(|&&q| vertex_clash(p, q)));
            }
            v
        })
        .collect();
    // `invalid_at[c] == pair_tick` marks c as no third contact of the current pair; `seen`
    // likewise marks the positions counted, as near lists of a pair may share some.
    let (mut invalid_at, mut seen) = (vec![usize::MAX; n], vec![usize::MAX; n]);
    let mut pair_tick = 0usize;
    let tables = TripleTables::new(&sp, alpha);
    let mut scratch = ClipScratch::new();
    // `cones_may_span`'s bound, computed as it computes it.
    let span_gap = std::f64::consts::PI + 2.0 * alpha + 1e-9;

    let mut rng = SplitMix64::new(params.sample_seed);
    let cap = params.rejected_sample_per_reason;
    let mut res_nfc = Reservoir::new(cap);
    let mut res_unreach = Reservoir::new(cap);
    let mut res_coll = Reservoir::new(cap);
    let mut counts = RejectionCounts {
        region_too_short: short_segments.len() as u64,
        ..Default::default()
    };
    let mut candidates = 0u64;
    // Selected grasps by their lowest contact index (the map orders them by their
    // sorted contact indices), each bucket in enumeration order.
    let mut found: Vec<Vec<Found>> = (0..n).map(|_| Vec::new()).collect();
    let window = params.focus_window_rho;

    for a in 0..n {
        for b in (a + 1)..n {
            if !pair_ok(a, b) {
                continue;
            }
            let ab_same = sreg[a] == sreg[b];
            let valid =
                |c: usize| !(ab_same && sreg[b] == sreg[c]) && pair_ok(a, c) && pair_ok(b, c);
            // With sorted angles θa ≤ θb ≤ θc, cones_may_span is θb − θa < g (this
            // pair), θc − θb < g (true up to some c) and 2π − (θc − θa) < g (true
            // from some c on): the third contacts that pass are one run [lo, hi).
            let rest = &theta[b + 1..];
            let (lo, hi) = if theta[b] - theta[a] < span_gap {
                let (ta, tb) = (theta[a], theta[b]);
                let lo = rest.partition_point(|&t| std::f64::consts::TAU - (t - ta) >= span_gap);
                let hi = rest.partition_point(|&t| t - tb < span_gap);
                (b + 1 + lo, b + 1 + hi.max(lo))
            } else {
                (b + 1, b + 1)
            };
            let (mut invalid, mut invalid_in_run) = (0usize, 0usize);
            pair_tick += 1;
            for &c in near[a].iter().chain(&near[b]) {
                if c > b && seen[c] != pair_tick {
                    seen[c] = pair_tick;
                    if !valid(c) {
                        invalid_at[c] = pair_tick;
                        invalid += 1;
                        invalid_in_run += (lo..hi).contains(&c) as usize;
                    }
                }
            }
            let all = n - b - 1;
            candidates += (all - invalid) as u64;
            let pruned = ((all - (hi - lo)) - (invalid - invalid_in_run)) as u64;
            counts.not_force_closure += pruned;
            counts.pruned_by_cone_span += pruned;
            for c in lo..hi {
                if invalid_at[c] == pair_tick {
                    continue;
                }
                let orig = || sort3([order[a], order[b], order[c]]);
                if !tables.wrench(a, b, c) {
                    counts.not_force_closure += 1;
                    res_nfc.offer(&mut rng, || RejectedGrasp {
                        contacts: orig(),
                        reason: RejectReason::NotForceClosure,
                    });
                    continue;
                }
                let tri = [sp[a], sp[b], sp[c]];
                // The geometric test and the focus from the tables, but for
                // collinear contacts (rare), which the per-triple functions handle.
                let fast = tables.geometric(a, b, c);
                let geo = fast.map_or_else(|| force_closure_geometric(&tri), |g| g.closure);
                if !geo.is_force_closure() {
                    counts.not_force_closure += 1;
                    counts.methods_disagree += 1;
                    res_nfc.offer(&mut rng, || RejectedGrasp {
                        contacts: orig(),
                        reason: RejectReason::NotForceClosure,
                    });
                    continue;
                }
                let focus = match &fast {
                    Some(g) => tables.best_focus(g, com, rho, window, &mut scratch),
                    None => best_focus(&tri, &geo, com, rho, window),
                };
                let quality = GraspQuality {
                    focus,
                    epsilon: tables.epsilon(a, b, c),
                };
                // Finger assignment: counter-clockwise about the focus (or the com).
                let centre = focus.map_or(com, |f| f.point);
                let enum_order = [order[a], order[b], order[c]];
                let [u, v, w] = ccw_about(
                    enum_order,
                    enum_order.map(|i| contact_points[i].contact.point - centre),
                );
                let all = [
                    [u, v, w],
                    [v, w, u],
                    [w, u, v],
                    [u, w, v],
                    [w, v, u],
                    [v, u, w],
                ];
                let tries: &[[usize; 3]] = match params.finger_order {
                    FingerOrder::CcwRotations => &all[..3],
                    FingerOrder::AllPermutations => &all,
                };
                let mut first_err: Option<RejectReason> = None;
                let mut chosen: Option<[usize; 3]> = None;
                for t in tries {
                    let cs = t.map(|i| contact_points[i].contact);
                    match hand.check(&cs) {
                        Ok(()) => {
                            chosen = Some(*t);
                            break;
                        }
                        Err(e) => {
                            first_err.get_or_insert(e);
                        }
                    }
                }
                let Some(assign) = chosen else {
                    let reason = first_err.unwrap_or(RejectReason::Unreachable);
                    let rej = || RejectedGrasp {
                        contacts: tries[0],
                        reason,
                    };
                    match reason {
                        RejectReason::Collision => {
                            counts.collision += 1;
                            res_coll.offer(&mut rng, rej);
                        }
                        RejectReason::NotForceClosure => {
                            counts.not_force_closure += 1;
                            res_nfc.offer(&mut rng, rej);
                        }
                        // Unreachable, and a hand that (oddly) says region-too-short.
                        _ => {
                            counts.unreachable += 1;
                            res_unreach.offer(&mut rng, rej);
                        }
                    }
                    continue;
                };
                // The focus pattern was found with the contacts in enumeration
                // order; report it in finger order.
                let slot = assign.map(|i| enum_order.iter().position(|&e| e == i).unwrap_or(0));
                let mut quality = quality;
                if let Some(f) = quality.focus.as_mut() {
                    f.pattern = f.pattern.permuted(slot);
                }
                let closure = ClosureFlags {
                    forward_focus: geo.forward_focus(),
                    collinear: geo.collinear(),
                    normals_positively_span: normals_positively_span(&tri),
                    focus_patterns: geo.certified.count_ones() as u8,
                };
                let [low, mid, high] = sort3(assign);
                found[low].push(Found {
                    rest: (mid * n + high) as u32,
                    contacts: assign.map(|i| i as u32),
                    closure,
                    quality,
                });
            }
        }
    }

    // G_s in the order of the sorted contact indices: bucket by bucket, each sorted
    // by its other two (one grasp per triple, so the key is unique and an
    // unstable sort gives the same order). G_b's candidates: the accepted grasps
    // by score, best first, ties by index.
    let mut selected: Vec<Grasp> = Vec::with_capacity(found.iter().map(Vec::len).sum());
    let mut by_score: Vec<(u64, usize)> = Vec::new();
    let mut keys: Vec<u64> = Vec::new();
    for bucket in &found {
        keys.clear();
        keys.extend(
            bucket
                .iter()
                .enumerate()
                .map(|(i, f)| u64::from(f.rest) << 32 | i as u64),
        );
        keys.sort_unstable();
        for &key in &keys {
            let f = &bucket[(key & u64::from(u32::MAX)) as usize];
            let contacts = f.contacts.map(|i| i as usize);
            let (accepted, score) = rank(&f.quality, rho, params);
            if accepted {
                let s = score.unwrap_or(f64::NEG_INFINITY);
                by_score.push((!total_order_key(s), selected.len()));
            }
            selected.push(Grasp {
                contacts,
                closure: f.closure,
                quality: f.quality,
                contact_distances_m: contacts.map(|i| contact_points[i].com_distance_m),
                accepted,
                score,
                robust: None,
            });
        }
    }
    drop(found);
    // Only the first few of G_b are kept, so they are selected before they are sorted.
    let keep = if params.robust.active_sigma_m().is_some() {
        params.robust.candidates
    } else {
        params.best_count
    };
    if keep < by_score.len() {
        by_score.select_nth_unstable(keep);
        by_score.truncate(keep);
    }
    by_score.sort_unstable();
    let mut best: Vec<usize> = by_score.into_iter().map(|(_, i)| i).collect();
    // Robust ranking, in two passes so that its cost stays that of a few hundred grasps:
    // the seed's best candidates re-ranked by their expected ε under the positioning error
    // (shifted contacts cast onto the object), then the leaders evaluated again with the
    // hand asked to reach every shifted grasp (the costlier test), and ranked by that.
    if let Some(sigma_m) = params.robust.active_sigma_m() {
        best.truncate(params.robust.candidates);
        let mut sampler = RobustSampler::with_cache(&params.robust, sigma_m, std::mem::take(cache));
        let mut rank_by = |best: &mut Vec<usize>, selected: &mut Vec<Grasp>, with_hand: bool| {
            for &i in best.iter() {
                let g = &mut selected[i];
                let contacts = g.contacts.map(|k| contact_points[k].contact);
                let q = sampler.evaluate(polygon, &contacts, com, rho, alpha, hand, with_hand);
                g.robust = Some(q.ordered_by(params.robust.among_equals, g.score));
            }
            // The chance to hold first, then the expected ε (or the seed's score) among equals.
            let key = |g: &Grasp| {
                g.robust
                    .map_or((f64::NEG_INFINITY, f64::NEG_INFINITY), |r| r.rank_key())
            };
            best.sort_by(|&x, &y| {
                let (kx, ky) = (key(&selected[x]), key(&selected[y]));
                ky.0.total_cmp(&kx.0)
                    .then(ky.1.total_cmp(&kx.1))
                    .then(x.cmp(&y))
            });
        };
        rank_by(&mut best, &mut selected, false);
        let leaders = params.robust.hand_checked.min(best.len());
        let mut top: Vec<usize> = best[..leaders].to_vec();
        rank_by(&mut top, &mut selected, true);
        best.splice(..leaders, top);
        *cache = sampler.into_cache();
    }
    best.truncate(params.best_count);

    let mut rejected_sample = res_nfc.items;
    rejected_sample.extend(res_unreach.items);
    rejected_sample.extend(res_coll.items);
    rejected_sample.sort_by_key(|r| (r.reason, r.contacts));

    Ok(GraspMap {
        com,
        object_size_m: rho,
        friction_half_angle_rad: alpha,
        fingertip_radius_m: fr,
        regions,
        short_segments,
        contact_points,
        candidates,
        selected,
        best,
        rejected_sample,
        rejected_counts: counts,
    })
}

/// A selected grasp as the enumeration finds it: what [`Grasp`] holds but what
/// follows from it (distances, acceptance, score), in a third of the space.
struct Found {
    /// mid·n + high of its sorted contact indices (low, mid, high).
    rest: u32,
    contacts: [u32; 3],
    closure: ClosureFlags,
    quality: GraspQuality,
}

/// A key whose order is `f64::total_cmp`'s.
#[inline]
fn total_order_key(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | 1 << 63 }
}

/// Three indices in ascending order.
#[inline]
fn sort3(mut t: [usize; 3]) -> [usize; 3] {
    if t[0] > t[1] {
        t.swap(0, 1);
    }
    if t[1] > t[2] {
        t.swap(1, 2);
    }
    if t[0] > t[1] {
        t.swap(0, 1);
    }
    t
}

/// Below this relative size a direction's y, or the cross product of two
/// directions, does not settle their angular order without `atan2`: the true
/// angles then may be within `atan2`'s rounding (about 1e-16) of each other or of
/// the ±π cut. Above it they are more than 1e-10 apart, so the rounded angles
/// are ordered as the true ones.
const ORDER_TOL: f64 = 1e-9;

/// `ids` sorted by the angle `atan2(y, x)` of their directions `d`, ties by id:
/// the order `sort_by(|x, y| ang(x).total_cmp(&ang(y)).then(x.cmp(&y)))` gives,
/// decided without `atan2` when the angles are far enough apart to be ordered the
/// same (see [`ORDER_TOL`]).
#[inline]
fn ccw_about(ids: [usize; 3], d: [Vector2<f64>; 3]) -> [usize; 3] {
    let l1 = d.map(|v| v.x.abs() + v.y.abs());
    // Upper half-plane: angle in (0, π]; lower: [−π, 0); decided when y is clear.
    let clear = (0..3).all(|i| d[i].y.abs() > ORDER_TOL * l1[i]);
    let before = |i: usize, j: usize| -> Option<bool> {
        let (ui, uj) = (d[i].y > 0.0, d[j].y > 0.0);
        if ui != uj {
            return Some(uj);
        }
        let cr = d[i].x * d[j].y - d[i].y * d[j].x;
        (cr.abs() > ORDER_TOL * l1[i] * l1[j]).then_some(cr > 0.0)
    };
    if clear && let (Some(b01), Some(b02), Some(b12)) = (before(0, 1), before(0, 2), before(1, 2)) {
        let mut r = [0usize, 1, 2];
        // Rank of each by how many it comes after.
        let rank = [
            (!b01) as usize + (!b02) as usize,
            b01 as usize + (!b12) as usize,
            b02 as usize + b12 as usize,
        ];
        for (i, &k) in rank.iter().enumerate() {
            r[k] = i;
        }
        return r.map(|i| ids[i]);
    }
    let ang = d.map(|v| v.y.atan2(v.x));
    let mut r = [0usize, 1, 2];
    r.sort_by(|&x, &y| ang[x].total_cmp(&ang[y]).then(ids[x].cmp(&ids[y])));
    r.map(|i| ids[i])
}

/// The quality test. Acceptable: a focus in the window and R, d, ε within the
/// acceptance bounds. Score: w_R·R/ρ − w_d·d/ρ + w_ε·ε (dimensionless; larger R
/// and ε and smaller d are better, as the seed reads Table 1).
pub(super) fn rank(q: &GraspQuality, rho: f64, params: &PlannerParams) -> (bool, Option<f64>) {
    let Some(f) = q.focus else {
        return (false, None);
    };
    let acc = &params.acceptance;
    let accepted = acc.focus_radius_m.contains(f.radius_m)
        && acc.focus_offset_m.contains(f.offset_m)
        && acc.epsilon.contains(q.epsilon);
    let w = &params.ranking;
    let score = w.focus_radius * f.radius_m / rho - w.focus_offset * f.offset_m / rho
        + w.epsilon * q.epsilon;
    (accepted, Some(score))
}

/// Force closure and quality of given contacts (no hand).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactAnalysis {
    /// Both methods agree that the grasp is force closure.
    pub force_closure: bool,
    /// Method (a), the geometric focus test.
    pub geometric: bool,
    /// Method (b), the wrench test.
    pub wrench: bool,
    /// The seed's forward-cone case certifies.
    pub forward_focus: bool,
    /// The contacts are collinear.
    pub collinear: bool,
    /// The inward normals positively span the plane.
    pub normals_positively_span: bool,
    /// Ponce & Faverjon's linear sufficient condition, read literally.
    pub ponce_faverjon_literal: bool,
    /// The certifying focus patterns (up to 14; unused slots `None`).
    pub focus_patterns: [Option<FocusPattern>; 14],
    /// Quality, when force closure.
    pub quality: Option<GraspQuality>,
    /// d1, d2, d3, metres.
    pub contact_distances_m: [f64; 3],
}

/// Analyses three contacts on an object with centre of mass `com` and size
/// `rho_m` (the torque scale; the planner uses the largest vertex distance).
pub fn analyse_contacts(
    contacts: &[Contact; 3],
    com: Point2<f64>,
    rho_m: f64,
    alpha_rad: f64,
    focus_window_rho: f64,
) -> Result<ContactAnalysis, PlannerError> {
    if !(com.x.is_finite() && com.y.is_finite()) {
        return Err(PlannerError::NonFiniteCom);
    }
    if !(rho_m.is_finite() && rho_m > 0.0) {
        return Err(PlannerError::BadContact {
            index: 0,
            what: "object size must be positive and finite",
        });
    }
    if !(alpha_rad > 0.0 && alpha_rad < std::f64::consts::FRAC_PI_2) {
        return Err(PlannerError::Params(PlannerParamsError::OutOfRange {
            field: "friction_half_angle_deg",
            value: alpha_rad.to_degrees(),
            expected: "degrees in (0, 90)",
        }));
    }
    for (index, c) in contacts.iter().enumerate() {
        if !(c.point.x.is_finite() && c.point.y.is_finite()) {
            return Err(PlannerError::BadContact {
                index,
                what: "non-finite point",
            });
        }
        if (c.inward_normal.norm() - 1.0).abs() >= 1e-6 || !c.inward_normal.norm().is_finite() {
            return Err(PlannerError::BadContact {
                index,
                what: "the inward normal must be a unit vector",
            });
        }
    }
    for i in 0..3 {
        for j in (i + 1)..3 {
            if (contacts[i].point - contacts[j].point).norm() <= 1e-9 * rho_m {
                return Err(PlannerError::BadContact {
                    index: j,
                    what: "coincides with another contact",
                });
            }
        }
    }
    let tri = contacts.map(|c| PreparedContact::with_alpha(&c, com, rho_m, alpha_rad));
    let wrench = force_closure_wrench(&tri);
    let geo = force_closure_geometric(&tri);
    let force_closure = wrench && geo.is_force_closure();
    let mut focus_patterns = [None; 14];
    for (slot, p) in focus_patterns.iter_mut().zip(geo.patterns()) {
        *slot = Some(p);
    }
    let quality = force_closure.then(|| GraspQuality {
        focus: best_focus(&tri, &geo, com, rho_m, focus_window_rho),
        epsilon: epsilon_l1(&tri, alpha_rad),
    });
    Ok(ContactAnalysis {
        force_closure,
        geometric: geo.is_force_closure(),
        wrench,
        forward_focus: geo.forward_focus(),
        collinear: geo.collinear(),
        normals_positively_span: normals_positively_span(&tri),
        ponce_faverjon_literal: ponce_faverjon_literal(&tri),
        focus_patterns,
        quality,
        contact_distances_m: contact_distances(contacts.map(|c| c.point), com),
    })
}

/// A scene-given grasp's evaluation: analysis plus the hand's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspEvaluation {
    /// Force closure and quality.
    pub analysis: ContactAnalysis,
    /// `Some(reason)` when the hand rejects the grasp as given (finger order kept).
    pub infeasible: Option<RejectReason>,
    /// Acceptable by the quality test.
    pub accepted: bool,
    /// Ranking score, as in the map.
    pub score: Option<f64>,
}

/// Evaluates contacts given directly (e.g. by a scene) on the object of
/// `input`, with the planner's parameters: force closure, quality, and the
/// hand's feasibility for the given finger order.
pub fn evaluate_grasp<H: GraspFeasibility + ?Sized>(
    input: &PlannerInput,
    contacts: &[Contact; 3],
    params: &PlannerParams,
    hand: &H,
) -> Result<GraspEvaluation, PlannerError> {
    params.validate()?;
    let polygon = Polygon::new(input.vertices.clone())?;
    if !(input.com.x.is_finite() && input.com.y.is_finite()) {
        return Err(PlannerError::NonFiniteCom);
    }
    let rho = object_size(&polygon, input.com);
    let analysis = analyse_contacts(
        contacts,
        input.com,
        rho,
        params.friction_half_angle_rad(),
        params.focus_window_rho,
    )?;
    let (accepted, score) = analysis
        .quality
        .as_ref()
        .map_or((false, None), |q| rank(q, rho, params));
    Ok(GraspEvaluation {
        analysis,
        infeasible: hand.check(contacts).err(),
        accepted,
        score,
    })
}
