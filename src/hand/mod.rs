//! The hand's kinematics and the finger controller's geometry.

mod kinematics;

pub use kinematics::{FingerChain, IkError, IkSolution, JointAngles, wrap_angle};
