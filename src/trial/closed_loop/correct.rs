//! The correction policy: what each finger does after each touch (correct, probe a
//! vertex, or stop), and the moves that carry it out.

use nalgebra::{Point2, Vector2};

use super::measure::{TouchMatcher, VisualReference};
use super::{ClosedLoopError, CorrectionStep, CorrectionStop, TouchSite, in_contact_frame};
use crate::FINGER_COUNT;
use crate::geometry::Polygon;
use crate::model::ClosedLoopParams;
use crate::trial::execution::{Execution, PlannedContact};
use crate::trial::observer::TrialObserver;

/// Where a finger can localise itself along its edge: a convex vertex of the visual
/// polygon at one end of the edge it touches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeSite {
    /// The vertex, world.
    pub vertex: Point2<f64>,
    /// Unit vector from the vertex along the edge towards the planned contact.
    pub inward: Vector2<f64>,
}

/// The convex ends of the visual edge under `contact` (inward normal `normal`), nearest
/// first: a probe there sees a vertex, which fixes the tangential offset that a straight
/// edge leaves undetermined. Reflex vertices are skipped (the fingertip would hit the
/// other edge).
pub fn probe_sites(
    polygon: &Polygon,
    contact: Point2<f64>,
    normal: Vector2<f64>,
) -> Vec<ProbeSite> {
    let v = polygon.vertices();
    let n = v.len();
    let mut best: Option<(f64, usize)> = None;
    for k in 0..n {
        let (a, b) = (v[k], v[(k + 1) % n]);
        let ab = b - a;
        let len = ab.norm();
        if len <= 0.0 || (ab / len).dot(&normal).abs() > 0.5 {
            continue;
        }
        let s = ((contact - a).dot(&ab) / (len * len)).clamp(0.0, 1.0);
        let d = (contact - (a + ab * s)).norm();
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, k));
        }
    }
    let Some((_, k)) = best else {
        return Vec::new();
    };
    let convex = |j: usize| {
        let (p, q, r) = (v[(j + n - 1) % n], v[j], v[(j + 1) % n]);
        let (e1, e2) = (q - p, r - q);
        e1.x * e2.y - e1.y * e2.x > 0.0
    };
    let (a, b) = (k, (k + 1) % n);
    let mut sites: Vec<ProbeSite> = [(a, b), (b, a)]
        .into_iter()
        .filter(|&(j, _)| convex(j))
        .map(|(j, other)| ProbeSite {
            vertex: v[j],
            inward: (v[other] - v[j]).normalize(),
        })
        .collect();
    sites.sort_by(|x, y| {
        (x.vertex - contact)
            .norm()
            .total_cmp(&(y.vertex - contact).norm())
    });
    sites
}

/// `step` with the target of the move that follows it.
fn with_next(mut step: CorrectionStep, next: Next) -> CorrectionStep {
    if let Next::Correct(along) = next {
        step.next_target_mm = Some(along * 1e3);
    }
    step
}

/// What a finger does next in the correction: the state of its correction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    /// Nothing more: within the margin, or nothing more to learn.
    Done,
    /// Move to the planned contact shifted this far along its tangent (metres) and touch.
    Correct(f64),
    /// Touch at the probe site, this far from the vertex along the edge (metres), on
    /// this attempt.
    Probe(ProbeSite, f64, usize),
}

/// What one touch's match says about a finger's calibration offset (the fingertip's
/// actual place less its believed place), where the match determines it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Offsets {
    /// Along the planned contact's tangent, metres.
    pub tangential: Option<f64>,
    /// Along its inward normal, metres.
    pub normal: Option<f64>,
    /// The contact's normal (the pad's axis) is turned from the planned one: the fingertip
    /// touched a vertex, not the edge's face.
    pub on_vertex: bool,
}

/// After a touch at (or aimed `aim_along` metres along the tangent from) the planned
/// contact: correct the determined tangential offset while the residual against the plan
/// exceeds the margin and moves are left, else stop.
pub fn decide_at_contact(
    aim_along: f64,
    found: &Offsets,
    moves: usize,
    params: &ClosedLoopParams,
) -> Next {
    match found.tangential {
        // The residual against the plan: where the fingertip is (aim + offset).
        Some(e) if (aim_along + e).abs() > params.margin_m && moves < params.max_iterations => {
            Next::Correct(-e)
        }
        _ => Next::Done,
    }
}

/// After a move that found no surface: a probe steps back from the vertex (the fingertip
/// is beyond it) while attempts are left; anything else stops (the squeeze goes to the
/// last goal, and the final approach decides).
pub fn after_miss(doing: Next, params: &ClosedLoopParams) -> Next {
    match doing {
        Next::Probe(site, inset, attempt) if attempt + 1 < params.probe_attempts => {
            Next::Probe(site, inset + 2.0 * params.probe_step_m, attempt + 1)
        }
        _ => Next::Done,
    }
}

/// After a move that touched, doing `doing` (aimed `aim_along` along the tangent), whose
/// match found `found`, with `moves` correction moves made before it: what the finger does
/// next, and whether this touch counts as a correction move.
pub fn after_touch(
    doing: Next,
    found: &Offsets,
    aim_along: f64,
    moves: usize,
    params: &ClosedLoopParams,
) -> (Next, bool) {
    match (doing, found.tangential) {
        (Next::Correct(_), Some(_)) => {
            (decide_at_contact(aim_along, found, moves + 1, params), true)
        }
        (Next::Correct(_), None) => (Next::Done, false),
        // The offset along the edge, seen at the vertex, is the same at the planned
        // contact.
        (Next::Probe(..), Some(e)) if e.abs() > params.margin_m => (Next::Correct(-e), false),
        (Next::Probe(..), Some(_)) => (Next::Correct(0.0), false),
        // On the vertex itself: the fingertip is past the probe point; step back.
        (Next::Probe(site, inset, attempt), None)
            if found.on_vertex && attempt + 1 < params.probe_attempts =>
        {
            (
                Next::Probe(site, inset + params.probe_step_m, attempt + 1),
                false,
            )
        }
        // The vertex is out of the pad: the fingertip is further from it; step closer.
        (Next::Probe(site, inset, attempt), None) if attempt + 1 < params.probe_attempts => (
            Next::Probe(site, inset - params.probe_step_m, attempt + 1),
            false,
        ),
        (Next::Probe(..), None) => (Next::Correct(0.0), false),
        (Next::Done, _) => (Next::Done, false),
    }
}

/// A contact normal more than this far from the planned one is not on the planned face.
const FACE_TOLERANCE_RAD: f64 = 0.17;

/// What the frame of finger `finger`'s last touch says, matched at the pad pose the hand
/// believes: the step to record (the match, and the hand's estimate of its contact's error
/// against `contour_tip`, the fingertip centre at which the touch's target contact lies on
/// the camera's contour) and the offsets the match determines. The matcher's buffers then
/// hold this match's images (for a snapshot).
#[allow(clippy::too_many_arguments)]
pub fn measure_touch(
    ex: &Execution,
    finger: usize,
    planned: &PlannedContact,
    contour_tip: Point2<f64>,
    site: TouchSite,
    visual: &VisualReference,
    matcher: &mut TouchMatcher,
    r_tip: f64,
) -> Result<(CorrectionStep, Offsets), ClosedLoopError> {
    let i = finger;
    let believed_tip = ex.touched_tip(i);
    let frame = ex.touch_frame(i).filter(|f| f.touching);
    let Some(frame) = frame else {
        let step = CorrectionStep {
            time_s: ex.world().time_s(),
            site,
            matched: None,
            estimated_error_mm: [0.0; 2],
            next_target_mm: None,
        };
        return Ok((step, Offsets::default()));
    };
    // Where the hand believes its pad is: the physical pad (its place on the fingertip
    // is sensed) less the calibration offset its kinematics do not know about.
    let believed_pad = ex.believed_pose(i, &frame.world_from_pad);
    let expected = contour_tip + planned.normal * r_tip;
    let matched = matcher.measure(frame, &believed_pad, expected, visual)?;
    let n = planned.normal;
    let mut offset = Vector2::zeros();
    let mut found = Offsets::default();
    let pad_normal = believed_pad.transform_vector(Vector2::y());
    found.on_vertex = pad_normal.dot(&n) < FACE_TOLERANCE_RAD.cos();
    if let Some(m) = matched.as_ref().filter(|_| !found.on_vertex) {
        let du = if m.tangent_observable {
            m.motion_px[0]
        } else {
            0.0
        };
        let dv = if m.normal_observable {
            m.motion_px[1]
        } else {
            0.0
        };
        offset = believed_pad.transform_vector(Vector2::new(du, dv) * matcher.pitch_m());
        let e = in_contact_frame(offset, n);
        // A weak match explains little; one still on the window's border after the
        // re-centrings may have its true minimum outside: neither is used.
        if !m.weak && !m.out_of_range {
            found.tangential = m.tangent_observable.then_some(e[0]);
            found.normal = m.normal_observable.then_some(e[1]);
        }
    }
    let err = in_contact_frame(believed_tip + offset - contour_tip, n);
    let step = CorrectionStep {
        time_s: frame.time_s,
        site,
        matched,
        estimated_error_mm: [err[0] * 1e3, err[1] * 1e3],
        next_target_mm: None,
    };
    Ok((step, found))
}

/// Runs the tactile correction on a world whose fingers all touch the object (each
/// sampled at its touch): the steps of each finger, or why it stopped (a move that ended
/// the trial, or a matcher or coder failure).
///
/// Per finger: the frame at its touch is matched at the planned contact; the motion
/// vector is the fingertip's offset from where its kinematics put it. When the match
/// determines the tangential offset, the finger moves to cancel it (measured again, up to
/// `max_iterations` moves) while the residual exceeds the margin. When it does not (a
/// straight edge), and the hand's positioning σ (`prior_sigma_m`, the one it plans with)
/// exceeds the margin, the finger probes the nearest convex vertex of its edge in the
/// camera's polygon: it touches `probe_inset` from it, where the match determines both
/// components.
/// A probe that does not see the vertex steps `probe_step` closer; one that finds no
/// surface (the finger is beyond the vertex) steps back by twice that; up to
/// `probe_attempts` touches. The offset along the edge found at the vertex is the same at
/// the planned contact, so the finger then goes there corrected. Every new target keeps
/// the finger's measured depth along the normal, so that its approach never starts inside
/// the object. Fingers back off the surface while others move, so that the object is not
/// pushed around, and all touch again before the squeeze.
#[allow(clippy::too_many_arguments)]
pub fn correct(
    ex: &mut Execution,
    planned: &[PlannedContact; FINGER_COUNT],
    visual: &VisualReference,
    polygon: Option<&Polygon>,
    matcher: &mut TouchMatcher,
    params: &ClosedLoopParams,
    prior_sigma_m: f64,
    r_tip: f64,
    observer: &mut dyn TrialObserver,
) -> Result<[Vec<CorrectionStep>; FINGER_COUNT], CorrectionStop> {
    // A probe costs touches near a vertex, which can push the object or leave the reach;
    // it pays only when the error it would find is likely to exceed what the correction
    // acts on: the hand's own positioning σ above the margin.
    let probing_pays = prior_sigma_m > params.margin_m;
    let mut steps: [Vec<CorrectionStep>; FINGER_COUNT] = Default::default();
    let tangent = |i: usize| Vector2::new(-planned[i].normal.y, planned[i].normal.x);

    // What the frame at finger i's last touch says. `contour_tip` is the fingertip centre
    // at which the touch's target contact lies on the camera's contour; the error reported
    // is the estimated fingertip's against it.
    let mut measure = |ex: &Execution,
                       i: usize,
                       iteration: usize,
                       site: TouchSite,
                       contour_tip: Point2<f64>,
                       observer: &mut dyn TrialObserver|
     -> Result<(CorrectionStep, Offsets), ClosedLoopError> {
        let (step, found) = measure_touch(
            ex,
            i,
            &planned[i],
            contour_tip,
            site,
            visual,
            matcher,
            r_tip,
        )?;
        if let Some(m) = &step.matched {
            observer.on_match(&matcher.snapshot(
                i,
                iteration,
                step.time_s,
                m,
                step.estimated_error_mm,
            ));
        }
        Ok((step, found))
    };

    // The believed depth along the normal at which each finger meets the surface: where it
    // touched at the planned contact, then the match's normal offset whenever determined.
    let mut depth: [f64; FINGER_COUNT] = std::array::from_fn(|i| {
        (ex.touched_tip(i) - planned[i].tip_at_contact).dot(&planned[i].normal)
    });
    // A target `along` the tangent from the planned contact (on the contour) and its
    // fingertip at the finger's depth. Each move backs off `retract` behind its target;
    // the depth is kept where that start stays inside the approach the planner checked
    // (from `clearance` behind the contact): a finger that touched far before its contact
    // (another part of a concave outline) would otherwise start its next move outside
    // the workspace (report half, σ = 1 mm: 15 of the 27 pairs the closed loop lost ended
    // unreachable; letter_017, seed 2, traced: so).
    let min_depth = params.retract_m - ex.approach_clearance_m();
    let target = |i: usize, along: f64, depth: f64| PlannedContact {
        tip_at_contact: planned[i].tip_at_contact
            + tangent(i) * along
            + planned[i].normal * depth.max(min_depth),
        normal: planned[i].normal,
    };
    let along_of =
        |i: usize, p: Point2<f64>| (p - planned[i].contact_point(r_tip)).dot(&tangent(i));
    // Each finger's current aim along the tangent, and where it goes for the squeeze.
    let mut aim_along = [0.0f64; FINGER_COUNT];
    let mut goal_along = [0.0f64; FINGER_COUNT];
    let mut moves = [0usize; FINGER_COUNT];
    let mut next = [Next::Done; FINGER_COUNT];

    for i in 0..FINGER_COUNT {
        let (step, found) = measure(
            ex,
            i,
            0,
            TouchSite::Planned,
            planned[i].tip_at_contact,
            observer,
        )?;
        if let Some(e_n) = found.normal {
            depth[i] = -e_n;
        }
        next[i] = if found.tangential.is_some() {
            decide_at_contact(0.0, &found, 0, params)
        } else if step.matched.is_some() && params.probe_attempts > 0 && probing_pays {
            // The nearest convex end of the edge whose probe the finger can reach.
            let sites = polygon.map_or_else(Vec::new, |p| {
                probe_sites(p, planned[i].contact_point(r_tip), planned[i].normal)
            });
            sites
                .into_iter()
                .find(|site| {
                    let q = site.vertex + site.inward * params.probe_inset_m;
                    ex.can_move_to(i, &target(i, along_of(i, q), depth[i]), params.retract_m)
                })
                .map_or(Next::Done, |site| {
                    Next::Probe(site, params.probe_inset_m, 0)
                })
        } else {
            Next::Done
        };
        steps[i].push(with_next(step, next[i]));
    }

    let mut any_moved = false;
    for round in 1..=(params.max_iterations + params.probe_attempts) {
        let mut targets: [Option<PlannedContact>; FINGER_COUNT] = [None; FINGER_COUNT];
        for i in 0..FINGER_COUNT {
            let along = match next[i] {
                Next::Done => continue,
                Next::Correct(along) => {
                    // A correction the finger cannot follow is not commanded: back to the
                    // plan, or, when even that path is out of reach, stay.
                    if ex.can_move_to(i, &target(i, along, depth[i]), params.retract_m) {
                        along
                    } else if ex.can_move_to(i, &target(i, 0.0, depth[i]), params.retract_m) {
                        0.0
                    } else {
                        next[i] = Next::Done;
                        continue;
                    }
                }
                Next::Probe(site, inset, _) => {
                    let along = along_of(i, site.vertex + site.inward * inset);
                    if !ex.can_move_to(i, &target(i, along, depth[i]), params.retract_m) {
                        // Out of the finger's workspace: no probe there; back to the plan.
                        next[i] = Next::Correct(0.0);
                        0.0
                    } else {
                        along
                    }
                }
            };
            aim_along[i] = along;
            targets[i] = Some(target(i, along, depth[i]));
        }
        if targets.iter().all(Option::is_none) {
            break;
        }
        if !any_moved {
            // Everyone lets go of the surface first: a finger pressing alone would push
            // the object across the table while the others move.
            ex.back_off([true; FINGER_COUNT], params.retract_m, observer)?;
            any_moved = true;
        }
        let touched = ex.move_to_touch(targets, params.retract_m, false, observer)?;
        for i in 0..FINGER_COUNT {
            if targets[i].is_none() {
                continue;
            }
            let probing = matches!(next[i], Next::Probe(..));
            if !touched[i] {
                next[i] = after_miss(next[i], params);
                continue;
            }
            let site = if probing {
                TouchSite::Probe
            } else {
                TouchSite::Corrected
            };
            let contour_tip = target(i, aim_along[i], 0.0).tip_at_contact;
            let (step, found) = measure(ex, i, round, site, contour_tip, observer)?;
            if let Some(e_n) = found.normal {
                depth[i] = -e_n;
            }
            // A correction move's touch makes its aim the goal, whatever it found.
            if matches!(next[i], Next::Correct(_)) {
                goal_along[i] = aim_along[i];
            }
            let (decided, counted) = after_touch(next[i], &found, aim_along[i], moves[i], params);
            moves[i] += usize::from(counted);
            next[i] = decided;
            if let Next::Correct(along) = next[i] {
                goal_along[i] = along;
            }
            steps[i].push(with_next(step, next[i]));
        }
        ex.back_off(touched, params.retract_m, observer)?;
    }
    if any_moved {
        // Every finger touches again at its final target: the goal, else the plan, else
        // where it last touched, whichever path it can follow.
        let targets = std::array::from_fn(|i| {
            let goal = target(i, goal_along[i], depth[i]);
            let plan = target(i, 0.0, depth[i]);
            Some(if ex.can_move_to(i, &goal, params.retract_m) {
                goal
            } else if ex.can_move_to(i, &plan, params.retract_m) {
                plan
            } else {
                target(
                    i,
                    along_of(i, ex.touched_tip(i) + planned[i].normal * r_tip),
                    depth[i],
                )
            })
        });
        ex.move_to_touch(targets, params.retract_m, true, observer)?;
    }
    Ok(steps)
}
