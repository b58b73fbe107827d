//! Convex decomposition of simple polygons: ear clipping, Hertel–Mehlhorn, and the
//! collider decomposition the physics builds from (simplified, checked in `f32`, with
//! its area error stated).
//!
//! # Why a collider decomposition of its own
//! rapier 0.36 and parry2d are `f32`. parry's `SharedShape::convex_polyline` removes
//! every vertex whose two edges turn by less than about 1.5° (it drops a vertex when the
//! dot product of the edge normals exceeds 1 − √ε_f32), so a piece along a smooth run of
//! outline either collapses below three vertices (refused: "degenerate") or silently
//! loses area (measured: 7 % of a 768-vertex blob, 10 % of a 2000-vertex one). Rounding
//! to `f32` can also merge near-duplicate vertices or make a collinear vertex slightly
//! reflex. [`ConvexDecomposition`] therefore
//! 1. simplifies the outline: drops vertices within [`SIMPLIFY_TOLERANCE_M`] of the
//!    chord of their neighbours (collinear runs, near-duplicates, sub-micrometre wiggle),
//!    cheapest first and only where the removal keeps the polygon simple, so the outline
//!    moves by at most the tolerance (Hausdorff) and the area change, at most
//!    2 · tolerance · perimeter, is exact and stated;
//! 2. partitions it into convex pieces (ear clipping, then Hertel–Mehlhorn merging);
//! 3. makes each piece buildable as it is in `f32`: vertices that coincide, are
//!    collinear or reflex after rounding are removed (moving the outline by at most
//!    [`F32_CLEAN_DISTANCE_M`]), and a piece left with no area in `f32` is dropped, its
//!    area stated.
//!
//! The pieces are then built with `convex_polyline_unmodified`, which keeps them as given.
//!
//! # Costs
//! Ear clipping keeps, per vertex, whether it is an ear and otherwise one vertex that
//! blocks it (re-tested only when that vertex goes or a neighbour changes), with a grid
//! over the vertices for the containment tests; Hertel–Mehlhorn looks shared edges up in
//! a hash map. Both give the same result as the straightforward versions (the crate's
//! former ear clipper and parry2d's `hertel_mehlhorn_idx`, checked by the tests).

use std::collections::{BTreeSet, HashMap};

use nalgebra::{Point2, Vector2};

use super::polygon::dist_to_segment;

/// Largest distance the collider's outline may move when the outline is simplified, m
/// (1 µm). Far below the fingertip radius (5 mm), the camera's pixel (0.625 mm) and
/// rapier's own contact tolerances at `length_unit` = 1 cm (allowed penetration 10 µm),
/// and far above `f32` rounding of object coordinates (about 4 nm at 5 cm). It is capped
/// at 1e-4 of the polygon's size, so a tiny polygon is not reshaped.
pub const SIMPLIFY_TOLERANCE_M: f64 = 1e-6;

/// A vertex of a piece closer than this to the chord of its neighbours after rounding to
/// `f32` (or lying on the wrong side of it) is removed from the piece, m (1 nm; capped at
/// 1e-5 of the polygon's size); so is one within [`F32_MIN_EDGE_M`] of its predecessor.
pub const F32_CLEAN_DISTANCE_M: f64 = 1e-9;

/// Shortest edge a piece keeps after rounding to `f32`, m (10 nm, a few `f32` steps at
/// object coordinates of centimetres, where a shorter edge's direction is quantised by
/// the rounding; capped at 1e-4 of the polygon's size).
pub const F32_MIN_EDGE_M: f64 = 1e-8;

/// The convex pieces the physics builds an object from, and what building them cost.
///
/// Area errors are all measured against the polygon's own (`f64`) area; the pieces'
/// area is that of their `f32` vertices, i.e. what parry receives.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexDecomposition {
    /// Convex pieces, counter-clockwise, in the polygon's frame. Each is a subsequence
    /// of the polygon's vertices whose `f32` rounding is strictly convex with edges of at
    /// least [`F32_MIN_EDGE_M`], ready for parry's `convex_polyline_unmodified`.
    pub pieces: Vec<Vec<Point2<f64>>>,
    /// The simplification tolerance used, m (see [`SIMPLIFY_TOLERANCE_M`]).
    pub tolerance_m: f64,
    /// Vertices of the polygon.
    pub polygon_vertices: usize,
    /// Vertices left after the simplification.
    pub simplified_vertices: usize,
    /// Area of the polygon, m².
    pub polygon_area_m2: f64,
    /// Area change of the simplification (simplified − polygon), m², signed.
    pub simplification_area_change_m2: f64,
    /// Vertices removed from pieces because `f32` rounding made them coincident,
    /// collinear or reflex.
    pub f32_removed_vertices: usize,
    /// Pieces dropped because nothing with positive area was left of them in `f32`.
    pub dropped_pieces: usize,
    /// The (`f64`) area of the dropped pieces, m².
    pub dropped_area_m2: f64,
    /// Ears the triangulation had to force because rounding left no clean ear (0 for
    /// every polygon whose ears the exact test finds; a forced ear may overlap).
    pub forced_ears: usize,
    /// Total area of the pieces as the physics receives them (`f32` vertices), m².
    pub pieces_area_m2: f64,
    /// Area centroid of the pieces as the physics receives them, m.
    pub pieces_centroid: Point2<f64>,
}

impl ConvexDecomposition {
    /// Pieces' area minus the polygon's, m² (simplification, `f32` cleaning and rounding,
    /// dropped pieces together).
    pub fn area_error_m2(&self) -> f64 {
        self.pieces_area_m2 - self.polygon_area_m2
    }

    /// [`Self::area_error_m2`] relative to the polygon's area.
    pub fn relative_area_error(&self) -> f64 {
        self.area_error_m2() / self.polygon_area_m2
    }

    /// Whether the collider differs from the polygon by more than `f32` rounding: vertices
    /// were simplified away, pieces dropped or ears forced, or the area is off by more than
    /// 1e-6 relative. (Collinear vertices removed from pieces alone do not count: parry's
    /// `convex_polyline` removed those too.)
    pub fn changed_outline(&self) -> bool {
        self.simplified_vertices != self.polygon_vertices
            || self.dropped_pieces > 0
            || self.forced_ears > 0
            || self.relative_area_error().abs() > 1e-6
    }

    /// One line saying what the collider changed, or `None` when it is the polygon up to
    /// `f32` rounding. For reports; no file names.
    pub fn note(&self) -> Option<String> {
        if !self.changed_outline() {
            return None;
        }
        let mut s = format!(
            "collider: {} convex pieces; outline simplified from {} to {} vertices \
             (within {:.1} µm, area {:+.3e} m²)",
            self.pieces.len(),
            self.polygon_vertices,
            self.simplified_vertices,
            self.tolerance_m * 1e6,
            self.simplification_area_change_m2,
        );
        if self.f32_removed_vertices > 0 {
            s += &format!(
                "; {} vertices removed for f32 rounding",
                self.f32_removed_vertices
            );
        }
        if self.dropped_pieces > 0 {
            s += &format!(
                "; {} piece(s) too thin for f32 dropped ({:.3e} m²)",
                self.dropped_pieces, self.dropped_area_m2
            );
        }
        if self.forced_ears > 0 {
            s += &format!("; {} ear(s) forced", self.forced_ears);
        }
        s += &format!(
            "; collider area error {:+.3e} m² ({:+.2e} relative)",
            self.area_error_m2(),
            self.relative_area_error()
        );
        Some(s)
    }
}

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Orientation of (a, b, c), the crate's formula (>0 counter-clockwise).
fn orient(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>) -> f64 {
    cross(b - a, c - a)
}

/// Signed shoelace area.
pub(crate) fn signed_area(v: &[Point2<f64>]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| {
            let a = v[i];
            let b = v[(i + 1) % n];
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        * 0.5
}

/// Area and area-weighted centroid sum, about `o`, of a polygon.
fn area_and_moment(v: &[Point2<f64>], o: Vector2<f64>) -> (f64, Vector2<f64>) {
    let n = v.len();
    let (mut a2, mut m) = (0.0, Vector2::zeros());
    for i in 0..n {
        let p = v[i].coords - o;
        let q = v[(i + 1) % n].coords - o;
        let cr = cross(p, q);
        a2 += cr;
        m += (p + q) * cr;
    }
    (a2 * 0.5, m / 6.0)
}

fn round_f32(p: Point2<f64>) -> Point2<f64> {
    Point2::new(f64::from(p.x as f32), f64::from(p.y as f32))
}

// ---------------------------------------------------------------------------------------
// A uniform grid over the vertices, for "is any live vertex in this region" queries.

struct Grid {
    min: Point2<f64>,
    inv: Vector2<f64>,
    nx: usize,
    ny: usize,
    /// Cell `k` holds `items[starts[k]..starts[k + 1]]`.
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    fn new(v: &[Point2<f64>]) -> Self {
        let (mut min, mut max) = (v[0], v[0]);
        for p in v {
            min = Point2::new(min.x.min(p.x), min.y.min(p.y));
            max = Point2::new(max.x.max(p.x), max.y.max(p.y));
        }
        let side = ((v.len() as f64).sqrt().ceil() as usize).clamp(1, 1024);
        let ext = max - min;
        let inv = Vector2::new(
            if ext.x > 0.0 {
                side as f64 / ext.x
            } else {
                0.0
            },
            if ext.y > 0.0 {
                side as f64 / ext.y
            } else {
                0.0
            },
        );
        let mut g = Self {
            min,
            inv,
            nx: side,
            ny: side,
            starts: vec![0; side * side + 1],
            items: vec![0; v.len()],
        };
        let cells: Vec<usize> = v.iter().map(|&p| g.cell(p)).collect();
        for &c in &cells {
            g.starts[c + 1] += 1;
        }
        for k in 0..side * side {
            g.starts[k + 1] += g.starts[k];
        }
        let mut fill = g.starts.clone();
        for (i, &c) in cells.iter().enumerate() {
            g.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        g
    }

    fn coord(&self, x: f64, lo: f64, inv: f64, n: usize) -> usize {
        let f = ((x - lo) * inv).floor();
        if f.is_nan() || f < 0.0 {
            0
        } else {
            (f as usize).min(n - 1)
        }
    }

    fn cell(&self, p: Point2<f64>) -> usize {
        self.coord(p.y, self.min.y, self.inv.y, self.ny) * self.nx
            + self.coord(p.x, self.min.x, self.inv.x, self.nx)
    }

    /// Calls `f` on every vertex in cells meeting the box `[lo, hi]`, until it returns true.
    fn any_in_box(&self, lo: Point2<f64>, hi: Point2<f64>, mut f: impl FnMut(u32) -> bool) -> bool {
        let (x0, x1) = (
            self.coord(lo.x, self.min.x, self.inv.x, self.nx),
            self.coord(hi.x, self.min.x, self.inv.x, self.nx),
        );
        let (y0, y1) = (
            self.coord(lo.y, self.min.y, self.inv.y, self.ny),
            self.coord(hi.y, self.min.y, self.inv.y, self.ny),
        );
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                let k = cy * self.nx + cx;
                for &i in &self.items[self.starts[k] as usize..self.starts[k + 1] as usize] {
                    if f(i) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

fn bbox3(a: Point2<f64>, b: Point2<f64>, c: Point2<f64>) -> (Point2<f64>, Point2<f64>) {
    (
        Point2::new(a.x.min(b.x).min(c.x), a.y.min(b.y).min(c.y)),
        Point2::new(a.x.max(b.x).max(c.x), a.y.max(b.y).max(c.y)),
    )
}

// ---------------------------------------------------------------------------------------
// Ear clipping.

/// A triangulation and how it went.
pub(crate) struct Triangulation {
    /// Triangles, counter-clockwise, as vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Ears clipped although the exact test found none (rounding).
    pub forced: usize,
}

#[derive(Clone, Copy, PartialEq)]
enum EarState {
    /// Not convex (or collinear): not an ear until a neighbour changes.
    Reflex,
    /// Convex, but this live vertex lies in its triangle.
    Blocked(u32),
    /// An ear.
    Ear,
}

struct EarClipper<'a> {
    v: &'a [Point2<f64>],
    prev: Vec<u32>,
    next: Vec<u32>,
    alive: Vec<bool>,
    state: Vec<EarState>,
    dependents: Vec<Vec<u32>>,
    ears: BTreeSet<u32>,
    grid: Grid,
    remaining: usize,
    /// Size of the polygon (bounding-box diagonal, at least its largest coordinate), m.
    scale: f64,
}

impl<'a> EarClipper<'a> {
    fn new(v: &'a [Point2<f64>]) -> Self {
        let n = v.len();
        let grid = Grid::new(v);
        let ext = Vector2::new(grid.nx as f64, grid.ny as f64);
        let size = Vector2::new(
            if grid.inv.x > 0.0 {
                ext.x / grid.inv.x
            } else {
                0.0
            },
            if grid.inv.y > 0.0 {
                ext.y / grid.inv.y
            } else {
                0.0
            },
        );
        let scale = size
            .norm()
            .max(grid.min.coords.amax())
            .max(f64::MIN_POSITIVE);
        let mut c = Self {
            v,
            prev: (0..n).map(|i| ((i + n - 1) % n) as u32).collect(),
            next: (0..n).map(|i| ((i + 1) % n) as u32).collect(),
            alive: vec![true; n],
            state: vec![EarState::Reflex; n],
            dependents: vec![Vec::new(); n],
            ears: BTreeSet::new(),
            grid,
            remaining: n,
            scale,
        };
        for i in 0..n as u32 {
            c.evaluate(i);
        }
        c
    }

    fn p(&self, i: u32) -> Point2<f64> {
        self.v[i as usize]
    }

    /// The exact ear test of the former clipper: strictly convex, and no other live
    /// vertex in the closed triangle.
    fn evaluate(&mut self, b: u32) {
        let (a, c) = (self.prev[b as usize], self.next[b as usize]);
        let (pa, pb, pc) = (self.p(a), self.p(b), self.p(c));
        self.ears.remove(&b);
        let st = if orient(pa, pb, pc) <= 0.0 {
            EarState::Reflex
        } else {
            let (lo, hi) = bbox3(pa, pb, pc);
            let mut blocker = None;
            self.grid.any_in_box(lo, hi, |j| {
                let hit = self.alive[j as usize]
                    && j != a
                    && j != b
                    && j != c
                    && orient(pa, pb, self.v[j as usize]) >= 0.0
                    && orient(pb, pc, self.v[j as usize]) >= 0.0
                    && orient(pc, pa, self.v[j as usize]) >= 0.0;
                if hit {
                    blocker = Some(j);
                }
                hit
            });
            match blocker {
                Some(j) => EarState::Blocked(j),
                None => EarState::Ear,
            }
        };
        self.state[b as usize] = st;
        match st {
            EarState::Ear => {
                self.ears.insert(b);
            }
            EarState::Blocked(j) => self.dependents[j as usize].push(b),
            EarState::Reflex => {}
        }
    }

    /// Removes `b` from the outline (clipping its ear or dropping it), re-testing its
    /// neighbours and the vertices it blocked.
    fn remove(&mut self, b: u32) {
        let (a, c) = (self.prev[b as usize], self.next[b as usize]);
        self.next[a as usize] = c;
        self.prev[c as usize] = a;
        self.alive[b as usize] = false;
        self.ears.remove(&b);
        self.remaining -= 1;
        self.evaluate(a);
        self.evaluate(c);
        let deps = std::mem::take(&mut self.dependents[b as usize]);
        for d in deps {
            if self.alive[d as usize] && self.state[d as usize] == EarState::Blocked(b) {
                self.evaluate(d);
            }
        }
    }

    fn triangle(&self, b: u32) -> [u32; 3] {
        [self.prev[b as usize], b, self.next[b as usize]]
    }

    fn live(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.v.len() as u32).filter(|&i| self.alive[i as usize])
    }

    /// When no exact ear is left (rounding can do that to near-degenerate input): a
    /// vertex collinear within rounding is dropped (no area), else the first ear whose
    /// blockers all lie on its triangle's boundary within rounding is clipped, else the
    /// most convex vertex is (forced: its triangle may overlap the rest).
    fn fallback(&self) -> Option<Fallback> {
        for b in self.live() {
            let [a, _, c] = self.triangle(b);
            let (pa, pb, pc) = (self.p(a), self.p(b), self.p(c));
            let (u, w) = (pb - pa, pc - pb);
            let o = orient(pa, pb, pc);
            if o.abs() <= 1e-18 || (o.abs() <= 1e-12 * u.norm() * w.norm() && u.dot(&w) > 0.0) {
                return Some(Fallback::Drop(b));
            }
        }
        let eps = 1e-12 * self.scale;
        for b in self.live() {
            let [a, _, c] = self.triangle(b);
            let (pa, pb, pc) = (self.p(a), self.p(b), self.p(c));
            if orient(pa, pb, pc) <= 0.0 {
                continue;
            }
            let inside = |p: Point2<f64>, s: Point2<f64>, e: Point2<f64>| {
                orient(s, e, p) > eps * (e - s).norm()
            };
            let blocked = self.live().any(|j| {
                let pj = self.p(j);
                j != a
                    && j != b
                    && j != c
                    && inside(pj, pa, pb)
                    && inside(pj, pb, pc)
                    && inside(pj, pc, pa)
            });
            if !blocked {
                return Some(Fallback::Relaxed(b));
            }
        }
        self.live()
            .map(|b| {
                let [a, _, c] = self.triangle(b);
                (b, orient(self.p(a), self.p(b), self.p(c)))
            })
            .filter(|&(_, o)| o > 0.0)
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(b, _)| Fallback::Forced(b))
    }
}

/// What the ear clipper does when no exact ear is left.
enum Fallback {
    /// Drop a collinear vertex.
    Drop(u32),
    /// Clip an ear whose blockers are on its boundary within rounding.
    Relaxed(u32),
    /// Clip the most convex vertex although a vertex is inside its triangle.
    Forced(u32),
}

/// Ear clipping: the first ear in vertex order is clipped, repeatedly (the crate's former
/// O(n³) clipper, made O(n²) at worst by caching each vertex's verdict). Triangles are
/// counter-clockwise for a counter-clockwise input.
pub(crate) fn ear_clip(v: &[Point2<f64>]) -> Triangulation {
    let n = v.len();
    let mut out = Triangulation {
        triangles: Vec::with_capacity(n.saturating_sub(2)),
        forced: 0,
    };
    if n < 3 {
        return out;
    }
    let mut c = EarClipper::new(v);
    while c.remaining > 3 {
        if let Some(&b) = c.ears.first() {
            out.triangles.push(c.triangle(b));
            c.remove(b);
            continue;
        }
        match c.fallback() {
            Some(Fallback::Drop(b)) => c.remove(b),
            Some(Fallback::Relaxed(b)) => {
                out.triangles.push(c.triangle(b));
                c.remove(b);
            }
            Some(Fallback::Forced(b)) => {
                out.triangles.push(c.triangle(b));
                out.forced += 1;
                c.remove(b);
            }
            None => break,
        }
    }
    if c.remaining == 3 {
        let i0 = c.live().next().unwrap_or(0);
        let i1 = c.next[i0 as usize];
        let i2 = c.next[i1 as usize];
        if orient(v[i0 as usize], v[i1 as usize], v[i2 as usize]) > 0.0 {
            out.triangles.push([i0, i1, i2]);
        }
    }
    out
}

// ---------------------------------------------------------------------------------------
// Hertel–Mehlhorn.

/// Parry's corner test: `Cw` when the cross product of (p1 − p2) and (p3 − p2) is positive.
fn corner_is_cw(p1: Point2<f64>, p2: Point2<f64>, p3: Point2<f64>) -> bool {
    cross(p1 - p2, p3 - p2) > 0.0
}

fn edge_key(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

/// Hertel–Mehlhorn merging of a triangulation into convex pieces: parry2d's
/// `hertel_mehlhorn_idx` step for step (same merge order, same output order, its corner
/// test in `f64`), with shared edges found through a hash map instead of a scan.
pub(crate) fn hertel_mehlhorn(v: &[Point2<f64>], tris: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let n = v.len();
    let mut slots: Vec<Vec<u32>> = tris.iter().map(|t| t.to_vec()).collect();
    let mut edges: HashMap<u64, usize> = HashMap::with_capacity(3 * tris.len());
    for (s, t) in tris.iter().enumerate() {
        for k in 0..3 {
            edges.entry(edge_key(t[k], t[(k + 1) % 3])).or_insert(s);
        }
    }
    let mut next = vec![u32::MAX; n];
    let mut prev = vec![u32::MAX; n];
    let mut done = vec![false; n];
    // member[i] = slot + 1 while vertex i is on the polygon being grown (a guard: a
    // triangle whose third vertex is already on it would make it non-simple).
    let mut member = vec![0usize; n];
    let p = |i: u32| v[i as usize];
    let mut i1 = 0;
    while i1 < slots.len() {
        let poly = std::mem::take(&mut slots[i1]);
        let m0 = poly.len();
        for k in 0..m0 {
            next[poly[k] as usize] = poly[(k + 1) % m0];
            prev[poly[(k + 1) % m0] as usize] = poly[k];
            done[poly[k] as usize] = false;
            member[poly[k] as usize] = i1 + 1;
        }
        let mut start = poly[0];
        let mut len = m0;
        'scan: loop {
            let mut s = start;
            // One pass over the current edges; a merge restarts the scan (`'scan`).
            let edges_now = len;
            for _ in 0..edges_now {
                let e = next[s as usize];
                if !done[s as usize] {
                    let partner = edges
                        .get(&edge_key(e, s))
                        .copied()
                        .filter(|&i2| i2 > i1 && i2 < slots.len());
                    if let Some(i2) = partner {
                        let t = &slots[i2];
                        let k = t.iter().position(|&x| x == e).unwrap_or(0);
                        let x = t[(k + 2) % 3];
                        let ok1 = !corner_is_cw(p(x), p(prev[s as usize]), p(s));
                        let ok2 = !corner_is_cw(p(next[e as usize]), p(x), p(e));
                        if ok1 && ok2 && t[(k + 1) % 3] == s && member[x as usize] != i1 + 1 {
                            // Merge: x goes between s and e; the polygon now starts at e.
                            let ps = prev[s as usize];
                            next[s as usize] = x;
                            prev[x as usize] = s;
                            next[x as usize] = e;
                            prev[e as usize] = x;
                            member[x as usize] = i1 + 1;
                            for q in [ps, s, x, e] {
                                done[q as usize] = false;
                            }
                            len += 1;
                            start = e;
                            let tri = [t[0], t[1], t[2]];
                            for kk in 0..3 {
                                let key = edge_key(tri[kk], tri[(kk + 1) % 3]);
                                if edges.get(&key) == Some(&i2) {
                                    edges.remove(&key);
                                }
                            }
                            let last = slots.len() - 1;
                            slots.swap_remove(i2);
                            if i2 != last {
                                let moved = &slots[i2];
                                for kk in 0..moved.len() {
                                    let key = edge_key(moved[kk], moved[(kk + 1) % moved.len()]);
                                    if edges.get(&key) == Some(&last) {
                                        edges.insert(key, i2);
                                    }
                                }
                            }
                            continue 'scan;
                        }
                    }
                    done[s as usize] = true;
                }
                s = e;
            }
            break;
        }
        let mut out = Vec::with_capacity(len);
        let mut s = start;
        for _ in 0..len {
            out.push(s);
            s = next[s as usize];
        }
        slots[i1] = out;
        i1 += 1;
    }
    slots
}

// ---------------------------------------------------------------------------------------
// Simplification.

/// Distance from `p` to the closed triangle (a, b, c) of either orientation (or degenerate).
fn dist_to_triangle(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>, c: Point2<f64>) -> f64 {
    let o = orient(a, b, c);
    if o != 0.0 {
        let s = o.signum();
        if s * orient(a, b, p) >= 0.0 && s * orient(b, c, p) >= 0.0 && s * orient(c, a, p) >= 0.0 {
            return 0.0;
        }
    }
    dist_to_segment(p, a, b)
        .min(dist_to_segment(p, b, c))
        .min(dist_to_segment(p, c, a))
}

/// A removal candidate: the largest distance from the chord that removing `b` would put
/// between the outline and the original vertices it stands for.
struct Candidate {
    cost: f64,
    b: u32,
    stamp: u32,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    /// Reversed, so the max-heap pops the cheapest (then the lowest index) first.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other
            .cost
            .total_cmp(&self.cost)
            .then(other.b.cmp(&self.b))
            .then(other.stamp.cmp(&self.stamp))
    }
}

/// Drops vertices within `tol` of the chord of their neighbours, cheapest first (so
/// collinear and duplicate points go before any corner is touched), where that keeps the
/// polygon simple: every original vertex between two kept ones stays within `tol` of the
/// segment joining them (so the outline moves by at most `tol`, Hausdorff), and no other
/// live vertex lies within `guard` of the triangle a removal cuts off or adds (then the
/// new edge crosses no edge). Returns the kept indices, in order.
fn simplify(v: &[Point2<f64>], tol: f64, guard: f64) -> Vec<u32> {
    let n = v.len();
    let mut prev: Vec<u32> = (0..n).map(|i| ((i + n - 1) % n) as u32).collect();
    let mut next: Vec<u32> = (0..n).map(|i| ((i + 1) % n) as u32).collect();
    let mut alive = vec![true; n];
    let mut stamp = vec![0u32; n];
    // absorbed[u]: original vertices removed from the edge starting at live vertex u.
    let mut absorbed: Vec<Vec<u32>> = vec![Vec::new(); n];
    let grid = Grid::new(v);
    let cost = |b: u32, prev: &[u32], next: &[u32], absorbed: &[Vec<u32>]| {
        let (a, c) = (prev[b as usize], next[b as usize]);
        let (pa, pc) = (v[a as usize], v[c as usize]);
        let mut worst = dist_to_segment(v[b as usize], pa, pc);
        for &q in absorbed[a as usize].iter().chain(&absorbed[b as usize]) {
            if worst > tol {
                break;
            }
            worst = worst.max(dist_to_segment(v[q as usize], pa, pc));
        }
        worst
    };
    let mut heap = std::collections::BinaryHeap::new();
    for b in 0..n as u32 {
        let c = cost(b, &prev, &next, &absorbed);
        if c <= tol {
            heap.push(Candidate {
                cost: c,
                b,
                stamp: 0,
            });
        }
    }
    let mut remaining = n;
    while let Some(Candidate { b, stamp: st, .. }) = heap.pop() {
        if remaining <= 3 {
            break;
        }
        if !alive[b as usize] || st != stamp[b as usize] {
            continue;
        }
        let (a, c) = (prev[b as usize], next[b as usize]);
        let (pa, pb, pc) = (v[a as usize], v[b as usize], v[c as usize]);
        let (lo, hi) = bbox3(pa, pb, pc);
        let g = Vector2::new(guard, guard);
        let blocked = grid.any_in_box(lo - g, hi + g, |j| {
            alive[j as usize]
                && j != a
                && j != b
                && j != c
                && dist_to_triangle(v[j as usize], pa, pb, pc) <= guard
        });
        if blocked {
            continue;
        }
        let mut moved = std::mem::take(&mut absorbed[b as usize]);
        absorbed[a as usize].push(b);
        absorbed[a as usize].append(&mut moved);
        next[a as usize] = c;
        prev[c as usize] = a;
        alive[b as usize] = false;
        remaining -= 1;
        for q in [a, c] {
            stamp[q as usize] += 1;
            let cq = cost(q, &prev, &next, &absorbed);
            if cq <= tol {
                heap.push(Candidate {
                    cost: cq,
                    b: q,
                    stamp: stamp[q as usize],
                });
            }
        }
    }
    (0..n as u32).filter(|&i| alive[i as usize]).collect()
}

// ---------------------------------------------------------------------------------------
// f32 cleaning of a convex piece.

/// Removes the vertices of a convex piece (counter-clockwise) that rounding to `f32`
/// makes coincident (closer than `min_edge` to the previous kept vertex), collinear or
/// reflex (within `min_dist` of, or beyond, the chord of its neighbours). Returns the
/// kept vertices (fewer than three when nothing is left).
fn clean_f32(piece: &[Point2<f64>], min_edge: f64, min_dist: f64) -> Vec<Point2<f64>> {
    let mut pts: Vec<(Point2<f64>, Point2<f64>)> =
        piece.iter().map(|&p| (p, round_f32(p))).collect();
    loop {
        let n = pts.len();
        if n < 3 {
            return pts.into_iter().map(|(p, _)| p).collect();
        }
        let bad = (0..n).find(|&i| {
            let a = pts[(i + n - 1) % n].1;
            let b = pts[i].1;
            let c = pts[(i + 1) % n].1;
            let ac = c - a;
            let l = ac.norm();
            (b - a).norm() < min_edge || l == 0.0 || cross(ac, b - a) / l >= -min_dist
        });
        match bad {
            Some(i) => {
                pts.remove(i);
            }
            None => return pts.into_iter().map(|(p, _)| p).collect(),
        }
    }
}

// ---------------------------------------------------------------------------------------
// The decompositions.

/// Convex pieces tiling a counter-clockwise simple polygon exactly (no vertex moved):
/// the polygon when convex, else Hertel–Mehlhorn over the ear clipping.
pub(crate) fn exact_pieces(v: &[Point2<f64>], convex: bool) -> (Vec<Vec<Point2<f64>>>, usize) {
    if convex {
        return (vec![v.to_vec()], 0);
    }
    let tri = ear_clip(v);
    let pieces = hertel_mehlhorn(v, &tri.triangles)
        .into_iter()
        .map(|piece| piece.iter().map(|&i| v[i as usize]).collect())
        .collect();
    (pieces, tri.forced)
}

/// The collider decomposition of a counter-clockwise simple polygon of area `area_m2`.
pub(crate) fn collider_decomposition(
    v: &[Point2<f64>],
    area_m2: f64,
    is_convex: impl Fn(&[Point2<f64>]) -> bool,
) -> ConvexDecomposition {
    let (mut lo, mut hi) = (v[0], v[0]);
    for p in v {
        lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    let size = (hi - lo).norm();
    let tol = SIMPLIFY_TOLERANCE_M.min(1e-4 * size);
    let kept = simplify(v, tol, 1e-3 * tol);
    let simplified: Vec<Point2<f64>> = kept.iter().map(|&i| v[i as usize]).collect();
    let simplified_area = signed_area(&simplified);
    let (raw, forced) = exact_pieces(&simplified, is_convex(&simplified));
    let mut pieces = Vec::with_capacity(raw.len());
    let (mut f32_removed, mut dropped, mut dropped_area) = (0usize, 0usize, 0.0);
    let o = Vector2::new(f64::from(v[0].x as f32), f64::from(v[0].y as f32));
    let (mut area, mut moment) = (0.0, Vector2::zeros());
    for piece in raw {
        let clean = clean_f32(
            &piece,
            F32_MIN_EDGE_M.min(1e-4 * size),
            F32_CLEAN_DISTANCE_M.min(1e-5 * size),
        );
        let rounded: Vec<Point2<f64>> = clean.iter().map(|&p| round_f32(p)).collect();
        let (a, m) = if clean.len() >= 3 {
            area_and_moment(&rounded, o)
        } else {
            (0.0, Vector2::zeros())
        };
        if clean.len() < 3 || a <= 0.0 {
            dropped += 1;
            dropped_area += signed_area(&piece);
            continue;
        }
        f32_removed += piece.len() - clean.len();
        area += a;
        moment += m;
        pieces.push(clean);
    }
    let centroid = if area > 0.0 {
        Point2::from(o + moment / area)
    } else {
        Point2::from(o)
    };
    ConvexDecomposition {
        pieces,
        tolerance_m: tol,
        polygon_vertices: v.len(),
        simplified_vertices: simplified.len(),
        polygon_area_m2: area_m2,
        simplification_area_change_m2: simplified_area - area_m2,
        f32_removed_vertices: f32_removed,
        dropped_pieces: dropped,
        dropped_area_m2: dropped_area,
        forced_ears: forced,
        pieces_area_m2: area,
        pieces_centroid: centroid,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The crate's former ear clipper, verbatim (O(n³)): the reference for [`ear_clip`].
    fn reference_triangulate(v: &[Point2<f64>]) -> Vec<[u32; 3]> {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        let mut tris = Vec::with_capacity(v.len().saturating_sub(2));
        let mut guard = 0usize;
        while idx.len() > 3 && guard < 10 * v.len() * v.len() {
            guard += 1;
            let m = idx.len();
            let mut clipped = false;
            for k in 0..m {
                let (ia, ib, ic) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
                let (a, b, c) = (v[ia], v[ib], v[ic]);
                let o = orient(a, b, c);
                if o <= 0.0 {
                    continue;
                }
                let blocked = idx.iter().any(|&j| {
                    j != ia
                        && j != ib
                        && j != ic
                        && orient(a, b, v[j]) >= 0.0
                        && orient(b, c, v[j]) >= 0.0
                        && orient(c, a, v[j]) >= 0.0
                });
                if !blocked {
                    tris.push([ia as u32, ib as u32, ic as u32]);
                    idx.remove(k);
                    clipped = true;
                    break;
                }
            }
            if !clipped {
                let m = idx.len();
                if let Some(k) = (0..m).find(|&k| {
                    orient(v[idx[(k + m - 1) % m]], v[idx[k]], v[idx[(k + 1) % m]]).abs() <= 1e-18
                }) {
                    idx.remove(k);
                } else {
                    break;
                }
            }
        }
        if idx.len() == 3 && orient(v[idx[0]], v[idx[1]], v[idx[2]]) > 0.0 {
            tris.push([idx[0] as u32, idx[1] as u32, idx[2] as u32]);
        }
        tris
    }

    fn reference_hm(v: &[Point2<f64>], tris: &[[u32; 3]]) -> Vec<Vec<u32>> {
        let pts: Vec<parry2d::math::Vector> = v
            .iter()
            .map(|p| parry2d::math::Vector::new(p.x as f32, p.y as f32))
            .collect();
        parry2d::transformation::hertel_mehlhorn_idx(&pts, tris)
    }

    struct Lcg(u64);
    impl Lcg {
        fn f(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A star-shaped polygon with integer coordinates (exact in f32 too, so parry's f32
    /// corner test and ours agree), CCW.
    fn integer_star(rng: &mut Lcg, n: usize, spiky: bool) -> Vec<Point2<f64>> {
        let mut v: Vec<Point2<f64>> = Vec::new();
        for k in 0..n {
            let t = (k as f64 + 0.8 * rng.f()) / n as f64 * std::f64::consts::TAU;
            let r = if spiky && k % 2 == 1 {
                60.0 + 20.0 * rng.f()
            } else {
                200.0 + 300.0 * rng.f()
            };
            let p = Point2::new((r * t.cos()).round(), (r * t.sin()).round());
            if v.last() != Some(&p) {
                v.push(p);
            }
        }
        v
    }

    #[test]
    fn ear_clip_and_hertel_mehlhorn_match_the_reference_implementations() {
        let mut rng = Lcg(12);
        let mut checked = 0;
        for case in 0..400 {
            let n = 4 + case % 60;
            let v = integer_star(&mut rng, n, case % 3 == 0);
            let Ok(poly) = crate::geometry::Polygon::new(v) else {
                continue;
            };
            let v = poly.vertices();
            let tris = ear_clip(v);
            let want = reference_triangulate(v);
            assert_eq!(tris.triangles, want, "case {case}");
            assert_eq!(tris.forced, 0);
            assert_eq!(
                hertel_mehlhorn(v, &want),
                reference_hm(v, &want),
                "case {case}"
            );
            checked += 1;
        }
        assert!(checked > 300, "{checked}");
    }

    #[test]
    fn shipped_shapes_decompose_as_before() {
        // The non-convex shipped assets (mm): pieces equal the former triangulation + parry.
        for v in [
            vec![
                (-25., -25.),
                (25., -25.),
                (25., 0.),
                (0., 0.),
                (0., 25.),
                (-25., 25.),
            ],
            vec![
                (-30., -20.),
                (30., -20.),
                (30., 20.),
                (8., 20.),
                (0., 10.),
                (-8., 20.),
                (-30., 20.),
            ],
            vec![
                (-10., -27.),
                (10., -27.),
                (10., 9.),
                (30., 9.),
                (30., 27.),
                (-30., 27.),
                (-30., 9.),
                (-10., 9.),
            ],
        ] {
            let v: Vec<Point2<f64>> = v
                .iter()
                .map(|&(x, y)| Point2::new(x * 1e-3, y * 1e-3))
                .collect();
            let poly = crate::geometry::Polygon::new(v).unwrap();
            let v = poly.vertices();
            let want_tris = reference_triangulate(v);
            assert_eq!(poly.triangulate(), want_tris);
            let want: Vec<Vec<Point2<f64>>> = reference_hm(v, &want_tris)
                .into_iter()
                .map(|p| p.iter().map(|&i| v[i as usize]).collect())
                .collect();
            assert_eq!(poly.convex_pieces(), want);
            // The collider pieces are what parry's convex_polyline kept of them before
            // (collinear vertices removed), as f32.
            let d = poly.convex_decomposition();
            assert!(!d.changed_outline(), "{:?}", d.note());
            assert_eq!(d.pieces.len(), want.len());
            for (got, w) in d.pieces.iter().zip(&want) {
                let pts = w
                    .iter()
                    .map(|p| parry2d::math::Vector::new(p.x as f32, p.y as f32));
                let before =
                    parry2d::shape::ConvexPolygon::from_convex_polyline(pts.collect()).unwrap();
                let got: Vec<parry2d::math::Vector> = got
                    .iter()
                    .map(|p| parry2d::math::Vector::new(p.x as f32, p.y as f32))
                    .collect();
                assert_eq!(got, before.points());
            }
        }
    }

    #[test]
    fn simplification_moves_the_outline_within_tolerance_and_keeps_corners() {
        // A square with 50 collinear points per side and near-duplicates at the corners.
        let mut v = Vec::new();
        let corners = [(0.0, 0.0), (0.04, 0.0), (0.04, 0.04), (0.0, 0.04)];
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            for i in 0..50 {
                let t = i as f64 / 50.0;
                v.push(Point2::new(a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
            }
            // A near-duplicate 4 nm before the corner.
            v.push(Point2::new(
                b.0 - (b.0 - a.0) * 1e-7,
                b.1 - (b.1 - a.1) * 1e-7,
            ));
        }
        let kept = simplify(&v, 1e-6, 1e-9);
        assert_eq!(kept.len(), 4, "{kept:?}");
        let poly = crate::geometry::Polygon::new(v).unwrap();
        let d = poly.convex_decomposition();
        assert_eq!(d.pieces.len(), 1);
        assert_eq!(d.pieces[0].len(), 4);
        assert!(d.relative_area_error().abs() < 1e-7, "{:?}", d.note());
    }

    #[test]
    fn a_thin_gap_is_not_simplified_shut() {
        // Two prongs 0.5 µm apart: removing the gap's vertices would make it non-simple.
        let v = vec![
            Point2::new(0.0, 0.0),
            Point2::new(0.02, 0.0),
            Point2::new(0.02, 0.01),
            Point2::new(0.010_000_5, 0.01),
            Point2::new(0.010_000_5, 0.000_000_5),
            Point2::new(0.01, 0.000_000_5),
            Point2::new(0.01, 0.01),
            Point2::new(0.0, 0.01),
        ];
        let poly = crate::geometry::Polygon::new(v).unwrap();
        let d = poly.convex_decomposition();
        let simplified: Vec<Point2<f64>> =
            simplify(poly.vertices(), d.tolerance_m, 1e-3 * d.tolerance_m)
                .iter()
                .map(|&i| poly.vertices()[i as usize])
                .collect();
        assert!(crate::geometry::Polygon::new(simplified).is_ok());
        // The outline moved by at most the tolerance: the area by at most 2·tol·perimeter.
        let perimeter: f64 = poly.edges().map(|e| e.length_m).sum();
        assert!(
            d.simplification_area_change_m2.abs() <= 2.0 * d.tolerance_m * perimeter,
            "{:?}",
            d.note()
        );
    }
}
