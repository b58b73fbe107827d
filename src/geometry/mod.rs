//! Planar geometry shared by every stage: validated polygons and their convex pieces.

mod polygon;

pub use polygon::{Edge, Polygon, PolygonError};
