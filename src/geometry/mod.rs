//! Planar geometry shared by every stage: validated polygons and their convex pieces,
//! rigid poses and angles.

mod decompose;
mod polygon;
mod pose;

pub use decompose::{
    ConvexDecomposition, F32_CLEAN_DISTANCE_M, F32_MIN_EDGE_M, SIMPLIFY_TOLERANCE_M,
};
pub(crate) use polygon::segment_distance;
pub use polygon::{Edge, Polygon, PolygonError};
pub use pose::{Pose2, wrap_angle};
