//! Grasp regions: the contour segments a fingertip fits on (seed eq. 6).

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::serde_util::{ser_point, ser_vector};
use crate::geometry::Polygon;

/// A grasp region g_m: a contour segment at least one fingertip diameter long.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspRegion {
    /// Index in glist.
    pub index: usize,
    /// Index of the segment (polygon edge) it comes from.
    pub segment: usize,
    /// Segment start, metres.
    #[serde(serialize_with = "ser_point")]
    pub start: Point2<f64>,
    /// Segment end, metres.
    #[serde(serialize_with = "ser_point")]
    pub end: Point2<f64>,
    /// Length, metres.
    pub length_m: f64,
    /// Unit inward normal.
    #[serde(serialize_with = "ser_vector")]
    pub inward_normal: Vector2<f64>,
    /// Signed distance from the centre of mass to the segment's line, positive
    /// when the centre of mass is on the inner side (always, for convex objects).
    pub com_line_distance_m: f64,
}

impl GraspRegion {
    /// Unit direction from start to end.
    pub fn direction(&self) -> Vector2<f64> {
        (self.end - self.start) / self.length_m
    }

    /// The point at arc length `s_m` from the start.
    pub fn point_at(&self, s_m: f64) -> Point2<f64> {
        self.start + self.direction() * s_m
    }
}

/// A segment too short for a fingertip; a member of G_r with reason
/// [`RejectReason::RegionTooShort`](super::RejectReason::RegionTooShort).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShortSegment {
    /// Index of the segment (polygon edge).
    pub segment: usize,
    /// Its length, metres.
    pub length_m: f64,
}

/// Splits the polygon's edges into grasp regions (length ≥ 2·f_r; the seed
/// discards s_i < 2·f_r) and short segments.
pub fn grasp_regions(
    polygon: &Polygon,
    com: Point2<f64>,
    fingertip_radius_m: f64,
) -> (Vec<GraspRegion>, Vec<ShortSegment>) {
    let mut regions = Vec::new();
    let mut short = Vec::new();
    for (segment, e) in polygon.edges().enumerate() {
        if e.length_m < 2.0 * fingertip_radius_m {
            short.push(ShortSegment {
                segment,
                length_m: e.length_m,
            });
        } else {
            regions.push(GraspRegion {
                index: regions.len(),
                segment,
                start: e.start,
                end: e.end,
                length_m: e.length_m,
                inward_normal: e.inward_normal,
                com_line_distance_m: e.inward_normal.dot(&(com - e.start)),
            });
        }
    }
    (regions, short)
}
