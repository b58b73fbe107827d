//! Simple polygons: validation, orientation, area, centroid, edges.
//!
//! All coordinates are in metres in the polygon's own frame. The polygon is
//! stored counter-clockwise, so the inward normal of edge `i` is the edge
//! direction rotated by +90°.

use std::sync::{Arc, OnceLock};

use nalgebra::{Point2, Vector2};
use thiserror::Error;

use super::decompose::{self, ConvexDecomposition, signed_area};

/// Why a vertex list is not a usable polygon.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PolygonError {
    /// Fewer than three vertices.
    #[error("a polygon needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// A coordinate is NaN or infinite.
    #[error("vertex {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// Two consecutive vertices coincide (a zero-length edge).
    #[error("vertices {0} and {1} coincide (zero-length edge)")]
    DuplicateVertex(usize, usize),
    /// The enclosed area is (numerically) zero.
    #[error("the polygon has zero area ({area_m2:.3e} m²): degenerate or collinear vertices")]
    ZeroArea {
        /// The signed area that was found.
        area_m2: f64,
    },
    /// Two non-adjacent edges cross or touch.
    #[error("edges {0} and {1} intersect: the polygon is not simple")]
    SelfIntersecting(usize, usize),
}

/// A validated simple polygon, counter-clockwise, in metres.
///
/// Equality compares the vertices, area and centroid only.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<Point2<f64>>,
    area_m2: f64,
    centroid: Point2<f64>,
    decomposition: DecompositionCache,
}

/// The collider decomposition, computed once per polygon and shared by its clones.
#[derive(Clone, Default)]
struct DecompositionCache(OnceLock<Arc<ConvexDecomposition>>);

impl PartialEq for DecompositionCache {
    fn eq(&self, _: &Self) -> bool {
        // A function of the vertices, which the polygon compares.
        true
    }
}

impl std::fmt::Debug for DecompositionCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0.get() {
            Some(d) => write!(f, "<{} convex pieces>", d.pieces.len()),
            None => write!(f, "<not decomposed>"),
        }
    }
}

/// One edge of a polygon, with the quantities the planner and the hold test need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Start vertex.
    pub start: Point2<f64>,
    /// End vertex.
    pub end: Point2<f64>,
    /// Edge length in metres.
    pub length_m: f64,
    /// Unit direction from start to end.
    pub direction: Vector2<f64>,
    /// Unit normal pointing into the polygon.
    pub inward_normal: Vector2<f64>,
}

impl Edge {
    /// The point at fraction `t` (0 = start, 1 = end) along the edge.
    pub fn point_at(&self, t: f64) -> Point2<f64> {
        self.start + (self.end - self.start) * t
    }
}

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Orientation of the triple (a, b, c): >0 counter-clockwise, <0 clockwise.
fn orient(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>) -> f64 {
    cross(b - a, c - a)
}

fn on_segment(a: Point2<f64>, b: Point2<f64>, p: Point2<f64>) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Distance from `p` to the segment `[a, b]`.
pub(crate) fn dist_to_segment(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
    let d = b - a;
    let l2 = d.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

/// Distance between the segments `[a, b]` and `[c, d]` (zero when they meet).
pub(crate) fn segment_distance(
    a: Point2<f64>,
    b: Point2<f64>,
    c: Point2<f64>,
    d: Point2<f64>,
) -> f64 {
    if segments_intersect(a, b, c, d, 0.0) {
        return 0.0;
    }
    dist_to_segment(a, c, d)
        .min(dist_to_segment(b, c, d))
        .min(dist_to_segment(c, a, b))
        .min(dist_to_segment(d, a, b))
}

/// Closed-segment intersection test (touching counts), exact up to `eps`.
pub(crate) fn segments_intersect(
    a: Point2<f64>,
    b: Point2<f64>,
    c: Point2<f64>,
    d: Point2<f64>,
    eps: f64,
) -> bool {
    let d1 = orient(c, d, a);
    let d2 = orient(c, d, b);
    let d3 = orient(a, b, c);
    let d4 = orient(a, b, d);
    if ((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps))
        && ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps))
    {
        return true;
    }
    (d1.abs() <= eps && on_segment(c, d, a))
        || (d2.abs() <= eps && on_segment(c, d, b))
        || (d3.abs() <= eps && on_segment(a, b, c))
        || (d4.abs() <= eps && on_segment(a, b, d))
}

impl Polygon {
    /// Validates a vertex list (either orientation) and stores it counter-clockwise.
    ///
    /// Rejects fewer than three vertices, non-finite coordinates, coincident
    /// consecutive vertices, zero area and self-intersection. Collinear
    /// consecutive vertices are allowed (they split an edge in two).
    pub fn new(vertices: Vec<Point2<f64>>) -> Result<Self, PolygonError> {
        let n = vertices.len();
        if n < 3 {
            return Err(PolygonError::TooFewVertices(n));
        }
        if let Some(i) = vertices
            .iter()
            .position(|p| !p.x.is_finite() || !p.y.is_finite())
        {
            return Err(PolygonError::NonFinite(i));
        }
        let scale = vertices
            .iter()
            .map(|p| p.coords.amax())
            .fold(0.0_f64, f64::max)
            .max(1e-12);
        let len_eps = scale * 1e-9;
        for i in 0..n {
            let j = (i + 1) % n;
            if (vertices[j] - vertices[i]).norm() <= len_eps {
                return Err(PolygonError::DuplicateVertex(i, j));
            }
        }
        let area = signed_area(&vertices);
        let area_eps = scale * scale * 1e-9;
        // All vertices on one line: degenerate, reported as zero area rather than as
        // the overlapping edges it also has.
        let far = vertices
            .iter()
            .max_by(|a, b| {
                (*a - vertices[0])
                    .norm()
                    .total_cmp(&(*b - vertices[0]).norm())
            })
            .copied()
            .unwrap_or(vertices[0]);
        if vertices
            .iter()
            .all(|&p| orient(vertices[0], far, p).abs() <= area_eps)
        {
            return Err(PolygonError::ZeroArea { area_m2: area });
        }
        let orient_eps = scale * scale * 1e-12;
        for i in 0..n {
            for j in (i + 1)..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                if adjacent {
                    // Adjacent edges share a vertex; they fail only if they fold back
                    // onto each other (overlap beyond the shared vertex).
                    let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                    let (c, d) = (vertices[j], vertices[(j + 1) % n]);
                    let (shared, p, q) = if b == c { (b, a, d) } else { (a, b, c) };
                    let u = p - shared;
                    let w = q - shared;
                    if cross(u, w).abs() <= orient_eps && u.dot(&w) > 0.0 {
                        return Err(PolygonError::SelfIntersecting(i, j));
                    }
                    continue;
                }
                if segments_intersect(
                    vertices[i],
                    vertices[(i + 1) % n],
                    vertices[j],
                    vertices[(j + 1) % n],
                    orient_eps,
                ) {
                    return Err(PolygonError::SelfIntersecting(i, j));
                }
            }
        }
        if area.abs() <= area_eps {
            return Err(PolygonError::ZeroArea { area_m2: area });
        }
        let mut vertices = vertices;
        if area < 0.0 {
            vertices.reverse();
        }
        let area_m2 = area.abs();
        let centroid = centroid_of(&vertices, area_m2);
        Ok(Self {
            vertices,
            area_m2,
            centroid,
            decomposition: DecompositionCache::default(),
        })
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Point2<f64>] {
        &self.vertices
    }

    /// Number of vertices (and of edges).
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// Always false: a valid polygon has at least three vertices.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Enclosed area in m².
    pub fn area_m2(&self) -> f64 {
        self.area_m2
    }

    /// Area centroid (the centre of mass of a uniform lamina).
    pub fn centroid(&self) -> Point2<f64> {
        self.centroid
    }

    /// Edge `i`, from vertex `i` to vertex `i + 1`.
    pub fn edge(&self, i: usize) -> Edge {
        let n = self.vertices.len();
        let start = self.vertices[i % n];
        let end = self.vertices[(i + 1) % n];
        let d = end - start;
        let length_m = d.norm();
        let direction = d / length_m;
        Edge {
            start,
            end,
            length_m,
            direction,
            // Counter-clockwise: the interior lies to the left of each edge.
            inward_normal: Vector2::new(-direction.y, direction.x),
        }
    }

    /// All edges in order.
    pub fn edges(&self) -> impl Iterator<Item = Edge> + '_ {
        (0..self.vertices.len()).map(|i| self.edge(i))
    }

    /// Whether every interior angle is at most 180° (collinear vertices allowed).
    pub fn is_convex(&self) -> bool {
        is_convex_ccw(&self.vertices)
    }

    /// Radius of the smallest disk about the centroid that contains the polygon.
    pub fn radius_about_centroid_m(&self) -> f64 {
        self.vertices
            .iter()
            .map(|p| (p - self.centroid).norm())
            .fold(0.0, f64::max)
    }

    /// Polar moment of area about the centroid, in m⁴ (multiply by areal density for inertia).
    pub fn polar_moment_about_centroid_m4(&self) -> f64 {
        let n = self.vertices.len();
        let c = self.centroid.coords;
        let mut j = 0.0;
        for i in 0..n {
            let a = self.vertices[i].coords - c;
            let b = self.vertices[(i + 1) % n].coords - c;
            let cr = cross(a, b);
            j += cr * (a.dot(&a) + a.dot(&b) + b.dot(&b));
        }
        j / 12.0
    }

    /// Whether a point lies inside (or on the boundary of) the polygon.
    pub fn contains(&self, p: Point2<f64>) -> bool {
        let n = self.vertices.len();
        let mut inside = false;
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if p.x < x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Distance from a point to the polygon's boundary.
    pub fn distance_to_boundary_m(&self, p: Point2<f64>) -> f64 {
        self.edges()
            .map(|e| {
                let t = ((p - e.start).dot(&e.direction) / e.length_m).clamp(0.0, 1.0);
                (p - e.point_at(t)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Ear-clipping triangulation: indices into [`Self::vertices`], each triangle
    /// counter-clockwise. The first ear in vertex order is clipped, repeatedly; each
    /// vertex's verdict is cached (re-tested only when a neighbour or the vertex that
    /// blocked it goes) and containment tests use a grid, so it is at worst O(n²) and
    /// near-linear on smooth outlines.
    pub fn triangulate(&self) -> Vec<[u32; 3]> {
        decompose::ear_clip(&self.vertices).triangles
    }

    /// Convex pieces whose union is the polygon, exactly (no vertex moved): the polygon
    /// itself when convex, otherwise the Hertel–Mehlhorn merge (parry2d's, step for step)
    /// of the ear-clipping triangulation.
    ///
    /// This is the geometric partition; the physics builds from
    /// [`Self::convex_decomposition`], which also makes the pieces buildable in `f32`.
    pub fn convex_pieces(&self) -> Vec<Vec<Point2<f64>>> {
        decompose::exact_pieces(&self.vertices, self.is_convex()).0
    }

    /// The convex pieces the physics builds this polygon from, with what building them
    /// changed (simplification within [`super::SIMPLIFY_TOLERANCE_M`], `f32` cleaning,
    /// dropped pieces, the area error): see [`ConvexDecomposition`]. Computed on first
    /// use and kept (clones share it), so a world per trial does not redo it.
    pub fn convex_decomposition(&self) -> &ConvexDecomposition {
        self.decomposition.0.get_or_init(|| {
            Arc::new(decompose::collider_decomposition(
                &self.vertices,
                self.area_m2,
                is_convex_ccw,
            ))
        })
    }

    /// The polygon moved by a rigid transform (rotation `angle_rad`, then translation).
    pub fn transformed(&self, angle_rad: f64, translation: Vector2<f64>) -> Polygon {
        let (s, c) = angle_rad.sin_cos();
        let map = |p: &Point2<f64>| Point2::new(c * p.x - s * p.y, s * p.x + c * p.y) + translation;
        Polygon {
            vertices: self.vertices.iter().map(map).collect(),
            area_m2: self.area_m2,
            centroid: map(&self.centroid),
            decomposition: DecompositionCache::default(),
        }
    }
}

/// Whether a counter-clockwise vertex cycle turns left (or goes straight) at every vertex.
fn is_convex_ccw(v: &[Point2<f64>]) -> bool {
    let n = v.len();
    (0..n).all(|i| orient(v[i], v[(i + 1) % n], v[(i + 2) % n]) >= -1e-15)
}

fn centroid_of(v: &[Point2<f64>], area_m2: f64) -> Point2<f64> {
    let n = v.len();
    let mut cx = 0.0;
    let mut cy = 0.0;
    // Shift to the first vertex to limit cancellation far from the origin.
    let o = v[0].coords;
    for i in 0..n {
        let a = v[i].coords - o;
        let b = v[(i + 1) % n].coords - o;
        let cr = cross(a, b);
        cx += (a.x + b.x) * cr;
        cy += (a.y + b.y) * cr;
    }
    Point2::new(cx / (6.0 * area_m2) + o.x, cy / (6.0 * area_m2) + o.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point2<f64> {
        Point2::new(x, y)
    }

    #[test]
    fn clockwise_input_is_normalised() {
        let poly = Polygon::new(vec![p(0., 0.), p(0., 1.), p(1., 1.), p(1., 0.)]).unwrap();
        assert!((poly.area_m2() - 1.0).abs() < 1e-12);
        assert!((poly.centroid() - p(0.5, 0.5)).norm() < 1e-12);
        // Inward normal of the bottom edge points up.
        let e = poly
            .edges()
            .find(|e| e.start.y == 0.0 && e.end.y == 0.0)
            .unwrap();
        assert!(e.inward_normal.y > 0.99);
    }

    #[test]
    fn rejects_bowtie_and_zero_area() {
        let bowtie = Polygon::new(vec![p(0., 0.), p(1., 1.), p(1., 0.), p(0., 1.)]);
        assert!(matches!(bowtie, Err(PolygonError::SelfIntersecting(..))));
        let line = Polygon::new(vec![p(0., 0.), p(1., 0.), p(2., 0.)]);
        assert!(matches!(line, Err(PolygonError::ZeroArea { .. })));
    }

    #[test]
    fn concave_polygon_decomposes_into_convex_pieces_covering_its_area() {
        let l = Polygon::new(vec![
            p(0., 0.),
            p(2., 0.),
            p(2., 1.),
            p(1., 1.),
            p(1., 2.),
            p(0., 2.),
        ])
        .unwrap();
        assert!(!l.is_convex());
        let pieces = l.convex_pieces();
        assert!(pieces.len() >= 2);
        let total: f64 = pieces.iter().map(|piece| signed_area(piece)).sum();
        assert!((total - l.area_m2()).abs() < 1e-6, "{total}");
        for piece in &pieces {
            assert!(Polygon::new(piece.clone()).unwrap().is_convex());
        }
    }
}
