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
//! separated). [`respond`] finds the state by an active-set iteration: a contact pulled
//! (normal force < 0) separates, a sticking one outside its cone slides towards the side
//! its friction pushes, a sliding one whose slip reverses sticks again. The preloads need
//! not balance: what the table held before the lift is part of the load.
//!
//! [`QuasiStatic`] follows a load history in increments and carries each fingertip's slip
//! from one to the next (the springs re-anchor where a sliding tip stopped), so a sequence
//! of disturbances can ratchet the object where each alone would not; [`respond`] applies
//! one wrench to the squeezed state at once.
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
    /// Whether the active-set iteration settled on a consistent contact state.
    pub converged: bool,
}

impl Response {
    fn unbounded(sliding: usize, separated: usize) -> Self {
        Self {
            drift_m: f64::INFINITY,
            rotation_rad: f64::INFINITY,
            sliding,
            separated,
            converged: true,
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

/// Largest iteration count of the active-set search: each pass changes at least one of
/// three contacts' states, and a state cycle is cut here.
const MAX_PASSES: usize = 12;
/// Unknowns: δ (3) and one slip per contact.
const N: usize = 3 + FINGER_COUNT;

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
    /// state, and returns the response. An unbounded response (nothing holds the object in
    /// some direction) leaves the state as it was.
    pub fn load(&mut self, force_n: Vector2<f64>, torque_nm: f64) -> Response {
        let mut state = self.state;
        let mut anchor = self.slip;
        let mut last = Response::unbounded(0, 0);
        for _ in 0..MAX_PASSES {
            let counts = count(&state);
            let Some(delta) = solve(
                self.contacts,
                &state,
                &anchor,
                self.com,
                self.mu,
                force_n,
                torque_nm,
            ) else {
                return Response::unbounded(counts.0, counts.1);
            };
            let mut next = state;
            let slip = |i: usize| delta[3 + i];
            for (i, c) in self.contacts.iter().enumerate() {
                let (n, t) = (c.normal_into_object, c.tangent());
                let f = force_after(c, self.com, &delta, slip(i));
                let (fn_, ft) = (f.dot(&n), f.dot(&t));
                next[i] = match state[i] {
                    State::Separated => {
                        // The fingertip's relaxed spring reaches past the surface again.
                        let rest = c
                            .stiffness_n_per_m
                            .try_inverse()
                            .map_or_else(Vector2::zeros, |k_inv| k_inv * c.force_on_object_n);
                        let u = point_motion(c.point_in_world - self.com, &delta);
                        if c.presses() && (rest - u).dot(&n) > 0.0 {
                            // It sticks where its fingertip rests: no tangential spring
                            // force.
                            let k = c.stiffness_n_per_m;
                            let ktt = t.dot(&(k * t));
                            if ktt > 0.0 {
                                anchor[i] = t.dot(&(c.force_on_object_n - k * u)) / ktt;
                            }
                            State::Stick
                        } else {
                            State::Separated
                        }
                    }
                    _ if fn_ < 0.0 => State::Separated,
                    State::Stick if ft.abs() > self.mu * fn_ => {
                        State::Slide(if ft > 0.0 { 1 } else { -1 })
                    }
                    // Friction on the object points the way the fingertip slips relative to
                    // it; a slip against the assumed side means the contact sticks.
                    State::Slide(side) if (slip(i) - self.slip[i]) * f64::from(side) < 0.0 => {
                        State::Stick
                    }
                    s => s,
                };
            }
            last = Response {
                drift_m: Vector2::new(delta[0], delta[1]).norm(),
                rotation_rad: delta[2].abs(),
                sliding: counts.0,
                separated: counts.1,
                converged: next == state,
            };
            if next == state {
                // Keep the state reached, with the slip the sliding contacts accumulated.
                self.delta = delta;
                for (i, s) in state.iter().enumerate() {
                    if let State::Slide(_) = s {
                        anchor[i] = slip(i);
                    }
                }
                self.slip = anchor;
                self.state = state;
                return last;
            }
            state = next;
        }
        last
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
        assert!(r.converged);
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
