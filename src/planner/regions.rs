//! Grasp regions: the contour segments a fingertip fits on (seed eq. 6), and the gentle
//! vertices between short segments.
//!
//! The seed drops segments shorter than a fingertip's diameter. On a polygon that
//! approximates a smooth outline every segment may be that short (a disk of 48 mm seen as
//! a 16-gon has 9.4 mm sides), and the object would have no grasp at all although a round
//! fingertip touches a smooth convex curve anywhere. So a convex vertex that turns the
//! contour by little, next to a short segment, is a region of its own: one contact at the
//! vertex, its normal the bisector of the two edges' (off by at most half the turn from
//! either edge's, which the robust ranking's shifted contacts then meet). And a short
//! flat face between two convex corners (an E's arm end, a chamfer) is touched by a
//! fingertip at one point however short it is: a face at least f_r long is a region with
//! one contact at its midpoint, on its normal.

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::serde_util::{ser_point, ser_vector};
use crate::geometry::Polygon;

/// A grasp region g_m: a contour segment at least one fingertip diameter long, or a
/// gentle convex vertex next to a shorter one (`vertex`; then start = end, length 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspRegion {
    /// Index in glist.
    pub index: usize,
    /// Index of the segment (polygon edge) it comes from; for a vertex region, the edge
    /// that starts at the vertex.
    pub segment: usize,
    /// For a vertex region, the vertex's index in the polygon; `None` for a segment.
    pub vertex: Option<usize>,
    /// A short edge between two convex vertices: one contact at its midpoint, on the
    /// edge's normal (start = end = the midpoint, length 0).
    pub short_edge: bool,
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
    /// Whether the region is a single contact (a vertex, or a short edge's midpoint)
    /// rather than a segment contacts are sampled along.
    pub fn is_point(&self) -> bool {
        self.vertex.is_some() || self.short_edge
    }

    /// Unit direction from start to end (for a point region, the contour's direction
    /// there: the inward normal turned clockwise, as for a counter-clockwise edge).
    pub fn direction(&self) -> Vector2<f64> {
        if self.is_point() || self.length_m <= 0.0 {
            return Vector2::new(self.inward_normal.y, -self.inward_normal.x);
        }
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
/// discards s_i < 2·f_r) and short segments; with `vertex_max_turn_rad` > 0, a convex
/// vertex that turns the contour by at most that angle and touches a short segment is a
/// region too, listed before the edge that starts at it.
pub fn grasp_regions(
    polygon: &Polygon,
    com: Point2<f64>,
    fingertip_radius_m: f64,
    vertex_max_turn_rad: f64,
) -> (Vec<GraspRegion>, Vec<ShortSegment>) {
    let mut regions = Vec::new();
    let mut short = Vec::new();
    let edges: Vec<_> = polygon.edges().collect();
    let k = edges.len();
    let is_short = |e: &crate::geometry::Edge| e.length_m < 2.0 * fingertip_radius_m;
    // The contour's turn from edge `a` into edge `b`: (cross, dot) of their directions,
    // positive cross at a convex (left-turning, CCW) vertex.
    let turn_of = |a: &crate::geometry::Edge, b: &crate::geometry::Edge| {
        let (d0, d1) = (a.end - a.start, b.end - b.start);
        (d0.x * d1.y - d0.y * d1.x, d0.dot(&d1))
    };
    for (segment, e) in edges.iter().enumerate() {
        let prev = &edges[(segment + k - 1) % k];
        if vertex_max_turn_rad > 0.0 && (is_short(prev) || is_short(e)) {
            let (cross, dot) = turn_of(prev, e);
            let turn = cross.atan2(dot);
            let bisector = prev.inward_normal + e.inward_normal;
            if turn > 0.0 && turn <= vertex_max_turn_rad && bisector.norm() > 1e-9 {
                let n = bisector.normalize();
                regions.push(GraspRegion {
                    index: regions.len(),
                    segment,
                    vertex: Some(segment),
                    short_edge: false,
                    start: e.start,
                    end: e.start,
                    length_m: 0.0,
                    inward_normal: n,
                    com_line_distance_m: n.dot(&(com - e.start)),
                });
            }
        }
        if is_short(e) {
            short.push(ShortSegment {
                segment,
                length_m: e.length_m,
            });
            // A fingertip touches a flat face between two convex corners at one point,
            // however short the face: its midpoint is a contact on the face's normal,
            // at least f_r / 2 from either corner.
            let next = &edges[(segment + 1) % k];
            if vertex_max_turn_rad > 0.0
                && e.length_m >= fingertip_radius_m
                && turn_of(prev, e).0 > 0.0
                && turn_of(e, next).0 > 0.0
            {
                let mid = nalgebra::center(&e.start, &e.end);
                regions.push(GraspRegion {
                    index: regions.len(),
                    segment,
                    vertex: None,
                    short_edge: true,
                    start: mid,
                    end: mid,
                    length_m: 0.0,
                    inward_normal: e.inward_normal,
                    com_line_distance_m: e.inward_normal.dot(&(com - mid)),
                });
            }
        } else {
            regions.push(GraspRegion {
                index: regions.len(),
                segment,
                vertex: None,
                short_edge: false,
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
