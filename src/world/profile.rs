//! Where a physics step's time goes, from rapier's own stage counters.
//!
//! rapier times its stages only when built with its `profiler` feature (grasplab's
//! `rapier-profiler` feature; off by default, because its timers read the clock every
//! step even while disabled). Even then a [`World`](super::World) keeps the counters off
//! unless asked
//! ([`World::set_profiling`](super::World::set_profiling)), so that a measured trial and
//! a profiled one are different runs and the profile's own cost never hides in a
//! throughput figure.

use rapier2d::counters::Counters;
use serde::Serialize;

/// Wall time summed over steps per rapier stage, seconds. The solver's sub-stages are
/// part of `solver_s`; collision detection's are part of `collision_detection_s`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PhysicsProfile {
    /// Steps summed.
    pub steps: u64,
    /// Whole `step` calls.
    pub step_s: f64,
    /// Applying user changes to bodies, colliders and joints.
    pub user_changes_s: f64,
    /// Broad and narrow phase.
    pub collision_detection_s: f64,
    /// Of which the broad phase.
    pub broad_phase_s: f64,
    /// Of which the narrow phase (contact manifolds).
    pub narrow_phase_s: f64,
    /// Island construction and constraint collection.
    pub island_s: f64,
    /// Position integration and body updates.
    pub update_s: f64,
    /// The constraints solver, all of it.
    pub solver_s: f64,
    /// Of which building the contact and joint constraints.
    pub solver_assembly_s: f64,
    /// Of which the iterations (velocity and stabilisation passes over every substep).
    pub solver_resolution_s: f64,
    /// Of which writing impulses and velocities back.
    pub solver_writeback_s: f64,
    /// Continuous collision detection.
    pub ccd_s: f64,
}

impl PhysicsProfile {
    /// Adds the stage times of the step rapier last took (its counters reset every step).
    pub fn add_step(&mut self, c: &Counters) {
        let s = |t: &rapier2d::counters::Timer| t.time().as_secs_f64();
        self.steps += 1;
        self.step_s += s(&c.step_time);
        self.user_changes_s += s(&c.stages.user_changes);
        self.collision_detection_s += s(&c.stages.collision_detection_time);
        self.broad_phase_s += s(&c.cd.broad_phase_time) + s(&c.cd.final_broad_phase_time);
        self.narrow_phase_s += s(&c.cd.narrow_phase_time);
        self.island_s +=
            s(&c.stages.island_construction_time) + s(&c.stages.island_constraints_collection_time);
        self.update_s += s(&c.stages.update_time);
        self.solver_s += s(&c.stages.solver_time);
        self.solver_assembly_s += s(&c.solver.velocity_assembly_time);
        self.solver_resolution_s += s(&c.solver.velocity_resolution_time);
        self.solver_writeback_s += s(&c.solver.velocity_writeback_time);
        self.ccd_s += s(&c.stages.ccd_time);
    }

    /// Adds another profile (e.g. of another trial).
    pub fn merge(&mut self, o: &PhysicsProfile) {
        self.steps += o.steps;
        self.step_s += o.step_s;
        self.user_changes_s += o.user_changes_s;
        self.collision_detection_s += o.collision_detection_s;
        self.broad_phase_s += o.broad_phase_s;
        self.narrow_phase_s += o.narrow_phase_s;
        self.island_s += o.island_s;
        self.update_s += o.update_s;
        self.solver_s += o.solver_s;
        self.solver_assembly_s += o.solver_assembly_s;
        self.solver_resolution_s += o.solver_resolution_s;
        self.solver_writeback_s += o.solver_writeback_s;
        self.ccd_s += o.ccd_s;
    }

    /// Whether rapier timed anything (false without its `profiler` feature).
    pub fn is_timed(&self) -> bool {
        self.step_s > 0.0
    }

    /// The stages as (name, seconds), top level then the solver's and collision
    /// detection's parts, for tables.
    pub fn rows(&self) -> [(&'static str, f64); 11] {
        [
            ("user changes", self.user_changes_s),
            ("collision detection", self.collision_detection_s),
            ("  broad phase", self.broad_phase_s),
            ("  narrow phase", self.narrow_phase_s),
            ("islands", self.island_s),
            ("update", self.update_s),
            ("solver", self.solver_s),
            ("  assembly", self.solver_assembly_s),
            ("  resolution", self.solver_resolution_s),
            ("  writeback", self.solver_writeback_s),
            ("ccd", self.ccd_s),
        ]
    }
}
