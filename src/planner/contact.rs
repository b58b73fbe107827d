//! Contacts, friction cones, and the per-contact data the inner loop reuses.

use nalgebra::{Point2, Vector2, Vector3};
use serde::Serialize;

use super::serde_util::{ser_point, ser_vector};

/// A point contact with friction on the object's boundary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    /// Contact point in the object (input) frame, metres.
    #[serde(serialize_with = "ser_point")]
    pub point: Point2<f64>,
    /// Unit normal pointing into the object.
    #[serde(serialize_with = "ser_vector")]
    pub inward_normal: Vector2<f64>,
}

impl Contact {
    /// The contact's point and normal as bits: an exact key for caches of per-contact work.
    pub fn bits(&self) -> [u64; 4] {
        [
            self.point.x,
            self.point.y,
            self.inward_normal.x,
            self.inward_normal.y,
        ]
        .map(f64::to_bits)
    }

    /// A contact from a point and an inward normal (not necessarily unit; it is normalised).
    pub fn new(point: Point2<f64>, inward_normal: Vector2<f64>) -> Self {
        let n = inward_normal.norm();
        Self {
            point,
            inward_normal: if n > 0.0 {
                inward_normal / n
            } else {
                inward_normal
            },
        }
    }

    /// Where the centre of a fingertip disk of radius `fingertip_radius_m` sits
    /// when it touches the object here (outside the object, along the outward normal).
    pub fn fingertip_centre(&self, fingertip_radius_m: f64) -> Point2<f64> {
        self.point - self.inward_normal * fingertip_radius_m
    }

    /// The friction cone of half-angle `alpha_rad` at this contact.
    pub fn friction_cone(&self, alpha_rad: f64) -> FrictionCone {
        FrictionCone::new(self.point, self.inward_normal, alpha_rad)
    }
}

/// Rotates `v` counter-clockwise by the angle whose cosine and sine are given.
#[inline]
pub(crate) fn rotate(v: Vector2<f64>, cos: f64, sin: f64) -> Vector2<f64> {
    Vector2::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y)
}

/// 2D cross product (z component of the 3D one).
#[inline]
pub(crate) fn cross2(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// A planar friction cone: the forces a finger can push with at a contact.
///
/// In the plane the Coulomb cone {|f_t| ≤ μ f_n} is exactly the cone spanned
/// by its two edges, so no linearisation error arises (seed §2.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrictionCone {
    /// The apex (the contact point), metres.
    #[serde(serialize_with = "ser_point")]
    pub apex: Point2<f64>,
    /// Unit axis: the inward normal.
    #[serde(serialize_with = "ser_vector")]
    pub axis: Vector2<f64>,
    /// Half-angle α, radians.
    pub half_angle_rad: f64,
    /// Unit edge direction on the clockwise side of the axis (axis rotated by −α).
    #[serde(serialize_with = "ser_vector")]
    pub edge_cw: Vector2<f64>,
    /// Unit edge direction on the counter-clockwise side (axis rotated by +α).
    #[serde(serialize_with = "ser_vector")]
    pub edge_ccw: Vector2<f64>,
}

impl FrictionCone {
    /// The cone at `apex` around unit `axis` with half-angle `alpha_rad`.
    pub fn new(apex: Point2<f64>, axis: Vector2<f64>, alpha_rad: f64) -> Self {
        let (s, c) = alpha_rad.sin_cos();
        Self {
            apex,
            axis,
            half_angle_rad: alpha_rad,
            edge_cw: rotate(axis, c, -s),
            edge_ccw: rotate(axis, c, s),
        }
    }

    /// Whether direction `d` lies strictly inside the (one-sided) cone.
    pub fn contains_direction(&self, d: Vector2<f64>) -> bool {
        cross2(self.edge_cw, d) > 0.0 && cross2(d, self.edge_ccw) > 0.0
    }

    /// Whether point `x` lies strictly inside the double-sided cone (the wedge
    /// with apex at the contact, extended to both sides): the planar region in
    /// which a line of action through the contact can meet other lines.
    pub fn double_sided_contains(&self, x: Point2<f64>) -> bool {
        let d = x - self.apex;
        self.contains_direction(d) || self.contains_direction(-d)
    }
}

/// A contact prepared for the force-closure tests: coordinates relative to
/// the centre of mass and divided by the object size ρ (so every quantity is
/// O(1) and tolerances are relative), cone edges, and primitive wrenches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedContact {
    /// (contact − com) / ρ.
    pub p: Vector2<f64>,
    /// Unit inward normal.
    pub normal: Vector2<f64>,
    /// Unit cone edge, axis rotated by −α.
    pub edge_cw: Vector2<f64>,
    /// Unit cone edge, axis rotated by +α.
    pub edge_ccw: Vector2<f64>,
    /// Primitive wrench (f_x, f_y, τ/ρ) of the unit force along `edge_cw`.
    pub wrench_cw: Vector3<f64>,
    /// Primitive wrench of the unit force along `edge_ccw`.
    pub wrench_ccw: Vector3<f64>,
    /// Angle of the normal, radians in [−π, π].
    pub normal_angle_rad: f64,
}

impl PreparedContact {
    /// Prepares `contact` for an object with centre of mass `com` and size
    /// `rho_m` (> 0), with friction half-angle given by its cosine and sine.
    pub fn new(contact: &Contact, com: Point2<f64>, rho_m: f64, cos_a: f64, sin_a: f64) -> Self {
        let p = (contact.point - com) / rho_m;
        let n = contact.inward_normal;
        let edge_cw = rotate(n, cos_a, -sin_a);
        let edge_ccw = rotate(n, cos_a, sin_a);
        Self {
            p,
            normal: n,
            edge_cw,
            edge_ccw,
            wrench_cw: Vector3::new(edge_cw.x, edge_cw.y, cross2(p, edge_cw)),
            wrench_ccw: Vector3::new(edge_ccw.x, edge_ccw.y, cross2(p, edge_ccw)),
            normal_angle_rad: n.y.atan2(n.x),
        }
    }

    /// Prepares with the half-angle in radians.
    pub fn with_alpha(contact: &Contact, com: Point2<f64>, rho_m: f64, alpha_rad: f64) -> Self {
        let (s, c) = alpha_rad.sin_cos();
        Self::new(contact, com, rho_m, c, s)
    }
}
