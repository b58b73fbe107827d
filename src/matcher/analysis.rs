//! What the cost surface says beyond its minimum: local curvature (for the
//! sub-pixel fit), and which directions the match determines.
//!
//! Two ambiguity estimators, both from the cost surface:
//!
//! * **Valley moments** (full search, robust): the low-cost region
//!   `ΔMAD < valley_fraction · mean ΔMAD` is weighted by how far below that
//!   threshold each offset lies, and its second moments give two principal
//!   spreads in pixels. A textured block has a compact blob (spreads ≈ 0.3–0.5
//!   px); a straight edge has a valley along its tangent spanning the window
//!   (spread ≈ L / √12 ≈ 3.7 px for L = 13), at any orientation. Because the
//!   threshold is relative to the surface's own mean, the measure depends on
//!   the shape of the surface, not on contrast.
//! * **Local cone fit** (fast searches, which lack the full surface): a SAD
//!   surface near its minimum is a cone, `ΔMAD(d) ≈ √(dᵀ A d)` — along a
//!   straight edge `A = s² n nᵀ` exactly. Fitting `ΔMAD² = dᵀ A d` to the
//!   eight neighbours by least squares gives the slopes `√λ(A)` (grey levels
//!   per px) along the principal directions. Reliable for axis-aligned and
//!   diagonal edges; an oblique edge with a sub-pixel offset can leave the
//!   weak slope at 20–30 % of the strong one and escape the flag.

use nalgebra::{Matrix3, Vector2, Vector3};

/// Thresholds of the ambiguity estimators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmbiguityParams {
    /// Valley moments: offsets with ΔMAD below this fraction of the mean
    /// ΔMAD form the valley.
    pub valley_fraction: f64,
    /// Valley moments: a principal spread above this is an undetermined
    /// direction (px). Capped internally at half the spread of a valley that
    /// spans the window, 0.5 · (2p+1)/√12, so small windows still work.
    pub max_spread_px: f64,
    /// Below this mean ΔMAD (grey levels) the surface is flat: nothing is
    /// determined (a textureless block).
    pub min_contrast_mad: f64,
    /// Cone fit: a direction whose slope is below this (grey levels / px) is flat.
    pub min_slope_mad: f64,
    /// Cone fit: a direction whose slope is below this fraction of the
    /// strongest slope is flat relative to it (the aperture problem).
    pub min_slope_ratio: f64,
    /// An axis component is undetermined when the unit weak direction has a
    /// component above this along that axis (0.17 ≈ sin 10°).
    pub axis_tolerance: f64,
}

impl Default for AmbiguityParams {
    fn default() -> Self {
        Self {
            valley_fraction: 0.2,
            max_spread_px: 1.5,
            min_contrast_mad: 1.0,
            min_slope_mad: 1.0,
            min_slope_ratio: 0.15,
            axis_tolerance: 0.17,
        }
    }
}

impl AmbiguityParams {
    pub(crate) fn fields(&self) -> [(&'static str, f64); 6] {
        [
            ("valley_fraction", self.valley_fraction),
            ("max_spread_px", self.max_spread_px),
            ("min_contrast_mad", self.min_contrast_mad),
            ("min_slope_mad", self.min_slope_mad),
            ("min_slope_ratio", self.min_slope_ratio),
            ("axis_tolerance", self.axis_tolerance),
        ]
    }
}

/// Which estimator produced the principal directions and flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AmbiguitySource {
    /// Second moments of the low-cost valley over the full surface.
    ValleyMoments,
    /// Least-squares cone fit to the 3x3 neighbourhood of the minimum.
    LocalConeFit,
}

/// What the cost surface says about how well each direction is determined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ambiguity {
    /// Estimator behind `weak_direction` and the flags.
    pub source: AmbiguitySource,
    /// Second difference of MAD along x at the minimum (grey levels / px²);
    /// one-sided (twice the slope toward the interior) on the window border.
    pub curvature_x_mad: f64,
    /// Second difference of MAD along y at the minimum.
    pub curvature_y_mad: f64,
    /// Mixed second difference ∂²MAD/∂x∂y at the minimum.
    pub curvature_xy_mad: f64,
    /// Cone-fit slope along the weak direction (grey levels / px).
    pub slope_weak_mad: f64,
    /// Cone-fit slope along the strong direction (grey levels / px).
    pub slope_strong_mad: f64,
    /// Valley spread along the weak direction (px); full search only.
    pub spread_weak_px: Option<f64>,
    /// Valley spread along the strong direction (px); full search only.
    pub spread_strong_px: Option<f64>,
    /// Unit vector (image frame, px) of the least determined direction;
    /// along a straight edge, the edge tangent.
    pub weak_direction: Vector2<f64>,
    /// The weak direction is undetermined (aperture problem).
    pub weak_direction_ambiguous: bool,
    /// No direction is determined (textureless block).
    pub all_ambiguous: bool,
    /// The x component of the motion is not determined on its own.
    pub ambiguous_x: bool,
    /// The y component of the motion is not determined on its own.
    pub ambiguous_y: bool,
}

impl Ambiguity {
    /// The unit strong direction (perpendicular to the weak one).
    pub fn strong_direction(&self) -> Vector2<f64> {
        Vector2::new(-self.weak_direction.y, self.weak_direction.x)
    }

    /// The part of `v` (image frame) the match determines: `v` itself when
    /// nothing is ambiguous, its projection on the strong direction when the
    /// weak one is, zero when nothing is determined.
    pub fn observable_part(&self, v: Vector2<f64>) -> Vector2<f64> {
        if self.all_ambiguous {
            Vector2::zeros()
        } else if self.weak_direction_ambiguous {
            let s = self.strong_direction();
            s * s.dot(&v)
        } else {
            v
        }
    }
}

/// Eigen-decomposition of a symmetric 2x2 matrix [[a, b], [b, c]]:
/// (smaller eigenvalue, larger eigenvalue, unit eigenvector of the smaller).
pub(crate) fn sym2_eigen(a: f64, b: f64, c: f64) -> (f64, f64, Vector2<f64>) {
    let mean = 0.5 * (a + c);
    let half_diff = 0.5 * (a - c);
    let radius = (half_diff * half_diff + b * b).sqrt();
    let lo = mean - radius;
    // (A − λ I) v = 0: both rows give a candidate; take the better conditioned.
    let v1 = Vector2::new(b, lo - a);
    let v2 = Vector2::new(lo - c, b);
    // Which candidate wins depends on the data: a select, not a branch.
    let v = std::hint::select_unpredictable(v1.norm_squared() >= v2.norm_squared(), v1, v2);
    let norm = v.norm();
    let dir = if norm > 1e-300 {
        v / norm
    } else if a <= c {
        // Diagonal (or isotropic) matrix: the smaller diagonal entry's axis.
        Vector2::new(1.0, 0.0)
    } else {
        Vector2::new(0.0, 1.0)
    };
    (lo, mean + radius, dir)
}

/// Local second differences (cxx, cyy, cxy) of the cost at the minimum, in
/// the cost's units; `at(ox, oy)` is the cost at the minimum + (ox, oy).
pub(crate) fn local_curvature(c0: f64, at: &impl Fn(i32, i32) -> Option<f64>) -> (f64, f64, f64) {
    let axis = |minus: Option<f64>, plus: Option<f64>| match (minus, plus) {
        (Some(m), Some(q)) => m - 2.0 * c0 + q,
        (Some(m), None) => 2.0 * (m - c0),
        (None, Some(q)) => 2.0 * (q - c0),
        (None, None) => 0.0,
    };
    let cxx = axis(at(-1, 0), at(1, 0));
    let cyy = axis(at(0, -1), at(0, 1));
    // Mixed derivative: mean of the available quadrant estimates (all four
    // average to the central formula).
    let mut sum = 0.0;
    let mut count = 0.0;
    for (sx, sy) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
        if let (Some(a), Some(b), Some(c)) = (at(sx, sy), at(sx, 0), at(0, sy)) {
            sum += (sx * sy) as f64 * (a - b - c + c0);
            count += 1.0;
        }
    }
    (cxx, cyy, if count > 0.0 { sum / count } else { 0.0 })
}

/// Least-squares cone fit `ΔC² = dᵀ A d` over the 3x3 neighbourhood:
/// (weak slope, strong slope, weak direction), slopes in the cost's units
/// per px.
pub(crate) fn cone_fit(c0: f64, at: &impl Fn(i32, i32) -> Option<f64>) -> (f64, f64, Vector2<f64>) {
    let mut m = Matrix3::<f64>::zeros();
    let mut r = Vector3::<f64>::zeros();
    let mut samples = 0;
    for oy in -1..=1 {
        for ox in -1..=1 {
            if ox == 0 && oy == 0 {
                continue;
            }
            if let Some(c) = at(ox, oy) {
                let (x, y) = (ox as f64, oy as f64);
                let f = Vector3::new(x * x, 2.0 * x * y, y * y);
                let d = (c - c0).max(0.0);
                m += f * f.transpose();
                r += f * (d * d);
                samples += 1;
            }
        }
    }
    let solved = if samples >= 3 {
        m.try_inverse().map(|inv| inv * r)
    } else {
        None
    };
    match solved {
        Some(a) => {
            let (lo, hi, weak) = sym2_eigen(a[0], a[1], a[2]);
            (lo.max(0.0).sqrt(), hi.max(0.0).sqrt(), weak)
        }
        None => (0.0, 0.0, Vector2::new(1.0, 0.0)),
    }
}

/// Valley second moments over a full surface (row-major SADs, `shifts` per
/// row): (weak spread, strong spread, weak direction), spreads in px.
/// Offsets with ΔSAD < `threshold_sad` weigh `threshold_sad − ΔSAD`; exact
/// sums of integers, so every kernel gives the same answer.
pub(crate) fn valley_moments(
    costs: &[u32],
    shifts: usize,
    min_sad: u32,
    threshold_sad: u32,
) -> (f64, f64, Vector2<f64>) {
    if threshold_sad == 0 {
        return (f64::INFINITY, f64::INFINITY, Vector2::new(1.0, 0.0));
    }
    // Integer sums (reassociable, so they vectorise; f64 sums would form a
    // serial dependency chain): w < 2^25 and x <= 128 keep w·x² below 2^40.
    let limit = min_sad.saturating_add(threshold_sad);
    let (mut sw, mut sx, mut sy) = (0u64, 0u64, 0u64);
    let (mut sxx, mut sxy, mut syy) = (0u64, 0u64, 0u64);
    for (y, row) in costs.chunks_exact(shifts).enumerate() {
        let y = y as u64;
        let (mut rw, mut rx, mut rxx) = (0u64, 0u64, 0u64);
        for (x, &c) in row.iter().enumerate() {
            // 32 x 32 -> 64-bit products (pmuludq when vectorised).
            let w = limit.saturating_sub(c) as u64;
            let x = x as u32;
            rw += w;
            rx += w * x as u64;
            rxx += w * (x * x) as u64;
        }
        sw += rw;
        sx += rx;
        sxx += rxx;
        sy += rw * y;
        sxy += rx * y;
        syy += rw * y * y;
    }
    let (sw, sx, sy, sxx, sxy, syy) = (
        sw as f64, sx as f64, sy as f64, sxx as f64, sxy as f64, syy as f64,
    );
    // sw > 0: the minimum itself weighs threshold_sad.
    let (mx, my) = (sx / sw, sy / sw);
    let cxx = (sxx / sw - mx * mx).max(0.0);
    let cxy = sxy / sw - mx * my;
    let cyy = (syy / sw - my * my).max(0.0);
    let (lo, hi, minor) = sym2_eigen(cxx, cxy, cyy);
    // The valley runs along the major axis of the moments.
    let weak = Vector2::new(minor.y, -minor.x);
    (hi.max(0.0).sqrt(), lo.max(0.0).sqrt(), weak)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_of_a_45_degree_valley() {
        let (lo, hi, v) = sym2_eigen(5.0, -5.0, 5.0);
        assert!(lo.abs() < 1e-12 && (hi - 10.0).abs() < 1e-12);
        assert!((v.x - v.y).abs() < 1e-12 && (v.norm() - 1.0).abs() < 1e-12);
        // Diagonal matrices: the axis of the smaller entry.
        let (_, _, v) = sym2_eigen(1.0, 0.0, 4.0);
        assert!((v.x.abs() - 1.0).abs() < 1e-12 && v.y.abs() < 1e-12);
        let (_, _, v) = sym2_eigen(4.0, 0.0, 1.0);
        assert!(v.x.abs() < 1e-12 && (v.y.abs() - 1.0).abs() < 1e-12);
        // A random symmetric matrix: A v = λ v.
        let (lo, _, v) = sym2_eigen(3.0, 1.2, -0.5);
        let av = Vector2::new(3.0 * v.x + 1.2 * v.y, 1.2 * v.x - 0.5 * v.y);
        assert!((av - v * lo).norm() < 1e-12);
    }

    #[test]
    fn cone_fit_recovers_an_oblique_valley_exactly() {
        // ΔC = s |n·d| with n at 30°: the fit is exact, weak slope 0.
        let n = Vector2::new(30f64.to_radians().cos(), 30f64.to_radians().sin());
        let at = |ox: i32, oy: i32| Some(7.5 * (n.x * ox as f64 + n.y * oy as f64).abs());
        let (weak, strong, dir) = cone_fit(0.0, &at);
        assert!(weak < 1e-9, "weak slope {weak}");
        assert!((strong - 7.5).abs() < 1e-9);
        assert!(dir.dot(&n).abs() < 1e-9);
    }

    #[test]
    fn valley_moments_of_a_line_and_a_blob() {
        let shifts = 13;
        let mean = |v: &[u32]| v.iter().map(|&c| c as f64).sum::<f64>() / v.len() as f64;
        // Valley along x (cost depends on y only).
        let line: Vec<u32> = (0..shifts * shifts)
            .map(|i| 300 * ((i / shifts) as i64 - 6).unsigned_abs() as u32)
            .collect();
        let t = (0.2 * mean(&line)) as u32;
        let (weak, strong, dir) = valley_moments(&line, shifts, 0, t);
        assert!(weak > 3.0 && strong < 0.5, "{weak} {strong}");
        assert!(dir.x.abs() > 0.99);
        // Isotropic cone.
        let cone: Vec<u32> = (0..shifts * shifts)
            .map(|i| {
                let (x, y) = ((i % shifts) as f64 - 6.0, (i / shifts) as f64 - 6.0);
                (300.0 * (x * x + y * y).sqrt()) as u32
            })
            .collect();
        let t = (0.2 * mean(&cone)) as u32;
        let (weak, strong, _) = valley_moments(&cone, shifts, 0, t);
        assert!(weak < 0.8 && strong < 0.8, "{weak} {strong}");
    }
}
