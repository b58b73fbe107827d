//! The grasp planner (seed §2, §4, Table 1): grasp regions, friction cones,
//! force closure two ways, quality, the grasp map, grip forces.
//!
//! Input is plain ([`PlannerInput`]: contour vertices and centre of mass, as
//! vision produces them); the hand's reachability and collision checks come in
//! through [`GraspFeasibility`]. Entry points:
//! - [`plan`] / [`plan_polygon`]: the grasp map G = {G_s, G_b, G_r};
//! - [`evaluate_grasp`] / [`analyse_contacts`]: one given grasp;
//! - [`grip_forces`]: the least squeeze that holds a disturbance wrench;
//! - [`GraspMap::report`] / [`format_table`]: Table 1 as text; `GraspMap` is `Serialize`.
//!
//! Frames and units: everything is in the input's object frame, metres,
//! radians, newtons; millimetres only in the text tables, degrees only in
//! [`PlannerParams::friction_half_angle_deg`].

mod closure;
mod compliance;
mod contact;
mod feasibility;
mod focus;
mod grip;
mod map;
mod map_reference;
mod params;
mod quality;
mod regions;
mod report;
mod robust;
mod serde_util;
pub mod testkit;
mod triples;

pub use closure::{
    FocusPattern, GeometricClosure, cones_may_span, double_cones_intersect,
    force_closure_geometric, force_closure_wrench, normals_positively_span, ponce_faverjon_literal,
};
pub use compliance::{QuasiStatic, Response, SqueezedContact, respond, tip_stiffness};
pub use contact::{Contact, FrictionCone, PreparedContact};
pub use feasibility::{AlwaysFeasible, GraspFeasibility, RejectReason};
pub use focus::{
    ChebyshevBall, Focus, FocusPiece, HalfPlane, LpError, MAX_EXACT_PLANES, MAX_PIECE_PLANES,
    best_focus, chebyshev_clarabel, chebyshev_exact, focus_pieces,
};
pub use grip::{GripError, GripForces, GripObjective, Wrench2, even_squeeze, grip_forces};
pub use map::{
    ClosureFlags, ContactAnalysis, ContactPoint, Grasp, GraspEvaluation, GraspMap, PlannerError,
    PlannerInput, RejectedGrasp, RejectionCounts, analyse_contacts, evaluate_grasp, plan,
    plan_cached, plan_polygon, plan_polygon_cached,
};
#[doc(hidden)]
pub use map_reference::plan_polygon_reference;
pub use params::{
    AcceptanceBounds, Bound, ContactSampling, FingerOrder, PlannerParams, PlannerParamsError,
    RankingWeights,
};
pub use quality::{GraspQuality, contact_distances, epsilon_l1};
pub use regions::{GraspRegion, ShortSegment, grasp_regions};
pub use report::{TableRow, format_rows, format_table};
pub use robust::{
    AmongEquals, HoldRequirement, RobustParams, RobustQuality, RobustSampler, SampleCache, cast,
};
