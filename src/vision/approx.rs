//! Polygonal approximation of a closed sub-pixel contour.
//!
//! Two modes find the *breakpoints* (contour points where the polygon bends):
//! - **split-and-merge** (default; Pavlidis & Horowitz 1974, the linking /
//!   merging family the seed cites via Rosin 1997): start from a
//!   Douglas–Peucker split, then repeat until stable: merge neighbouring
//!   segments whose joint least-squares line still fits within the tolerance,
//!   move each breakpoint locally to minimise the two fits' squared residuals,
//!   and split any segment whose fitted line misses a point by more than the
//!   tolerance;
//! - **Douglas–Peucker** on the closed curve (Ramer 1972; Douglas & Peucker 1973).
//!
//! Then the vertices are *refined*: each segment gets a total-least-squares
//! line through its points away from the corners (corners are rounded by the
//! pixel grid and by blur), and each vertex is the intersection of its two
//! adjacent lines. This is what brings vertices to sub-pixel accuracy: a line
//! through dozens of sub-pixel points is far better located than any single
//! contour point near a corner. Finally, neighbouring segments whose lines
//! turn by less than a minimum angle are merged (they are one straight edge).

use nalgebra::{Point2, Vector2};

/// A fitted line: a point on it, unit direction along the contour, fit quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Line {
    pub point: Point2<f64>,
    pub dir: Vector2<f64>,
    /// Root-mean-square perpendicular residual, pixels.
    pub rms_px: f64,
    /// Points used.
    pub count: usize,
    /// Points left after trimming the corners (0 when the segment was too short to trim).
    pub support: usize,
}

/// Streaming second-moment accumulator for total-least-squares line fits.
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
}

impl Moments {
    #[inline]
    fn add(&mut self, p: Point2<f64>, origin: Point2<f64>) {
        let (x, y) = (p.x - origin.x, p.y - origin.y);
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
    }

    fn sub(&self, o: &Moments) -> Moments {
        Moments {
            n: self.n - o.n,
            sx: self.sx - o.sx,
            sy: self.sy - o.sy,
            sxx: self.sxx - o.sxx,
            sxy: self.sxy - o.sxy,
            syy: self.syy - o.syy,
        }
    }

    /// Central second moments (a = Sxx, b = Sxy, c = Syy) about the mean.
    #[inline]
    fn central(&self) -> (f64, f64, f64, f64, f64) {
        let (mx, my) = (self.sx / self.n, self.sy / self.n);
        let a = self.sxx - self.n * mx * mx;
        let b = self.sxy - self.n * mx * my;
        let c = self.syy - self.n * my * my;
        (mx, my, a, b, c)
    }

    /// Sum of squared perpendicular residuals of the TLS line (its smallest
    /// scatter eigenvalue); no line needs to be built.
    #[inline]
    fn sse(&self) -> f64 {
        if self.n < 2.0 {
            return 0.0;
        }
        let (_, _, a, b, c) = self.central();
        (0.5 * (a + c) - (0.25 * (a - c) * (a - c) + b * b).sqrt()).max(0.0)
    }

    /// The TLS line; `along` orients the direction (the contour's travel).
    fn line(&self, origin: Point2<f64>, along: Vector2<f64>) -> Option<Line> {
        if self.n < 2.0 {
            return None;
        }
        let (mx, my, a, b, c) = self.central();
        if a + c <= 1e-18 {
            return None;
        }
        let root = (0.25 * (a - c) * (a - c) + b * b).sqrt();
        let half = 0.5 * (a + c);
        let lambda_max = half + root;
        // Major eigenvector of [[a, b], [b, c]]: take the better conditioned of
        // its two expressions (no trigonometry on this hot path).
        let v1 = Vector2::new(b, lambda_max - a);
        let v2 = Vector2::new(lambda_max - c, b);
        let v = if v1.norm_squared() >= v2.norm_squared() {
            v1
        } else {
            v2
        };
        let mut dir = v.try_normalize(1e-300).unwrap_or(Vector2::x());
        if dir.dot(&along) < 0.0 {
            dir = -dir;
        }
        let lambda_min = (half - root).max(0.0);
        Some(Line {
            point: Point2::new(mx + origin.x, my + origin.y),
            dir,
            rms_px: (lambda_min / self.n).sqrt(),
            count: self.n as usize,
            support: self.n as usize,
        })
    }
}

/// How breakpoints are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ApproxMode {
    /// Split-and-merge with breakpoint adjustment (default).
    #[default]
    SplitMerge,
    /// Plain Douglas–Peucker on the closed contour.
    DouglasPeucker,
}

/// Approximation buffers, reused frame to frame.
#[derive(Debug, Default)]
pub(crate) struct Approximator {
    /// Prefix moments over the doubled contour (so cyclic ranges are contiguous).
    prefix: Vec<Moments>,
    origin: Point2<f64>,
    stack: Vec<(usize, usize)>,
    scratch: Vec<usize>,
    previous: Vec<usize>,
    /// Breakpoint indices into the contour, increasing.
    pub breaks: Vec<usize>,
    /// Refined vertices and the fitted line of the segment leaving each vertex.
    pub vertices: Vec<Point2<f64>>,
    pub lines: Vec<Line>,
}

fn dist_to_chord(p: Point2<f64>, a: Point2<f64>, b: Point2<f64>) -> f64 {
    let d = b - a;
    let len = d.norm();
    if len < 1e-12 {
        return (p - a).norm();
    }
    ((p - a).perp(&d) / len).abs()
}

fn intersect(l1: &Line, l2: &Line) -> Option<Point2<f64>> {
    let denom = l1.dir.perp(&l2.dir);
    if denom.abs() < 1e-9 {
        return None;
    }
    let t = (l2.point - l1.point).perp(&l2.dir) / denom;
    Some(l1.point + l1.dir * t)
}

fn project(l: &Line, p: Point2<f64>) -> Point2<f64> {
    l.point + l.dir * (p - l.point).dot(&l.dir)
}

/// Tunables of the approximation (validated by the caller).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ApproxSettings {
    pub mode: ApproxMode,
    pub tolerance_px: f64,
    pub min_turn_rad: f64,
    pub min_segment_px: f64,
    pub corner_trim_px: f64,
    pub refine: bool,
}

/// Where the smallest of cyclically ordered breakpoints (taken mod n) sits:
/// rotating left by it restores increasing order.
fn order_shift(breaks: &[usize]) -> usize {
    (0..breaks.len()).min_by_key(|&k| breaks[k]).unwrap_or(0)
}

impl Approximator {
    /// Prefix moments over the contour repeated three times, so that every
    /// cyclic range used below is a contiguous slice.
    fn build_prefix(&mut self, pts: &[Point2<f64>]) {
        let n = pts.len();
        self.origin = pts[0];
        self.prefix.clear();
        let mut m = Moments::default();
        self.prefix.push(m);
        for k in 0..3 * n {
            m.add(pts[k % n], self.origin);
            self.prefix.push(m);
        }
    }

    /// TLS line over contour indices `i..=j` (unwrapped, `i <= j < 3n`).
    fn fit(&self, pts: &[Point2<f64>], i: usize, j: usize) -> Option<Line> {
        let n = pts.len();
        let m = self.prefix[j + 1].sub(&self.prefix[i]);
        let along = pts[j % n] - pts[i % n];
        m.line(self.origin, along)
    }

    /// Squared TLS residuals and point count over `i..=j`, from the prefix sums alone.
    fn sse(&self, i: usize, j: usize) -> (f64, f64) {
        let m = self.prefix[j + 1].sub(&self.prefix[i]);
        (m.sse(), m.n)
    }

    fn max_residual(pts: &[Point2<f64>], line: &Line, i: usize, j: usize) -> f64 {
        let n = pts.len();
        (i..=j)
            .map(|k| (pts[k % n] - line.point).perp(&line.dir).abs())
            .fold(0.0, f64::max)
    }

    /// Index (unwrapped) of the point of `i+1..j` farthest from chord `i`–`j`, and its distance.
    fn farthest(pts: &[Point2<f64>], i: usize, j: usize) -> Option<(usize, f64)> {
        let n = pts.len();
        let (a, b) = (pts[i % n], pts[j % n]);
        (i + 1..j)
            .map(|k| (k, dist_to_chord(pts[k % n], a, b)))
            .max_by(|x, y| x.1.total_cmp(&y.1))
    }

    /// Closed-curve Douglas–Peucker: seeds at the point farthest from the mean
    /// and the point farthest from that one, then recursive splitting.
    fn douglas_peucker(&mut self, pts: &[Point2<f64>], tol: f64) {
        let n = pts.len();
        let mean = pts.iter().fold(Vector2::zeros(), |s, p| s + p.coords) / n as f64;
        let far = |from: Vector2<f64>| {
            (0..n)
                .max_by(|&a, &b| {
                    (pts[a].coords - from)
                        .norm_squared()
                        .total_cmp(&(pts[b].coords - from).norm_squared())
                })
                .unwrap_or(0)
        };
        let i0 = far(mean);
        let i1 = far(pts[i0].coords);
        let (a, b) = (i0.min(i1), i0.max(i1));
        self.breaks.clear();
        self.stack.clear();
        self.breaks.push(a);
        if b != a {
            self.breaks.push(b);
            self.stack.push((a, b));
            self.stack.push((b, a + n));
        } else {
            self.stack.push((a, a + n));
        }
        while let Some((s, e)) = self.stack.pop() {
            if let Some((k, d)) = Self::farthest(pts, s, e)
                && d > tol
            {
                self.breaks.push(k % n);
                self.stack.push((s, k));
                self.stack.push((k, e));
            }
        }
        self.breaks.sort_unstable();
        self.breaks.dedup();
    }

    /// Unwrapped end index of segment `k` (from `breaks[k]` to `breaks[k+1]`).
    fn seg_end(&self, k: usize, n: usize) -> usize {
        if k + 1 < self.breaks.len() {
            self.breaks[k + 1]
        } else {
            self.breaks[0] + n
        }
    }

    /// Merging: repeatedly drop the breakpoint whose two segments are best fitted
    /// by one line, while that line stays within `tol` of every point.
    fn merge_pass(&mut self, pts: &[Point2<f64>], tol: f64) {
        let n = pts.len();
        while self.breaks.len() > 3 {
            let m = self.breaks.len();
            let mut best: Option<(usize, f64)> = None;
            for k in 0..m {
                let s = self.breaks[(k + m - 1) % m];
                let e = if k == 0 {
                    self.breaks[1] + n
                } else {
                    self.seg_end(k, n)
                };
                // The largest residual is at least the RMS one: skip the scan
                // when the RMS alone already rules the merge out.
                let (sse, count) = self.sse(s, e);
                if sse > tol * tol * count {
                    continue;
                }
                let Some(line) = self.fit(pts, s, e) else {
                    continue;
                };
                let r = Self::max_residual(pts, &line, s, e);
                if best.is_none_or(|(_, br)| r < br) {
                    best = Some((k, r));
                }
            }
            match best {
                Some((k, r)) if r <= tol => {
                    self.breaks.remove(k);
                }
                _ => break,
            }
        }
    }

    /// Adjustment: move each breakpoint a few points either way to minimise the
    /// squared residuals of its two segments' lines. Moves use the old
    /// neighbours and stay within half of each gap, so breakpoints never cross.
    fn adjust_pass(&mut self, pts: &[Point2<f64>]) {
        const REACH: usize = 3;
        let n = pts.len();
        let m = self.breaks.len();
        self.scratch.clear();
        for k in 0..m {
            // Unwrapped and shifted by n: prev < b < next, all in [0, 3n).
            let b = self.breaks[k] + n;
            let prev = if k > 0 {
                self.breaks[k - 1] + n
            } else {
                self.breaks[m - 1]
            };
            let next = if k + 1 < m {
                self.breaks[k + 1] + n
            } else {
                self.breaks[0] + 2 * n
            };
            let lo = b - REACH.min((b - prev).saturating_sub(1) / 2);
            let hi = b + REACH.min((next - b).saturating_sub(1) / 2);
            let cost = |c: usize| self.sse(prev, c).0 + self.sse(c, next).0;
            let mut best = (b, cost(b));
            for c in lo..=hi {
                let v = cost(c);
                if v < best.1 - 1e-12 {
                    best = (c, v);
                }
            }
            self.scratch.push(best.0 % n);
        }
        self.breaks.clear();
        self.breaks.extend_from_slice(&self.scratch);
        let shift = order_shift(&self.breaks);
        self.breaks.rotate_left(shift);
    }

    /// Splitting: a segment whose line misses a point by more than `tol` is
    /// split at the point farthest from its chord.
    fn split_pass(&mut self, pts: &[Point2<f64>], tol: f64) {
        let n = pts.len();
        let m = self.breaks.len();
        self.scratch.clear();
        for k in 0..m {
            let (s, e) = (self.breaks[k], self.seg_end(k, n));
            if e - s < 2 {
                continue;
            }
            let Some(line) = self.fit(pts, s, e) else {
                continue;
            };
            if Self::max_residual(pts, &line, s, e) > tol
                && let Some((idx, _)) = Self::farthest(pts, s, e)
            {
                self.scratch.push(idx % n);
            }
        }
        self.breaks.extend_from_slice(&self.scratch);
        self.breaks.sort_unstable();
        self.breaks.dedup();
    }

    /// Approximates the closed contour `pts` by a polygon: fills `breaks`,
    /// `vertices` and `lines`. Returns false if fewer than three vertices remain.
    pub fn approximate(&mut self, pts: &[Point2<f64>], s: &ApproxSettings) -> bool {
        self.vertices.clear();
        self.lines.clear();
        if pts.len() < 3 {
            return false;
        }
        self.build_prefix(pts);
        self.douglas_peucker(pts, s.tolerance_px);
        if s.mode == ApproxMode::SplitMerge {
            // Converges in a few rounds; the cap only guards against a two-cycle.
            for _ in 0..12 {
                self.previous.clear();
                self.previous.extend_from_slice(&self.breaks);
                self.merge_pass(pts, s.tolerance_px);
                self.adjust_pass(pts);
                self.split_pass(pts, s.tolerance_px);
                if self.previous == self.breaks {
                    break;
                }
            }
        }
        if self.breaks.len() < 3 {
            return false;
        }
        loop {
            if s.refine {
                self.refine(pts, s.corner_trim_px);
            } else {
                self.chord_vertices(pts);
            }
            if self.breaks.len() <= 3 {
                break;
            }
            if !self.merge_straight(s.min_turn_rad) && !self.absorb_short(s.min_segment_px) {
                break;
            }
        }
        self.vertices.len() >= 3
    }

    /// Vertices at the breakpoints themselves, lines along the chords (no refinement).
    fn chord_vertices(&mut self, pts: &[Point2<f64>]) {
        let n = pts.len();
        self.vertices.clear();
        self.lines.clear();
        for k in 0..self.breaks.len() {
            let (s, e) = (self.breaks[k], self.seg_end(k, n));
            self.vertices.push(pts[s]);
            let chord = pts[e % n] - pts[s];
            self.lines.push(Line {
                point: pts[s],
                dir: chord.try_normalize(1e-12).unwrap_or(Vector2::x()),
                rms_px: self.fit(pts, s, e).map_or(0.0, |l| l.rms_px),
                count: e - s + 1,
                support: e - s + 1,
            });
        }
    }

    /// Drops the vertex with the smallest turn if it turns by less than `min_turn_rad`.
    fn merge_straight(&mut self, min_turn_rad: f64) -> bool {
        let m = self.lines.len();
        let mut best: Option<(usize, f64)> = None;
        for k in 0..m {
            let a = self.lines[(k + m - 1) % m].dir;
            let b = self.lines[k].dir;
            let turn = a.perp(&b).atan2(a.dot(&b)).abs();
            if best.is_none_or(|(_, t)| turn < t) {
                best = Some((k, turn));
            }
        }
        match best {
            Some((k, t)) if t < min_turn_rad => {
                self.breaks.remove(k);
                true
            }
            _ => false,
        }
    }

    /// A segment shorter than `min_len_px`, or with fewer than 3 contour points
    /// once its ends are trimmed, lies within a corner's zone where no edge was
    /// measured (points there are skipped or rounded): it is absorbed into the
    /// neighbour whose direction it is closer to, so that the corner becomes
    /// one vertex at the intersection of the two measured edges.
    fn absorb_short(&mut self, min_len_px: f64) -> bool {
        let m = self.vertices.len();
        let unmeasured = (0..m)
            .map(|k| (k, (self.vertices[(k + 1) % m] - self.vertices[k]).norm()))
            .filter(|&(k, len)| len < min_len_px || self.lines[k].support < 3)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((k, _)) = unmeasured else {
            return false;
        };
        let turn = |a: Vector2<f64>, b: Vector2<f64>| a.perp(&b).atan2(a.dot(&b)).abs();
        let d = self.lines[k].dir;
        let back = turn(self.lines[(k + m - 1) % m].dir, d);
        let fwd = turn(d, self.lines[(k + 1) % m].dir);
        // Dropping breakpoint k joins the segment to its predecessor, k + 1 to its successor.
        let drop = if back <= fwd { k } else { (k + 1) % m };
        self.breaks.remove(drop);
        true
    }

    /// Least-squares lines per segment away from the corners; vertices at their
    /// intersections. Three rounds: each re-anchors the breakpoints on the
    /// contour points nearest the new vertices and re-trims.
    fn refine(&mut self, pts: &[Point2<f64>], trim_px: f64) {
        let n = pts.len();
        let m = self.breaks.len();
        self.vertices.clear();
        self.vertices.extend(self.breaks.iter().map(|&b| pts[b]));
        for _round in 0..3 {
            self.lines.clear();
            for k in 0..m {
                let (s, e) = (self.breaks[k], self.seg_end(k, n));
                let (va, vb) = (self.vertices[k], self.vertices[(k + 1) % m]);
                let trim = trim_px.min(0.2 * (vb - va).norm());
                let mut mom = Moments::default();
                for idx in s..=e {
                    let p = pts[idx % n];
                    if (p - va).norm() >= trim && (p - vb).norm() >= trim {
                        mom.add(p, va);
                    }
                }
                let trimmed = mom.n < 3.0;
                if trimmed {
                    // Too short to trim: use the middle half of its points.
                    mom = Moments::default();
                    let q = (e - s) / 4;
                    for idx in s + q..=e - q {
                        mom.add(pts[idx % n], va);
                    }
                }
                let mut line = mom.line(va, vb - va).unwrap_or(Line {
                    point: va,
                    dir: (vb - va).try_normalize(1e-12).unwrap_or(Vector2::x()),
                    rms_px: 0.0,
                    count: 0,
                    support: 0,
                });
                if trimmed {
                    line.support = 0;
                }
                self.lines.push(line);
            }
            for k in 0..m {
                let prev = &self.lines[(k + m - 1) % m];
                let cur = &self.lines[k];
                let guess = self.vertices[k];
                self.vertices[k] = match intersect(prev, cur) {
                    // Nearly parallel lines meet far away: keep the corner near the contour.
                    Some(v) if (v - guess).norm() <= 6.0 => v,
                    _ => Point2::from(
                        (project(prev, guess).coords + project(cur, guess).coords) * 0.5,
                    ),
                };
            }
            // Re-anchor each breakpoint on the contour point nearest its vertex,
            // within less than half of each gap so that breakpoints never cross.
            self.scratch.clear();
            for k in 0..m {
                let b = self.breaks[k];
                let prev = self.breaks[(k + m - 1) % m];
                let next = self.breaks[(k + 1) % m];
                let back = ((b + n - prev) % n).saturating_sub(1) / 2;
                let fwd = ((next + n - b) % n).saturating_sub(1) / 2;
                let v = self.vertices[k];
                let mut best = (b, (pts[b] - v).norm_squared());
                for idx in (b + n - back.min(8))..=(b + n + fwd.min(8)) {
                    let d = (pts[idx % n] - v).norm_squared();
                    if d < best.1 {
                        best = (idx % n, d);
                    }
                }
                self.scratch.push(best.0);
            }
            self.breaks.clear();
            self.breaks.extend_from_slice(&self.scratch);
            let shift = order_shift(&self.breaks);
            self.breaks.rotate_left(shift);
            self.vertices.rotate_left(shift);
            self.lines.rotate_left(shift);
        }
    }
}
