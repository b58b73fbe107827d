//! The static, validated description of a trial: scene, object, hand, protocol.
//!
//! Built once from files; stages read it and never change it (the MuJoCo model/data split).

mod check;
mod error;
mod hand;
mod object;
mod reference;
mod scene;
mod uncertainty;

pub use error::ModelError;
pub use hand::{
    FINGER_COUNT, FingerModel, HandModel, JointModel, LinkModel, MAX_JOINTS, MotorModel,
};
pub use object::ObjectAsset;
pub use reference::scene_reference;

/// Records, while the scene reference is being generated, that the scene key `key`
/// accepts `accepted` (for sections validated outside the model module: camera, vision,
/// planner). Does nothing, and calls neither closure, otherwise.
pub(crate) fn note_range(key: impl FnOnce() -> String, accepted: impl FnOnce() -> String) {
    check::note(None, key, accepted);
}
pub use scene::{
    ContactSpec, GraspSpec, HandPlacement, Model, ObjectModel, PalmPlacement, TrialParams,
};
pub use uncertainty::{ClosedLoopParams, ErrorModel};
