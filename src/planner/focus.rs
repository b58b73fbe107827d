//! The focus region and its Chebyshev ball (seed Table 1: F and R).
//!
//! For a force-closure triple, every certifying pattern of the geometric test
//! gives a convex focus region (three sectors, one per contact). The focus
//! point F is the Chebyshev centre of the best such region, restricted to a
//! square window around the centre of mass (focus regions can be unbounded
//! when forces are nearly parallel), and R is the radius of that largest
//! inscribed ball: how far F may wander before some contact's line of action
//! leaves its cone.
//!
//! The Chebyshev LP `max r s.t. n_k·x − r ≥ b_k` is solved exactly: the region
//! is clipped into a polygon (dropping redundant constraints), and because the
//! LP is bounded with a pointed feasible set its optimum is a vertex, fixed by
//! three active edge lines; with the handful of edges here, trying every
//! triple costs less than setting up an interior-point solve.
//! [`chebyshev_clarabel`] solves the same LP with clarabel for the tests.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use nalgebra::{Point2, Vector2};
use serde::Serialize;
use thiserror::Error;

use super::closure::{
    FocusPattern, GeometricClosure, pattern_from_bits, pattern_sectors, sector_halfplanes,
};
use super::contact::PreparedContact;
use super::serde_util::ser_point;

/// A closed half-plane {x : normal·x ≥ offset}, unit normal pointing inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// Unit inner normal.
    pub normal: Vector2<f64>,
    /// Offset: the signed distance of x from the boundary line is normal·x − offset.
    pub offset: f64,
}

impl HalfPlane {
    /// From a (not necessarily unit) normal and offset; `None` for a zero normal.
    pub fn new(normal: Vector2<f64>, offset: f64) -> Option<Self> {
        let n = normal.norm();
        (n > 0.0 && n.is_finite()).then(|| Self {
            normal: normal / n,
            offset: offset / n,
        })
    }

    /// Signed distance of `x` from the boundary (positive inside).
    #[inline]
    pub fn distance(&self, x: Vector2<f64>) -> f64 {
        self.normal.dot(&x) - self.offset
    }
}

/// A largest inscribed ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChebyshevBall {
    /// Centre.
    pub centre: Vector2<f64>,
    /// Radius.
    pub radius: f64,
}

/// Most half-planes a focus piece has: six from the sectors, four from the window.
pub const MAX_PIECE_PLANES: usize = 10;

/// The half-planes bounding one focus region (one certifying pattern),
/// including the window, in normalised coordinates ((x − com)/ρ).
#[derive(Debug, Clone, Copy)]
pub struct FocusPiece {
    /// The certifying pattern.
    pub pattern: FocusPattern,
    planes: [HalfPlane; MAX_PIECE_PLANES],
    len: usize,
}

impl FocusPiece {
    /// The bounding half-planes.
    pub fn planes(&self) -> &[HalfPlane] {
        &self.planes[..self.len]
    }
}

/// The focus pieces of a geometric result, each clipped to the square window
/// |x|, |y| ≤ `window` (normalised units).
pub fn focus_pieces<'a>(
    c: &'a [PreparedContact; 3],
    g: &GeometricClosure,
    window: f64,
) -> impl Iterator<Item = FocusPiece> + 'a {
    let certified = g.certified;
    let collinear = g.collinear;
    (0u8..16)
        .filter(move |b| certified & (1 << b) != 0)
        .filter_map(move |bits| {
            let sectors = pattern_sectors(c, bits, collinear)?;
            let mut planes = [HalfPlane {
                normal: Vector2::zeros(),
                offset: 0.0,
            }; MAX_PIECE_PLANES];
            let mut len = 0;
            for (i, s) in sectors.iter().enumerate() {
                for h in sector_halfplanes(c[i].p, s) {
                    planes[len] = HalfPlane::new(h.a, h.b)?;
                    len += 1;
                }
            }
            for n in [
                Vector2::new(1.0, 0.0),
                Vector2::new(-1.0, 0.0),
                Vector2::new(0.0, 1.0),
                Vector2::new(0.0, -1.0),
            ] {
                planes[len] = HalfPlane {
                    normal: n,
                    offset: -window,
                };
                len += 1;
            }
            Some(FocusPiece {
                pattern: pattern_from_bits(bits, collinear),
                planes,
                len,
            })
        })
}

/// Most half-planes [`chebyshev_exact`] accepts (each clip adds at most one vertex).
pub const MAX_EXACT_PLANES: usize = 32;
const MAX_POLY: usize = 4 + MAX_EXACT_PLANES;
const UNBOUNDED: u8 = u8::MAX;

/// Buffers of [`piece_chebyshev`], reused from call to call (so that a call
/// neither allocates nor clears them).
pub(crate) struct ClipScratch {
    polys: [ClipPoly; 2],
    dist: [f64; MAX_POLY],
}

impl ClipScratch {
    /// Empty buffers.
    pub(crate) fn new() -> Self {
        let empty = || ClipPoly {
            pts: [Vector2::zeros(); MAX_POLY],
            label: [UNBOUNDED; MAX_POLY],
            n: 0,
        };
        Self {
            polys: [empty(), empty()],
            dist: [0.0; MAX_POLY],
        }
    }
}

/// A convex polygon with, for each vertex, the index of the half-plane on
/// which the edge to the next vertex lies.
struct ClipPoly {
    pts: [Vector2<f64>; MAX_POLY],
    label: [u8; MAX_POLY],
    n: usize,
}

fn clip(poly: &ClipPoly, h: &HalfPlane, id: u8, out: &mut ClipPoly) {
    out.n = 0;
    let n = poly.n;
    let push = |p: Vector2<f64>, l: u8, out: &mut ClipPoly| {
        if out.n < MAX_POLY {
            out.pts[out.n] = p;
            out.label[out.n] = l;
            out.n += 1;
        }
    };
    for k in 0..n {
        let p = poly.pts[k];
        let q = poly.pts[(k + 1) % n];
        let l = poly.label[k];
        let dp = h.distance(p);
        let dq = h.distance(q);
        if dp >= 0.0 {
            push(p, l, out);
            if dq < 0.0 {
                let t = dp / (dp - dq);
                push(p + (q - p) * t, id, out);
            }
        } else if dq >= 0.0 {
            let t = dp / (dp - dq);
            push(p + (q - p) * t, l, out);
        }
    }
}

/// Exact Chebyshev ball of the intersection of at most [`MAX_EXACT_PLANES`]
/// half-planes; `None` when the intersection is empty, has no interior, is
/// unbounded, or there are too many planes.
pub fn chebyshev_exact(planes: &[HalfPlane]) -> Option<ChebyshevBall> {
    if planes.len() > MAX_EXACT_PLANES {
        return None;
    }
    // Start from a box far larger than any focus window; an edge of it that
    // survives means the region is unbounded.
    chebyshev_from_square(planes, 1e9, [UNBOUNDED; 4], planes.len())
}

/// Clips the square |x|, |y| ≤ `half` (edge labels bottom, right, top, left)
/// by the first `clip_count` planes, then solves the Chebyshev LP on the
/// polygon's edge lines by trying every triple.
fn chebyshev_from_square(
    planes: &[HalfPlane],
    half: f64,
    square_labels: [u8; 4],
    clip_count: usize,
) -> Option<ChebyshevBall> {
    let mut a = ClipPoly {
        pts: [Vector2::zeros(); MAX_POLY],
        label: [UNBOUNDED; MAX_POLY],
        n: 4,
    };
    a.pts[0] = Vector2::new(-half, -half);
    a.pts[1] = Vector2::new(half, -half);
    a.pts[2] = Vector2::new(half, half);
    a.pts[3] = Vector2::new(-half, half);
    a.label[..4].copy_from_slice(&square_labels);
    let mut b = ClipPoly {
        pts: [Vector2::zeros(); MAX_POLY],
        label: [UNBOUNDED; MAX_POLY],
        n: 0,
    };
    for (i, h) in planes[..clip_count].iter().enumerate() {
        clip(&a, h, i as u8, &mut b);
        std::mem::swap(&mut a, &mut b);
        if a.n < 3 {
            return None;
        }
    }
    // Distinct supporting lines of the polygon's edges.
    let mut lines = [0u8; MAX_POLY];
    let mut m = 0;
    for k in 0..a.n {
        let l = a.label[k];
        if l == UNBOUNDED {
            return None;
        }
        let e = a.pts[(k + 1) % a.n] - a.pts[k];
        if e.norm_squared() == 0.0 || lines[..m].contains(&l) {
            continue;
        }
        lines[m] = l;
        m += 1;
    }
    if m < 3 {
        return None;
    }
    let mut best: Option<ChebyshevBall> = None;
    for i in 0..m {
        for j in (i + 1)..m {
            for k in (j + 1)..m {
                let (p, q, r) = (
                    &planes[lines[i] as usize],
                    &planes[lines[j] as usize],
                    &planes[lines[k] as usize],
                );
                let Some((x, rad)) = equidistant(p, q, r) else {
                    continue;
                };
                if rad <= 0.0 || best.is_some_and(|b| rad <= b.radius) {
                    continue;
                }
                let tol = 1e-12 * (1.0 + x.norm());
                if lines[..m]
                    .iter()
                    .all(|&l| planes[l as usize].distance(x) >= rad - tol)
                {
                    best = Some(ChebyshevBall {
                        centre: x,
                        radius: rad,
                    });
                }
            }
        }
    }
    best
}

/// [`FocusPiece::chebyshev`] of a piece with all [`MAX_PIECE_PLANES`] planes (six
/// from the sectors, then the window's four), with the same result bit for bit and
/// less work: a vertex's distance from a clipping line is computed once instead of
/// twice, a line that keeps every vertex is not clipped with (that clip would copy
/// the polygon), one that keeps none ends the search (that clip would leave no
/// polygon), and a Chebyshev candidate's centre is computed only when its radius
/// could win (each value still comes from the same operations on the same
/// operands as in `equidistant`).
pub(crate) fn piece_chebyshev(
    planes: &[HalfPlane; MAX_PIECE_PLANES],
    scratch: &mut ClipScratch,
) -> Option<ChebyshevBall> {
    const N: usize = MAX_PIECE_PLANES;
    let half = -planes[N - 4].offset;
    let [a, b] = &mut scratch.polys;
    let (mut a, mut b) = (a, b);
    a.n = 4;
    a.pts[0] = Vector2::new(-half, -half);
    a.pts[1] = Vector2::new(half, -half);
    a.pts[2] = Vector2::new(half, half);
    a.pts[3] = Vector2::new(-half, half);
    a.label[..4].copy_from_slice(&[N - 2, N - 3, N - 1, N - 4].map(|i| i as u8));
    let dist = &mut scratch.dist;
    for (id, h) in planes[..N - 4].iter().enumerate() {
        let n = a.n;
        let (pts, labels, dist) = (&a.pts[..n], &a.label[..n], &mut dist[..n]);
        let (mut inside, mut outside) = (0usize, 0usize);
        for (d, p) in dist.iter_mut().zip(pts) {
            *d = h.distance(*p);
            inside += (*d >= 0.0) as usize;
            outside += (*d < 0.0) as usize;
        }
        if inside == n {
            continue; // the clip would copy the polygon
        }
        if outside == n {
            return None; // … or leave nothing of it
        }
        let mut m = 0;
        macro_rules! push {
            ($p:expr, $l:expr) => {
                if m < MAX_POLY {
                    b.pts[m] = $p;
                    b.label[m] = $l;
                    m += 1;
                }
            };
        }
        for k in 0..n {
            let next = if k + 1 < n { k + 1 } else { 0 };
            let (p, q, l) = (pts[k], pts[next], labels[k]);
            let (dp, dq) = (dist[k], dist[next]);
            if dp >= 0.0 {
                push!(p, l);
                if dq < 0.0 {
                    let t = dp / (dp - dq);
                    push!(p + (q - p) * t, id as u8);
                }
            } else if dq >= 0.0 {
                let t = dp / (dp - dq);
                push!(p + (q - p) * t, l);
            }
        }
        b.n = m;
        std::mem::swap(&mut a, &mut b);
        if a.n < 3 {
            return None;
        }
    }
    let mut lines = [0u8; MAX_POLY];
    let mut m = 0;
    for k in 0..a.n {
        let l = a.label[k];
        if l == UNBOUNDED {
            return None;
        }
        let e = a.pts[(k + 1) % a.n] - a.pts[k];
        if e.norm_squared() == 0.0 || lines[..m].contains(&l) {
            continue;
        }
        lines[m] = l;
        m += 1;
    }
    if m < 3 {
        return None;
    }
    // At most one line per plane.
    let pl: [HalfPlane; MAX_PIECE_PLANES] =
        std::array::from_fn(|i| planes[lines[i.min(m - 1)] as usize]);
    let mut best: Option<ChebyshevBall> = None;
    for i in 0..m {
        let p = &pl[i];
        for j in (i + 1)..m {
            let q = &pl[j];
            for r in &pl[(j + 1)..m] {
                // `equidistant`'s determinants (rows (n_x, n_y, −1) of p, q, r;
                // right-hand sides the offsets), expanded along the first row as
                // `det3` expands them, each 2×2 minor as it forms it (a product
                // with the −1 entry is an exact negation).
                let minor_y = -q.normal.y - -r.normal.y;
                let minor_x = -q.normal.x - -r.normal.x;
                let minor_xy = q.normal.x * r.normal.y - q.normal.y * r.normal.x;
                let d = (p.normal.x * minor_y - p.normal.y * minor_x) + -minor_xy;
                if d.abs() < 1e-14 {
                    continue;
                }
                let minor_yo = q.normal.y * r.offset - q.offset * r.normal.y;
                let minor_xo = q.normal.x * r.offset - q.offset * r.normal.x;
                let rad =
                    ((p.normal.x * minor_yo - p.normal.y * minor_xo) + p.offset * minor_xy) / d;
                if rad <= 0.0 || best.is_some_and(|b| rad <= b.radius) {
                    continue;
                }
                let minor_o = -q.offset - -r.offset;
                let minor_oy = q.offset * r.normal.y - q.normal.y * r.offset;
                let x = Vector2::new(
                    ((p.offset * minor_y - p.normal.y * minor_o) + -minor_oy) / d,
                    ((p.normal.x * minor_o - p.offset * minor_x) + -minor_xo) / d,
                );
                let tol = 1e-12 * (1.0 + x.norm());
                if pl[..m].iter().all(|h| h.distance(x) >= rad - tol) {
                    best = Some(ChebyshevBall {
                        centre: x,
                        radius: rad,
                    });
                }
            }
        }
    }
    best
}

impl FocusPiece {
    /// The exact Chebyshev ball of the piece (as [`chebyshev_exact`] on
    /// [`Self::planes`], but clipping starts from the window square).
    pub fn chebyshev(&self) -> Option<ChebyshevBall> {
        let n = self.len;
        // Window planes are the last four: x ≥ −W, x ≤ W, y ≥ −W, y ≤ W.
        let half = -self.planes[n - 4].offset;
        let labels = [n - 2, n - 3, n - 1, n - 4].map(|i| i as u8);
        chebyshev_from_square(&self.planes[..n], half, labels, n - 4)
    }
}

/// The point at equal signed distance r from three lines: n_i·x − r = b_i.
#[inline]
fn equidistant(p: &HalfPlane, q: &HalfPlane, r: &HalfPlane) -> Option<(Vector2<f64>, f64)> {
    // Rows (n_x, n_y, −1); solve by Cramer's rule.
    let m = [
        [p.normal.x, p.normal.y, -1.0],
        [q.normal.x, q.normal.y, -1.0],
        [r.normal.x, r.normal.y, -1.0],
    ];
    let rhs = [p.offset, q.offset, r.offset];
    let det3 = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det3(&m);
    if d.abs() < 1e-14 {
        return None;
    }
    let mut sol = [0.0; 3];
    for (col, s) in sol.iter_mut().enumerate() {
        let mut mc = m;
        for row in 0..3 {
            mc[row][col] = rhs[row];
        }
        *s = det3(&mc) / d;
    }
    Some((Vector2::new(sol[0], sol[1]), sol[2]))
}

/// Why clarabel did not produce a Chebyshev ball.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LpError {
    /// The solver could not be set up.
    #[error("clarabel setup failed: {0}")]
    Setup(String),
    /// The solver stopped without a solution.
    #[error("clarabel stopped with status {0}")]
    Status(String),
}

/// The Chebyshev ball by clarabel's interior-point LP (for cross-checking
/// [`chebyshev_exact`]). `Ok(None)` when the region is empty or unbounded.
pub fn chebyshev_clarabel(planes: &[HalfPlane]) -> Result<Option<ChebyshevBall>, LpError> {
    // Variables (x, y, r); minimise −r subject to −n·x + r ≤ −b (cone: s ≥ 0).
    let m = planes.len();
    let (mut ri, mut ci, mut v) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::with_capacity(m);
    for (k, h) in planes.iter().enumerate() {
        for (col, val) in [(0, -h.normal.x), (1, -h.normal.y), (2, 1.0)] {
            ri.push(k);
            ci.push(col);
            v.push(val);
        }
        b.push(-h.offset);
    }
    let a = CscMatrix::new_from_triplets(m, 3, ri, ci, v);
    let p = CscMatrix::zeros((3, 3));
    let q = [0.0, 0.0, -1.0];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .build()
        .map_err(|e| LpError::Setup(e.to_string()))?;
    let cones = [NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| LpError::Setup(format!("{e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            Ok((x[2] > 0.0).then(|| ChebyshevBall {
                centre: Vector2::new(x[0], x[1]),
                radius: x[2],
            }))
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Ok(None),
        s => Err(LpError::Status(format!("{s:?}"))),
    }
}

/// The focus point F and its ball, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Focus {
    /// F: the Chebyshev centre of the best focus region, metres.
    #[serde(serialize_with = "ser_point")]
    pub point: Point2<f64>,
    /// R: radius of the largest ball about F inside that region, metres.
    pub radius_m: f64,
    /// d = |F − com|, metres.
    pub offset_m: f64,
    /// Which focus pattern the region belongs to.
    pub pattern: FocusPattern,
}

/// The focus of a force-closure triple. When the seed's own case certifies
/// (a focus in front of all three contacts, inside their triangle: the
/// intersection of the forward friction cones, always bounded), F and R come
/// from that region, as in the seed. Otherwise from the certifying region with
/// the largest R inside the window (such regions may be unbounded, and their
/// R then depends on the window). `None` if no focus region reaches into the window.
pub fn best_focus(
    c: &[PreparedContact; 3],
    g: &GeometricClosure,
    com: Point2<f64>,
    rho_m: f64,
    window_rho: f64,
) -> Option<Focus> {
    let mut best: Option<(ChebyshevBall, FocusPattern)> = None;
    let forward_only = g.forward_focus();
    for piece in focus_pieces(c, g, window_rho) {
        let is_forward =
            piece.pattern.behind == [false; 3] && piece.pattern.barycentric_sign.is_some();
        if forward_only && !is_forward {
            continue;
        }
        if let Some(ball) = piece.chebyshev()
            && best.is_none_or(|(b, _)| ball.radius > b.radius)
        {
            best = Some((ball, piece.pattern));
        }
    }
    best.map(|(ball, pattern)| {
        let point = com + ball.centre * rho_m;
        Focus {
            point,
            radius_m: ball.radius * rho_m,
            offset_m: ball.centre.norm() * rho_m,
            pattern,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::closure::force_closure_geometric;
    use crate::planner::testkit::{
        random_boundary_contact, random_convex_polygon, random_star_polygon,
    };
    use crate::rng::SplitMix64;
    use proptest::prelude::*;

    fn same(a: Option<ChebyshevBall>, b: Option<ChebyshevBall>) -> bool {
        match (a, b) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                a.radius.to_bits() == b.radius.to_bits()
                    && a.centre.x.to_bits() == b.centre.x.to_bits()
                    && a.centre.y.to_bits() == b.centre.y.to_bits()
            }
            _ => false,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 4096, ..ProptestConfig::default() })]

        /// Focus pieces of random triples, and the same planes perturbed to
        /// near-degenerate ones (repeated, parallel, axis-aligned, through the
        /// window's corners).
        #[test]
        fn the_fast_chebyshev_ball_is_the_pieces_bit_for_bit(
            seed in any::<u64>(),
            window in prop_oneof![Just(2.0f64), 0.01..10.0f64],
            edits in prop::collection::vec((0usize..6, 0usize..10, 0usize..4), 0..3),
        ) {
            let mut rng = SplitMix64::new(seed);
            let nv = rng.below(9);
            let poly = if rng.below(2) == 0 {
                random_convex_polygon(&mut rng, 3 + nv, 0.05)
            } else {
                random_star_polygon(&mut rng, 4 + nv, 0.05, 0.3)
            };
            let (com, rho) = (poly.centroid(), poly.radius_about_centroid_m());
            let alpha = rng.uniform(1.0, 70.0).to_radians();
            let mut pieces = 0;
            let mut scratch = ClipScratch::new();
            for _ in 0..16 {
            let t = [0, 1, 2].map(|_| {
                let c = random_boundary_contact(&mut rng, &poly, 1e-3).1;
                PreparedContact::with_alpha(&c, com, rho, alpha)
            });
            let g = force_closure_geometric(&t);
            for piece in focus_pieces(&t, &g, window) {
                pieces += 1;
                let mut planes: [HalfPlane; MAX_PIECE_PLANES] = piece.planes().try_into().unwrap();
                prop_assert!(same(piece_chebyshev(&planes, &mut scratch), piece.chebyshev()));
                for &(i, j, how) in &edits {
                    planes[i] = match how {
                        0 => planes[j],
                        1 => HalfPlane { normal: -planes[j].normal, offset: -planes[j].offset - 1e-3 },
                        2 => HalfPlane { normal: Vector2::new(1.0, 0.0), offset: planes[j].offset },
                        _ => HalfPlane { normal: Vector2::new(0.5f64.sqrt(), 0.5f64.sqrt()), offset: -window },
                    };
                }
                let edited = FocusPiece { pattern: piece.pattern, planes, len: MAX_PIECE_PLANES };
                prop_assert!(same(piece_chebyshev(&planes, &mut scratch), edited.chebyshev()));
            }
            }
            prop_assert!(pieces < 1000);
        }
    }
}
