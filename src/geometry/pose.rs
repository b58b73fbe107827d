//! Planar rigid poses and angles.

use nalgebra::{Point2, Vector2};

/// A planar rigid pose: rotation by `angle_rad`, then translation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pose2 {
    /// Translation in metres.
    pub translation: Vector2<f64>,
    /// Rotation in radians.
    pub angle_rad: f64,
}

impl Pose2 {
    /// A pose from a translation and an angle.
    pub fn new(translation: Vector2<f64>, angle_rad: f64) -> Self {
        Self {
            translation,
            angle_rad,
        }
    }

    /// The identity pose.
    pub fn identity() -> Self {
        Self::new(Vector2::zeros(), 0.0)
    }

    /// Maps a point from the local frame into the parent frame.
    pub fn transform_point(&self, p: Point2<f64>) -> Point2<f64> {
        let (s, c) = self.angle_rad.sin_cos();
        Point2::new(c * p.x - s * p.y, s * p.x + c * p.y) + self.translation
    }

    /// Rotates a vector from the local frame into the parent frame.
    pub fn transform_vector(&self, v: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.angle_rad.sin_cos();
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }

    /// Rotates a vector from the parent frame into the local frame.
    pub fn inverse_transform_vector(&self, v: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.angle_rad.sin_cos();
        Vector2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
    }

    /// Maps a point from the parent frame into the local frame.
    pub fn inverse_transform_point(&self, p: Point2<f64>) -> Point2<f64> {
        let d = p - self.translation;
        let (s, c) = self.angle_rad.sin_cos();
        Point2::new(c * d.x + s * d.y, -s * d.x + c * d.y)
    }
}

/// Wraps an angle to (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    // `%` is a libm `fmod` call, and the IK and controllers wrap angles millions of times
    // per trial. Below 2τ the remainder is one exact subtraction (Sterbenz: τ/2 ≤ |a| ≤ 2τ),
    // with the dividend's sign, as `fmod` keeps it (−τ gives −0), so the fast path returns
    // the same bits as `fmod`; NaN and larger angles take `fmod`.
    let mut a = if a.abs() < TAU {
        a
    } else if a.abs() < 2.0 * TAU {
        (a.abs() - TAU).copysign(a)
    } else {
        a % TAU
    };
    if a > PI {
        a -= TAU;
    } else if a <= -PI {
        a += TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::wrap_angle;
    use std::f64::consts::{PI, TAU};

    /// `wrap_angle` as written with `fmod` alone, the reference of the fast path.
    fn wrap_reference(a: f64) -> f64 {
        let mut a = a % TAU;
        if a > PI {
            a -= TAU;
        } else if a <= -PI {
            a += TAU;
        }
        a
    }

    #[test]
    fn the_fast_wrap_gives_the_bits_of_fmod() {
        let mut rng = crate::rng::SplitMix64::new(3);
        let edges = [
            0.0,
            -0.0,
            PI,
            -PI,
            TAU,
            -TAU,
            2.0 * TAU,
            -2.0 * TAU,
            f64::from_bits(TAU.to_bits() - 1),
            f64::from_bits(TAU.to_bits() + 1),
            f64::from_bits((2.0 * TAU).to_bits() - 1),
            f64::from_bits((2.0 * TAU).to_bits() + 1),
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        let random =
            (0..1_000_000).map(|i| rng.uniform(-30.0, 30.0) * if i % 2 == 0 { 1.0 } else { 0.1 });
        for a in edges.into_iter().chain(random) {
            let (x, y) = (wrap_angle(a), wrap_reference(a));
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{a}: {x} against {y}"
            );
            assert!(x.is_nan() || (x > -PI && x <= PI), "{a}: {x}");
        }
    }
}
