//! The planner's straightforward implementation, kept as the reference for the fast one.

use nalgebra::{Point2, Vector2};

use super::closure::{
    cones_may_span, force_closure_geometric, force_closure_wrench, normals_positively_span,
};
use super::contact::Contact;
use super::contact::PreparedContact;
use super::feasibility::{GraspFeasibility, RejectReason};
use super::focus::best_focus;
use super::map::{
    ClosureFlags, ContactPoint, Grasp, GraspMap, PlannerError, RejectedGrasp, RejectionCounts,
    object_size, rank,
};
use super::params::{FingerOrder, PlannerParams};
use super::quality::{GraspQuality, contact_distances, epsilon_l1};
use super::regions::grasp_regions;
use super::robust::RobustSampler;
use crate::geometry::Polygon;
use crate::rng::SplitMix64;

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

    fn offer(&mut self, g: RejectedGrasp, rng: &mut SplitMix64) {
        self.seen += 1;
        if self.items.len() < self.cap {
            self.items.push(g);
        } else if self.cap > 0 {
            let j = rng.below(self.seen as usize);
            if j < self.cap {
                self.items[j] = g;
            }
        }
    }
}

#[doc(hidden)]
/// [`plan_polygon`](super::plan_polygon) implemented straightforwardly: every
/// triple enumerated and put through the public tests one by one (the planner as
/// of vertex regions and the p_success ranking). Kept as the reference the fast
/// planner must reproduce bit for bit (tests and the planner bench compare the
/// two); a change to the map's behaviour is made here first. Not for use.
///
/// Its description:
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
pub fn plan_polygon_reference<H: GraspFeasibility + ?Sized>(
    polygon: &Polygon,
    com: Point2<f64>,
    params: &PlannerParams,
    hand: &H,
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
    let pair_ok = |a: usize, b: usize| -> bool {
        if (svertex[a] || svertex[b]) && (spoint[a] - spoint[b]).norm() < min_gap {
            return false;
        }
        sreg[a] != sreg[b] || (params.allow_shared_region && (sarc[a] - sarc[b]).abs() >= min_gap)
    };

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
    let mut selected: Vec<Grasp> = Vec::new();
    let window = params.focus_window_rho;

    for a in 0..n {
        for b in (a + 1)..n {
            if !pair_ok(a, b) {
                continue;
            }
            let ab_same = sreg[a] == sreg[b];
            for c in (b + 1)..n {
                if (ab_same && sreg[b] == sreg[c]) || !pair_ok(a, c) || !pair_ok(b, c) {
                    continue;
                }
                candidates += 1;
                let tri = [sp[a], sp[b], sp[c]];
                let orig = {
                    let mut o = [order[a], order[b], order[c]];
                    o.sort_unstable();
                    o
                };
                if !cones_may_span(
                    [
                        tri[0].normal_angle_rad,
                        tri[1].normal_angle_rad,
                        tri[2].normal_angle_rad,
                    ],
                    alpha,
                ) {
                    counts.not_force_closure += 1;
                    counts.pruned_by_cone_span += 1;
                    continue;
                }
                let wrench = force_closure_wrench(&tri);
                let geo = if wrench {
                    force_closure_geometric(&tri)
                } else {
                    Default::default()
                };
                if !(wrench && geo.is_force_closure()) {
                    counts.not_force_closure += 1;
                    if wrench {
                        counts.methods_disagree += 1;
                    }
                    res_nfc.offer(
                        RejectedGrasp {
                            contacts: orig,
                            reason: RejectReason::NotForceClosure,
                        },
                        &mut rng,
                    );
                    continue;
                }
                let focus = best_focus(&tri, &geo, com, rho, window);
                let quality = GraspQuality {
                    focus,
                    epsilon: epsilon_l1(&tri, alpha),
                };
                // Finger assignment: counter-clockwise about the focus (or the com).
                let centre = focus.map_or(com, |f| f.point);
                let mut ccw = [order[a], order[b], order[c]];
                let ang = |i: usize| {
                    let d: Vector2<f64> = contact_points[i].contact.point - centre;
                    d.y.atan2(d.x)
                };
                ccw.sort_by(|&x, &y| ang(x).total_cmp(&ang(y)).then(x.cmp(&y)));
                let [u, v, w] = ccw;
                let rotations = [[u, v, w], [v, w, u], [w, u, v]];
                let reflections = [[u, w, v], [w, v, u], [v, u, w]];
                let all = [
                    rotations[0],
                    rotations[1],
                    rotations[2],
                    reflections[0],
                    reflections[1],
                    reflections[2],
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
                    let rej = RejectedGrasp {
                        contacts: tries[0],
                        reason,
                    };
                    match reason {
                        RejectReason::Collision => {
                            counts.collision += 1;
                            res_coll.offer(rej, &mut rng);
                        }
                        RejectReason::NotForceClosure => {
                            counts.not_force_closure += 1;
                            res_nfc.offer(rej, &mut rng);
                        }
                        // Unreachable, and a hand that (oddly) says region-too-short.
                        _ => {
                            counts.unreachable += 1;
                            res_unreach.offer(rej, &mut rng);
                        }
                    }
                    continue;
                };
                let contact_distances_m =
                    contact_distances(assign.map(|i| contact_points[i].contact.point), com);
                // The focus pattern was found with the contacts in enumeration
                // order; report it in finger order.
                let enum_order = [order[a], order[b], order[c]];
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
                let (accepted, score) = rank(&quality, rho, params);
                selected.push(Grasp {
                    contacts: assign,
                    closure,
                    quality,
                    contact_distances_m,
                    accepted,
                    score,
                    robust: None,
                });
            }
        }
    }

    selected.sort_by_key(|g| {
        let mut k = g.contacts;
        k.sort_unstable();
        (k, g.contacts)
    });
    let mut best: Vec<usize> = (0..selected.len())
        .filter(|&i| selected[i].accepted)
        .collect();
    best.sort_by(|&x, &y| {
        let sx = selected[x].score.unwrap_or(f64::NEG_INFINITY);
        let sy = selected[y].score.unwrap_or(f64::NEG_INFINITY);
        sy.total_cmp(&sx).then(x.cmp(&y))
    });
    // Robust ranking, in two passes so that its cost stays that of a few hundred grasps:
    // the seed's best candidates re-ranked by their expected ε under the positioning error
    // (shifted contacts cast onto the object), then the leaders evaluated again with the
    // hand asked to reach every shifted grasp (the costlier test), and ranked by that.
    let sigma_m = params.robust.sigma_m.unwrap_or(0.0);
    if params.robust.samples > 0 && sigma_m > 0.0 {
        best.truncate(params.robust.candidates);
        let mut sampler = RobustSampler::new(&params.robust, sigma_m);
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
                    .map_or((f64::NEG_INFINITY, f64::NEG_INFINITY), |r| {
                        (r.p_success, r.among_equals_key)
                    })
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
