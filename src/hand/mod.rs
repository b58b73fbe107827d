//! The hand's kinematics, approach planning and its feasibility answer to the planner.

mod feasibility;
mod kinematics;

pub use feasibility::{ApproachPlan, HandFeasibility, PATH_CHECK_STEP_M, plan_approach};
pub use kinematics::{FingerChain, IkError, IkSolution, JointAngles, branch_jump};
