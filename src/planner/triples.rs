//! The grasp map's inner loop: force closure and quality of many contact triples
//! drawn from one set of contacts, with everything that depends on one contact or
//! one pair of contacts computed once per map instead of once per triple.
//!
//! Every quantity here is computed with the same floating-point operations, on the
//! same operands, as the per-triple functions it stands for ([`force_closure_wrench`]
//! and its reference form, …), so each verdict and value is the same bit for bit;
//! only operations whose result is independent of order (a conjunction, a maximum)
//! are regrouped. The tests of this module compare every function with the one it
//! replaces on random and degenerate triples.
//!
//! Contacts are indexed in the map's enumeration order (by normal angle); a triple
//! is `a < b < c`, the order in which the per-triple functions see it.
//!
//! [`force_closure_wrench`]: super::closure::force_closure_wrench

use nalgebra::{Point2, Vector2, Vector3};

use super::closure::{
    COLLINEAR_EPS, GeometricClosure, Sector, StrictHalfPlane, WRENCH_TOL, pattern_from_bits,
    sector_halfplanes,
};
use super::contact::{PreparedContact, cross2};
use super::focus::{
    ChebyshevBall, ClipScratch, Focus, HalfPlane, MAX_PIECE_PLANES, piece_chebyshev,
};

/// Side flags of generators against a plane: some strictly above the tolerance
/// (`POS`), some strictly below its negative (`NEG`).
const POS: u8 = 1;
const NEG: u8 = 2;
const BOTH: u8 = POS | NEG;

/// With side flags in one byte: the plane spans (is not degenerate).
const LIVE: u8 = 4;

/// A plane through the origin spanned by two primitive wrenches, as the wrench
/// test forms it.
#[derive(Debug, Clone, Copy)]
struct PairPlane {
    /// n = w_a × w_b.
    n: Vector3<f64>,
    /// WRENCH_TOL·|n|.
    tol: f64,
}

impl PairPlane {
    /// The plane, and [`LIVE`] when `!(|n|² <= 1e-24)` (the generators span a
    /// plane; NaN counts as spanning).
    #[inline(always)]
    fn new(wa: &Vector3<f64>, wb: &Vector3<f64>) -> (Self, u8) {
        let n = wa.cross(wb);
        let nn = n.norm_squared();
        let live = if nn > 1e-24 || nn.is_nan() { LIVE } else { 0 };
        (
            Self {
                n,
                tol: WRENCH_TOL * nn.sqrt(),
            },
            live,
        )
    }

    #[inline(always)]
    fn side(&self, w: &Vector3<f64>) -> u8 {
        let s = self.n.dot(w);
        (s > self.tol) as u8 | (((s < -self.tol) as u8) << 1)
    }
}

/// What the wrench test needs of one pair p < q: the four planes spanned by one
/// generator of each (index 2i + j for p's generator i and q's j).
#[derive(Debug, Clone, Copy)]
struct PairWrench {
    planes: [PairPlane; 4],
    /// Each plane's [`LIVE`] and the side flags of its other two generators
    /// within the pair.
    flags: [u8; 4],
    /// Some plane of the four is live.
    any_live: bool,
}

/// Side flags in `epsilon_l1`: strictly more than 1e-12 above or below a plane.
#[inline(always)]
fn eps_side(s: f64) -> u8 {
    (s > 1e-12) as u8 | (((s < -1e-12) as u8) << 1)
}

/// A plane of `epsilon_l1` through three generators of one pair p < q (scaled by
/// 1/cos α), the first of them one of p's (the first of p's for the planes
/// 0, 1, 2 of a pair, the second for plane 3).
#[derive(Debug, Clone, Copy, Default)]
struct EpsPlane {
    /// Unit normal n/|n| as `epsilon_l1` forms it.
    n: Vector3<f64>,
    /// n·w_first: the facet offset when the other points are below; (−n)·w_first
    /// (when they are above) is its negation unless it is a zero.
    out_below: f64,
}

/// `epsilon_l1`'s planes of one pair p < q, local generators (p0, p1, q0, q1):
/// (0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3).
#[derive(Debug, Clone, Copy, Default)]
struct EpsPair {
    planes: [EpsPlane; 4],
    /// Each plane's [`LIVE`] (`!(|n| < 1e-12)`) and the side flags of the pair's
    /// fourth generator.
    flags: [u8; 4],
}

/// How one `epsilon_l1` plane ends: not a facet, a facet with this offset, or a
/// plane holding all six points (ε = 0).
enum Facet {
    No,
    Offset(f64),
    Flat,
}

#[inline(always)]
fn facet(flags: u8, out_above: f64, out_below: f64) -> Facet {
    match flags {
        BOTH => Facet::No,
        0 => Facet::Flat,
        _ if flags & POS != 0 => Facet::Offset(out_above),
        _ => Facet::Offset(out_below),
    }
}

/// The normalised half-planes (as `focus_pieces` makes them) of a boundary
/// direction v at a contact, as a sector's lo edge and as its hi edge; those of
/// −v are the same two swapped (the lo normal of −v, (v.y, −v.x), is the hi
/// normal of v, exactly). [`NO_PLANE`] where `HalfPlane::new` gives none.
type FocusPlanes = [HalfPlane; 2];

/// Marks a missing [`FocusPlanes`] entry (`HalfPlane::new` gives none for a
/// zero or non-finite normal, so never a NaN one).
const NO_PLANE: HalfPlane = HalfPlane {
    normal: Vector2::new(f64::NAN, f64::NAN),
    offset: f64::NAN,
};

/// [`FocusPlanes`] of direction `v` at `apex`.
fn focus_planes(apex: Vector2<f64>, v: Vector2<f64>) -> FocusPlanes {
    sector_halfplanes(apex, &Sector { lo: v, hi: v })
        .map(|h| HalfPlane::new(h.a, h.b).unwrap_or(NO_PLANE))
}

/// Contact and pair tables for the triples of one contact list.
pub(crate) struct TripleTables {
    n: usize,
    /// The contacts.
    contacts: Vec<PreparedContact>,
    /// `epsilon_l1`'s generators of each contact (the primitive wrenches / cos α).
    eps_w: Vec<[Vector3<f64>; 2]>,
    /// `eps_w[p][1 − i] − eps_w[p][i]`.
    eps_within: Vec<[Vector3<f64>; 2]>,
    /// `epsilon_l1`'s planes of each pair p < q.
    eps_pairs: Vec<EpsPair>,
    /// Threshold of the division-free test that a plane through one generator of
    /// each contact is not a facet (see [`Self::epsilon`]); infinite to disable.
    eps_not_facet: f64,
    /// Focus half-planes of each contact's cone edges: `[edge (cw, ccw)]`.
    focus_edges: Vec<[FocusPlanes; 2]>,
    /// … of each pair p < q's rays: `[ray (p → q at p, q → p at q)]`.
    focus_rays: Vec<[FocusPlanes; 2]>,
    /// The two primitive wrenches of each contact (cw, ccw edge).
    gens: Vec<[Vector3<f64>; 2]>,
    /// Whether the plane of each contact's own two generators is [`LIVE`].
    own_live: Vec<bool>,
    /// `own_sides[p·n + q]`: side flags of q's generators against p's own plane.
    own_sides: Vec<u8>,
    /// Pair data, upper triangle p < q (see [`Self::pair_index`]).
    pairs: Vec<PairWrench>,
}

impl TripleTables {
    /// Tables for `contacts` (in enumeration order), friction half-angle `alpha_rad`.
    pub(crate) fn new(contacts: &[PreparedContact], alpha_rad: f64) -> Self {
        let n = contacts.len();
        let gens: Vec<[Vector3<f64>; 2]> = contacts
            .iter()
            .map(|c| [c.wrench_cw, c.wrench_ccw])
            .collect();
        let (own, own_live): (Vec<PairPlane>, Vec<bool>) = gens
            .iter()
            .map(|g| {
                let (plane, live) = PairPlane::new(&g[0], &g[1]);
                (plane, live != 0)
            })
            .unzip();
        let mut own_sides = vec![0u8; n * n];
        for (p, plane) in own.iter().enumerate() {
            for (q, g) in gens.iter().enumerate() {
                own_sides[p * n + q] = plane.side(&g[0]) | plane.side(&g[1]);
            }
        }
        let mut pairs = Vec::with_capacity(n * n.saturating_sub(1) / 2);
        for p in 0..n {
            for q in (p + 1)..n {
                let (gp, gq) = (&gens[p], &gens[q]);
                let mut flags = [0u8; 4];
                let planes: [PairPlane; 4] = std::array::from_fn(|k| {
                    let (i, j) = (k >> 1, k & 1);
                    let (plane, live) = PairPlane::new(&gp[i], &gq[j]);
                    flags[k] = live | plane.side(&gp[1 - i]) | plane.side(&gq[1 - j]);
                    plane
                });
                pairs.push(PairWrench {
                    any_live: flags.iter().any(|f| f & LIVE != 0),
                    flags,
                    planes,
                });
            }
        }
        // As epsilon_l1 scales them.
        let k = 1.0 / alpha_rad.cos();
        let eps_w: Vec<[Vector3<f64>; 2]> = gens.iter().map(|g| [g[0] * k, g[1] * k]).collect();
        let eps_within = eps_w.iter().map(|w| [w[1] - w[0], w[0] - w[1]]).collect();
        let mut eps_pairs = Vec::with_capacity(pairs.len());
        for p in 0..n {
            for q in (p + 1)..n {
                let l = [eps_w[p][0], eps_w[p][1], eps_w[q][0], eps_w[q][1]];
                let mut pair = EpsPair::default();
                for (k, (a, b, d, m)) in [(0, 1, 2, 3), (0, 1, 3, 2), (0, 2, 3, 1), (1, 2, 3, 0)]
                    .into_iter()
                    .enumerate()
                {
                    let n = (l[b] - l[a]).cross(&(l[d] - l[a]));
                    let len = n.norm();
                    if len < 1e-12 {
                        continue;
                    }
                    let n = n / len;
                    pair.planes[k] = EpsPlane {
                        n,
                        out_below: n.dot(&l[a]),
                    };
                    pair.flags[k] = LIVE | eps_side(n.dot(&(l[m] - l[a])));
                }
                eps_pairs.push(pair);
            }
        }
        // A plane's side test is |s| > 1e-12 with s = (n/|n|)·v as rounded; with
        // u = n·v (no division), |s − u/|n|| < 7.1·2⁻⁵³·|v|₁, and |v|₁ (a
        // difference of two generators) is below `v_max`. So u > |n|·(1e-12 +
        // 1e-14·v_max) (the margin more than ten times that error, and than the
        // rounding of the bound itself) implies s > 1e-12, and likewise below;
        // |n|₁·(1 + 1e-12), as computed, is at least |n| as computed.
        let w_max = eps_w
            .iter()
            .flatten()
            .map(|w| w.x.abs() + w.y.abs() + w.z.abs())
            .fold(0.0, f64::max);
        let v_max = 2.0 * w_max * (1.0 + 1e-12);
        let eps_not_facet = if v_max.is_finite() {
            (1e-12 + 1e-14 * v_max.max(1.0)) * (1.0 + 1e-12)
        } else {
            f64::INFINITY
        };
        let focus_edges = contacts
            .iter()
            .map(|c| [focus_planes(c.p, c.edge_cw), focus_planes(c.p, c.edge_ccw)])
            .collect();
        let mut focus_rays = Vec::with_capacity(pairs.len());
        for p in 0..n {
            for q in (p + 1)..n {
                let (cp, cq) = (&contacts[p], &contacts[q]);
                // The rays as the geometric test forms them: (p_j − p_i)·1.
                focus_rays.push([
                    focus_planes(cp.p, (cq.p - cp.p) * 1.0),
                    focus_planes(cq.p, (cp.p - cq.p) * 1.0),
                ]);
            }
        }
        Self {
            n,
            contacts: contacts.to_vec(),
            focus_edges,
            focus_rays,
            gens,
            own_live,
            own_sides,
            pairs,
            eps_w,
            eps_within,
            eps_pairs,
            eps_not_facet,
        }
    }

    /// Position of pair p < q in the upper-triangle tables.
    #[inline(always)]
    fn pair_index(&self, p: usize, q: usize) -> usize {
        debug_assert!(p < q && q < self.n);
        p * (2 * self.n - p - 1) / 2 + (q - p - 1)
    }

    /// The planes of `epsilon_l1` through one generator of each of a < b < c:
    /// generator i of a, j of b, k of c. `dab[i][j] = w_b_j − w_a_i`,
    /// `dac[i][k] = w_c_k − w_a_i`.
    #[inline(always)]
    fn eps_across(
        &self,
        a: usize,
        (i, j, k): (usize, usize, usize),
        dab: &[[Vector3<f64>; 2]; 2],
        dac: &[[Vector3<f64>; 2]; 2],
    ) -> Facet {
        let n = dab[i][j].cross(&dac[i][k]);
        let others = [&self.eps_within[a][i], &dab[i][1 - j], &dac[i][1 - k]];
        // Most of these planes have generators clearly on both sides, decided
        // without the norm's square root or the division (see `eps_not_facet`;
        // |n|₁ bounds |n|). Such a plane is no facet whether or not it is
        // degenerate, so that test can come second.
        let lim = (n.x.abs() + n.y.abs() + n.z.abs()) * self.eps_not_facet;
        let (mut above, mut below) = (false, false);
        for v in others {
            let u = n.dot(v);
            above |= u > lim;
            below |= u < -lim;
        }
        if above && below {
            return Facet::No;
        }
        let len = n.norm();
        if len < 1e-12 {
            return Facet::No;
        }
        let n = n / len;
        let flags = others.iter().fold(0, |f, v| f | eps_side(n.dot(v)));
        let w = &self.eps_w[a][i];
        facet(flags, (-n).dot(w), n.dot(w))
    }

    /// [`epsilon_l1`](super::quality::epsilon_l1) of contacts `a < b < c` (the
    /// same value, bit for bit): its 20 planes in its order, the 12 within one
    /// pair from the pair table (with the third contact's two side tests), the 8
    /// across all three computed here, most of those rejected as facets without
    /// normalising their normal.
    pub(crate) fn epsilon(&self, a: usize, b: usize, c: usize) -> f64 {
        let w = &self.eps_w;
        let dab: [[Vector3<f64>; 2]; 2] =
            std::array::from_fn(|i| [w[b][0] - w[a][i], w[b][1] - w[a][i]]);
        let dac: [[Vector3<f64>; 2]; 2] =
            std::array::from_fn(|i| [w[c][0] - w[a][i], w[c][1] - w[a][i]]);
        let dba: [[Vector3<f64>; 2]; 2] =
            std::array::from_fn(|i| [w[a][0] - w[b][i], w[a][1] - w[b][i]]);
        let (ab, ac, bc) = (
            &self.eps_pairs[self.pair_index(a, b)],
            &self.eps_pairs[self.pair_index(a, c)],
            &self.eps_pairs[self.pair_index(b, c)],
        );
        // Plane k of pair (p, q), first generator `first`; the third contact's
        // generators relative to it.
        let within = |pair: &EpsPair, k: usize, first: &Vector3<f64>, third: &[Vector3<f64>; 2]| {
            let flags = pair.flags[k];
            if flags & LIVE == 0 {
                return Facet::No;
            }
            let pl = &pair.planes[k];
            let flags =
                (flags | eps_side(pl.n.dot(&third[0])) | eps_side(pl.n.dot(&third[1]))) & BOTH;
            let above = if pl.out_below != 0.0 {
                -pl.out_below
            } else {
                (-pl.n).dot(first)
            };
            facet(flags, above, pl.out_below)
        };
        let mut eps = f64::INFINITY;
        let mut found = false;
        macro_rules! plane {
            ($f:expr) => {
                match $f {
                    Facet::No => {}
                    Facet::Flat => return 0.0,
                    Facet::Offset(o) => {
                        eps = eps.min(o);
                        found = true;
                    }
                }
            };
        }
        // epsilon_l1's order: (a, b, d) ascending over the generators
        // a0 a1 b0 b1 c0 c1.
        let (wa, wb) = (&w[a], &w[b]);
        plane!(within(ab, 0, &wa[0], &dac[0]));
        plane!(within(ab, 1, &wa[0], &dac[0]));
        plane!(within(ac, 0, &wa[0], &dab[0]));
        plane!(within(ac, 1, &wa[0], &dab[0]));
        plane!(within(ab, 2, &wa[0], &dac[0]));
        plane!(self.eps_across(a, (0, 0, 0), &dab, &dac));
        plane!(self.eps_across(a, (0, 0, 1), &dab, &dac));
        plane!(self.eps_across(a, (0, 1, 0), &dab, &dac));
        plane!(self.eps_across(a, (0, 1, 1), &dab, &dac));
        plane!(within(ac, 2, &wa[0], &dab[0]));
        plane!(within(ab, 3, &wa[1], &dac[1]));
        plane!(self.eps_across(a, (1, 0, 0), &dab, &dac));
        plane!(self.eps_across(a, (1, 0, 1), &dab, &dac));
        plane!(self.eps_across(a, (1, 1, 0), &dab, &dac));
        plane!(self.eps_across(a, (1, 1, 1), &dab, &dac));
        plane!(within(ac, 3, &wa[1], &dab[1]));
        plane!(within(bc, 0, &wb[0], &dba[0]));
        plane!(within(bc, 1, &wb[0], &dba[0]));
        plane!(within(bc, 2, &wb[0], &dba[0]));
        plane!(within(bc, 3, &wb[1], &dba[1]));
        if found { eps } else { 0.0 }
    }

    /// [`force_closure_geometric`](super::closure::force_closure_geometric) of
    /// contacts `a < b < c`, with what [`Self::best_focus`] needs; `None` when
    /// the contacts are collinear (that branch is left to the per-triple function).
    ///
    /// The 24 sectors (contact, wedge side, barycentric signs) are decided from
    /// the signs of six cross products per contact instead of the 200-odd the
    /// per-triple test forms (each of its cross products of boundary directions is
    /// ± one of these six, exactly, and only their signs are used); the
    /// half-planes and the elimination of each pattern are its own.
    pub(crate) fn geometric(&self, a: usize, b: usize, c: usize) -> Option<TripleGeometry> {
        let ids = [a, b, c];
        let (ca, cb, cc) = (&self.contacts[a], &self.contacts[b], &self.contacts[c]);
        let frames = [
            ContactFrame::new(ca, cb.p - ca.p, cc.p - ca.p),
            ContactFrame::new(cb, cc.p - cb.p, ca.p - cb.p),
            ContactFrame::new(cc, ca.p - cc.p, cb.p - cc.p),
        ];
        // cross2(c[1].p − c[0].p, c[2].p − c[0].p), as the per-triple test forms it.
        let o = cross2(frames[0].dirs[2], frames[0].dirs[3]);
        if o.abs() <= COLLINEAR_EPS {
            return None;
        }
        let codes = [
            frames[0].sector_codes(),
            frames[1].sector_codes(),
            frames[2].sector_codes(),
        ];
        let nonempty = codes.map(|c| {
            c.iter().enumerate().fold(0usize, |m, (i, &code)| {
                m | (((code != EMPTY) as usize) << i)
            })
        });
        // The patterns whose three sectors are all non-empty.
        let mut open = PATTERNS_WITH[0][nonempty[0]]
            & PATTERNS_WITH[1][nonempty[1]]
            & PATTERNS_WITH[2][nonempty[2]];
        let mut certified = 0u16;
        while open != 0 {
            let bits = open.trailing_zeros() as usize;
            open &= open - 1;
            let mut hp = [StrictHalfPlane {
                a: Vector2::zeros(),
                b: 0.0,
            }; 6];
            for i in 0..3 {
                let code = codes[i][PATTERN_SLOTS[bits][i] as usize];
                let h = sector_halfplanes(frames[i].p, &frames[i].sector(code));
                hp[2 * i] = h[0];
                hp[2 * i + 1] = h[1];
            }
            if halfplanes_feasible(&hp) {
                certified |= 1 << bits;
            }
        }
        Some(TripleGeometry {
            closure: GeometricClosure {
                certified,
                collinear: false,
            },
            ids,
            codes,
        })
    }

    /// The normalised half-plane of direction `dir` of contact i of a triple in
    /// `role` (0 lo, 1 hi), what `focus_pieces` makes of it; `pairs` are the
    /// triple's pair-table positions (ab, ac, bc).
    #[inline(always)]
    fn focus_plane(
        &self,
        ids: &[usize; 3],
        pairs: &[usize; 3],
        i: usize,
        dir: Dir,
        role: usize,
    ) -> HalfPlane {
        // The ray of contact i toward contact i + 1 and i + 2 (mod 3): which pair,
        // and which of its two rays (from its lower contact or back).
        const RAYS: [[(usize, usize); 2]; 3] =
            [[(0, 0), (1, 0)], [(2, 0), (0, 1)], [(1, 1), (2, 1)]];
        // A negated direction's plane in one role is the direction's in the other.
        let role = role ^ (dir & NEGATED != 0) as usize;
        match dir & 3 {
            base @ (0 | 1) => self.focus_edges[ids[i]][base as usize][role],
            base => {
                let (pair, ray) = RAYS[i][base as usize - 2];
                self.focus_rays[pairs[pair]][ray][role]
            }
        }
    }

    /// [`best_focus`](super::focus::best_focus) of a triple whose geometric test
    /// [`Self::geometric`] gave `g` (the same focus bit for bit).
    pub(crate) fn best_focus(
        &self,
        g: &TripleGeometry,
        com: Point2<f64>,
        rho_m: f64,
        window_rho: f64,
        scratch: &mut ClipScratch,
    ) -> Option<Focus> {
        let certified = g.closure.certified;
        let [a, b, c] = g.ids;
        let pairs = [
            self.pair_index(a, b),
            self.pair_index(a, c),
            self.pair_index(b, c),
        ];
        // Only the forward pattern (bits 0) when it certifies: the seed's case.
        let bits_range = if g.closure.forward_focus() {
            0..1
        } else {
            0..16
        };
        let mut best: Option<(ChebyshevBall, u8)> = None;
        'pieces: for bits in bits_range {
            if certified & (1 << bits) == 0 {
                continue;
            }
            let Some(sectors) = pattern_codes(&g.codes, bits) else {
                continue;
            };
            let mut planes = [NO_PLANE; MAX_PIECE_PLANES];
            for (i, &code) in sectors.iter().enumerate() {
                for (role, dir) in [code & 7, code >> 3].into_iter().enumerate() {
                    let plane = self.focus_plane(&g.ids, &pairs, i, dir, role);
                    if plane.normal.x.is_nan() {
                        continue 'pieces;
                    }
                    planes[2 * i + role] = plane;
                }
            }
            for (slot, n) in planes[6..].iter_mut().zip([
                Vector2::new(1.0, 0.0),
                Vector2::new(-1.0, 0.0),
                Vector2::new(0.0, 1.0),
                Vector2::new(0.0, -1.0),
            ]) {
                *slot = HalfPlane {
                    normal: n,
                    offset: -window_rho,
                };
            }
            if let Some(ball) = piece_chebyshev(&planes, scratch)
                && best.is_none_or(|(b, _)| ball.radius > b.radius)
            {
                best = Some((ball, bits));
            }
        }
        best.map(|(ball, bits)| {
            let point = com + ball.centre * rho_m;
            Focus {
                point,
                radius_m: ball.radius * rho_m,
                offset_m: ball.centre.norm() * rho_m,
                pattern: pattern_from_bits(bits, false),
            }
        })
    }

    /// [`force_closure_wrench`](super::closure::force_closure_wrench) of contacts
    /// `a < b < c`: the same 15 pair planes, the same side tests, the same verdict
    /// (every spanning plane has generators strictly on both sides, and some plane
    /// spans). The planes of one contact's own cone edges, which reject most
    /// triples, need only table look-ups; the 12 planes of two contacts need the
    /// third contact's two side tests.
    #[inline]
    pub(crate) fn wrench(&self, a: usize, b: usize, c: usize) -> bool {
        let n = self.n;
        let own_fails = |p: usize, q: usize, r: usize| {
            self.own_live[p] && (self.own_sides[p * n + q] | self.own_sides[p * n + r]) != BOTH
        };
        if own_fails(a, b, c) || own_fails(b, a, c) || own_fails(c, a, b) {
            return false;
        }
        let (ab, ac, bc) = (
            &self.pairs[self.pair_index(a, b)],
            &self.pairs[self.pair_index(a, c)],
            &self.pairs[self.pair_index(b, c)],
        );
        for (pair, third) in [(ab, c), (ac, b), (bc, a)] {
            let g = &self.gens[third];
            for (plane, &flags) in pair.planes.iter().zip(&pair.flags) {
                if flags & LIVE != 0
                    && ((flags | plane.side(&g[0]) | plane.side(&g[1])) & BOTH) != BOTH
                {
                    return false;
                }
            }
        }
        self.own_live[a]
            || self.own_live[b]
            || self.own_live[c]
            || ab.any_live
            || ac.any_live
            || bc.any_live
    }
}

/// A contact of a triple as the geometric test sees it: its position and its
/// eight boundary directions ([`Dir`]).
#[derive(Debug, Clone, Copy)]
struct ContactFrame {
    p: Vector2<f64>,
    /// Indexed by [`Dir`]: the cone edges cw, ccw, and p_j − p_i, p_k − p_i
    /// (j = i + 1, k = i + 2 mod 3), then the same negated as the per-triple test
    /// negates them (an edge for the backward nappe, a ray by its barycentric sign
    /// −1).
    dirs: [Vector2<f64>; 8],
}

/// A boundary direction of a sector: bits 0–1 the base (0 the cw edge, 1 the ccw
/// edge, 2 toward j, 3 toward k), bit 2 set when negated.
type Dir = u8;
const NEGATED: Dir = 4;
/// No sector.
const EMPTY: u8 = u8::MAX;

impl ContactFrame {
    #[inline(always)]
    fn new(c: &PreparedContact, toward_j: Vector2<f64>, toward_k: Vector2<f64>) -> Self {
        Self {
            p: c.p,
            dirs: [
                c.edge_cw,
                c.edge_ccw,
                toward_j * 1.0,
                toward_k * 1.0,
                -c.edge_cw,
                -c.edge_ccw,
                toward_j * -1.0,
                toward_k * -1.0,
            ],
        }
    }

    /// The sector of a code `lo | hi << 3`.
    #[inline(always)]
    fn sector(&self, code: u8) -> Sector {
        Sector {
            lo: self.dirs[(code & 7) as usize],
            hi: self.dirs[(code >> 3) as usize],
        }
    }

    /// The sectors (as `lo | hi << 3`, or [`EMPTY`]) of this contact for wedge side
    /// bi and barycentric signs bj, bk of the next two contacts, at index
    /// `bi | bj << 1 | bk << 2`: `intersect(wedge(bi), barycentric_sector(bj, bk))`
    /// of the per-triple test. Each cross product of two boundary directions it
    /// forms is ± one of six (exactly: negating a factor or swapping the two
    /// negates the result, up to the sign of a zero), and it only compares them
    /// with zero, so the sectors are a function of the six signs: [`SECTORS`].
    #[inline(always)]
    fn sector_codes(&self) -> [u8; 8] {
        let [cw, ccw, tj, tk, ..] = self.dirs;
        let index = sign_class(cross2(cw, ccw))
            | sign_class(cross2(cw, tj)) << 2
            | sign_class(cross2(cw, tk)) << 4
            | sign_class(cross2(ccw, tj)) << 6
            | sign_class(cross2(ccw, tk)) << 8
            | sign_class(cross2(tj, tk)) << 10;
        SECTORS[index]
    }
}

/// The sign class of a cross product: 0 zero, 1 positive, 2 negative, 3 NaN.
#[inline(always)]
fn sign_class(v: f64) -> usize {
    (v > 0.0) as usize | (((v < 0.0) as usize) << 1) | ((v.is_nan() as usize) * 3)
}

/// [`ContactFrame::sector_codes`] for every combination of the six sign classes
/// (of base pairs (0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3), two bits each,
/// in that order): the per-triple test's `intersect` and `barycentric_sector`
/// run on signs instead of vectors.
static SECTORS: [[u8; 8]; 4096] = {
    let mut table = [[EMPTY; 8]; 4096];
    let mut classes = 0;
    while classes < 4096 {
        let mut index = 0;
        while index < 8 {
            table[classes][index] = sector_of_signs(classes, index);
            index += 1;
        }
        classes += 1;
    }
    table
};

/// One entry of [`SECTORS`].
const fn sector_of_signs(classes: usize, index: usize) -> u8 {
    // Class of cross2(x, y) for directions x, y of different bases.
    const fn cross(classes: usize, x: Dir, y: Dir) -> usize {
        let (bx, by) = ((x & 3) as usize, (y & 3) as usize);
        let (lo, hi) = if bx < by { (bx, by) } else { (by, bx) };
        let pair = match (lo, hi) {
            (0, 1) => 0,
            (0, 2) => 1,
            (0, 3) => 2,
            (1, 2) => 3,
            (1, 3) => 4,
            _ => 5,
        };
        let c = (classes >> (2 * pair)) & 3;
        let flip = ((x ^ y) & NEGATED != 0) != (bx > by);
        // Negation swaps positive and negative; zero and NaN stay.
        if flip { (c & 1) << 1 | (c >> 1) & 1 } else { c }
    }
    const fn ge0(c: usize) -> bool {
        c == 0 || c == 1
    }
    const fn gt0(c: usize) -> bool {
        c == 1
    }
    const fn in_closed(classes: usize, d: Dir, lo: Dir, hi: Dir) -> bool {
        ge0(cross(classes, lo, d)) && ge0(cross(classes, d, hi))
    }
    const fn neg(index: usize, bit: usize) -> Dir {
        if index & bit != 0 { NEGATED } else { 0 }
    }
    let (w_lo, w_hi) = (neg(index, 1), 1 | neg(index, 1));
    let (rj, rk) = (2 | neg(index, 2), 3 | neg(index, 4));
    let (b_lo, b_hi) = if gt0(cross(classes, rj, rk)) {
        (rj, rk)
    } else {
        (rk, rj)
    };
    let lo = if in_closed(classes, b_lo, w_lo, w_hi) {
        b_lo
    } else if in_closed(classes, w_lo, b_lo, b_hi) {
        w_lo
    } else {
        return EMPTY;
    };
    let hi = if in_closed(classes, b_hi, w_lo, w_hi) {
        b_hi
    } else if in_closed(classes, w_hi, b_lo, b_hi) {
        w_hi
    } else {
        return EMPTY;
    };
    if gt0(cross(classes, lo, hi)) {
        lo | hi << 3
    } else {
        EMPTY
    }
}

/// For each pattern `bits` (as the geometric test numbers them: s = bits & 7 the
/// behind flags, σ = s, or its complement when bits & 8), the index into
/// [`ContactFrame::sector_codes`] of each contact's sector: wedge side s_i and
/// barycentric signs σ_j, σ_k.
const PATTERN_SLOTS: [[u8; 3]; 16] = {
    let mut slots = [[0u8; 3]; 16];
    let mut bits = 0;
    while bits < 16 {
        let s = bits & 7;
        let sig = if bits & 8 != 0 { !s & 7 } else { s };
        let mut i = 0;
        while i < 3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            slots[bits][i] = (((s >> i) & 1) | ((sig >> j) & 1) << 1 | ((sig >> k) & 1) << 2) as u8;
            i += 1;
        }
        bits += 1;
    }
    slots
};

/// `PATTERNS_WITH[i][m]`: the patterns (bit `bits`) whose sector at contact i is
/// in the set m of that contact's non-empty sectors, leaving out the two with all
/// barycentric signs negative (σ = 7, an empty region the test skips).
const PATTERNS_WITH: [[u16; 256]; 3] = {
    let mut t = [[0u16; 256]; 3];
    let mut i = 0;
    while i < 3 {
        let mut m = 0;
        while m < 256 {
            let mut bits = 0;
            while bits < 16 {
                let s = bits & 7;
                let sig = if bits & 8 != 0 { !s & 7 } else { s };
                if sig != 7 && m & (1 << PATTERN_SLOTS[bits][i]) != 0 {
                    t[i][m] |= 1 << bits;
                }
                bits += 1;
            }
            m += 1;
        }
        i += 1;
    }
    t
};

/// The three sectors of pattern `bits` (as in `pattern_sectors`), or `None` if
/// one is empty.
#[inline(always)]
fn pattern_codes(codes: &[[u8; 8]; 3], bits: u8) -> Option<[u8; 3]> {
    let slots = PATTERN_SLOTS[bits as usize];
    let out = [0, 1, 2].map(|i| codes[i][slots[i] as usize]);
    (!out.contains(&EMPTY)).then_some(out)
}

/// `strict_halfplanes_feasible` of six half-planes, the same verdict: its bounds
/// (each from the same operations) only tighten, so it stops as soon as they
/// cross or a one-dimensional constraint fails.
#[inline(always)]
fn halfplanes_feasible(hp: &[StrictHalfPlane; 6]) -> bool {
    let mut lo = f64::NEG_INFINITY;
    let mut hi = f64::INFINITY;
    // g·x > h; false when infeasible.
    let mut one_d = |g: f64, h: f64| -> bool {
        if g > 0.0 {
            lo = lo.max(h / g);
        } else if g < 0.0 {
            hi = hi.min(h / g);
        } else if h >= 0.0 {
            return false;
        }
        lo < hi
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

/// The geometric test of one non-collinear triple, kept for its focus.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TripleGeometry {
    /// The verdict.
    pub(crate) closure: GeometricClosure,
    /// The contacts a < b < c.
    ids: [usize; 3],
    codes: [[u8; 8]; 3],
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polygon;
    use crate::planner::closure::{force_closure_geometric, force_closure_wrench};
    use crate::planner::contact::Contact;
    use crate::planner::focus::best_focus;
    use crate::planner::quality::epsilon_l1;
    use crate::planner::testkit::{
        random_boundary_contact, random_convex_polygon, random_star_polygon,
    };
    use crate::rng::SplitMix64;
    use proptest::prelude::*;

    struct Set {
        contacts: Vec<PreparedContact>,
        com: Point2<f64>,
        rho: f64,
        alpha: f64,
    }

    /// Contacts on a random polygon, some repeated (parallel and equal
    /// generators), or the edge midpoints of an axis-aligned shape about its
    /// centre (exact zeros, parallel and collinear contacts), in normal-angle
    /// order as the planner enumerates them.
    fn contacts(seed: u64) -> Set {
        let mut rng = SplitMix64::new(seed);
        let alpha = match rng.below(4) {
            0 => 17f64.to_radians(),
            _ => rng.uniform(0.1, 80.0).to_radians(),
        };
        let nv = rng.below(9);
        let kind = rng.below(5);
        let poly = match kind {
            0 | 1 => random_convex_polygon(&mut rng, 3 + nv, 0.05),
            2 | 3 => random_star_polygon(&mut rng, 4 + nv, 0.05, 0.3),
            _ => {
                let s = 0.01 * (1 + rng.below(3)) as f64;
                let v = [
                    (0.0, 0.0),
                    (2.0, 0.0),
                    (2.0, 1.0),
                    (1.0, 1.0),
                    (1.0, 2.0),
                    (0.0, 2.0),
                ];
                Polygon::new(
                    v.iter()
                        .map(|&(x, y)| Point2::new(x * s - s, y * s - s))
                        .collect(),
                )
                .unwrap()
            }
        };
        let com = if kind == 4 && rng.below(2) == 0 {
            Point2::origin()
        } else {
            poly.centroid()
        };
        let rho = poly.radius_about_centroid_m();
        let mut v: Vec<PreparedContact> = if kind == 4 {
            poly.edges()
                .flat_map(|e| {
                    [0.5, 0.25].map(|t| {
                        PreparedContact::with_alpha(
                            &Contact::new(e.point_at(t), e.inward_normal),
                            com,
                            rho,
                            alpha,
                        )
                    })
                })
                .collect()
        } else {
            (0..3 + rng.below(10))
                .map(|_| {
                    let c = random_boundary_contact(&mut rng, &poly, 1e-3).1;
                    PreparedContact::with_alpha(&c, com, rho, alpha)
                })
                .collect()
        };
        for _ in 0..rng.below(3) {
            let k = rng.below(v.len());
            v.push(v[k]);
        }
        v.sort_by(|x, y| x.normal_angle_rad.total_cmp(&y.normal_angle_rad));
        Set {
            contacts: v,
            com,
            rho,
            alpha,
        }
    }

    /// A contact whose primitive wrenches are the given vectors (nothing else
    /// of it is used by the wrench test and ε).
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
            1 => prop::sample::select(vec![0.0, -0.0, 1.0, -1.0, 0.5]),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 4096, ..ProptestConfig::default() })]

        /// ε and the wrench test on generators placed on or within a few 1e-12 of
        /// one plane (where a side test is decided at its tolerance, and the
        /// division-free shortcut must step aside), or repeated.
        #[test]
        fn near_coplanar_generators_give_the_same_epsilon_and_verdict(
            v in prop::array::uniform6((component(), component(), component())),
            on_plane in prop::array::uniform6(any::<bool>()),
            offsets in prop::array::uniform6(prop::sample::select(vec![
                0.0, 1e-13, -1e-13, 9e-13, -9e-13, 1e-12, -1e-12, 1.1e-12, -1.1e-12, 3e-12, -3e-12, 1e-11,
            ])),
            normal in (component(), component(), component()),
            alpha in 0.05..1.3f64,
            repeat in any::<bool>(),
        ) {
            let n = Vector3::new(normal.0, normal.1, normal.2);
            let n = if n.norm() > 1e-3 { n / n.norm() } else { Vector3::z() };
            let mut w: Vec<Vector3<f64>> = v
                .iter()
                .zip(on_plane)
                .zip(offsets)
                .map(|((&(x, y, z), on), off)| {
                    let p = Vector3::new(x, y, z);
                    // Onto the plane n·w = 0.3 (so ε's facets pass near the
                    // points), then off it by `off`.
                    if on { p - n * (n.dot(&p) - 0.3) + n * off } else { p }
                })
                .collect();
            if repeat {
                w[3] = w[0];
            }
            let cs: Vec<PreparedContact> = (0..3).map(|i| with_wrenches(w[2 * i], w[2 * i + 1])).collect();
            let t = TripleTables::new(&cs, alpha);
            let tri = [cs[0], cs[1], cs[2]];
            prop_assert_eq!(format!("{:?}", t.epsilon(0, 1, 2)), format!("{:?}", epsilon_l1(&tri, alpha)));
            prop_assert_eq!(t.wrench(0, 1, 2), force_closure_wrench(&tri));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 1024, ..ProptestConfig::default() })]

        /// Every function against the per-triple one it stands for, on every
        /// triple of the set, bit for bit (floats compared by their `Debug`
        /// text, which tells -0.0 from 0.0).
        #[test]
        fn every_triple_is_decided_and_measured_as_by_the_per_triple_functions(
            seed in any::<u64>(),
            window in prop_oneof![Just(2.0f64), 0.05..6.0f64],
        ) {
            let set = contacts(seed);
            let v = &set.contacts;
            let t = TripleTables::new(v, set.alpha);
            let mut scratch = ClipScratch::new();
            for a in 0..v.len() {
                for b in (a + 1)..v.len() {
                    for c in (b + 1)..v.len() {
                        let tri = [v[a], v[b], v[c]];
                        prop_assert_eq!(t.wrench(a, b, c), force_closure_wrench(&tri));
                        prop_assert_eq!(
                            format!("{:?}", t.epsilon(a, b, c)),
                            format!("{:?}", epsilon_l1(&tri, set.alpha))
                        );
                        let geo = force_closure_geometric(&tri);
                        match t.geometric(a, b, c) {
                            None => prop_assert!(geo.collinear()),
                            Some(g) => {
                                prop_assert_eq!(g.closure, geo);
                                if geo.is_force_closure() {
                                    prop_assert_eq!(
                                        format!("{:?}", t.best_focus(&g, set.com, set.rho, window, &mut scratch)),
                                        format!("{:?}", best_focus(&tri, &geo, set.com, set.rho, window))
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}
