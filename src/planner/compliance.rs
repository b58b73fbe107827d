//! The quasi-static response of a squeezed grasp to a disturbance wrench: elastic fingers
//! on Coulomb contacts (the stiffness model of a grasp, Cutkosky & Kao 1989, with
//! sliding contacts at the cone edge).
//!
//! Each fingertip is a spring with its Cartesian stiffness K_i (from the servo's joint
//! stiffness through the finger's Jacobian, [`tip_stiffness`]), preloaded with the force it
//! exerts on the object after the squeeze. A disturbance moves the object by
//! δ = (dx, dy, dθ) about its centre of mass; a sticking contact drags its fingertip with
//! the object point, so its force changes by −K_i G_i δ; a sliding one lets the fingertip
//! slip tangentially by s_i and transmits a force on the edge of its friction cone. The
//! object is in equilibrium with the disturbance:
//!
//! ```text
//! Σ_i f_i + F_d = 0,   Σ_i r_i × f_i + τ_d = 0,   f_i = f0_i − K_i (G_i δ + s_i t_i)
//! ```
//!
//! which is linear in (δ, s) for a given contact state (stick / slide towards ±t /
//! separated). [`QuasiStatic`] follows a load history in small increments and solves each
//! increment exactly over the 4³ combinations of contact states. A combination is
//! consistent when a sticking contact stays inside its cone, a sliding one slips the way
//! its friction acts, a separated one does not reach the object and none pulls. The
//! present state is kept while it stays consistent; otherwise the consistent combination
//! that moves the contacts least is taken (an increment can have several solutions, and
//! the others jump); none means no equilibrium: nothing holds the object. (An active-set
//! iteration, changing every inconsistent contact at once and re-solving, overshoots and
//! can cycle: `ARCHITECTURE.md`, "Each increment solved exactly".) The preloads need not
//! balance: what the table held before the lift is part of the load.
//!
//! Each fingertip's slip carries from one increment to the next (the springs re-anchor
//! where a sliding tip stopped), so a sequence of disturbances can ratchet the object where
//! each alone would not; [`respond`] applies one wrench to the squeezed state at once.
//!
//! What it answers: does the object stay within the drift tolerance under the protocol's
//! wrenches, with the contacts the squeeze actually made (points, normals and forces as
//! the fingertips measure them)? What it leaves out: dynamics (the ramp is slow against
//! the fingers' natural frequency), rolling of the round fingertips (the contact point
//! migrates over both surfaces as the tip turns), and joint limits and torque saturation.

use nalgebra::{Matrix2, Point2, SMatrix, SVector, Vector2};

use crate::FINGER_COUNT;

/// One contact of a squeezed grasp as the hand measures it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqueezedContact {
    /// Contact point, world, metres.
    pub point_in_world: Point2<f64>,
    /// Unit contact normal pointing into the object.
    pub normal_into_object: Vector2<f64>,
    /// The force the fingertip exerts on the object (normal and friction), newtons.
    pub force_on_object_n: Vector2<f64>,
    /// The fingertip's Cartesian stiffness, N/m (symmetric positive definite).
    pub stiffness_n_per_m: Matrix2<f64>,
}

impl SqueezedContact {
    /// Whether the fingertip presses on the object (a positive normal force).
    pub fn presses(&self) -> bool {
        self.force_on_object_n.dot(&self.normal_into_object) > 0.0
    }

    /// The contact tangent t = (−n_y, n_x).
    fn tangent(&self) -> Vector2<f64> {
        Vector2::new(-self.normal_into_object.y, self.normal_into_object.x)
    }
}

/// A contact's state in the quasi-static solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Stick,
    /// Sliding; +1 or −1: the side of the tangent t = (−n_y, n_x) the friction force takes.
    Slide(i8),
    Separated,
}

/// The object's quasi-static response to one wrench.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// Displacement of the centre of mass, metres (infinite when nothing holds the object
    /// in some direction).
    pub drift_m: f64,
    /// Rotation, radians (absolute; infinite as above).
    pub rotation_rad: f64,
    /// Contacts sliding in the solution.
    pub sliding: usize,
    /// Contacts that separated.
    pub separated: usize,
}

impl Response {
    fn unbounded(sliding: usize, separated: usize) -> Self {
        Self {
            drift_m: f64::INFINITY,
            rotation_rad: f64::INFINITY,
            sliding,
            separated,
        }
    }

    /// Whether the object stays within the drift tolerances.
    pub fn within(&self, drift_tolerance_m: f64, rotation_tolerance_rad: f64) -> bool {
        self.drift_m <= drift_tolerance_m && self.rotation_rad <= rotation_tolerance_rad
    }
}

/// The Cartesian stiffness of a fingertip driven by joint servos of stiffness
/// `joint_stiffness_nm_per_rad` each: K = (J K_q⁻¹ Jᵀ)⁻¹ = k (J Jᵀ)⁻¹, `jacobian` the
/// columns ∂tip/∂q_j. `None` at a singular posture (the finger cannot resist some
/// direction elastically: a straight finger along its own length is stiff there, not
/// soft, but the servo model gives no number for it).
pub fn tip_stiffness(
    jacobian: &[Vector2<f64>],
    joint_stiffness_nm_per_rad: f64,
) -> Option<Matrix2<f64>> {
    let mut jjt = Matrix2::zeros();
    for c in jacobian {
        jjt += c * c.transpose();
    }
    jjt.try_inverse().map(|m| m * joint_stiffness_nm_per_rad)
}

/// Unknowns: δ (3) and one slip per contact.
const N: usize = 3 + FINGER_COUNT;
/// The contact states a pressing contact can take.
const STATES: [State; 4] = [
    State::Stick,
    State::Slide(1),
    State::Slide(-1),
    State::Separated,
];
/// Every combination of [`STATES`] over the fingers.
const COMBINATIONS: usize = STATES.len().pow(FINGER_COUNT as u32);
/// Slack of the consistency tests on forces: what rounding leaves of an exact zero, far
/// below any force that matters.
const FORCE_SLACK_N: f64 = 1e-9;
/// The same for a slip's direction.
const SLIP_SLACK_M: f64 = 1e-15;
/// The same for a separated fingertip's gap.
const LENGTH_SLACK_M: f64 = 1e-15;

/// A consistent solution of one load increment.
struct Solution {
    /// The largest contact-point motion from the state before, metres.
    moved_m: f64,
    state: [State; FINGER_COUNT],
    anchor: [f64; FINGER_COUNT],
    delta: SVector<f64, N>,
}

/// The quasi-static state of a held object under a load history: its displacement, each
/// contact's state and where each fingertip's spring is anchored along its tangent (the
/// slip accumulated so far). Loads applied in small increments through [`Self::load`]
/// carry slip from one to the next, so a sequence of disturbances can ratchet the object
/// where each alone would not.
#[derive(Debug, Clone)]
pub struct QuasiStatic<'a> {
    contacts: &'a [SqueezedContact; FINGER_COUNT],
    com: Point2<f64>,
    mu: f64,
    state: [State; FINGER_COUNT],
    slip: [f64; FINGER_COUNT],
    delta: SVector<f64, N>,
}

impl<'a> QuasiStatic<'a> {
    /// The squeezed grasp before any load: contacts pressing with a positive normal force
    /// stick, the others are separated.
    pub fn new(contacts: &'a [SqueezedContact; FINGER_COUNT], com: Point2<f64>, mu: f64) -> Self {
        Self {
            contacts,
            com,
            mu,
            state: contacts.map(|c| {
                if c.presses() {
                    State::Stick
                } else {
                    State::Separated
                }
            }),
            slip: [0.0; FINGER_COUNT],
            delta: SVector::zeros(),
        }
    }

    /// The object's displacement from the squeezed pose: (centre of mass, m; rotation, rad).
    pub fn displacement(&self) -> (Vector2<f64>, f64) {
        (Vector2::new(self.delta[0], self.delta[1]), self.delta[2])
    }

    /// Applies the wrench (`force_n`, `torque_nm`) at the centre of mass, from the current
    /// state, and returns the response. The increment from the last load is solved
    /// exactly over the 4³ combinations of contact states: a combination is consistent
    /// when its sticking contacts stay inside their cones, its sliding ones slip the way
    /// their friction acts, its separated ones do not reach the object and none pulls.
    /// An unbounded response (no combination balances the load) leaves the state as it
    /// was.
    pub fn load(&mut self, force_n: Vector2<f64>, torque_nm: f64) -> Response {
        // The present state, if it stays consistent (an increment within one state is
        // the continuation); otherwise, of the combinations consistent at the new load,
        // the one that moves the contacts least from where they are: the incremental
        // problem can have several solutions, and the others jump (one contact letting
        // go, another sliding millimetres) where the grasp moves on smoothly.
        let mut best: Option<Solution> = None;
        for code in std::iter::once(None).chain((0..COMBINATIONS).map(Some)) {
            let cand: [State; FINGER_COUNT] = match code {
                None => self.state,
                Some(code) => {
                    let cand = std::array::from_fn(|i| {
                        STATES[code / STATES.len().pow(i as u32) % STATES.len()]
                    });
                    if cand == self.state {
                        continue;
                    }
                    cand
                }
            };
            // A fingertip that did not press at the squeeze stays off.
            if (0..FINGER_COUNT).any(|i| !self.contacts[i].presses() && cand[i] != State::Separated)
            {
                continue;
            }
            let mut anchor = self.slip;
            for (i, (&now, &next)) in self.state.iter().zip(&cand).enumerate() {
                // A fingertip touching again sticks where it rests (no tangential spring
                // force), judged at the present displacement.
                if now == State::Separated && next == State::Stick {
                    anchor[i] = self.rest_slip(i, &self.delta);
                }
            }
            let Some(delta) = solve(
                self.contacts,
                &cand,
                &anchor,
                self.com,
                self.mu,
                force_n,
                torque_nm,
            ) else {
                continue;
            };
            if !self.consistent(&cand, &delta) {
                continue;
            }
            if code.is_none() {
                best = Some(Solution {
                    moved_m: 0.0,
                    state: cand,
                    anchor,
                    delta,
                });
                break;
            }
            let step = delta - self.delta;
            let moved_m = self
                .contacts
                .iter()
                .map(|c| point_motion(c.point_in_world - self.com, &step).norm())
                .fold(0.0f64, f64::max);
            if best.as_ref().is_none_or(|b| moved_m < b.moved_m) {
                best = Some(Solution {
                    moved_m,
                    state: cand,
                    anchor,
                    delta,
                });
            }
        }
        let Some(Solution {
            state,
            mut anchor,
            delta,
            ..
        }) = best
        else {
            let counts = count(&self.state);
            return Response::unbounded(counts.0, counts.1);
        };
        for (i, s) in state.iter().enumerate() {
            if let State::Slide(_) = s {
                anchor[i] = delta[3 + i];
            }
        }
        self.delta = delta;
        self.slip = anchor;
        self.state = state;
        let counts = count(&state);
        Response {
            drift_m: Vector2::new(delta[0], delta[1]).norm(),
            rotation_rad: delta[2].abs(),
            sliding: counts.0,
            separated: counts.1,
        }
    }

    /// Whether the solution `delta` of the contact states `cand` is consistent with them.
    fn consistent(&self, cand: &[State; FINGER_COUNT], delta: &SVector<f64, N>) -> bool {
        cand.iter().enumerate().all(|(i, s)| {
            let c = &self.contacts[i];
            let (n, t) = (c.normal_into_object, c.tangent());
            let f = force_after(c, self.com, delta, delta[3 + i]);
            let (fn_, ft) = (f.dot(&n), f.dot(&t));
            match *s {
                State::Stick => fn_ >= -FORCE_SLACK_N && ft.abs() <= self.mu * fn_ + FORCE_SLACK_N,
                // Friction on the object points the way the fingertip slips relative to it.
                State::Slide(side) => {
                    fn_ >= -FORCE_SLACK_N
                        && (delta[3 + i] - self.slip[i]) * f64::from(side) >= -SLIP_SLACK_M
                }
                // A free fingertip relaxes to its spring's rest: separated while that stays
                // outside the object.
                State::Separated => !c.presses() || self.rest_gap_m(i, delta) >= -LENGTH_SLACK_M,
            }
        })
    }

    /// The slip at which separated contact `i`'s fingertip, touching again at object
    /// displacement `d`, carries no tangential spring force.
    fn rest_slip(&self, i: usize, d: &SVector<f64, N>) -> f64 {
        let c = &self.contacts[i];
        let (k, t) = (c.stiffness_n_per_m, c.tangent());
        let u = point_motion(c.point_in_world - self.com, d);
        let ktt = t.dot(&(k * t));
        if ktt > 0.0 {
            t.dot(&(c.force_on_object_n - k * u)) / ktt
        } else {
            0.0
        }
    }

    /// How far separated contact `i`'s fingertip, relaxed to its spring's rest (K⁻¹ f₀
    /// from where it pressed), stays outside the object displaced by `d` (negative: it
    /// would reach into it, and touches again).
    fn rest_gap_m(&self, i: usize, d: &SVector<f64, N>) -> f64 {
        let c = &self.contacts[i];
        let rest = c
            .stiffness_n_per_m
            .try_inverse()
            .map_or_else(Vector2::zeros, |k_inv| k_inv * c.force_on_object_n);
        let u = point_motion(c.point_in_world - self.com, d);
        -(rest - u).dot(&c.normal_into_object)
    }
}

/// The quasi-static response of the object held by `contacts` (centre of mass `com`,
/// friction coefficient `mu`) to the wrench (`force_n`, `torque_nm`) at its centre of mass,
/// applied at once to the squeezed state.
pub fn respond(
    contacts: &[SqueezedContact; FINGER_COUNT],
    com: Point2<f64>,
    mu: f64,
    force_n: Vector2<f64>,
    torque_nm: f64,
) -> Response {
    QuasiStatic::new(contacts, com, mu).load(force_n, torque_nm)
}

fn count(state: &[State; FINGER_COUNT]) -> (usize, usize) {
    let sliding = state
        .iter()
        .filter(|s| matches!(s, State::Slide(_)))
        .count();
    let separated = state.iter().filter(|s| **s == State::Separated).count();
    (sliding, separated)
}

/// The motion of a contact point for the object displacement δ: (dx, dy) + dθ × r.
fn point_motion(r: Vector2<f64>, delta: &SVector<f64, N>) -> Vector2<f64> {
    Vector2::new(delta[0] - delta[2] * r.y, delta[1] + delta[2] * r.x)
}

fn force_after(
    c: &SqueezedContact,
    com: Point2<f64>,
    delta: &SVector<f64, N>,
    slip: f64,
) -> Vector2<f64> {
    let v = point_motion(c.point_in_world - com, delta) + c.tangent() * slip;
    c.force_on_object_n - c.stiffness_n_per_m * v
}

/// Solves the linear equilibrium for one contact state: (δ, then each contact's slip), or
/// `None` when the held contacts leave the object free in some direction. A sticking contact's
/// fingertip keeps its accumulated slip `anchor`; a sliding one's slip is unknown.
fn solve(
    contacts: &[SqueezedContact; FINGER_COUNT],
    state: &[State; FINGER_COUNT],
    anchor: &[f64; FINGER_COUNT],
    com: Point2<f64>,
    mu: f64,
    force_n: Vector2<f64>,
    torque_nm: f64,
) -> Option<SVector<f64, N>> {
    let mut a = SMatrix::<f64, N, N>::zeros();
    let mut b = SVector::<f64, N>::zeros();
    b[0] = force_n.x;
    b[1] = force_n.y;
    b[2] = torque_nm;
    let cross = |r: Vector2<f64>, f: Vector2<f64>| r.x * f.y - r.y * f.x;
    // Scale of the rows: stiffness times the object's size, so the singularity test does
    // not depend on units.
    let mut scale = 0.0f64;
    for (i, (c, s)) in contacts.iter().zip(state).enumerate() {
        if *s == State::Separated {
            a[(3 + i, 3 + i)] = 1.0;
            continue;
        }
        let r = c.point_in_world - com;
        let k = c.stiffness_n_per_m;
        let (n, t) = (c.normal_into_object, c.tangent());
        // K G: the force change per unit of (dx, dy, dθ).
        let kg = [
            k.column(0).into_owned(),
            k.column(1).into_owned(),
            k * Vector2::new(-r.y, r.x),
        ];
        for (j, col) in kg.iter().enumerate() {
            a[(0, j)] += col.x;
            a[(1, j)] += col.y;
            a[(2, j)] += cross(r, *col);
        }
        b[0] += c.force_on_object_n.x;
        b[1] += c.force_on_object_n.y;
        b[2] += cross(r, c.force_on_object_n);
        scale = scale.max(k.norm() * (1.0 + r.norm()));
        let kt = k * t;
        match s {
            State::Slide(side) => {
                a[(0, 3 + i)] = kt.x;
                a[(1, 3 + i)] = kt.y;
                a[(2, 3 + i)] = cross(r, kt);
                // The force lies on the cone edge d = n + side·μ·t: d⊥ · f = 0.
                let d = n + t * (f64::from(*side) * mu);
                let dp = Vector2::new(-d.y, d.x);
                for (j, col) in kg.iter().enumerate() {
                    a[(3 + i, j)] = dp.dot(col);
                }
                a[(3 + i, 3 + i)] = dp.dot(&kt);
                b[3 + i] = dp.dot(&c.force_on_object_n);
            }
            _ => {
                // The spring anchored at the accumulated slip.
                let held = kt * anchor[i];
                b[0] -= held.x;
                b[1] -= held.y;
                b[2] -= cross(r, held);
                a[(3 + i, 3 + i)] = 1.0;
                b[3 + i] = anchor[i];
            }
        }
    }
    if scale == 0.0 {
        return None;
    }
    let lu = a.lu();
    // A pivot many orders below the stiffness scale is a direction nothing holds.
    let u = lu.u();
    let min_pivot = (0..N)
        .map(|i| u[(i, i)].abs())
        .fold(f64::INFINITY, f64::min);
    if min_pivot < scale * 1e-9 {
        return None;
    }
    lu.solve(&b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(p: [f64; 2], n: [f64; 2], f_n: f64, k: f64) -> SqueezedContact {
        let n = Vector2::new(n[0], n[1]).normalize();
        SqueezedContact {
            point_in_world: Point2::new(p[0], p[1]),
            normal_into_object: n,
            force_on_object_n: n * f_n,
            stiffness_n_per_m: Matrix2::identity() * k,
        }
    }

    /// Three fingers at 120° on a disc of radius 20 mm, 4 N each, 10 kN/m.
    fn tripod() -> [SqueezedContact; 3] {
        let r = 0.02;
        [0.0f64, 120.0, 240.0].map(|deg| {
            let a = deg.to_radians();
            let p = [r * a.cos(), r * a.sin()];
            contact(p, [-a.cos(), -a.sin()], 4.0, 1e4)
        })
    }

    #[test]
    fn a_small_force_is_held_elastically_by_sticking_contacts() {
        let r = respond(
            &tripod(),
            Point2::origin(),
            0.3,
            Vector2::new(1.0, 0.0),
            0.0,
        );
        assert_eq!((r.sliding, r.separated), (0, 0));
        // Three isotropic springs in parallel: 1 N / 30 kN/m.
        assert!((r.drift_m - 1.0 / 3e4).abs() < 1e-9, "{r:?}");
        assert!(r.rotation_rad < 1e-9);
    }

    #[test]
    fn a_force_beyond_friction_and_preload_is_not_held() {
        // 4 N preload per finger and μ = 0.3: 40 N sideways cannot be resisted.
        let r = respond(
            &tripod(),
            Point2::origin(),
            0.3,
            Vector2::new(40.0, 0.0),
            0.0,
        );
        assert!(!r.within(2e-3, 3f64.to_radians()), "{r:?}");
    }

    #[test]
    fn a_torque_beyond_friction_turns_the_object() {
        // Friction can resist at most 3 · μ · 4 N · 20 mm = 0.072 N·m about the centre.
        let held = respond(&tripod(), Point2::origin(), 0.3, Vector2::zeros(), 0.05);
        assert!(held.within(2e-3, 3f64.to_radians()), "{held:?}");
        let turned = respond(&tripod(), Point2::origin(), 0.3, Vector2::zeros(), 0.1);
        assert!(turned.sliding == 3 || !turned.within(2e-3, 3f64.to_radians()));
        assert!(!turned.within(2e-3, 3f64.to_radians()), "{turned:?}");
    }

    #[test]
    fn two_opposed_fingers_hold_along_their_axis_but_not_a_torque_beyond_friction() {
        let mut c = tripod();
        c[0] = contact([0.02, 0.0], [-1.0, 0.0], 4.0, 1e4);
        c[1] = contact([-0.02, 0.0], [1.0, 0.0], 4.0, 1e4);
        c[2].force_on_object_n = Vector2::zeros();
        let along = respond(&c, Point2::origin(), 0.3, Vector2::new(1.0, 0.0), 0.0);
        assert!(along.within(2e-3, 0.05), "{along:?}");
        assert_eq!(along.separated, 1);
        let twist = respond(&c, Point2::origin(), 0.3, Vector2::zeros(), 0.1);
        assert!(!twist.within(2e-3, 0.05), "{twist:?}");
    }

    #[test]
    fn an_unbalanced_preload_is_part_of_the_load() {
        // One finger pushing with nothing opposite: the object is pushed away.
        let mut c = tripod();
        c[1].force_on_object_n = Vector2::zeros();
        c[2].force_on_object_n = Vector2::zeros();
        let r = respond(&c, Point2::origin(), 0.3, Vector2::zeros(), 0.0);
        assert!(!r.within(2e-3, 0.05), "{r:?}");
    }

    #[test]
    fn slip_under_one_load_stays_after_its_release() {
        let c = tripod();
        let com = Point2::origin();
        // An elastic load returns the object to where it was.
        let mut q = QuasiStatic::new(&c, com, 0.3);
        q.load(Vector2::new(0.0, 0.5), 0.0);
        q.load(Vector2::zeros(), 0.0);
        assert!(q.displacement().0.norm() < 1e-12, "{:?}", q.displacement());
        // The smallest sideways load (in 0.1 N steps, ramped) at which some contact slides
        // while the others still hold leaves the object displaced once it is released.
        let mut q = QuasiStatic::new(&c, com, 0.3);
        let mut slid = false;
        for k in 1..=100 {
            let r = q.load(Vector2::new(0.0, 0.1 * f64::from(k)), 0.0);
            assert!(
                r.drift_m.is_finite(),
                "no partial slip before the grasp let go: {r:?}"
            );
            if r.sliding > 0 {
                slid = true;
                break;
            }
        }
        assert!(slid, "nothing slid under 10 N");
        q.load(Vector2::zeros(), 0.0);
        assert!(q.displacement().0.norm() > 1e-7, "{:?}", q.displacement());
    }

    /// A contact as the hand measured it at the squeeze: point (mm, about the centre of
    /// mass), unit normal into the object, normal and tangential force (N), stiffness
    /// entries (N/m: xx, xy, yy).
    fn measured(r_mm: [f64; 2], n: [f64; 2], f_n: f64, f_t: f64, k: [f64; 3]) -> SqueezedContact {
        let n = Vector2::new(n[0], n[1]).normalize();
        let t = Vector2::new(-n.y, n.x);
        SqueezedContact {
            point_in_world: Point2::new(r_mm[0] * 1e-3, r_mm[1] * 1e-3),
            normal_into_object: n,
            force_on_object_n: n * f_n + t * f_t,
            stiffness_n_per_m: Matrix2::new(k[0], k[1], k[1], k[2]),
        }
    }

    /// The hold test's protocol (`trial::hold_model`): the lift, then 1 N in eight
    /// directions from the palm's and ±0.01 N·m, each ramped up and down in eight
    /// increments. The largest drift (m) and rotation (rad), or `None` if some load finds
    /// no equilibrium.
    fn replay(contacts: &[SqueezedContact; 3], palm_rad: f64) -> Option<(f64, f64)> {
        let mut q = QuasiStatic::new(contacts, Point2::origin(), 17f64.to_radians().tan());
        let mut worst = (0.0f64, 0.0f64);
        let mut apply = |q: &mut QuasiStatic, f: Vector2<f64>, t: f64| {
            let r = q.load(f, t);
            worst = (worst.0.max(r.drift_m), worst.1.max(r.rotation_rad));
            r.drift_m.is_finite()
        };
        if !apply(&mut q, Vector2::zeros(), 0.0) {
            return None;
        }
        let loads = (0..8)
            .map(|k| {
                let a = palm_rad + f64::from(k) * std::f64::consts::FRAC_PI_4;
                (Vector2::new(a.cos(), a.sin()), 0.0)
            })
            .chain([(Vector2::zeros(), 0.01), (Vector2::zeros(), -0.01)]);
        for (f, t) in loads {
            for k in (1..=8).chain((0..8).rev()) {
                let s = f64::from(k) / 8.0;
                if !apply(&mut q, f * s, t * s) {
                    return None;
                }
            }
        }
        Some(worst)
    }

    /// Corpus seed 2's `holed_016` (development half, trial seed 1, open loop), as the
    /// squeeze left it: two contacts on their cone edges. Unloading the fourth
    /// disturbance, the increment admits two solutions: everything sticking again (the
    /// object hardly moves) and one contact letting go while another slides 4.8 mm (the
    /// object turns 6.5°). The physics held it within 0.22 mm and 0.87°; the solution that
    /// moves the contacts least is the continuation.
    #[test]
    fn an_increment_with_two_solutions_takes_the_one_that_moves_least() {
        let contacts = [
            measured(
                [-1.0255, -20.6629],
                [-0.470917, 0.882178],
                1.90921,
                -0.583704,
                [68087.25, -36126.05, 30808.34],
            ),
            measured(
                [14.8010, 20.3454],
                [-0.882176, -0.470920],
                4.61804,
                0.313001,
                [21265.85, 25131.82, 50060.06],
            ),
            measured(
                [-21.3119, 3.1311],
                [0.882177, 0.470918],
                3.91329,
                -1.196412,
                [69321.31, 14800.87, 11621.42],
            ),
        ];
        let (drift_m, rotation_rad) = replay(&contacts, -2.530490).expect("held throughout");
        assert!(
            drift_m < 2e-3 && rotation_rad < 3f64.to_radians(),
            "{drift_m} m, {rotation_rad} rad"
        );
    }

    /// Corpus seed 2's `non_convex_002` (development half, trial seed 5, open loop): the
    /// physics let it slip 11 mm and turn 25°. Under the first disturbance no combination of
    /// contact states balances the load; an active-set iteration that gave up after a
    /// dozen passes reported its last, inconsistent, state instead, 0.12 mm of drift, and
    /// called the grasp held.
    #[test]
    fn no_equilibrium_is_not_reported_as_a_hold() {
        let contacts = [
            measured(
                [7.9878, -5.2617],
                [-0.956427, 0.291970],
                2.65163,
                0.224142,
                [90549.53, 9263.14, 7432.55],
            ),
            measured(
                [-5.5315, 5.7580],
                [0.903054, -0.429528],
                2.09811,
                0.641457,
                [28473.17, -33944.33, 57215.43],
            ),
            measured(
                [-13.6668, -13.3663],
                [0.811987, -0.583676],
                0.903939,
                -0.009317,
                [43440.31, 58426.20, 100279.35],
            ),
        ];
        assert_eq!(replay(&contacts, -1.663490), None);
    }

    #[test]
    fn tip_stiffness_of_a_two_link_finger() {
        // Links of 1 m along x, q = (0, 90°): J columns (−y, x) of the tip from each joint.
        let j = [Vector2::new(-1.0, 1.0), Vector2::new(-1.0, 0.0)];
        let k = tip_stiffness(&j, 2.0).expect("regular posture");
        // K (J Jᵀ / k) = I.
        let jjt = j[0] * j[0].transpose() + j[1] * j[1].transpose();
        assert!((k * jjt / 2.0 - Matrix2::identity()).norm() < 1e-12);
        assert!(tip_stiffness(&[Vector2::new(0.0, 1.0), Vector2::new(0.0, 2.0)], 2.0).is_none());
    }
}
