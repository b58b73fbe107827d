//! Planar serial-chain kinematics of one finger: forward kinematics, Jacobian, and
//! inverse kinematics that places the fingertip centre at a target with an approach direction.

use nalgebra::{Point2, Vector2};
use thiserror::Error;

use std::f64::consts::{PI, SQRT_2};

use crate::geometry::{Pose2, wrap_angle};
use crate::model::{FingerModel, MAX_JOINTS};

/// Joint angles of one finger (the first `n` entries are used), radians.
pub type JointAngles = [f64; MAX_JOINTS];

/// Why a fingertip target cannot be reached.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IkError {
    /// The wrist point is farther than the proximal links can reach, or too close.
    #[error(
        "target out of reach: wrist {distance_mm:.1} mm from the base, reachable {min_mm:.1}..{max_mm:.1} mm"
    )]
    OutOfReach {
        /// Base-to-wrist distance of the best candidate, mm.
        distance_mm: f64,
        /// Smallest reachable distance, mm.
        min_mm: f64,
        /// Largest reachable distance, mm.
        max_mm: f64,
    },
    /// Reachable in position, but every solution violates a joint limit.
    #[error("every solution violates joint limits (closest: joint {joint} by {excess_deg:.1}°)")]
    JointLimits {
        /// 1-based joint index of the smallest violation found.
        joint: usize,
        /// How far past its limit it was, degrees.
        excess_deg: f64,
    },
    /// Every point is reachable, but following the straight path with the distal link
    /// fixed needs the other elbow branch somewhere (a joint would jump).
    #[error("the path needs the other elbow branch (a joint would jump)")]
    BranchJump,
}

/// A finger placed in the world: its model plus the world pose of its base frame.
#[derive(Debug, Clone)]
pub struct FingerChain {
    /// Link lengths, metres (first `n`).
    pub lengths_m: [f64; MAX_JOINTS],
    /// Joint limits, radians (first `n`).
    pub limits_rad: [[f64; 2]; MAX_JOINTS],
    /// Number of joints.
    pub n: usize,
    /// Base position in the world, metres.
    pub base_in_world: Point2<f64>,
    /// Direction of link 1 at zero joint angle in the world, radians.
    pub base_angle_rad: f64,
    /// How far the distal link may tilt away from the approach direction, radians.
    pub max_deviation_rad: f64,
}

/// The solution of an inverse-kinematics query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles, radians.
    pub angles: JointAngles,
    /// World direction of the distal link(s), radians.
    pub distal_angle_rad: f64,
}

impl FingerChain {
    /// Places a finger model in the world through the palm pose.
    pub fn new(finger: &FingerModel, palm_pose: &Pose2, max_deviation_rad: f64) -> Self {
        let mut lengths_m = [0.0; MAX_JOINTS];
        let mut limits_rad = [[0.0; 2]; MAX_JOINTS];
        for (i, l) in finger.links.iter().enumerate() {
            lengths_m[i] = l.length_m;
            limits_rad[i] = l.limits_rad;
        }
        Self {
            lengths_m,
            limits_rad,
            n: finger.links.len(),
            base_in_world: palm_pose.transform_point(finger.base_in_palm),
            base_angle_rad: palm_pose.angle_rad + finger.base_angle_rad,
            max_deviation_rad,
        }
    }

    /// World positions of the joints and the fingertip centre: `points[0]` is the base,
    /// `points[n]` the fingertip centre. Also returns the absolute link angles.
    pub fn forward(&self, q: &JointAngles) -> ([Point2<f64>; MAX_JOINTS + 1], [f64; MAX_JOINTS]) {
        let mut pts = [self.base_in_world; MAX_JOINTS + 1];
        let mut abs = [0.0; MAX_JOINTS];
        let mut phi = self.base_angle_rad;
        for i in 0..self.n {
            phi += q[i];
            abs[i] = phi;
            pts[i + 1] = pts[i] + self.lengths_m[i] * Vector2::new(phi.cos(), phi.sin());
        }
        (pts, abs)
    }

    /// Fingertip centre in the world.
    pub fn tip(&self, q: &JointAngles) -> Point2<f64> {
        self.forward(q).0[self.n]
    }

    /// Jacobian of the fingertip centre w.r.t. the joint angles: column j is ∂tip/∂q_j.
    pub fn jacobian(&self, q: &JointAngles) -> [Vector2<f64>; MAX_JOINTS] {
        let (pts, _) = self.forward(q);
        let tip = pts[self.n];
        let mut cols = [Vector2::zeros(); MAX_JOINTS];
        for (j, col) in cols.iter_mut().enumerate().take(self.n) {
            let r = tip - pts[j];
            *col = Vector2::new(-r.y, r.x);
        }
        cols
    }

    /// Joint torques that make the fingertip push with `force` (world, newtons): τ = Jᵀ f.
    pub fn torques_for_force(&self, q: &JointAngles, force: Vector2<f64>) -> JointAngles {
        let jac = self.jacobian(q);
        let mut tau = [0.0; MAX_JOINTS];
        for j in 0..self.n {
            tau[j] = jac[j].dot(&force);
        }
        tau
    }

    fn within_limits(&self, q: &JointAngles) -> Result<(), (usize, f64)> {
        let mut worst: Option<(usize, f64)> = None;
        for (i, (&[lo, hi], &qi)) in self.limits_rad.iter().zip(q).take(self.n).enumerate() {
            let excess = (lo - qi).max(qi - hi);
            if excess > 0.0 && worst.is_none_or(|(_, e)| excess < e) {
                worst = Some((i, excess));
            }
        }
        match worst {
            None => Ok(()),
            Some(w) => Err(w),
        }
    }

    /// Both elbow solutions with the distal links at world angle `psi`.
    fn solve_fixed_distal(&self, tip: Point2<f64>, psi: f64) -> Result<[JointAngles; 2], f64> {
        self.solve_fixed_distal_dir(tip, psi, Vector2::new(psi.cos(), psi.sin()))
    }

    /// [`Self::solve_fixed_distal`] with `dir` = (cos ψ, sin ψ) given: a path at one distal
    /// angle computes it once.
    #[inline]
    fn solve_fixed_distal_dir(
        &self,
        tip: Point2<f64>,
        psi: f64,
        dir: Vector2<f64>,
    ) -> Result<[JointAngles; 2], f64> {
        let distal: f64 = self.lengths_m[2..self.n].iter().sum();
        let wrist = tip - distal * dir;
        let (l1, l2) = (self.lengths_m[0], self.lengths_m[1]);
        let d = wrist - self.base_in_world;
        let r2 = d.norm_squared();
        let r = r2.sqrt();
        let cos_e = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&cos_e) {
            return Err(r);
        }
        // The two branches are mirror images: sin is odd, cos even and atan2 odd in y in
        // IEEE libms (sign handled apart from the magnitude), so the second branch's
        // angles are negations, bit for bit, and the trigonometry is done once.
        let e = cos_e.acos();
        let (sin_e, cos_e) = e.sin_cos();
        let towards_wrist = d.y.atan2(d.x);
        let beta = (l2 * sin_e).atan2(l1 + l2 * cos_e);
        let mut out = [[0.0; MAX_JOINTS]; 2];
        for (q, (e, beta)) in out.iter_mut().zip([(e, beta), (-e, -beta)]) {
            let a1 = towards_wrist - beta;
            q[0] = wrap_angle(a1 - self.base_angle_rad);
            q[1] = wrap_angle(e);
            let mut prev = a1 + e;
            for qi in q.iter_mut().take(self.n).skip(2) {
                *qi = wrap_angle(psi - prev);
                prev = psi;
            }
        }
        Ok(out)
    }

    /// Inverse kinematics with the distal link at exactly the world angle `psi_rad`: the
    /// elbow branch closest to `reference` that respects the joint limits. The approach
    /// path uses it (the distal angle is fixed along the approach line), which spares the
    /// scan over distal angles of [`Self::inverse`].
    pub fn inverse_at_distal_angle(
        &self,
        tip: Point2<f64>,
        psi_rad: f64,
        reference: &JointAngles,
    ) -> Result<IkSolution, IkError> {
        let dir = Vector2::new(psi_rad.cos(), psi_rad.sin());
        self.inverse_at_distal_dir(tip, psi_rad, dir, reference)
    }

    /// [`Self::inverse_at_distal_angle`] with `dir` = (cos ψ, sin ψ) given, for callers
    /// that solve many targets at one distal angle (the same bits as computing it here).
    #[inline]
    pub fn inverse_at_distal_dir(
        &self,
        tip: Point2<f64>,
        psi_rad: f64,
        dir: Vector2<f64>,
        reference: &JointAngles,
    ) -> Result<IkSolution, IkError> {
        if self.n == 2 {
            return self.inverse(tip, dir, Some(reference));
        }
        let sols = self
            .solve_fixed_distal_dir(tip, psi_rad, dir)
            .map_err(|r| {
                let reach_max = self.lengths_m[0] + self.lengths_m[1];
                let reach_min = (self.lengths_m[0] - self.lengths_m[1]).abs();
                IkError::OutOfReach {
                    distance_mm: r * 1e3,
                    min_mm: reach_min * 1e3,
                    max_mm: reach_max * 1e3,
                }
            })?;
        let mut best: Option<(f64, JointAngles)> = None;
        let mut closest: Option<(usize, f64)> = None;
        for q in sols {
            match self.within_limits(&q) {
                Ok(()) => {
                    let cost: f64 = (0..self.n)
                        .map(|i| wrap_angle(q[i] - reference[i]).powi(2))
                        .sum();
                    if best.is_none_or(|(c, _)| cost < c) {
                        best = Some((cost, q));
                    }
                }
                Err((j, e)) => {
                    if closest.is_none_or(|(_, ce)| e < ce) {
                        closest = Some((j, e));
                    }
                }
            }
        }
        match best {
            Some((_, q)) => Ok(IkSolution {
                angles: q,
                distal_angle_rad: psi_rad,
            }),
            None => {
                // Both candidates failed a limit, so `closest` is set.
                let (j, e) = closest.unwrap_or((0, 0.0));
                Err(IkError::JointLimits {
                    joint: j + 1,
                    excess_deg: e.to_degrees(),
                })
            }
        }
    }

    /// The distal link's deviations from an approach direction that the IK tries, in
    /// order: 0, +1°, −1°, +2°, … up to the allowed deviation (1° steps are exact per
    /// sample and fine enough for contact placement).
    fn distal_deviations(&self) -> impl Iterator<Item = f64> {
        let step = 1f64.to_radians();
        let count = (self.max_deviation_rad / step).floor() as i32;
        (0..=(2 * count)).map(move |k| {
            if k % 2 == 1 {
                (k / 2 + 1) as f64 * step
            } else {
                -((k / 2) as f64) * step
            }
        })
    }

    /// The preshape of a straight approach from `start` to `end` (fingertip centre) that
    /// the hand can follow with its distal link held at one world angle all the way, as
    /// the approach controller does: checked every `step_m` along the path, each point
    /// continuous with the last (no elbow flip, see [`branch_jump`]).
    ///
    /// The distal angles are tried outwards from `approach` in 1° steps, as
    /// [`Self::inverse`] does, and the first that carries the whole path wins: checking
    /// only the two ends with a free distal angle at the far end accepts paths the
    /// controller cannot follow. The error is the first blocking one of the
    /// smallest-deviation candidate.
    pub fn straight_path(
        &self,
        start: Point2<f64>,
        end: Point2<f64>,
        approach: Vector2<f64>,
        step_m: f64,
    ) -> Result<IkSolution, IkError> {
        self.straight_path_with(start, end, approach, step_m, true)
    }

    /// [`Self::straight_path`] always walking the path, never certifying it: the
    /// reference the certificate is tested and benchmarked against (the same answer).
    pub fn straight_path_walked(
        &self,
        start: Point2<f64>,
        end: Point2<f64>,
        approach: Vector2<f64>,
        step_m: f64,
    ) -> Result<IkSolution, IkError> {
        self.straight_path_with(start, end, approach, step_m, false)
    }

    /// [`Self::straight_path`], with `certify` false always walking the path.
    fn straight_path_with(
        &self,
        start: Point2<f64>,
        end: Point2<f64>,
        approach: Vector2<f64>,
        step_m: f64,
        certify: bool,
    ) -> Result<IkSolution, IkError> {
        let steps = ((end - start).norm() / step_m).ceil().max(1.0) as usize;
        let follow = |first: IkSolution| -> Result<IkSolution, IkError> {
            // At a fixed distal angle the wrist moves on a line, so its distance from the
            // base is convex along the path: the far end decides reach, and one solve there
            // spares the walk for most refused candidates.
            let psi = first.distal_angle_rad;
            let dir = Vector2::new(psi.cos(), psi.sin());
            self.inverse_at_distal_dir(end, psi, dir, &first.angles)?;
            if certify && self.path_certified(start, end, psi, dir, &first.angles, steps) {
                return Ok(first);
            }
            let mut q = first.angles;
            for k in 1..=steps {
                let p = start + (end - start) * (k as f64 / steps as f64);
                let sol = self.inverse_at_distal_dir(p, psi, dir, &q)?;
                if branch_jump(&q, &sol.angles) {
                    return Err(IkError::BranchJump);
                }
                q = sol.angles;
            }
            Ok(first)
        };
        if self.n == 2 {
            // No freedom in the distal angle: the preshape decides everything.
            return follow(self.inverse(start, approach, None)?);
        }
        let psi0 = approach.y.atan2(approach.x);
        let mut first_err: Option<IkError> = None;
        for dev in self.distal_deviations() {
            let psi = psi0 + dev;
            let sols = match self.solve_fixed_distal(start, psi) {
                Ok(s) => s,
                Err(r) => {
                    first_err.get_or_insert(IkError::OutOfReach {
                        distance_mm: r * 1e3,
                        min_mm: (self.lengths_m[0] - self.lengths_m[1]).abs() * 1e3,
                        max_mm: (self.lengths_m[0] + self.lengths_m[1]) * 1e3,
                    });
                    continue;
                }
            };
            for q in sols {
                if let Err((j, e)) = self.within_limits(&q) {
                    first_err.get_or_insert(IkError::JointLimits {
                        joint: j + 1,
                        excess_deg: e.to_degrees(),
                    });
                    continue;
                }
                match follow(IkSolution {
                    angles: q,
                    distal_angle_rad: psi,
                }) {
                    Ok(sol) => return Ok(sol),
                    Err(e) => {
                        first_err.get_or_insert(e);
                    }
                }
            }
        }
        Err(first_err.unwrap_or(IkError::BranchJump))
    }

    /// Whether the walk of [`Self::straight_path`] from the preshape `first` (at `start`,
    /// distal direction `dir` = (cos ψ, sin ψ)) over `steps` equal steps to `end` is
    /// certain to pass, shown without walking it; `false` means "walk it", not "it fails".
    ///
    /// At a fixed distal angle the wrist moves on a segment. On any piece of it the
    /// distance r from the base is convex, so its range is exact (ends and nearest point),
    /// and with it the elbow angle's range (|q₂| = acos of a function increasing in r).
    /// The elbow angle bounds the two-link Jacobian away from singular,
    /// ‖J⁻¹‖ ≤ ‖J‖_F / (l₁l₂ sin e): a bound L on the shoulder's and elbow's rate per metre
    /// of wrist travel (the distal joint's is √2·L). With it a piece is certified when the
    /// shoulder and distal angles at its midpoint clear their limits by L·(half its
    /// length), a walk step h moves the finger at most √2·L·h (no jump), and the other
    /// branch stays farther than √3·L·h (the walk keeps the branch). A piece that fails is
    /// halved, down to [`CERTIFY_DEPTH`] halvings. The checks hold with a margin far above
    /// rounding, so a certified path is one the walk accepts; anything else is walked.
    fn path_certified(
        &self,
        start: Point2<f64>,
        end: Point2<f64>,
        psi: f64,
        dir: Vector2<f64>,
        first: &JointAngles,
        steps: usize,
    ) -> bool {
        if self.n < 3 || first[1] == 0.0 {
            return false;
        }
        let [lo, hi] = self.limits_rad[0];
        let [lo2, hi2] = self.limits_rad[2];
        // Limits that reach ±π would let the wrapped angles jump between checked points.
        if lo <= -PI || hi >= PI || lo2 <= -PI || hi2 >= PI {
            return false;
        }
        let path = CertifyPath {
            chain: self,
            start,
            end,
            psi,
            dir,
            branch: usize::from(first[1] < 0.0),
            steps,
            length_m: (end - start).norm(),
        };
        path.certify(0.0, 1.0, CERTIFY_DEPTH)
    }

    /// Inverse kinematics: joint angles that put the fingertip centre at `tip` with the
    /// distal link pointing along `approach` (world, need not be unit), within the chain's
    /// allowed deviation. Among valid solutions the one closest to `reference` wins
    /// (continuity along a path); with no reference the smallest deviation wins.
    ///
    /// A two-joint finger has no freedom for the approach direction: its distal angle is
    /// whatever reaches the target, and the deviation bound applies to it.
    pub fn inverse(
        &self,
        tip: Point2<f64>,
        approach: Vector2<f64>,
        reference: Option<&JointAngles>,
    ) -> Result<IkSolution, IkError> {
        let psi0 = approach.y.atan2(approach.x);
        let reach_max = self.lengths_m[0] + self.lengths_m[1];
        let reach_min = (self.lengths_m[0] - self.lengths_m[1]).abs();
        let mut best: Option<(f64, IkSolution)> = None;
        let mut closest_limit: Option<(usize, f64)> = None;
        let mut best_r = f64::NAN;
        let check = |q: &JointAngles,
                     psi: f64,
                     dev: f64,
                     best: &mut Option<(f64, IkSolution)>,
                     closest: &mut Option<(usize, f64)>| {
            match self.within_limits(q) {
                Ok(()) => {
                    let cost = match reference {
                        Some(r) => (0..self.n).map(|i| wrap_angle(q[i] - r[i]).powi(2)).sum(),
                        None => dev.abs(),
                    };
                    if best.is_none_or(|(c, _)| cost < c) {
                        *best = Some((
                            cost,
                            IkSolution {
                                angles: *q,
                                distal_angle_rad: psi,
                            },
                        ));
                    }
                }
                Err((j, e)) => {
                    if closest.is_none_or(|(_, ce)| e < ce) {
                        *closest = Some((j, e));
                    }
                }
            }
        };
        if self.n == 2 {
            if let Ok(sols) = self.solve_fixed_distal(tip, 0.0) {
                for q in sols {
                    let (_, abs) = self.forward(&q);
                    let dev = wrap_angle(abs[1] - psi0);
                    if dev.abs() <= self.max_deviation_rad {
                        check(&q, abs[1], dev, &mut best, &mut closest_limit);
                    }
                }
            } else {
                best_r = (tip - self.base_in_world).norm();
            }
        } else {
            // Scan the distal angle outwards from the approach direction.
            for dev in self.distal_deviations() {
                let psi = psi0 + dev;
                match self.solve_fixed_distal(tip, psi) {
                    Ok(sols) => {
                        for q in sols {
                            check(&q, psi, dev, &mut best, &mut closest_limit);
                        }
                    }
                    Err(r) => {
                        let miss = |r: f64| (r - reach_max).max(reach_min - r);
                        if best_r.is_nan() || miss(r) < miss(best_r) {
                            best_r = r;
                        }
                    }
                }
                // Without a reference the first (smallest-deviation) solution is final.
                if reference.is_none() && best.is_some() {
                    break;
                }
            }
        }
        if let Some((_, sol)) = best {
            return Ok(sol);
        }
        if let Some((j, e)) = closest_limit {
            return Err(IkError::JointLimits {
                joint: j + 1,
                excess_deg: e.to_degrees(),
            });
        }
        Err(IkError::OutOfReach {
            distance_mm: best_r * 1e3,
            min_mm: reach_min * 1e3,
            max_mm: reach_max * 1e3,
        })
    }
}

/// Whether going from joint angles `a` to `b` in one small step of a path jumps (the IK
/// switched elbow branch): the servo would swing the finger through the workspace.
pub fn branch_jump(a: &JointAngles, b: &JointAngles) -> bool {
    a.iter()
        .zip(b)
        .any(|(x, y)| wrap_angle(y - x).abs() > BRANCH_JUMP_RAD)
}

/// A joint change per path step beyond this is a branch jump: a path step is well under a
/// millimetre, and 0.2 rad of a joint is centimetres.
const BRANCH_JUMP_RAD: f64 = 0.2;

/// How often [`FingerChain::path_certified`] may halve a piece of the path.
const CERTIFY_DEPTH: u32 = 4;

/// Far above the rounding of the angles compared (radians, or cosines).
const CERTIFY_MARGIN: f64 = 1e-9;

/// One approach path being certified piece by piece ([`FingerChain::path_certified`]).
struct CertifyPath<'a> {
    chain: &'a FingerChain,
    start: Point2<f64>,
    end: Point2<f64>,
    psi: f64,
    dir: Vector2<f64>,
    /// 0 for the elbow branch with q₂ > 0, 1 for q₂ < 0.
    branch: usize,
    /// The walk's steps from `start` to `end`.
    steps: usize,
    /// |end − start|, metres.
    length_m: f64,
}

impl CertifyPath<'_> {
    /// The fingertip centre at path parameter `t` (0 at `start`, 1 at `end`).
    fn at(&self, t: f64) -> Point2<f64> {
        self.start + (self.end - self.start) * t
    }

    /// The wrist's distance range from the base over the path's piece `[t0, t1]`: exact,
    /// as the distance is convex along a segment.
    fn wrist_range(&self, t0: f64, t1: f64) -> (f64, f64) {
        let c = self.chain;
        let distal: f64 = c.lengths_m[2..c.n].iter().sum();
        let w0 = self.at(t0) - distal * self.dir - c.base_in_world;
        let dw = self.at(t1) - self.at(t0);
        let len2 = dw.norm_squared();
        let t_near = if len2 > 0.0 {
            (-w0.dot(&dw) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let r_lo = (w0 + t_near * dw).norm();
        let r_hi = w0.norm().max((w0 + dw).norm());
        (r_lo, r_hi)
    }

    /// The elbow's |q₂| range over a wrist distance range, or `None` out of reach.
    fn elbow_range(&self, (r_lo, r_hi): (f64, f64)) -> Option<(f64, f64)> {
        let (l1, l2) = (self.chain.lengths_m[0], self.chain.lengths_m[1]);
        let cos_elbow = |r: f64| (r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        let (c_lo, c_hi) = (cos_elbow(r_lo), cos_elbow(r_hi));
        if c_lo < -1.0 + CERTIFY_MARGIN || c_hi > 1.0 - CERTIFY_MARGIN {
            return None;
        }
        Some((c_hi.acos(), c_lo.acos()))
    }

    /// Whether every walk point of the piece `[t0, t1]` keeps the branch within limits
    /// without a jump, halving the piece up to `depth` times.
    fn certify(&self, t0: f64, t1: f64, depth: u32) -> bool {
        match self.piece(t0, t1) {
            Some(true) => true,
            Some(false) if depth > 0 => {
                let mid = 0.5 * (t0 + t1);
                self.certify(t0, mid, depth - 1) && self.certify(mid, t1, depth - 1)
            }
            _ => false,
        }
    }

    /// `Some(true)`: the piece `[t0, t1]` is certified; `Some(false)`: not at this length
    /// (a shorter piece may be); `None`: no piece can be (the elbow leaves its limits or
    /// reach, or passes a singular pose).
    fn piece(&self, t0: f64, t1: f64) -> Option<bool> {
        let c = self.chain;
        let (l1, l2) = (c.lengths_m[0], c.lengths_m[1]);
        let (e_small, e_large) = self.elbow_range(self.wrist_range(t0, t1))?;
        let [lo, hi] = c.limits_rad[1];
        let (q_min, q_max) = if self.branch == 0 {
            (e_small, e_large)
        } else {
            (-e_large, -e_small)
        };
        if q_min < lo + CERTIFY_MARGIN || q_max > hi - CERTIFY_MARGIN {
            return None;
        }
        // A walk step ending in this piece starts at most one step before it: the rate and
        // the branch gap are bounded over the piece widened by a step (within the path).
        let dt = 1.0 / self.steps as f64;
        let wide = self.wrist_range((t0 - dt).max(0.0), (t1 + dt).min(1.0));
        let (w_small, w_large) = self.elbow_range(wide)?;
        let sin_min = w_small.sin().min(w_large.sin());
        if sin_min <= 1e-6 {
            return None;
        }
        let rate = (wide.1 * wide.1 + l2 * l2).sqrt() / (l1 * l2 * sin_min);
        let h = self.length_m * dt;
        let branch_gap = (2.0 * w_small).min(2.0 * PI - 2.0 * w_large);
        if SQRT_2 * rate * h >= BRANCH_JUMP_RAD - CERTIFY_MARGIN
            || branch_gap <= 3f64.sqrt() * rate * h + CERTIFY_MARGIN
        {
            return Some(false);
        }
        let slack = rate * self.length_m * (t1 - t0) * 0.5 + CERTIFY_MARGIN;
        let Ok(sols) = c.solve_fixed_distal_dir(self.at(0.5 * (t0 + t1)), self.psi, self.dir)
        else {
            return None;
        };
        let q = sols[self.branch];
        let clear = |j: usize, slack: f64| {
            let [lo, hi] = c.limits_rad[j];
            q[j] >= lo + slack && q[j] <= hi - slack
        };
        Some(clear(0, slack) && clear(2, SQRT_2 * slack))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LinkModel;

    fn finger() -> FingerChain {
        let link = |l: f64| LinkModel {
            length_m: l,
            mass_kg: 0.01,
            limits_rad: [-2.6, 2.6],
        };
        let f = FingerModel {
            name: "f".into(),
            base_in_palm: Point2::new(0.0, 0.06),
            base_angle_rad: -std::f64::consts::FRAC_PI_2,
            links: vec![link(0.038), link(0.032), link(0.022)],
        };
        FingerChain::new(&f, &Pose2::identity(), 50f64.to_radians())
    }

    #[test]
    fn a_straight_path_is_followable_all_the_way_at_its_distal_angle() {
        // Approaches pointing away from the base (−y), whose far ends lie near and past
        // the reach limit: whenever `straight_path` accepts, every point of the path has
        // an IK solution at the one distal angle it returns, continuous from the start.
        // The check of the two ends alone (the far end with a free distal angle) passes
        // paths the controller cannot follow at the preshape's distal angle; the geometry
        // must contain such cases, or the test would not test the difference.
        let f = finger();
        let reach = f.lengths_m[0] + f.lengths_m[1] + f.lengths_m[2];
        let follows = |start: Point2<f64>, end: Point2<f64>, sol: IkSolution| {
            let mut q = sol.angles;
            (0..=100).all(|i| {
                let p = start + (end - start) * (i as f64 / 100.0);
                match f.inverse_at_distal_angle(p, sol.distal_angle_rad, &q) {
                    Ok(next) if !branch_jump(&q, &next.angles) => {
                        q = next.angles;
                        true
                    }
                    _ => false,
                }
            })
        };
        let (mut accepted, mut ends_only_unfollowable) = (0, 0);
        for k in 0..60 {
            let depth = 0.6 * reach + 0.4 * reach * k as f64 / 60.0;
            for ax in [-0.6, -0.2, 0.0, 0.3] {
                let n = Vector2::new(ax, -1.0).normalize();
                let start = Point2::new(0.01, 0.06 - depth) - n * 0.012;
                let end = start + n * 0.024;
                if let Ok(s) = f.inverse(start, n, None)
                    && f.inverse(end, n, Some(&s.angles)).is_ok()
                    && !follows(start, end, s)
                {
                    ends_only_unfollowable += 1;
                }
                if let Ok(sol) = f.straight_path(start, end, n, 0.5e-3) {
                    accepted += 1;
                    assert!(follows(start, end, sol), "depth {depth}, ax {ax}");
                }
            }
        }
        assert!(accepted > 50, "{accepted}");
        assert!(ends_only_unfollowable > 0, "a weak test");
    }

    #[test]
    fn inverse_then_forward_reaches_the_target_with_the_approach_direction() {
        let f = finger();
        for (x, y, ax, ay) in [
            (0.0, 0.0, 0.0, -1.0),
            (0.02, 0.01, 0.3, -1.0),
            (-0.015, -0.01, -0.2, -1.0),
        ] {
            let target = Point2::new(x, y);
            let sol = f.inverse(target, Vector2::new(ax, ay), None).unwrap();
            let tip = f.tip(&sol.angles);
            assert!((tip - target).norm() < 1e-9, "{tip} vs {target}");
            let (_, abs) = f.forward(&sol.angles);
            let want = ay.atan2(ax);
            assert!(wrap_angle(abs[2] - want).abs() < 1e-9);
        }
    }

    #[test]
    fn fixed_distal_inverse_matches_the_scanning_inverse() {
        let f = finger();
        let target = Point2::new(0.01, 0.005);
        let sol = f.inverse(target, Vector2::new(0.2, -1.0), None).unwrap();
        let fixed = f
            .inverse_at_distal_angle(target, sol.distal_angle_rad, &sol.angles)
            .unwrap();
        for j in 0..3 {
            assert!((fixed.angles[j] - sol.angles[j]).abs() < 1e-12);
        }
    }

    #[test]
    fn far_targets_are_out_of_reach() {
        let f = finger();
        let err = f.inverse(Point2::new(0.0, -0.2), Vector2::new(0.0, -1.0), None);
        assert!(matches!(err, Err(IkError::OutOfReach { .. })), "{err:?}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let f = finger();
        let q = [0.3, -0.5, 0.7, 0.0];
        let jac = f.jacobian(&q);
        for j in 0..3 {
            let mut qp = q;
            qp[j] += 1e-6;
            let fd = (f.tip(&qp) - f.tip(&q)) / 1e-6;
            assert!((fd - jac[j]).norm() < 1e-6);
        }
    }

    /// The two-branch solve as it was written before its trigonometry was shared between
    /// the branches: the reference the shared version must equal bit for bit.
    fn solve_fixed_distal_reference(
        f: &FingerChain,
        tip: Point2<f64>,
        psi: f64,
    ) -> Result<[JointAngles; 2], f64> {
        let dir = Vector2::new(psi.cos(), psi.sin());
        let distal: f64 = f.lengths_m[2..f.n].iter().sum();
        let wrist = tip - distal * dir;
        let (l1, l2) = (f.lengths_m[0], f.lengths_m[1]);
        let d = wrist - f.base_in_world;
        let r2 = d.norm_squared();
        let r = r2.sqrt();
        let cos_e = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&cos_e) {
            return Err(r);
        }
        let mut out = [[0.0; MAX_JOINTS]; 2];
        for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
            let e: f64 = sign * cos_e.acos();
            let a1 = d.y.atan2(d.x) - (l2 * e.sin()).atan2(l1 + l2 * e.cos());
            let q = &mut out[k];
            q[0] = wrap_angle(a1 - f.base_angle_rad);
            q[1] = wrap_angle(e);
            let mut prev = a1 + e;
            for qi in q.iter_mut().take(f.n).skip(2) {
                *qi = wrap_angle(psi - prev);
                prev = psi;
            }
        }
        Ok(out)
    }

    #[test]
    fn the_shared_branch_trigonometry_gives_the_same_bits() {
        // The speed-up relies on sin(−e) = −sin(e), cos(−e) = cos(e) and
        // atan2(−y, x) = −atan2(y, x) exactly in this libm; a libm where they fail makes
        // this test fail rather than move verdicts silently.
        let f = finger();
        let mut rng = crate::rng::SplitMix64::new(7);
        let mut solved = 0;
        for _ in 0..200_000 {
            let tip = Point2::new(rng.uniform(-0.12, 0.12), rng.uniform(-0.1, 0.14));
            let psi = rng.uniform(-7.0, 7.0);
            let new = f.solve_fixed_distal(tip, psi);
            let old = solve_fixed_distal_reference(&f, tip, psi);
            match (new, old) {
                (Ok(a), Ok(b)) => {
                    solved += 1;
                    for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
                        assert_eq!(x.to_bits(), y.to_bits(), "tip {tip:?} psi {psi}");
                    }
                }
                (Err(a), Err(b)) => assert_eq!(a.to_bits(), b.to_bits()),
                (a, b) => panic!("tip {tip:?} psi {psi}: {a:?} against {b:?}"),
            }
        }
        // Both outcomes were exercised.
        assert!(solved > 20_000 && solved < 190_000, "{solved}");
    }

    #[test]
    fn a_certified_path_is_one_the_walk_accepts() {
        // Random approaches all over the workspace, fingers of several proportions and
        // limits: the certificate may only skip walks that would pass, so both ways give
        // the same preshape or the same error, and it must fire often enough to matter.
        let mut rng = crate::rng::SplitMix64::new(11);
        let (mut certified, mut passed, mut total) = (0, 0, 0);
        for case in 0..40_000 {
            let mut f = finger();
            if case % 2 == 1 {
                f.lengths_m = [0.045, 0.03, 0.018, 0.0];
                f.limits_rad = [[-1.2, 1.9], [-2.1, 0.3], [-2.4, 2.4], [0.0; 2]];
            }
            let tip = Point2::new(rng.uniform(-0.09, 0.09), rng.uniform(-0.07, 0.09));
            let a = rng.uniform(-PI, PI);
            let approach = Vector2::new(a.cos(), a.sin());
            let start = tip - approach * rng.uniform(0.0, 0.015);
            let end = tip + approach * rng.uniform(0.0, 0.015);
            let fast = f.straight_path_with(start, end, approach, 0.5e-3, true);
            let walked = f.straight_path_with(start, end, approach, 0.5e-3, false);
            assert_eq!(fast, walked, "case {case}");
            total += 1;
            if let Ok(sol) = walked {
                passed += 1;
                let psi = sol.distal_angle_rad;
                let dir = Vector2::new(psi.cos(), psi.sin());
                let steps = ((end - start).norm() / 0.5e-3).ceil().max(1.0) as usize;
                certified +=
                    usize::from(f.path_certified(start, end, psi, dir, &sol.angles, steps));
            }
        }
        assert!(passed > total / 10, "{passed} of {total} paths pass");
        assert!(
            certified > passed / 2,
            "{certified} of {passed} passing paths certified"
        );
    }
}
