//! grasplab: a physics-simulated grasping testbed.
//!
//! The pipeline and where each stage lives are described in `ARCHITECTURE.md`.
//! Units are SI inside the library (metres, kilograms, newtons, seconds,
//! radians); millimetres, degrees and pixels appear only at the edges that
//! speak them (scene files, printed tables, images).

/// The number of fingers the testbed's hand, planner, pads and matcher are built for (the
/// seed's three-fingered hand): every per-finger array has this length.
pub const FINGER_COUNT: usize = 3;

pub mod camera;
pub mod coding;
pub mod corpus;
pub mod fsio;
pub mod geometry;
pub mod hand;
pub mod imaging;
pub mod matcher;
pub mod model;
pub mod planner;
pub mod record;
pub mod report;
pub mod rng;
pub mod runs;
pub mod stats;
pub mod strict;
pub mod tactile;
pub mod trial;
pub mod vision;
pub mod world;
