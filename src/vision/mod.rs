//! Vision: from a grey frame to the visual features V = {vlist, slist, llist, com}.
//!
//! - [`threshold`]: histogram and Otsu's threshold;
//! - `components`: run-based connected components, holes;
//! - [`contour`]: outer crack contour and sub-pixel edge points;
//! - `approx`: split-and-merge / Douglas–Peucker, least-squares vertices;
//! - [`features`]: the pipeline and the feature types;
//! - [`draw`]: an overlay for a person to check;
//! - [`asset`]: polygons from PNG silhouettes through the same code.

mod approx;
pub mod asset;
mod components;
pub mod contour;
pub mod draw;
pub mod features;
pub mod threshold;

pub use approx::ApproxMode;
pub use asset::{
    AssetError, Silhouette, polygon_from_png, polygon_from_silhouette, silhouette_from_grey,
    silhouette_from_png, silhouette_from_png_bytes,
};
pub use components::BoundingBox;
pub use contour::ContourPoint;
pub use draw::{OVERLAY_SCALE, draw_features, draw_features_scaled};
pub use features::{
    BlobSummary, CentreOfMass, Extractor, FrameNotes, FrameSides, HoleSummary, NoObjectReason,
    Polarity, Segment, SegmentParams, ThresholdMode, Vertex, VisionError, VisionParams,
    VisualFeatures, extract_features,
};
