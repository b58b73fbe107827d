//! The rapier2d world built from a [`Model`]: object, palm, finger chains, fingertips.
//!
//! The plane is a table seen from above: gravity is zero in the plane, the table's
//! support before the lift is velocity damping on the object, and the palm sits above
//! the plane (no collider). Finger links are above the table too (mass, no collider);
//! only the fingertip disks reach into the plane and touch the object and each other.
//!
//! rapier 0.36 speaks glam `f32`; everything here converts at the boundary so the rest
//! of the crate works in `f64` nalgebra types.

use nalgebra::{Point2, Vector2};
use rapier2d::prelude::*;
use thiserror::Error;

use crate::FINGER_COUNT;
use crate::geometry::Pose2;
use crate::hand::{FingerChain, JointAngles};
use crate::model::{JointModel, MAX_JOINTS, Model};
use crate::tactile::{PadContact, PadInputs};

mod profile;
pub use profile::PhysicsProfile;

/// Collision group of the object.
const OBJECT_GROUP: Group = Group::GROUP_1;
/// Collision group of the fingertips.
const TIP_GROUP: Group = Group::GROUP_2;

/// Why a world could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum WorldError {
    /// parry refused a convex piece of the object even as a convex hull. Not expected:
    /// the pieces of [`crate::geometry::ConvexDecomposition`] are checked in `f32`
    /// (strictly convex, edges of at least 10 nm) and pieces too thin for that are
    /// dropped there, with their area stated.
    #[error("object convex piece {0} could not be built (parry refused it even as a convex hull)")]
    DegeneratePiece(usize),
    /// rapier refused a multibody joint (it would close a loop).
    #[error("finger {finger}: rapier refused multibody joint {joint}")]
    MultibodyRefused {
        /// 0-based finger.
        finger: usize,
        /// 0-based joint.
        joint: usize,
    },
}

/// A joint handle of either joint model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointRef {
    /// An impulse joint.
    Impulse(ImpulseJointHandle),
    /// A multibody joint.
    Multibody(MultibodyJointHandle),
}

/// The rapier handles of one finger.
#[derive(Debug, Clone)]
pub struct FingerBodies {
    /// Link bodies, proximal to distal.
    pub links: Vec<RigidBodyHandle>,
    /// Joints, proximal to distal (joint k drives link k).
    pub joints: Vec<JointRef>,
    /// The fingertip disk collider (on the last link).
    pub tip_collider: ColliderHandle,
}

/// What one fingertip feels from the object after the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TipContact {
    /// Whether the solver applied any contact impulse this step.
    pub touching: bool,
    /// Total normal force magnitude, newtons.
    pub normal_force_n: f64,
    /// Total force the fingertip exerts on the object (normal + friction), world, newtons.
    pub force_on_object_n: Vector2<f64>,
    /// Impulse-weighted mean contact point, world, metres (`None` without contact).
    pub point_in_world: Option<Point2<f64>>,
    /// Mean contact normal pointing into the object, world (zero without contact).
    pub normal_into_object: Vector2<f64>,
}

/// The simulated state of one trial (the MuJoCo "data").
///
/// Its state changes only through [`World::step`] and the actuator and disturbance setters,
/// so time, step count and bodies stay consistent; everything else reads it.
pub struct World {
    physics: PhysicsWorld,
    object_body: RigidBodyHandle,
    object_collider: ColliderHandle,
    palm: RigidBodyHandle,
    fingers: Vec<FingerBodies>,
    chains: Vec<FingerChain>,
    time_s: f64,
    steps: u64,
    fingertip_radius_m: f64,
    motor_stiffness: f32,
    motor_damping: f32,
    /// The table's Coulomb friction on the object (a velocity motor to a fixed body),
    /// removed at the lift.
    table_friction: Option<ImpulseJointHandle>,
    /// The finger joints' limits, given to rapier only while a joint is near one.
    limit_guards: Vec<LimitGuard>,
}

/// A finger joint's limits, handed to rapier only while the joint is within reach of one:
/// a limit row that cannot bind contributes an exactly zero impulse, so leaving it out
/// changes no trajectory (checked bit for bit on the suite) and spares the solver a
/// quarter of the finger joints' rows, every substep.
#[derive(Debug, Clone, Copy)]
struct LimitGuard {
    finger: usize,
    joint: usize,
    handle: ImpulseJointHandle,
    limits_rad: [f32; 2],
    on: bool,
}

/// How close to a limit (beyond a few steps of the joint's present speed) its row is put
/// in place: several steps of the fastest joint motion a trial makes.
const LIMIT_GUARD_MARGIN_RAD: f64 = 0.2;

pub(crate) fn v2(v: Vector2<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32)
}
pub(crate) fn p2(v: Point2<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32)
}
pub(crate) fn from_v(v: Vector) -> Vector2<f64> {
    Vector2::new(v.x as f64, v.y as f64)
}

impl World {
    /// Builds the world with the object at `object_pose` (its true pose in this trial, which
    /// may differ from the scene's) and every finger at the joint angles `initial[i]` (the
    /// preshape).
    pub fn build(
        model: &Model,
        object_pose: &Pose2,
        initial: &[JointAngles; FINGER_COUNT],
    ) -> Result<Self, WorldError> {
        let t = &model.trial;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::ZERO;
        let ip = &mut physics.integration_parameters;
        ip.dt = t.dt_s as f32;
        ip.length_unit = t.length_unit_m as f32;
        ip.num_solver_iterations = t.solver_iterations;
        ip.num_internal_pgs_iterations = t.pgs_iterations;
        // Near-rigid contacts: rapier's default (30 Hz) lets a servo-driven fingertip sink
        // into the object instead of loading it, so squeeze forces never build up.
        ip.contact_softness = SpringCoefficients::new(
            t.contact_frequency_hz as f32,
            t.contact_damping_ratio as f32,
        );
        // Without friction in the position-correction pass, every squeeze-correction impulse
        // lets the object creep sideways between the fingertips (measured: 3 mm in 0.2 s
        // under a 0.5 N load that friction should hold); with it, 0.01 mm.
        ip.friction_in_bias_pass = true;
        // Contact recycling reuses a pair's contact geometry (frozen world-space anchors)
        // while it moves less than a drift bound; under a squeeze that let the box turn
        // 4° between two fingertips that had not moved (measured), so recompute every step.
        ip.contact_recycling = false;
        // Clustering merges the manifolds of a compound's convex pieces; the merged cluster
        // did not report its impulses back per point (a fingertip on the junction of two
        // pieces read 0 N while pushing), and tactile sensing needs per-point contacts.
        ip.contact_clustering = false;
        // rapier's stage timers run only when asked (`set_profiling`): with its `profiler`
        // feature they read the clock ~30 times a step.
        physics.physics_pipeline.counters.disable();

        // Object: one collider, convex or a compound of convex pieces. The pieces are the
        // polygon's collider decomposition (computed once per asset and cached): already
        // simplified within 1 µm and checked in f32, so parry keeps them as given (its
        // `convex_polyline` would drop every vertex turning by less than ~1.5°, collapsing
        // or shrinking pieces of smooth outlines); see `geometry::ConvexDecomposition`.
        let poly = &model.object.asset.polygon;
        let pieces = &poly.convex_decomposition().pieces;
        let build_piece = |i: usize, piece: &[Point2<f64>]| {
            let pts: Vec<Vector> = piece.iter().map(|p| p2(*p)).collect();
            SharedShape::convex_polyline_unmodified(pts.clone())
                .or_else(|| SharedShape::convex_hull(&pts))
                .ok_or(WorldError::DegeneratePiece(i))
        };
        let shape = if pieces.is_empty() {
            // Nothing survived f32 (a polygon thinner than f32 resolves): its convex hull,
            // if f32 can hold even that.
            let pts: Vec<Vector> = poly.vertices().iter().map(|p| p2(*p)).collect();
            SharedShape::convex_hull(&pts).ok_or(WorldError::DegeneratePiece(0))?
        } else if pieces.len() == 1 {
            build_piece(0, &pieces[0])?
        } else {
            let mut parts = Vec::with_capacity(pieces.len());
            for (i, piece) in pieces.iter().enumerate() {
                parts.push((Pose::IDENTITY, build_piece(i, piece)?));
            }
            SharedShape::compound(parts)
        };
        let op = *object_pose;
        let object_rb = RigidBodyBuilder::dynamic()
            .pose(Pose::new(v2(op.translation), op.angle_rad as f32))
            .linear_damping(t.support_linear_damping_per_s as f32)
            .angular_damping(t.support_angular_damping_per_s as f32)
            .can_sleep(false)
            .build();
        let object_body = physics.bodies.insert(object_rb);
        let area = poly.area_m2() as f32;
        let object_col = ColliderBuilder::new(shape)
            .density(model.object.mass_kg as f32 / area)
            .friction(model.object.friction as f32)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0)
            .collision_groups(InteractionGroups::new(
                OBJECT_GROUP,
                TIP_GROUP,
                InteractionTestMode::And,
            ))
            .build();
        let object_collider =
            physics
                .colliders
                .insert_with_parent(object_col, object_body, &mut physics.bodies);

        // Palm: kinematic, above the plane, no collider.
        let pp = model.hand.palm_pose;
        let palm = physics.bodies.insert(
            RigidBodyBuilder::kinematic_position_based()
                .pose(Pose::new(v2(pp.translation), pp.angle_rad as f32))
                .build(),
        );

        let hand = &model.hand.model;
        let motor = hand.motor;
        let mut chains = Vec::with_capacity(FINGER_COUNT);
        let mut fingers = Vec::with_capacity(FINGER_COUNT);
        let mut limit_guards = Vec::new();
        for (fi, finger) in hand.fingers.iter().enumerate() {
            let chain = FingerChain::new(finger, &pp, hand.max_approach_deviation_rad);
            let q = &initial[fi];
            let (pts, abs) = chain.forward(q);
            let mut links = Vec::with_capacity(chain.n);
            let mut joints = Vec::with_capacity(chain.n);
            let mut parent = palm;
            let mut tip_collider = None;
            for (k, link) in finger.links.iter().enumerate() {
                let len = link.length_m as f32;
                let is_last = k + 1 == chain.n;
                let rb = RigidBodyBuilder::dynamic()
                    .pose(Pose::new(p2(pts[k]), abs[k] as f32))
                    .additional_mass_properties(MassProperties::new(
                        Vector::new(0.5 * len, 0.0),
                        link.mass_kg as f32,
                        link.mass_kg as f32 * len * len / 12.0,
                    ))
                    .can_sleep(false)
                    .build();
                let h = physics.bodies.insert(rb);
                if is_last {
                    let tip = ColliderBuilder::ball(hand.fingertip_radius_m as f32)
                        .translation(Vector::new(len, 0.0))
                        .mass(hand.fingertip_mass_kg as f32)
                        .friction(model.object.friction as f32)
                        .friction_combine_rule(CoefficientCombineRule::Min)
                        .restitution(0.0)
                        .collision_groups(InteractionGroups::new(
                            TIP_GROUP,
                            OBJECT_GROUP | TIP_GROUP,
                            InteractionTestMode::And,
                        ))
                        .build();
                    tip_collider = Some(physics.colliders.insert_with_parent(
                        tip,
                        h,
                        &mut physics.bodies,
                    ));
                }
                let frame1 = if k == 0 {
                    Pose::new(p2(finger.base_in_palm), finger.base_angle_rad as f32)
                } else {
                    Pose::new(Vector::new(finger.links[k - 1].length_m as f32, 0.0), 0.0)
                };
                let limits_rad = [link.limits_rad[0] as f32, link.limits_rad[1] as f32];
                let builder = RevoluteJointBuilder::new().local_anchor2(Vector::ZERO);
                // Impulse joints get their limits from the guard (`guard_limits`);
                // a multibody joint keeps them (its limits are part of its coordinates).
                let builder = match hand.joint_model {
                    JointModel::Impulse => builder,
                    JointModel::Multibody => builder.limits(limits_rad),
                };
                let mut joint: GenericJoint = builder
                    .motor_model(MotorModel::ForceBased)
                    .motor_position(
                        q[k] as f32,
                        motor.stiffness_nm_per_rad as f32,
                        motor.damping_nms_per_rad as f32,
                    )
                    .motor_max_force(motor.max_torque_nm as f32)
                    .contacts_enabled(false)
                    .build()
                    .into();
                joint.set_local_frame1(frame1);
                let jr = match hand.joint_model {
                    JointModel::Impulse => {
                        let handle = physics.impulse_joints.insert(parent, h, joint, true);
                        limit_guards.push(LimitGuard {
                            finger: fi,
                            joint: k,
                            handle,
                            limits_rad,
                            on: false,
                        });
                        JointRef::Impulse(handle)
                    }
                    JointModel::Multibody => JointRef::Multibody(
                        physics
                            .multibody_joints
                            .insert(parent, h, joint, true)
                            .ok_or(WorldError::MultibodyRefused {
                                finger: fi,
                                joint: k,
                            })?,
                    ),
                };
                links.push(h);
                joints.push(jr);
                parent = h;
            }
            fingers.push(FingerBodies {
                links,
                joints,
                tip_collider: tip_collider.expect("a finger has at least two links"),
            });
            chains.push(chain);
        }

        // The table: Coulomb friction on the object while it rests on it, as velocity
        // motors (target 0, force-limited) of a free joint to a fixed body, so that the
        // solver treats it like contact friction: pushes below μ m g do not move the
        // object at all. Per axis limits make the friction region a square of half-width
        // μ m g (up to √2 larger diagonally). The torque limit μ m g r uses r = 0.94 k
        // (k the radius of gyration; the mean distance from the centre for a disc).
        let table_friction = (t.support_friction > 0.0).then(|| {
            let ground = physics.bodies.insert(RigidBodyBuilder::fixed().build());
            let com_local = poly.centroid();
            let com_world = op.transform_point(com_local);
            let g = 9.81;
            let max_force = (t.support_friction * model.object.mass_kg * g) as f32;
            let k = (poly.polar_moment_about_centroid_m4() / poly.area_m2()).sqrt();
            let max_torque = max_force * (0.94 * k) as f32;
            // A velocity motor's damping sets its softness (rapier's CFM is 1 / (dt · d)):
            // 1e4 / dt makes it a near-rigid lock within its force limit.
            let factor = (1e4 / t.dt_s) as f32;
            let joint = GenericJointBuilder::new(JointAxesMask::empty())
                .local_anchor1(p2(com_world))
                .local_anchor2(p2(com_local))
                .motor_velocity(JointAxis::LinX, 0.0, factor)
                .motor_velocity(JointAxis::LinY, 0.0, factor)
                .motor_velocity(JointAxis::AngX, 0.0, factor)
                .motor_max_force(JointAxis::LinX, max_force)
                .motor_max_force(JointAxis::LinY, max_force)
                .motor_max_force(JointAxis::AngX, max_torque)
                .build();
            physics
                .impulse_joints
                .insert(ground, object_body, joint, true)
        });
        let mut world = Self {
            physics,
            object_body,
            object_collider,
            palm,
            fingers,
            chains,
            time_s: 0.0,
            steps: 0,
            fingertip_radius_m: hand.fingertip_radius_m,
            motor_stiffness: motor.stiffness_nm_per_rad as f32,
            motor_damping: motor.damping_nms_per_rad as f32,
            table_friction,
            limit_guards,
        };
        world.guard_limits();
        Ok(world)
    }

    /// Puts each finger joint's limit rows in place while the joint is near a limit, and
    /// takes them out once it is clear of both.
    fn guard_limits(&mut self) {
        let dt = self.dt_s();
        for g in &mut self.limit_guards {
            let fb = &self.fingers[g.finger];
            let child = &self.physics.bodies[fb.links[g.joint]];
            // The relative rotation's angle is already wrapped: one atan2, no fmod.
            let (q, parent_w) = if g.joint == 0 {
                let base = Rotation::new(self.chains[g.finger].base_angle_rad as f32);
                ((base.inverse() * *child.rotation()).angle(), 0.0)
            } else {
                let p = &self.physics.bodies[fb.links[g.joint - 1]];
                (
                    (p.rotation().inverse() * *child.rotation()).angle(),
                    p.angvel(),
                )
            };
            let q = f64::from(q);
            let w = f64::from(child.angvel() - parent_w).abs();
            let margin = LIMIT_GUARD_MARGIN_RAD + 4.0 * w * dt;
            let [lo, hi] = g.limits_rad.map(f64::from);
            let near = q < lo + margin || q > hi - margin;
            if near != g.on
                && let Some(j) = self.physics.impulse_joints.get_mut(g.handle, true)
            {
                if near {
                    j.data.set_limits(JointAxis::AngX, g.limits_rad);
                } else {
                    j.data.limit_axes.remove(JointAxesMask::ANG_X);
                }
                g.on = near;
            }
        }
    }

    /// Advances the simulation by one time step.
    pub fn step(&mut self) {
        self.guard_limits();
        self.physics.step();
        self.steps += 1;
        self.time_s += self.physics.integration_parameters.dt as f64;
    }

    /// Turns rapier's stage timers on or off (they time only when rapier is built with its
    /// `profiler` feature); read them after each step with [`World::add_step_profile`].
    pub fn set_profiling(&mut self, on: bool) {
        let c = &mut self.physics.physics_pipeline.counters;
        if on { c.enable() } else { c.disable() }
    }

    /// Adds the last step's stage times to `profile` (nothing is timed unless profiling is
    /// on).
    pub fn add_step_profile(&self, profile: &mut PhysicsProfile) {
        let c = &self.physics.physics_pipeline.counters;
        if c.enabled() {
            profile.add_step(c);
        }
    }

    /// Time step in seconds.
    pub fn dt_s(&self) -> f64 {
        self.physics.integration_parameters.dt as f64
    }

    /// Simulated time since the world was built, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Physics steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The fingers' kinematic chains in the world (bases on the palm).
    pub fn chains(&self) -> &[FingerChain] {
        &self.chains
    }

    /// The rapier handles of the fingers (link bodies, joints, fingertip colliders).
    pub fn finger_bodies(&self) -> &[FingerBodies] {
        &self.fingers
    }

    /// The positions of a finger's link bodies (their joint ends), proximal to distal.
    pub fn link_positions(&self, finger: usize) -> impl Iterator<Item = Point2<f64>> + '_ {
        self.fingers[finger].links.iter().map(|&h| {
            let t = self.physics.bodies[h].position().translation;
            Point2::new(t.x as f64, t.y as f64)
        })
    }

    /// The object's mass as rapier computed it from its collider, kg.
    pub fn object_mass_kg(&self) -> f64 {
        self.physics.bodies[self.object_body].mass() as f64
    }

    /// rapier's sets and pipelines, read-only (for inspection and tests).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.physics
    }

    /// The pad on fingertip `finger` as the tactile sensor reads it: the pad frame at the
    /// contact (origin the impulse-weighted contact point, v along the inward normal), or,
    /// without contact, at the fingertip's front along its last link, and the normal force.
    pub fn pad_contact(&self, finger: usize) -> PadContact {
        let contact = self.tip_contact(finger);
        let (origin, v_axis) = match contact.point_in_world {
            Some(p) if contact.touching && contact.normal_into_object.norm() > 0.5 => {
                (p, contact.normal_into_object)
            }
            _ => {
                let tip = self.tip_in_world(finger);
                let a = self.fingers[finger]
                    .links
                    .last()
                    .map_or(0.0, |&h| self.physics.bodies[h].rotation().angle() as f64);
                let d = Vector2::new(a.cos(), a.sin());
                (tip + d * self.fingertip_radius_m, d)
            }
        };
        // u = v rotated by −90°, so that (u, v) is right-handed: the pose's angle is u's angle.
        let u = Vector2::new(v_axis.y, -v_axis.x);
        PadContact {
            world_from_pad: Pose2::new(origin.coords, u.y.atan2(u.x)),
            touching: contact.touching,
            normal_force_n: contact.normal_force_n,
        }
    }

    /// Everything the tactile pads read from the world after the last step.
    pub fn pad_inputs(&self) -> PadInputs {
        PadInputs {
            time_s: self.time_s,
            dt_s: self.dt_s(),
            object_pose: self.object_pose(),
            pads: std::array::from_fn(|i| self.pad_contact(i)),
        }
    }

    /// World pose of the object's body frame.
    pub fn object_pose(&self) -> Pose2 {
        let p = self.physics.bodies[self.object_body].position();
        Pose2::new(from_v(p.translation), p.rotation.angle() as f64)
    }

    /// World pose of the palm.
    pub fn palm_pose(&self) -> Pose2 {
        let p = self.physics.bodies[self.palm].position();
        Pose2::new(from_v(p.translation), p.rotation.angle() as f64)
    }

    /// The object's centre of mass in the world.
    pub fn object_com_in_world(&self) -> Point2<f64> {
        let rb = &self.physics.bodies[self.object_body];
        let c = rb.center_of_mass();
        Point2::new(c.x as f64, c.y as f64)
    }

    /// The object relative to the palm: its centre of mass in the palm frame and its
    /// angle relative to the palm's. Drift is measured on this (hold test, recordings).
    pub fn object_in_palm(&self) -> (Point2<f64>, f64) {
        let palm = self.palm_pose();
        (
            palm.inverse_transform_point(self.object_com_in_world()),
            self.object_pose().angle_rad - palm.angle_rad,
        )
    }

    /// World position of a fingertip centre, from the simulated bodies.
    pub fn tip_in_world(&self, finger: usize) -> Point2<f64> {
        let col = &self.physics.colliders[self.fingers[finger].tip_collider];
        let t = col.position().translation;
        Point2::new(t.x as f64, t.y as f64)
    }

    /// Measured joint angles of a finger (relative rotations of consecutive bodies).
    pub fn joint_angles(&self, finger: usize) -> JointAngles {
        let fb = &self.fingers[finger];
        let chain = &self.chains[finger];
        let mut q = [0.0; MAX_JOINTS];
        let mut prev = chain.base_angle_rad;
        for (k, &h) in fb.links.iter().enumerate() {
            let a = self.physics.bodies[h].rotation().angle() as f64;
            q[k] = crate::geometry::wrap_angle(a - prev);
            prev = a;
        }
        q
    }

    /// Sets the position-servo targets of a finger's joints.
    pub fn set_joint_targets(&mut self, finger: usize, targets: &JointAngles) {
        let (k, c) = (self.motor_stiffness, self.motor_damping);
        for (j, jr) in self.fingers[finger].joints.iter().enumerate() {
            let target = targets[j] as f32;
            match *jr {
                JointRef::Impulse(h) => {
                    // `get_mut` marks the joint modified (losing its warm start): skip it
                    // when the target is unchanged.
                    let same = self
                        .physics
                        .impulse_joints
                        .get(h)
                        .and_then(|j| j.data.motor(JointAxis::AngX))
                        .is_some_and(|m| m.target_pos == target);
                    if same {
                        continue;
                    }
                    if let Some(joint) = self.physics.impulse_joints.get_mut(h, true) {
                        joint.data.set_motor_position(JointAxis::AngX, target, k, c);
                    }
                }
                JointRef::Multibody(h) => {
                    if let Some((mb, link)) = self.physics.multibody_joints.get_mut(h)
                        && let Some(l) = mb.link_mut(link)
                    {
                        l.joint
                            .data
                            .set_motor_position(JointAxis::AngX, target, k, c);
                    }
                }
            }
        }
    }

    /// Sets the table support's velocity damping on the object; zero damping also lifts
    /// the object off the table (its friction is removed for good).
    pub fn set_support(&mut self, linear_per_s: f64, angular_per_s: f64) {
        let rb = &mut self.physics.bodies[self.object_body];
        rb.set_linear_damping(linear_per_s as f32);
        rb.set_angular_damping(angular_per_s as f32);
        if linear_per_s == 0.0
            && angular_per_s == 0.0
            && let Some(h) = self.table_friction.take()
        {
            self.physics.impulse_joints.remove(h, true);
        }
    }

    /// Applies a constant external wrench at the object's centre of mass until changed.
    pub fn set_disturbance(&mut self, force_n: Vector2<f64>, torque_nm: f64) {
        let rb = &mut self.physics.bodies[self.object_body];
        rb.reset_forces(true);
        rb.reset_torques(true);
        rb.add_force(v2(force_n), true);
        rb.add_torque(torque_nm as f32, true);
    }

    /// The contact a fingertip has with the object after the last step.
    pub fn tip_contact(&self, finger: usize) -> TipContact {
        let tip = self.fingers[finger].tip_collider;
        let Some(pair) = self
            .physics
            .narrow_phase
            .contact_pair(tip, self.object_collider)
        else {
            return TipContact::default();
        };
        let inv_dt = 1.0 / self.dt_s();
        // The manifold normal points from collider1 to collider2; flip it so it points
        // from the fingertip into the object.
        let sign = if pair.collider1 == tip { 1.0 } else { -1.0 };
        let c1 = &self.physics.colliders[pair.collider1];
        let mut normal_force = 0.0;
        let mut force = Vector2::zeros();
        let mut weighted_point = Vector2::zeros();
        let mut weighted_normal = Vector2::zeros();
        for m in pair.solver_manifolds() {
            let n = from_v(m.data.normal) * sign;
            let t = Vector2::new(-n.y, n.x);
            for pt in &m.points {
                let fn_ = pt.data.impulse as f64 * inv_dt;
                let ft = pt.data.tangent_impulse[0] as f64 * inv_dt;
                if fn_ <= 0.0 {
                    continue;
                }
                normal_force += fn_;
                // rapier's tangent impulse acts on body 1 along the manifold tangent; the
                // sign flip of the normal carries over to the tangent.
                force += n * fn_ + t * ft;
                let pw = c1.position().transform_point(pt.local_p1);
                weighted_point += from_v(pw) * fn_;
                weighted_normal += n * fn_;
            }
        }
        if normal_force <= 0.0 {
            return TipContact::default();
        }
        TipContact {
            touching: true,
            normal_force_n: normal_force,
            force_on_object_n: force,
            point_in_world: Some(Point2::from(weighted_point / normal_force)),
            normal_into_object: weighted_normal.normalize(),
        }
    }

    /// The largest linear speed of any body, and whether every pose is finite.
    pub fn health(&self) -> (f64, bool) {
        let mut max_speed = 0.0f64;
        let mut finite = true;
        for (_, rb) in self.physics.bodies.iter() {
            let p = rb.position();
            finite &= p.translation.is_finite() && p.rotation.is_finite();
            let v = rb.linvel();
            finite &= v.is_finite() && rb.angvel().is_finite();
            max_speed = max_speed.max(v.length() as f64);
        }
        (max_speed, finite)
    }
}
