//! Grasp quality: the Ferrari–Canny ε and the seed's Table 1 measures.

use nalgebra::{Point2, Vector3};
use serde::Serialize;

use super::contact::PreparedContact;
use super::focus::Focus;

/// Ferrari–Canny ε with the L1 metric: the distance from the origin to the
/// nearest facet of the convex hull of the six primitive wrenches, each with a
/// unit normal force (edge force n ± μt, μ = tan α) and torque divided by the
/// object size ρ, so ε is dimensionless: the largest disturbance wrench (in
/// that scaling) that the grasp resists in every direction with total normal
/// force 1.
///
/// The hull of six points is found by trying all 20 point triples as facets.
/// Positive when the origin is strictly inside (force closure); otherwise the
/// value is ≤ 0 and is not a distance.
pub fn epsilon_l1(c: &[PreparedContact; 3], alpha_rad: f64) -> f64 {
    let k = 1.0 / alpha_rad.cos();
    let w: [Vector3<f64>; 6] = [
        c[0].wrench_cw * k,
        c[0].wrench_ccw * k,
        c[1].wrench_cw * k,
        c[1].wrench_ccw * k,
        c[2].wrench_cw * k,
        c[2].wrench_ccw * k,
    ];
    let mut eps = f64::INFINITY;
    let mut found = false;
    for a in 0..6 {
        for b in (a + 1)..6 {
            for d in (b + 1)..6 {
                let n = (w[b] - w[a]).cross(&(w[d] - w[a]));
                let len = n.norm();
                if len < 1e-12 {
                    continue;
                }
                let n = n / len;
                let (mut pos, mut neg) = (false, false);
                for (m, wm) in w.iter().enumerate() {
                    if m == a || m == b || m == d {
                        continue;
                    }
                    let s = n.dot(&(wm - w[a]));
                    pos |= s > 1e-12;
                    neg |= s < -1e-12;
                }
                if pos && neg {
                    continue; // not a facet
                }
                if !pos && !neg {
                    return 0.0; // all six coplanar: a flat hull has no interior
                }
                let outward = if pos { -n } else { n };
                eps = eps.min(outward.dot(&w[a]));
                found = true;
            }
        }
    }
    if found { eps } else { 0.0 }
}

/// The quality measures of one force-closure contact triple.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspQuality {
    /// Focus point F, its ball radius R and offset d; `None` when no focus
    /// region reaches into the focus window.
    pub focus: Option<Focus>,
    /// Ferrari–Canny ε (L1).
    pub epsilon: f64,
}

impl GraspQuality {
    /// R, or 0 without a focus in the window.
    pub fn focus_radius_m(&self) -> f64 {
        self.focus.map_or(0.0, |f| f.radius_m)
    }
}

/// Distance of each contact from the centre of mass (seed Table 1: d1, d2, d3).
pub fn contact_distances(points: [Point2<f64>; 3], com: Point2<f64>) -> [f64; 3] {
    points.map(|p| (p - com).norm())
}
