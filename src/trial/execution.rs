//! Grasp execution: preshape (fingers built at a pose `clearance` behind each contact),
//! guarded approach along the inward normals until touch, back-off and re-touch moves for
//! the closed loop, and the squeeze (joint-space impedance: the servo target is offset by
//! K⁻¹ Jᵀ f so that the blocked fingertip pushes with force f).
//!
//! The hand moves on what it *believes*: each fingertip physically lands at its commanded
//! target plus a calibration offset the hand does not know ([`HandCalibration`]).

use nalgebra::{Point2, Vector2};

use super::hold_model::predict_at_squeeze;
use super::observer::{Phase, TrialObserver};
use super::outcome::{ApproachResult, Cause, DriftFigures, HoldReport, Measured, Verdict};
use crate::FINGER_COUNT;
use crate::geometry::Pose2;
use crate::hand::{FingerChain, IkError, JointAngles, branch_jump, plan_approach};
use crate::model::{GraspSpec, MAX_JOINTS, Model};
use crate::tactile::{TactileFrame, TactileSensor};
use crate::world::World;

/// One finger's planned contact in the world: where the hand means to put its fingertip
/// centre (one fingertip radius outside the contact point) and the inward normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedContact {
    /// Fingertip centre at the contact, world, metres.
    pub tip_at_contact: Point2<f64>,
    /// Inward normal of the object's surface at the contact (unit), world.
    pub normal: Vector2<f64>,
}

impl PlannedContact {
    /// The contact point on the object's surface.
    pub fn contact_point(&self, fingertip_radius_m: f64) -> Point2<f64> {
        self.tip_at_contact + self.normal * fingertip_radius_m
    }
}

/// A physics failure of the last step: non-finite state, or a body faster than `max_speed`.
pub(super) fn physics_error(world: &World, max_speed: f64) -> Option<Verdict> {
    let (speed, finite) = world.health();
    if !finite {
        return Some(Verdict::new(
            Cause::PhysicsError,
            format!("non-finite body state at t = {:.3} s", world.time_s()),
        ));
    }
    if speed > max_speed {
        return Some(Verdict::new(
            Cause::PhysicsError,
            format!(
                "blow-up: a body moves at {speed:.1} m/s (limit {max_speed} m/s) at t = {:.3} s",
                world.time_s()
            ),
        ));
    }
    None
}

/// The report of a trial that ends now, in `world`, with `verdict`.
pub(super) fn conclude(
    measured: Measured,
    world: &World,
    drift: Option<DriftFigures>,
    verdict: Verdict,
) -> HoldReport {
    HoldReport::conclude(
        measured,
        drift,
        (0..FINGER_COUNT)
            .map(|i| world.tip_contact(i).normal_force_n)
            .collect(),
        world.time_s(),
        world.steps(),
        verdict,
    )
}

/// A world in which the hand has closed on the object and squeezed it, still on the
/// table support: the state between grasp execution and the hold test.
///
/// A hand-off value: the world guards its own state, and the hold test takes both.
pub struct Grasped {
    /// The simulated world.
    pub world: World,
    /// What has been measured so far (approach, squeeze).
    pub measured: Measured,
}

/// The contacts of `grasp` (object frame) in the world at the object's pose in `model`.
pub fn planned_contacts(model: &Model, grasp: &GraspSpec) -> [PlannedContact; FINGER_COUNT] {
    let r_tip = model.hand.model.fingertip_radius_m;
    let pose = model.object.pose;
    std::array::from_fn(|i| {
        let c = &grasp.contacts[i];
        let n = pose.transform_vector(c.normal);
        PlannedContact {
            tip_at_contact: pose.transform_point(c.point) - n * r_tip,
            normal: n,
        }
    })
}

/// The hand's kinematic calibration error: per fingertip, where it physically is less
/// where the hand's kinematic model puts it. The trial draws it; the hand cannot see it:
/// it commands its joints through the miscalibrated model and reads its joint sensors back
/// through the same model, and nothing the controller decides reads the offsets directly.
#[derive(Debug, Clone, Copy)]
struct HandCalibration {
    offsets_m: [Vector2<f64>; FINGER_COUNT],
}

impl HandCalibration {
    /// Where a command for the believed point `believed` of finger `i` physically goes.
    fn physical(&self, i: usize, believed: Point2<f64>) -> Point2<f64> {
        believed + self.offsets_m[i]
    }

    /// Where the hand's kinematics put the physical point `physical` of finger `i`.
    fn believed(&self, i: usize, physical: Point2<f64>) -> Point2<f64> {
        physical - self.offsets_m[i]
    }

    /// [`Self::believed`] for a pose on finger `i` (a translation; the orientation of a
    /// sensed frame is read off the fingertip's own pad).
    fn believed_pose(&self, i: usize, physical: &Pose2) -> Pose2 {
        Pose2::new(physical.translation - self.offsets_m[i], physical.angle_rad)
    }
}

/// One straight piece of a fingertip path (targets the hand believes in).
#[derive(Debug, Clone, Copy)]
struct Segment {
    from: Point2<f64>,
    to: Point2<f64>,
    /// Stop at touch while on this segment.
    guarded: bool,
}

/// A fingertip path: up to three segments, the last one guarded.
#[derive(Debug, Clone, Copy)]
struct FingerPath {
    segments: [Segment; 3],
    count: usize,
}

/// Time for the servos to catch up with the end of a commanded path, seconds.
const SERVO_SLACK_S: f64 = 0.15;

/// The steps a move along `paths` may take: its longest path at `speed_m_s`, plus the
/// servo slack, at `dt` per step.
fn follow_steps(paths: &[Option<FingerPath>; FINGER_COUNT], speed_m_s: f64, dt: f64) -> u64 {
    let mut longest = 0.0f64;
    for p in paths.iter().flatten() {
        let len: f64 = p.segments[..p.count]
            .iter()
            .map(|s| (s.to - s.from).norm())
            .sum();
        longest = longest.max(len);
    }
    ((longest / speed_m_s + SERVO_SLACK_S) / dt).ceil() as u64 + 1
}

/// A move's first leg is skipped when it would back out less than this, metres: a finger
/// that backed off a touch sits at the next start's level but for the depth the touch's
/// match re-estimated (hundredths of a millimetre), and a finger that backed off into a
/// joint limit could not take even that step, so its every next move was refused
/// (development half, convex_004_image, seed 2, traced: a probe's finger kept there).
const OUT_LEG_MIN_M: f64 = 0.1e-3;

/// Where a finger at `now` backs out to along the inward `normal` before crossing to a
/// move's `start`: the start's level, unless it is already (all but) there or behind it.
fn out_of_surface(now: Point2<f64>, start: Point2<f64>, normal: Vector2<f64>) -> Point2<f64> {
    let depth_m = (now - start).dot(&normal);
    if depth_m > OUT_LEG_MIN_M {
        now - normal * depth_m
    } else {
        now
    }
}

/// Each finger's progress through a move ([`Execution::follow`]); on the stack, so a
/// move allocates nothing per step (but a stall's reason).
struct FollowState {
    /// The segment each finger is on.
    seg: [usize; FINGER_COUNT],
    /// Distance along that segment, metres.
    along: [f64; FINGER_COUNT],
    /// Distance travelled on guarded segments, metres (the approach's travel).
    guarded_travel: [f64; FINGER_COUNT],
    /// Finished: touched, waited out the slack, or given no path.
    done: [bool; FINGER_COUNT],
    /// Time waited at the path's end or stalled, seconds.
    slack: [f64; FINGER_COUNT],
    /// Simulated time of the touch.
    touched_at: [Option<f64>; FINGER_COUNT],
    /// Why the finger's path left the workspace, once it has.
    stalled: [Option<String>; FINGER_COUNT],
}

impl FollowState {
    /// At the start of `paths`; a finger without a path is done.
    fn new(paths: &[Option<FingerPath>; FINGER_COUNT]) -> Self {
        Self {
            seg: [0usize; FINGER_COUNT],
            along: [0.0f64; FINGER_COUNT],
            guarded_travel: [0.0f64; FINGER_COUNT],
            done: std::array::from_fn(|i| paths[i].is_none()),
            slack: [0.0f64; FINGER_COUNT],
            touched_at: [None; FINGER_COUNT],
            stalled: Default::default(),
        }
    }

    /// Advances finger `i` along `path` by one step's travel `step_m` (across segment
    /// ends) and returns its new target; at the path's end it only waits, counting `dt`
    /// of slack.
    fn advance(&mut self, i: usize, path: &FingerPath, step_m: f64, dt: f64) -> Point2<f64> {
        let mut left = step_m;
        while self.seg[i] < path.count {
            let s = path.segments[self.seg[i]];
            let len = (s.to - s.from).norm();
            let take = left.min(len - self.along[i]);
            self.along[i] += take;
            if s.guarded {
                self.guarded_travel[i] += take;
            }
            left -= take;
            if self.along[i] < len - 1e-12 || self.seg[i] + 1 == path.count {
                break;
            }
            self.seg[i] += 1;
            self.along[i] = 0.0;
        }
        let s = path.segments[self.seg[i]];
        let len = (s.to - s.from).norm().max(1e-12);
        let target = s.from + (s.to - s.from) * (self.along[i] / len).min(1.0);
        if self.seg[i] + 1 == path.count && self.along[i] >= len - 1e-12 {
            self.slack[i] += dt;
        }
        target
    }
}

/// A grasp being executed: the world, the hand's commands and what it believes.
///
/// Every target is what the hand *believes* it commands; each fingertip physically lands
/// at the target plus its (unknown to the hand) calibration offset.
pub struct Execution<'m> {
    model: &'m Model,
    chains: Vec<FingerChain>,
    /// The contacts the hand currently aims at (its belief), f1..f3.
    targets: [PlannedContact; FINGER_COUNT],
    calibration: HandCalibration,
    /// Each finger's distal link angle, held all the way (world, radians), and its
    /// (cos, sin), computed once for the IK of every step.
    distal: [f64; FINGER_COUNT],
    distal_dir: [Vector2<f64>; FINGER_COUNT],
    command: [JointAngles; FINGER_COUNT],
    /// Where each fingertip centre is commanded now (believed), world.
    commanded_tip: [Point2<f64>; FINGER_COUNT],
    sensor: Option<TactileSensor>,
    touch_frames: Vec<TactileFrame>,
    /// Wall time spent sampling the tactile pads, seconds.
    tactile_s: f64,
    world: World,
    measured: Measured,
}

impl<'m> Execution<'m> {
    /// Plans the preshape of every finger (IK, a clearance behind its contact, and the
    /// reachability of its whole approach line) and builds the world with the fingers
    /// there, with the object at its true pose `object_pose`; `targets` are the believed
    /// contacts; finger i physically lands `offsets_m[i]` from where the hand believes it
    /// is (its calibration error, which only the simulation knows).
    pub fn start(
        model: &'m Model,
        object_pose: &Pose2,
        targets: [PlannedContact; FINGER_COUNT],
        offsets_m: [Vector2<f64>; FINGER_COUNT],
    ) -> Result<Self, Box<HoldReport>> {
        let t = &model.trial;
        let hand = &model.hand.model;
        let mut chains = Vec::with_capacity(FINGER_COUNT);
        let mut preshape = [[0.0; MAX_JOINTS]; FINGER_COUNT];
        let mut distal = [0.0; FINGER_COUNT];
        for (i, finger) in hand.fingers.iter().enumerate() {
            let chain = FingerChain::new(
                finger,
                &model.hand.palm_pose,
                hand.max_approach_deviation_rad,
            );
            let c = targets[i];
            let plan = plan_approach(
                &chain,
                c.tip_at_contact + offsets_m[i],
                c.normal,
                t.approach_clearance_m,
                t.approach_overtravel_m,
            )
            .map_err(|e| {
                Box::new(HoldReport::early(
                    Cause::Unreachable,
                    format!("{} approach: {e}", finger.name),
                ))
            })?;
            preshape[i] = plan.preshape.angles;
            distal[i] = plan.preshape.distal_angle_rad;
            chains.push(chain);
        }
        let world = World::build(model, object_pose, &preshape).map_err(|e| {
            Box::new(HoldReport::early(
                Cause::PhysicsError,
                format!("world: {e}"),
            ))
        })?;
        let commanded_tip = std::array::from_fn(|i| {
            targets[i].tip_at_contact - targets[i].normal * t.approach_clearance_m
        });
        let measured = Measured {
            approach: (0..FINGER_COUNT)
                .map(|_| ApproachResult {
                    touched: false,
                    travel_mm: 0.0,
                    touch_time_s: None,
                })
                .collect(),
            ..Measured::default()
        };
        Ok(Self {
            model,
            chains,
            targets,
            calibration: HandCalibration { offsets_m },
            distal,
            distal_dir: distal.map(|a| Vector2::new(a.cos(), a.sin())),
            command: preshape,
            commanded_tip,
            sensor: None,
            touch_frames: Vec::new(),
            tactile_s: 0.0,
            world,
            measured,
        })
    }

    /// The contacts the hand currently aims at (believed), f1..f3.
    pub fn targets(&self) -> &[PlannedContact; FINGER_COUNT] {
        &self.targets
    }

    /// Whether `finger` can follow the path [`Self::move_to_touch`] would give it to
    /// `target` (backing out, across, and in to `back_m` past the expected contact: the
    /// overtravel beyond is only a search), checked by the same IK every 0.5 mm from its
    /// present command.
    pub fn can_move_to(&self, finger: usize, target: &PlannedContact, back_m: f64) -> bool {
        let now = self.commanded_tip[finger];
        let start = target.tip_at_contact - target.normal * back_m;
        let out = out_of_surface(now, start, target.normal);
        let end = target.tip_at_contact + target.normal * back_m;
        let mut q = self.command[finger];
        for (a, b) in [(now, out), (out, start), (start, end)] {
            let steps = ((b - a).norm() / 0.5e-3).ceil().max(1.0) as usize;
            for k in 1..=steps {
                let p = a + (b - a) * (k as f64 / steps as f64);
                match self.chains[finger].inverse_at_distal_dir(
                    self.calibration.physical(finger, p),
                    self.distal[finger],
                    self.distal_dir[finger],
                    &q,
                ) {
                    Ok(sol) if !branch_jump(&q, &sol.angles) => q = sol.angles,
                    _ => return false,
                }
            }
        }
        true
    }

    /// A pose sensed on finger `finger` (its pad, read off the fingertip) as the hand's
    /// kinematics place it: through the same miscalibrated model the hand commands with.
    pub fn believed_pose(&self, finger: usize, sensed_in_world: &Pose2) -> Pose2 {
        self.calibration.believed_pose(finger, sensed_in_world)
    }

    /// The simulated world (read-only: the hand acts on it through its moves only).
    /// How far behind its contact each approach starts (the scene's clearance), metres:
    /// the planner checked every approach path from there.
    pub fn approach_clearance_m(&self) -> f64 {
        self.model.trial.approach_clearance_m
    }

    /// The world as the hand has left it.
    pub fn world(&self) -> &World {
        &self.world
    }

    fn fail(&mut self, verdict: Verdict) -> Box<HoldReport> {
        let measured = std::mem::take(&mut self.measured);
        Box::new(conclude(measured, &self.world, None, verdict))
    }

    fn step(
        &mut self,
        phase: Phase,
        observer: &mut dyn TrialObserver,
    ) -> Result<(), Box<HoldReport>> {
        self.world.step();
        observer.on_step(&self.world, phase);
        match physics_error(&self.world, self.model.trial.max_speed_m_s) {
            Some(f) => Err(self.fail(f)),
            None => Ok(()),
        }
    }

    /// The first approach: every finger advances along its inward normal from the
    /// preshape until it touches (contact force ≥ the scene's threshold).
    pub fn approach(&mut self, observer: &mut dyn TrialObserver) -> Result<(), Box<HoldReport>> {
        // The first steps of the trial: from here on the observer may read the stage timers.
        self.world.set_profiling(observer.wants_physics_profile());
        let t = &self.model.trial;
        let paths: [Option<FingerPath>; FINGER_COUNT] = std::array::from_fn(|i| {
            let c = self.targets[i];
            let from = c.tip_at_contact - c.normal * t.approach_clearance_m;
            let guarded = Segment {
                from,
                to: c.tip_at_contact + c.normal * t.approach_overtravel_m,
                guarded: true,
            };
            Some(FingerPath {
                segments: [guarded; 3],
                count: 1,
            })
        });
        self.follow(paths, true, observer).map(|_| ())
    }

    /// Moves the fingers that are given a target to the point `back_m` behind it along its
    /// normal, then advances them until touch. Fingers without a target hold still.
    /// Returns which fingers touched; a finger that misses fails the trial only when
    /// `required` (a probe that misses is information, not a failure).
    pub fn move_to_touch(
        &mut self,
        new_targets: [Option<PlannedContact>; FINGER_COUNT],
        back_m: f64,
        required: bool,
        observer: &mut dyn TrialObserver,
    ) -> Result<[bool; FINGER_COUNT], Box<HoldReport>> {
        let t = &self.model.trial;
        let mut paths: [Option<FingerPath>; FINGER_COUNT] = [None; FINGER_COUNT];
        for i in 0..FINGER_COUNT {
            let Some(c) = new_targets[i] else { continue };
            let now = self.commanded_tip[i];
            let start = c.tip_at_contact - c.normal * back_m;
            // First back out along the normal to the start's level (a finger that went
            // past a vertex is beside the object), then across, then in.
            let out = out_of_surface(now, start, c.normal);
            let seg = |from, to, guarded| Segment { from, to, guarded };
            paths[i] = Some(FingerPath {
                // The legs across and in stop at a touch: an unexpected contact on the way
                // is a touch too.
                segments: [
                    seg(now, out, false),
                    seg(out, start, true),
                    seg(
                        start,
                        c.tip_at_contact + c.normal * t.approach_overtravel_m,
                        true,
                    ),
                ],
                count: 3,
            });
            self.targets[i] = c;
        }
        self.follow(paths, required, observer)
    }

    /// Backs the fingers in `mask` off the surface by `distance_m` along their normals, so
    /// that they stop pushing the object while others move.
    pub fn back_off(
        &mut self,
        mask: [bool; FINGER_COUNT],
        distance_m: f64,
        observer: &mut dyn TrialObserver,
    ) -> Result<(), Box<HoldReport>> {
        let paths: [Option<FingerPath>; FINGER_COUNT] = std::array::from_fn(|i| {
            mask[i].then(|| {
                let now = self.commanded_tip[i];
                let seg = Segment {
                    from: now,
                    to: now - self.targets[i].normal * distance_m,
                    guarded: false,
                };
                FingerPath {
                    segments: [seg; 3],
                    count: 1,
                }
            })
        });
        self.follow(paths, false, observer).map(|_| ())
    }

    /// Attaches a tactile sensor: from now on every touch is sampled at the step it is
    /// detected ([`Self::touch_frame`]).
    pub fn attach_sensor(&mut self, sensor: TactileSensor) {
        self.touch_frames = (0..FINGER_COUNT)
            .map(|_| TactileFrame::zeros(sensor.model()))
            .collect();
        self.sensor = Some(sensor);
    }

    /// Where the finger last touched, as the believed fingertip centre (the hand's
    /// kinematics at the touch).
    pub fn touched_tip(&self, finger: usize) -> Point2<f64> {
        self.commanded_tip[finger]
    }

    /// Wall time spent sampling the tactile pads so far, seconds.
    pub fn tactile_time_s(&self) -> f64 {
        self.tactile_s
    }

    /// The tactile frame of a finger's last touch (all zero before one).
    pub fn touch_frame(&self, finger: usize) -> Option<&TactileFrame> {
        self.touch_frames.get(finger)
    }

    /// Drives the fingers along their paths at the approach speed; a finger on its guarded
    /// segment stops where it touches.
    fn follow(
        &mut self,
        paths: [Option<FingerPath>; FINGER_COUNT],
        required: bool,
        observer: &mut dyn TrialObserver,
    ) -> Result<[bool; FINGER_COUNT], Box<HoldReport>> {
        let t = &self.model.trial;
        let dt = self.world.dt_s();
        let step_m = t.approach_speed_m_s * dt;
        let mut st = FollowState::new(&paths);
        let max_steps = follow_steps(&paths, t.approach_speed_m_s, dt);
        for _ in 0..max_steps {
            if st.done.iter().all(|&d| d) {
                break;
            }
            for (i, path) in paths.iter().enumerate() {
                let Some(path) = path else { continue };
                if st.done[i] {
                    continue;
                }
                if st.stalled[i].is_some() {
                    st.slack[i] += dt;
                    continue;
                }
                let target = st.advance(i, path, step_m, dt);
                self.command_toward(i, target, &mut st, dt);
            }
            self.step(Phase::Approach, observer)?;
            self.detect_touches(&paths, &mut st);
        }
        self.end_of_move(&paths, st, required)
    }

    /// Commands finger `i` to the believed point `target` when one IK step reaches it;
    /// otherwise the path leaves the workspace here: the finger stops at its last
    /// reachable point and waits (its servo may still bring it into touch); without a
    /// touch the move ends as unreachable.
    fn command_toward(&mut self, i: usize, target: Point2<f64>, st: &mut FollowState, dt: f64) {
        match self.ik_step(i, target) {
            Ok(angles) => {
                self.command[i] = angles;
                self.commanded_tip[i] = target;
            }
            Err(e) => {
                st.stalled[i] = Some(e);
                st.slack[i] += dt;
            }
        }
        self.world.set_joint_targets(i, &self.command[i]);
    }

    /// The joint angles that put finger `i` at the believed point `target` from its
    /// present command, or why not: out of reach, or the other elbow branch (the servo
    /// would swing the finger through the workspace, see [`branch_jump`]).
    fn ik_step(&self, i: usize, target: Point2<f64>) -> Result<JointAngles, String> {
        self.chains[i]
            .inverse_at_distal_dir(
                self.calibration.physical(i, target),
                self.distal[i],
                self.distal_dir[i],
                &self.command[i],
            )
            .map_err(|e| e.to_string())
            .and_then(|sol| {
                if branch_jump(&self.command[i], &sol.angles) {
                    Err(IkError::BranchJump.to_string())
                } else {
                    Ok(sol.angles)
                }
            })
    }

    /// After a step: a finger on a guarded segment whose contact force reached the
    /// scene's threshold has touched (stop it there); one that has waited longer than
    /// the servo slack at its path's end (or stalled) is done without a touch.
    fn detect_touches(&mut self, paths: &[Option<FingerPath>; FINGER_COUNT], st: &mut FollowState) {
        let contact_force_n = self.model.trial.contact_force_n;
        for (i, path) in paths.iter().enumerate() {
            let Some(path) = path else { continue };
            if st.done[i] {
                continue;
            }
            let on_guard = path.segments[st.seg[i]].guarded;
            if on_guard && self.world.tip_contact(i).normal_force_n >= contact_force_n {
                st.touched_at[i] = Some(self.world.time_s());
                st.done[i] = true;
                self.stop_at_touch(i, path);
                self.sample_touch(i);
            } else if st.slack[i] > SERVO_SLACK_S {
                st.done[i] = true;
            }
        }
    }

    /// Stops finger `i`, which touched while following `path`, and updates its believed
    /// tip.
    fn stop_at_touch(&mut self, i: usize, path: &FingerPath) {
        // Stop where the finger is (its joint sensors), not where the command had run
        // ahead to: holding the lead would keep pushing the object (measured: 0.4 N for
        // as long as the other fingers travel).
        self.command[i] = self.world.joint_angles(i);
        self.world.set_joint_targets(i, &self.command[i]);
        // The believed tip: on the commanded line (reachable with the approach
        // orientation, unlike a deflected fingertip), at the depth reached. Along the
        // approach normal only (the last leg): a touch on the way across must not shift
        // the believed tip sideways.
        let s = path.segments[path.count - 1];
        let dir = (s.to - s.from)
            .try_normalize(1e-12)
            .unwrap_or_else(Vector2::zeros);
        let reached = self.calibration.believed(i, self.world.tip_in_world(i));
        let lead = (self.commanded_tip[i] - reached).dot(&dir).max(0.0);
        self.commanded_tip[i] -= dir * lead;
    }

    /// Samples the pads at the step finger `i` touched, when a sensor is attached, and
    /// keeps the finger's frame (into its own buffer: no allocation).
    fn sample_touch(&mut self, i: usize) {
        if let Some(sensor) = &mut self.sensor {
            let start = std::time::Instant::now();
            sensor.sample_now(&self.world.pad_inputs());
            self.touch_frames[i].copy_from(&sensor.frames()[i]);
            self.tactile_s += start.elapsed().as_secs_f64();
        }
    }

    /// The end-of-move report: the approach results of every finger with a guarded
    /// segment, then which fingers touched, or, when the touch was `required`, the
    /// trial's failure (a stalled finger is unreachable, one that did not touch failed
    /// its approach).
    fn end_of_move(
        &mut self,
        paths: &[Option<FingerPath>; FINGER_COUNT],
        mut st: FollowState,
        required: bool,
    ) -> Result<[bool; FINGER_COUNT], Box<HoldReport>> {
        let guarded = |p: &FingerPath| p.segments[..p.count].iter().any(|s| s.guarded);
        for (i, path) in paths.iter().enumerate() {
            if !path.as_ref().is_some_and(guarded) {
                continue;
            }
            self.measured.approach[i] = ApproachResult {
                touched: st.touched_at[i].is_some(),
                travel_mm: st.guarded_travel[i] * 1e3,
                touch_time_s: st.touched_at[i],
            };
        }
        let touched = st.touched_at.map(|t| t.is_some());
        if !required {
            return Ok(touched);
        }
        if let Some(i) = (0..FINGER_COUNT)
            .find(|&i| required && st.touched_at[i].is_none() && st.stalled[i].is_some())
        {
            let name = self.model.hand.model.fingers[i].name.clone();
            let detail = format!(
                "{name} approach path: {}",
                st.stalled[i].take().unwrap_or_default()
            );
            return Err(self.fail(Verdict::new(Cause::Unreachable, detail)));
        }
        if let Some(i) = (0..FINGER_COUNT)
            .find(|&i| paths[i].as_ref().is_some_and(guarded) && st.touched_at[i].is_none())
        {
            let verdict = Verdict::new(
                Cause::ApproachFailed,
                format!(
                    "{} travelled {:.1} mm without touching the object",
                    self.model.hand.model.fingers[i].name,
                    st.guarded_travel[i] * 1e3
                ),
            );
            return Err(self.fail(verdict));
        }
        Ok(touched)
    }

    /// Squeezes with normal forces `forces_n` (f1..f3) along the targets' normals.
    ///
    /// The servo target is offset along the impedance direction K⁻¹ Jᵀ n by a force
    /// command u_i: a blocked fingertip then pushes with u_i at static equilibrium of an
    /// ideal servo. rapier's iterative joint solver makes the servo softer than its nominal
    /// gain, so an integral loop on the measured contact force (the fingertip's force
    /// sensing) corrects u_i until the contact force reaches its target; the targets are
    /// then frozen for the hold test (pure impedance).
    pub fn squeeze(
        mut self,
        forces_n: &[f64],
        observer: &mut dyn TrialObserver,
    ) -> Result<Grasped, Box<HoldReport>> {
        let t = &self.model.trial;
        let hand = &self.model.hand.model;
        let dt = self.world.dt_s();
        self.measured.squeeze_force_n = forces_n.to_vec();
        let k = hand.motor.stiffness_nm_per_rad;
        let mut q_touch = [[0.0; MAX_JOINTS]; FINGER_COUNT];
        for (i, q) in q_touch.iter_mut().enumerate() {
            *q = self.world.joint_angles(i);
        }
        let ramp_steps = (t.squeeze_ramp_s / dt).ceil().max(1.0) as u64;
        let hold_steps = (t.squeeze_hold_s / dt).ceil() as u64;
        // Force command per finger, a 2-D vector in the world: the loop drives the measured
        // contact force (normal and friction) to the planned normal force, so servo
        // anisotropy does not turn into a sideways push.
        let mut command = [Vector2::zeros(); FINGER_COUNT];
        let max_force = forces_n.iter().copied().fold(0.0, f64::max);
        // Integral gain of the force loop, 1/s: settles within ~0.1 s, well inside the hold.
        let force_gain_per_s = 50.0;
        let mut targets = q_touch;
        for s in 0..(ramp_steps + hold_steps) {
            let a = ((s + 1) as f64 / ramp_steps as f64).min(1.0);
            for i in 0..FINGER_COUNT {
                let n = self.targets[i].normal;
                let want = n * (a * forces_n[i]);
                let got = self.world.tip_contact(i).force_on_object_n;
                // Feed-forward of the ramp plus the integral of the force error.
                let ff = if s < ramp_steps {
                    forces_n[i] / ramp_steps as f64
                } else {
                    0.0
                };
                let mut u = command[i] + n * ff + (want - got) * (force_gain_per_s * dt);
                // Bounded by the largest squeeze force, not this finger's own (possibly
                // small) target: a finger that lost touch must be able to close the gap.
                let limit = 5.0 * max_force;
                if u.norm() > limit {
                    u *= limit / u.norm();
                }
                command[i] = u;
                let tau = self.chains[i].torques_for_force(&q_touch[i], u);
                for j in 0..self.chains[i].n {
                    targets[i][j] = q_touch[i][j] + tau[j] / k;
                }
                self.world.set_joint_targets(i, &targets[i]);
            }
            self.step(Phase::Squeeze, observer)?;
        }
        self.measured.contact_force_n = (0..FINGER_COUNT)
            .map(|i| self.world.tip_contact(i).normal_force_n)
            .collect();
        self.measured.squeeze_prediction = Some(predict_at_squeeze(self.model, &self.world));
        Ok(Grasped {
            world: self.world,
            measured: self.measured,
        })
    }
}
