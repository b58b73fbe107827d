//! Force closure of three frictional point contacts in the plane, decided two
//! independent ways.
//!
//! **(a) Geometric (focus points, after Ponce & Faverjon).** Three forces in
//! equilibrium in the plane have concurrent (or parallel) lines of action. So
//! a grasp is force closure exactly when some point F (a *focus point*) lies in
//! the double-sided friction cone of every contact — the wedge with apex at the
//! contact, extended to both sides — and the three forces f_i = ±λ_i (F − c_i)
//! that point along those lines, each inside its one-sided cone, positively
//! span the plane (then they cancel with positive weights, and the grasp can
//! squeeze). Writing s_i = +1 when F is in front of contact i (inside its
//! forward wedge) and −1 when F is behind it, equilibrium Σ μ_i s_i (F − c_i) = 0
//! with μ_i > 0 says that the barycentric coordinates β of F in the contact
//! triangle satisfy sign(β_i) = σ_i with σ = s or σ = −s. Each barycentric sign
//! region is the intersection of three angular sectors, one at each contact,
//! and so is each wedge region; at a contact, two sectors with the same apex
//! intersect in one sector. Force closure therefore holds iff, for one of the
//! 14 realisable (s, σ) patterns, three open sectors with apexes c_1, c_2, c_3
//! have a common point — six strict half-planes in the plane, decided exactly
//! (and unboundedly: focus points may be far away) by Fourier–Motzkin
//! elimination. When the contacts are collinear the barycentric condition
//! degenerates: the middle contact's focus side must be opposite to the outer
//! two, and any common point of the wedges will do.
//!
//! The seed (§2.2, §4.2) keeps only the forward wedges (s = +++) and asks that
//! their intersection be a bounded polytope; Ponce & Faverjon's *linear
//! sufficient* condition asks for a common point of the double-sided cones and
//! for the three *normals* to span the plane positively. Both are reported
//! ([`normals_positively_span`], [`ponce_faverjon_literal`]) but neither is
//! the decision: the normal condition is neither necessary (two antipodal
//! contacts plus any third are force closure with all normals in a closed
//! half-plane) nor, with wide cones, sufficient; tests measure both.
//!
//! **(b) Wrench space.** The six primitive wrenches (f_x, f_y, τ/ρ) of the
//! unit-length cone edges ([`PreparedContact::wrench_cw`], `wrench_ccw`), ρ the
//! torque scale the contacts were prepared with (the planner: the largest
//! distance of the boundary from the com), must contain the origin strictly
//! inside their convex hull, i.e. positively span R³. If they do not, some
//! plane through the origin supports them, and a supporting plane of a
//! polyhedral cone can be turned until it contains two generators; so it
//! suffices to check the 15 planes spanned by pairs of generators: force
//! closure iff every such plane has generators strictly on both sides (and
//! some pair spans a plane). The generators' lengths do not matter here; ε
//! ([`epsilon_l1`](crate::planner::epsilon_l1)) is the distance to the hull of
//! the same points times 1/cos α (edges with unit normal component).
//!
//! Both are exact in real arithmetic and cost a few hundred flops; no LP.

use nalgebra::{Vector2, Vector3};

use super::contact::{PreparedContact, cross2};

/// Orientation |(p2 − p1) × (p3 − p1)| (in units of ρ²) below which the
/// contacts are treated as collinear.
pub(crate) const COLLINEAR_EPS: f64 = 1e-12;

/// Relative tolerance of the wrench test's side decisions: a generator within
/// `WRENCH_TOL·|n|` of a pair plane counts as on it. The wrench entries are
/// O(1) (torque over ρ), so this is a few hundred ulps.
pub(crate) const WRENCH_TOL: f64 = 1e-12;

/// An open angular sector {d : lo × d > 0, d × hi > 0}, opening < π.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sector {
    pub lo: Vector2<f64>,
    pub hi: Vector2<f64>,
}

#[inline]
fn in_closed(d: Vector2<f64>, s: &Sector) -> bool {
    cross2(s.lo, d) >= 0.0 && cross2(d, s.hi) >= 0.0
}

/// Intersection of two sectors with the same apex. Two arcs shorter than a
/// half-turn meet in one arc, which starts at a start lying in the other arc.
#[inline]
fn intersect(a: &Sector, b: &Sector) -> Option<Sector> {
    let lo = if in_closed(b.lo, a) {
        b.lo
    } else if in_closed(a.lo, b) {
        a.lo
    } else {
        return None;
    };
    let hi = if in_closed(b.hi, a) {
        b.hi
    } else if in_closed(a.hi, b) {
        a.hi
    } else {
        return None;
    };
    if cross2(lo, hi) > 0.0 {
        Some(Sector { lo, hi })
    } else {
        None
    }
}

#[inline]
fn wedge(c: &PreparedContact, behind: bool) -> Sector {
    if behind {
        Sector {
            lo: -c.edge_cw,
            hi: -c.edge_ccw,
        }
    } else {
        Sector {
            lo: c.edge_cw,
            hi: c.edge_ccw,
        }
    }
}

/// The sector at `pi` where the barycentric coordinates of the other two
/// vertices have signs `sj`, `sk`: rays sj·(pj − pi) and sk·(pk − pi).
#[inline]
fn barycentric_sector(
    pi: Vector2<f64>,
    pj: Vector2<f64>,
    pk: Vector2<f64>,
    sj: f64,
    sk: f64,
) -> Sector {
    let rj = (pj - pi) * sj;
    let rk = (pk - pi) * sk;
    if cross2(rj, rk) > 0.0 {
        Sector { lo: rj, hi: rk }
    } else {
        Sector { lo: rk, hi: rj }
    }
}

/// A strict half-plane {x : a·x > b} (a need not be unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StrictHalfPlane {
    pub a: Vector2<f64>,
    pub b: f64,
}

/// The two half-planes of the open sector `s` with apex `apex`.
#[inline]
pub(crate) fn sector_halfplanes(apex: Vector2<f64>, s: &Sector) -> [StrictHalfPlane; 2] {
    // lo × (x − apex) > 0  and  (x − apex) × hi > 0.
    let a1 = Vector2::new(-s.lo.y, s.lo.x);
    let a2 = Vector2::new(s.hi.y, -s.hi.x);
    [
        StrictHalfPlane {
            a: a1,
            b: a1.dot(&apex),
        },
        StrictHalfPlane {
            a: a2,
            b: a2.dot(&apex),
        },
    ]
}

/// Whether strict half-planes have a common point: Fourier–Motzkin elimination
/// of y (pairing every lower bound with every upper bound, by positive
/// combinations, so nothing is divided), then an interval test in x.
#[inline]
pub(crate) fn strict_halfplanes_feasible(hp: &[StrictHalfPlane]) -> bool {
    let mut lo = f64::NEG_INFINITY;
    let mut hi = f64::INFINITY;
    // g·x > h
    let mut one_d = |g: f64, h: f64| -> bool {
        if g > 0.0 {
            lo = lo.max(h / g);
        } else if g < 0.0 {
            hi = hi.min(h / g);
        } else if h >= 0.0 {
            return false;
        }
        true
    };
    for p in hp {
        if p.a.y == 0.0 {
            if !one_d(p.a.x, p.b) {
                return false;
            }
        } else if p.a.y > 0.0 {
            for q in hp {
                if q.a.y < 0.0 {
                    let wp = -q.a.y;
                    let wq = p.a.y;
                    if !one_d(wp * p.a.x + wq * q.a.x, wp * p.b + wq * q.b) {
                        return false;
                    }
                }
            }
        }
    }
    lo < hi
}

/// One way the focus point can certify force closure: on which side of each
/// contact it lies, and (for a proper contact triangle) which barycentric region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct FocusPattern {
    /// `behind[i]`: the focus lies in the backward nappe of contact i's double
    /// cone (the finger's line of action meets it behind the contact).
    pub behind: [bool; 3],
    /// Signs of the focus point's barycentric coordinates in the contact
    /// triangle; `None` when the contacts are collinear.
    pub barycentric_sign: Option<[i8; 3]>,
}

impl FocusPattern {
    /// The pattern for the contacts reordered so that new contact i is old
    /// contact `from[i]`.
    pub fn permuted(self, from: [usize; 3]) -> Self {
        Self {
            behind: from.map(|j| self.behind[j]),
            barycentric_sign: self.barycentric_sign.map(|s| from.map(|j| s[j])),
        }
    }
}

/// Result of the geometric test (a): the set of certifying focus patterns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GeometricClosure {
    /// Bit `s | flip << 3` is set when pattern (s, σ = s or −s) certifies;
    /// bit i of s set means s_i = −1 (focus behind contact i).
    pub(crate) certified: u16,
    /// The contacts were collinear (σ is then void, only s matters).
    pub(crate) collinear: bool,
}

impl GeometricClosure {
    /// Whether some focus point certifies force closure.
    pub fn is_force_closure(&self) -> bool {
        self.certified != 0
    }

    /// Whether the contact triple was treated as collinear.
    pub fn collinear(&self) -> bool {
        self.collinear
    }

    /// The certifying patterns, in a fixed order.
    pub fn patterns(&self) -> impl Iterator<Item = FocusPattern> + '_ {
        (0..16u16)
            .filter(|b| self.certified & (1 << b) != 0)
            .map(|b| pattern_from_bits(b as u8, self.collinear))
    }

    /// Whether the seed's own case (focus in front of all three contacts,
    /// inside the contact triangle) certifies.
    pub fn forward_focus(&self) -> bool {
        !self.collinear && self.certified & 1 != 0
    }
}

pub(crate) fn pattern_from_bits(bits: u8, collinear: bool) -> FocusPattern {
    let s = bits & 7;
    let flip = bits & 8 != 0;
    let behind = [s & 1 != 0, s & 2 != 0, s & 4 != 0];
    let barycentric_sign = if collinear {
        None
    } else {
        let sig = if flip { !s & 7 } else { s };
        Some([0, 1, 2].map(|i| if sig & (1 << i) != 0 { -1 } else { 1 }))
    };
    FocusPattern {
        behind,
        barycentric_sign,
    }
}

#[inline]
fn collinear_middle(c: &[PreparedContact; 3]) -> usize {
    let d01 = (c[0].p - c[1].p).norm_squared();
    let d12 = (c[1].p - c[2].p).norm_squared();
    let d20 = (c[2].p - c[0].p).norm_squared();
    // The middle contact is the one outside the farthest pair.
    if d01 >= d12 && d01 >= d20 {
        2
    } else if d12 >= d20 {
        0
    } else {
        1
    }
}

/// The three sectors (one per contact) whose intersection is the focus region
/// of pattern `bits`; `None` if some sector is empty.
pub(crate) fn pattern_sectors(
    c: &[PreparedContact; 3],
    bits: u8,
    collinear: bool,
) -> Option<[Sector; 3]> {
    let s = bits & 7;
    let sig = if bits & 8 != 0 { !s & 7 } else { s };
    let sign = |m: u8, i: usize| if m & (1 << i) != 0 { -1.0 } else { 1.0 };
    let mut out = [Sector {
        lo: Vector2::zeros(),
        hi: Vector2::zeros(),
    }; 3];
    for i in 0..3 {
        let w = wedge(&c[i], s & (1 << i) != 0);
        out[i] = if collinear {
            w
        } else {
            let j = (i + 1) % 3;
            let k = (i + 2) % 3;
            let b = barycentric_sector(c[i].p, c[j].p, c[k].p, sign(sig, j), sign(sig, k));
            intersect(&w, &b)?
        };
    }
    Some(out)
}

/// Method (a): the geometric focus-point test. See the module docs.
pub fn force_closure_geometric(c: &[PreparedContact; 3]) -> GeometricClosure {
    let o = cross2(c[1].p - c[0].p, c[2].p - c[0].p);
    let mut out = GeometricClosure::default();
    if o.abs() <= COLLINEAR_EPS {
        out.collinear = true;
        let m = collinear_middle(c);
        for outer_behind in [false, true] {
            let mut s = 0u8;
            for i in 0..3 {
                let behind = if i == m { !outer_behind } else { outer_behind };
                if behind {
                    s |= 1 << i;
                }
            }
            let hp = wedge_halfplanes(c, s);
            if strict_halfplanes_feasible(&hp) {
                out.certified |= 1 << s;
            }
        }
        return out;
    }
    // Sector at contact i for (s_i, σ_j, σ_k): index [i][behind_i][σ_j < 0][σ_k < 0].
    let mut sectors: [[[[Option<Sector>; 2]; 2]; 2]; 3] = [[[[None; 2]; 2]; 2]; 3];
    for (i, per_contact) in sectors.iter_mut().enumerate() {
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        let wedges = [wedge(&c[i], false), wedge(&c[i], true)];
        for (bj, sj) in [(0usize, 1.0), (1, -1.0)] {
            for (bk, sk) in [(0usize, 1.0), (1, -1.0)] {
                let b = barycentric_sector(c[i].p, c[j].p, c[k].p, sj, sk);
                for (bi, w) in wedges.iter().enumerate() {
                    per_contact[bi][bj][bk] = intersect(w, &b);
                }
            }
        }
    }
    for bits in 0u8..16 {
        let s = bits & 7;
        let sig = if bits & 8 != 0 { !s & 7 } else { s };
        if sig == 7 {
            continue; // all barycentric coordinates negative: empty
        }
        let bit = |m: u8, i: usize| ((m >> i) & 1) as usize;
        let mut hp = [StrictHalfPlane {
            a: Vector2::zeros(),
            b: 0.0,
        }; 6];
        let mut ok = true;
        for i in 0..3 {
            let j = (i + 1) % 3;
            let k = (i + 2) % 3;
            match sectors[i][bit(s, i)][bit(sig, j)][bit(sig, k)] {
                Some(sec) => {
                    let h = sector_halfplanes(c[i].p, &sec);
                    hp[2 * i] = h[0];
                    hp[2 * i + 1] = h[1];
                }
                None => {
                    ok = false;
                    break;
                }
            }
        }
        if ok && strict_halfplanes_feasible(&hp) {
            out.certified |= 1 << bits;
        }
    }
    out
}

fn wedge_halfplanes(c: &[PreparedContact; 3], s: u8) -> [StrictHalfPlane; 6] {
    let mut hp = [StrictHalfPlane {
        a: Vector2::zeros(),
        b: 0.0,
    }; 6];
    for i in 0..3 {
        let h = sector_halfplanes(c[i].p, &wedge(&c[i], s & (1 << i) != 0));
        hp[2 * i] = h[0];
        hp[2 * i + 1] = h[1];
    }
    hp
}

/// Whether the intersection of the three double-sided friction cones (as
/// planar wedges) has an interior point, ignoring equilibrium.
pub fn double_cones_intersect(c: &[PreparedContact; 3]) -> bool {
    (0u8..8).any(|s| strict_halfplanes_feasible(&wedge_halfplanes(c, s)))
}

/// Whether the three inward normals positively span the plane (the origin is
/// strictly inside the triangle of their tips).
pub fn normals_positively_span(c: &[PreparedContact; 3]) -> bool {
    let a = cross2(c[0].normal, c[1].normal);
    let b = cross2(c[1].normal, c[2].normal);
    let d = cross2(c[2].normal, c[0].normal);
    (a > 0.0 && b > 0.0 && d > 0.0) || (a < 0.0 && b < 0.0 && d < 0.0)
}

/// Ponce & Faverjon's sufficient condition read literally: the double-sided
/// cones share a point and the normals positively span the plane. Reported for
/// comparison only (see the module docs).
pub fn ponce_faverjon_literal(c: &[PreparedContact; 3]) -> bool {
    normals_positively_span(c) && double_cones_intersect(c)
}

/// Method (b): the six primitive wrenches positively span R³.
///
/// The verdict is a conjunction over the 15 pair planes (each plane spanned
/// by two generators must have generators strictly on both sides), so the
/// planes may be tested in any order. They go in groups of four, most
/// discriminating first: the three planes of one contact's cone edges (and
/// one more) reject 94 % of the failing triples of the planner bench's pool
/// alone. With AVX the four planes of a group are the four lanes of one
/// register (one comparison per group decides); every plane's normal,
/// tolerance and side tests are computed with the same operations as the
/// scalar form, so the verdict is identical (tests compare with the
/// original lexicographic scalar loop).
#[inline]
pub fn force_closure_wrench(c: &[PreparedContact; 3]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx") {
        // SAFETY: AVX was detected just above (the result is cached).
        return unsafe { wrench_avx(c) };
    }
    force_closure_wrench_scalar(c)
}

/// The generators in the order the pair planes refer to them.
#[inline(always)]
fn generators(c: &[PreparedContact; 3]) -> [Vector3<f64>; 6] {
    [
        c[0].wrench_cw,
        c[0].wrench_ccw,
        c[1].wrench_cw,
        c[1].wrench_ccw,
        c[2].wrench_cw,
        c[2].wrench_ccw,
    ]
}

/// The 15 pair planes in four groups of four (the last lane of the last
/// group repeats a plane), most often supporting first: (0,1), (2,3), (4,5)
/// are the cone-edge planes of the three contacts. Ordered greedily by how
/// many not yet rejected triples of the planner bench's pool each rejects.
const PAIR_GROUPS: [[(usize, usize); 4]; 4] = [
    [(0, 1), (2, 3), (4, 5), (0, 4)],
    [(1, 5), (0, 5), (1, 4), (0, 2)],
    [(0, 3), (1, 2), (1, 3), (2, 4)],
    [(2, 5), (3, 4), (3, 5), (3, 5)],
];

/// Whether plane (a, b) passes: degenerate (parallel generators, skipped) or
/// with generators strictly on both sides. `None` when degenerate.
#[inline(always)]
fn pair_plane_passes(w: &[Vector3<f64>; 6], a: usize, b: usize) -> Option<bool> {
    let n = w[a].cross(&w[b]);
    let nn = n.norm_squared();
    if nn <= 1e-24 {
        return None; // parallel generators span no plane
    }
    let tol = WRENCH_TOL * nn.sqrt();
    let mut pos = false;
    let mut neg = false;
    for (k, wk) in w.iter().enumerate() {
        if k == a || k == b {
            continue;
        }
        let s = n.dot(wk);
        pos |= s > tol;
        neg |= s < -tol;
    }
    Some(pos && neg)
}

/// [`force_closure_wrench`] without SIMD: the planes one at a time, in the
/// order of [`PAIR_GROUPS`].
fn force_closure_wrench_scalar(c: &[PreparedContact; 3]) -> bool {
    let w = generators(c);
    let mut spans_a_plane = false;
    for &(a, b) in PAIR_GROUPS.iter().flatten() {
        match pair_plane_passes(&w, a, b) {
            None => {}
            Some(true) => spans_a_plane = true,
            Some(false) => return false, // a supporting plane through the origin
        }
    }
    spans_a_plane
}

/// `KEEP[g][k]`, lane i: all ones unless generator k spans plane
/// `PAIR_GROUPS[g][i]` (its own side test is skipped).
#[cfg(target_arch = "x86_64")]
const KEEP: [[[u64; 4]; 6]; 4] = {
    let mut keep = [[[0u64; 4]; 6]; 4];
    let mut g = 0;
    while g < 4 {
        let mut k = 0;
        while k < 6 {
            let mut i = 0;
            while i < 4 {
                let (a, b) = PAIR_GROUPS[g][i];
                if k != a && k != b {
                    keep[g][k][i] = u64::MAX;
                }
                i += 1;
            }
            k += 1;
        }
        g += 1;
    }
    keep
};

/// [`force_closure_wrench`] with AVX: lane i of group g is plane
/// `PAIR_GROUPS[g][i]`. Per lane the cross product, |n|², tolerance and dot
/// products are nalgebra's scalar expressions (same operations, same
/// order). Instead of OR-ing `s > tol` over the other generators, it takes
/// the maximum of their `s` and compares once: the same verdict, since
/// `max` selects exactly, `vmaxpd(s, acc)` drops a NaN `s` (which the
/// comparison would have rejected), and the skipped generators and the
/// start value are +0, which never exceeds `tol` (≥ +0 or NaN); likewise the
/// minimum against `-tol`.
///
/// # Safety
/// AVX must be available.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn wrench_avx(c: &[PreparedContact; 3]) -> bool {
    use std::arch::x86_64::*;
    let w = generators(c);
    let wx: [__m256d; 6] = std::array::from_fn(|k| _mm256_set1_pd(w[k].x));
    let wy: [__m256d; 6] = std::array::from_fn(|k| _mm256_set1_pd(w[k].y));
    let wz: [__m256d; 6] = std::array::from_fn(|k| _mm256_set1_pd(w[k].z));
    let lanes = |g: usize, f: fn(&Vector3<f64>) -> f64, first: bool| {
        let at = |i: usize| {
            let (a, b) = PAIR_GROUPS[g][i];
            f(&w[if first { a } else { b }])
        };
        _mm256_set_pd(at(3), at(2), at(1), at(0))
    };
    let zero = _mm256_setzero_pd();
    let mut spans_a_plane = false;
    for (g, keep) in KEEP.iter().enumerate() {
        let (ax, ay, az) = (
            lanes(g, |v| v.x, true),
            lanes(g, |v| v.y, true),
            lanes(g, |v| v.z, true),
        );
        let (bx, by, bz) = (
            lanes(g, |v| v.x, false),
            lanes(g, |v| v.y, false),
            lanes(g, |v| v.z, false),
        );
        // n = a × b as nalgebra forms it.
        let nx = _mm256_sub_pd(_mm256_mul_pd(ay, bz), _mm256_mul_pd(az, by));
        let ny = _mm256_sub_pd(_mm256_mul_pd(az, bx), _mm256_mul_pd(ax, bz));
        let nz = _mm256_sub_pd(_mm256_mul_pd(ax, by), _mm256_mul_pd(ay, bx));
        // norm_squared: 0 + ((x² + y²) + z²); adding +0 to a sum of squares
        // (≥ +0 or NaN) changes nothing, so it is left out.
        let nn = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(nx, nx), _mm256_mul_pd(ny, ny)),
            _mm256_mul_pd(nz, nz),
        );
        // `!(nn <= 1e-24)`: NaN counts as spanning, as in the scalar form.
        let live = _mm256_cmp_pd::<_CMP_NLE_UQ>(nn, _mm256_set1_pd(1e-24));
        let tol = _mm256_mul_pd(_mm256_set1_pd(WRENCH_TOL), _mm256_sqrt_pd(nn));
        let neg_tol = _mm256_xor_pd(tol, _mm256_set1_pd(-0.0));
        let (mut hi, mut lo) = (zero, zero);
        for k in 0..6 {
            let s = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(nx, wx[k]), _mm256_mul_pd(ny, wy[k])),
                _mm256_mul_pd(nz, wz[k]),
            );
            // SAFETY: `keep[k]` is four u64, the 32 bytes loaded.
            let keep = unsafe { _mm256_loadu_pd(keep[k].as_ptr().cast()) };
            let s = _mm256_and_pd(s, keep);
            hi = _mm256_max_pd(s, hi);
            lo = _mm256_min_pd(s, lo);
        }
        let both_sides = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_GT_OQ>(hi, tol),
            _mm256_cmp_pd::<_CMP_LT_OQ>(lo, neg_tol),
        );
        // A spanning plane with no generator strictly on one side supports
        // the cone: not force closure.
        if _mm256_movemask_pd(_mm256_andnot_pd(both_sides, live)) != 0 {
            return false;
        }
        spans_a_plane |= _mm256_movemask_pd(live) != 0;
    }
    spans_a_plane
}

/// The cheap necessary condition used to prune the enumeration: the three
/// one-sided cones (as direction arcs of width 2α around the normals) positively
/// span the plane, i.e. every cyclic gap between the normal angles is below
/// π + 2α. Arguments are normal angles sorted ascending within one turn.
#[inline]
pub fn cones_may_span(theta_sorted: [f64; 3], alpha_rad: f64) -> bool {
    // A little slack so that the filter never removes a triple that the exact
    // tests would accept at the rounding level.
    let g = std::f64::consts::PI + 2.0 * alpha_rad + 1e-9;
    let [a, b, c] = theta_sorted;
    b - a < g && c - b < g && std::f64::consts::TAU - (c - a) < g
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::testkit::{
        random_boundary_contact, random_convex_polygon, random_star_polygon,
    };
    use crate::rng::SplitMix64;
    use proptest::prelude::*;

    /// `force_closure_wrench` as first implemented (the planes in
    /// lexicographic order, scalar): the reference the fast forms must match.
    fn wrench_reference(c: &[PreparedContact; 3]) -> bool {
        let w = generators(c);
        let mut spans_a_plane = false;
        for a in 0..6 {
            for b in (a + 1)..6 {
                let n = w[a].cross(&w[b]);
                let nn = n.norm_squared();
                if nn <= 1e-24 {
                    continue;
                }
                spans_a_plane = true;
                let tol = WRENCH_TOL * nn.sqrt();
                let mut pos = false;
                let mut neg = false;
                for (k, wk) in w.iter().enumerate() {
                    if k == a || k == b {
                        continue;
                    }
                    let s = n.dot(wk);
                    pos |= s > tol;
                    neg |= s < -tol;
                }
                if !(pos && neg) {
                    return false;
                }
            }
        }
        spans_a_plane
    }

    /// Every form the dispatcher may take agrees with the reference.
    fn assert_all_agree(t: &[PreparedContact; 3]) -> Result<(), TestCaseError> {
        let expected = wrench_reference(t);
        prop_assert_eq!(force_closure_wrench(t), expected);
        prop_assert_eq!(force_closure_wrench_scalar(t), expected);
        #[cfg(target_arch = "x86_64")]
        if is_x86_feature_detected!("avx") {
            // SAFETY: AVX detected just above.
            prop_assert_eq!(unsafe { wrench_avx(t) }, expected);
        }
        Ok(())
    }

    /// A contact whose primitive wrenches are arbitrary vectors.
    fn with_wrenches(cw: Vector3<f64>, ccw: Vector3<f64>) -> PreparedContact {
        let z = Vector2::zeros();
        PreparedContact {
            p: z,
            normal: z,
            edge_cw: z,
            edge_ccw: z,
            wrench_cw: cw,
            wrench_ccw: ccw,
            normal_angle_rad: 0.0,
        }
    }

    fn component() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => -2.0f64..2.0,
            1 => prop::sample::select(vec![0.0, -0.0, 1.0, -1.0, 0.5, 1e-13, f64::NAN]),
        ]
    }

    fn vector() -> impl Strategy<Value = Vector3<f64>> {
        (component(), component(), component()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 4096, ..ProptestConfig::default() })]

        /// Triples on random polygons, as the planner and its bench make
        /// them (about a quarter are force closure).
        #[test]
        fn wrench_test_matches_the_reference_on_polygon_contacts(seed in any::<u64>()) {
            let mut rng = SplitMix64::new(seed);
            let nv = rng.below(9);
            let poly = if rng.below(2) == 0 {
                random_convex_polygon(&mut rng, 3 + nv, 0.05)
            } else {
                random_star_polygon(&mut rng, 4 + nv, 0.05, 0.3)
            };
            let (com, rho) = (poly.centroid(), poly.radius_about_centroid_m());
            let alpha = rng.uniform(0.0, 60.0).to_radians();
            let t = [0, 1, 2].map(|_| {
                let c = random_boundary_contact(&mut rng, &poly, 1e-3).1;
                PreparedContact::with_alpha(&c, com, rho, alpha)
            });
            assert_all_agree(&t)?;
            // The same contacts repeated or swapped (parallel generators,
            // coplanar sets: the degenerate and tolerance branches).
            assert_all_agree(&[t[0], t[0], t[1]])?;
            assert_all_agree(&[t[2], t[1], t[0]])?;
        }

        /// Arbitrary generators: zeros, signed zeros, parallel and nearly
        /// coplanar sets, NaN.
        #[test]
        fn wrench_test_matches_the_reference_on_arbitrary_generators(
            v in prop::array::uniform6(vector()),
            scale in prop::sample::select(vec![1.0f64, 1e-7, 1e6]),
            copies in prop::array::uniform6(0usize..6),
            copy in any::<bool>(),
        ) {
            let mut v = v.map(|x| x * scale);
            if copy {
                // Repeat or negate generators: degenerate planes.
                for (i, &j) in copies.iter().enumerate().skip(1) {
                    if j < i {
                        v[i] = if j % 2 == 0 { v[j] } else { -v[j] * 0.5 };
                    }
                }
            }
            let t = [0, 1, 2].map(|i| with_wrenches(v[2 * i], v[2 * i + 1]));
            assert_all_agree(&t)?;
        }
    }
}
