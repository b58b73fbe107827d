//! 8x8 DCT-II / DCT-III via rustdct, planned once, scratch preallocated.
//!
//! rustdct computes unnormalised 1-D transforms:
//! DCT-II `X_k = Σ_n x_n cos(π k (2n+1) / 16)` and DCT-III
//! `y_n = x_0 / 2 + Σ_{k≥1} x_k cos(π k (2n+1) / 16)`.
//! JPEG (T.81 A.3.3) uses `F(u) = C(u)/2 · Σ_x f(x) cos(…)` and
//! `f(x) = Σ_u C(u)/2 · F(u) cos(…)` with `C(0) = 1/√2`, `C(u) = 1` otherwise,
//! so the forward scale per axis is `C(u)/2` and the inverse pre-scale is
//! `1/√2` for `u = 0` and `1/2` otherwise. The codec folds these into its
//! quantization tables; [`Dct8::forward`] / [`Dct8::inverse`] apply them.
//!
//! The transform is the 8-point split-radix butterfly that
//! `DctPlanner::plan_dct2(8)` returns, held by value: calls through the
//! planner's `Arc<dyn TransformType2And3>` cost a virtual call and a length
//! check each, 16 per block, which measured twice the time of the statically
//! dispatched, inlined butterfly (≈190 ns vs ≈95 ns per 2-D block on this
//! machine). A unit test checks that both give bit-identical results.
//!
//! The 2-D transform is rows, transpose, rows. The raw passes leave the
//! coefficients *transposed* (index `u * 8 + v`, u horizontal frequency, v
//! vertical), which the codec's zig-zag table accounts for; the public
//! methods transpose back to natural order (`v * 8 + u`).
//!
//! The forward transform the encoder runs per block ([`Dct8::forward_raw`])
//! computes the same passes four rows at a time: after a 4x4 transpose,
//! element n of four rows sits in one SSE register, so the butterfly's
//! operations ([`dct2_lanes`]), replayed on registers, transform the four
//! rows at once, one instruction per operation instead of four. Each lane
//! performs exactly the scalar butterfly's operations in the same order, with
//! the same constants (read back from the butterfly itself), so the
//! coefficients are bit-identical; the transposes between the passes stay in
//! registers and land the coefficients in natural order. Tests compare
//! against [`Dct8::forward_raw_transposed`].

use rustdct::algorithm::type2and3_butterflies::Type2And3Butterfly8;
use rustdct::{Dct2, Dct3, RequiredScratch};

/// Forward per-axis scale C(u)/2.
pub(crate) const FORWARD_AXIS_SCALE: [f32; 8] = [
    std::f32::consts::FRAC_1_SQRT_2 * 0.5,
    0.5,
    0.5,
    0.5,
    0.5,
    0.5,
    0.5,
    0.5,
];

/// Inverse per-axis pre-scale (see module docs).
pub(crate) const INVERSE_AXIS_SCALE: [f32; 8] = [
    std::f32::consts::FRAC_1_SQRT_2,
    0.5,
    0.5,
    0.5,
    0.5,
    0.5,
    0.5,
    0.5,
];

/// A planned 8-point DCT with its (preallocated) scratch buffer.
pub struct Dct8 {
    plan: Type2And3Butterfly8<f32>,
    scratch: Vec<f32>,
    twiddles: Twiddles,
}

/// The constants of rustdct's 8-point DCT-II butterfly: the twiddle of its
/// inner 4-point stage and the two of the 8-point stage (re, im). Read back
/// from the butterfly (see [`Twiddles::of`]) rather than recomputed, so they
/// are its constants bit for bit however `cos` and `sin` were evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Twiddles {
    t4: (f32, f32),
    t8: [(f32, f32); 2],
}

impl Twiddles {
    /// Unit impulses through the butterfly expose each constant alone
    /// (multiplied by 1, plus or minus exact zeros): with the operation
    /// sequence of [`dct2_lanes`], impulse 0 yields X₁ = t8[0].re,
    /// X₂ = t4.re, X₆ = t4.im, X₇ = t8[0].im, and impulse 1 yields
    /// X₁ = t8[1].re, X₇ = −t8[1].im.
    fn of(plan: &Type2And3Butterfly8<f32>) -> Self {
        let mut e0 = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut e1 = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        plan.process_dct2_with_scratch(&mut e0, &mut []);
        plan.process_dct2_with_scratch(&mut e1, &mut []);
        Self {
            t4: (e0[2], e0[6]),
            t8: [(e0[1], e0[7]), (e1[1], -e1[7])],
        }
    }
}

/// One butterfly element across independent rows (SIMD lanes): element-wise
/// IEEE operations only, so every lane computes exactly what the scalar
/// butterfly computes for its row.
trait Lanes:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<f32, Output = Self>
{
}

impl<L> Lanes for L where
    L: Copy
        + std::ops::Add<Output = L>
        + std::ops::Sub<Output = L>
        + std::ops::Mul<f32, Output = L>
{
}

/// Eight lanes as a plain array: the portable form of [`Dct8::forward_raw`].
#[cfg(any(test, not(target_arch = "x86_64")))]
#[derive(Debug, Clone, Copy)]
struct Lanes8([f32; 8]);

#[cfg(any(test, not(target_arch = "x86_64")))]
impl std::ops::Add for Lanes8 {
    type Output = Lanes8;
    #[inline(always)]
    fn add(self, o: Lanes8) -> Lanes8 {
        Lanes8(std::array::from_fn(|i| self.0[i] + o.0[i]))
    }
}

#[cfg(any(test, not(target_arch = "x86_64")))]
impl std::ops::Sub for Lanes8 {
    type Output = Lanes8;
    #[inline(always)]
    fn sub(self, o: Lanes8) -> Lanes8 {
        Lanes8(std::array::from_fn(|i| self.0[i] - o.0[i]))
    }
}

#[cfg(any(test, not(target_arch = "x86_64")))]
impl std::ops::Mul<f32> for Lanes8 {
    type Output = Lanes8;
    #[inline(always)]
    fn mul(self, k: f32) -> Lanes8 {
        Lanes8(std::array::from_fn(|i| self.0[i] * k))
    }
}

/// Four lanes in an SSE register (SSE is part of the x86_64 baseline).
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
struct F4(std::arch::x86_64::__m128);

#[cfg(target_arch = "x86_64")]
impl std::ops::Add for F4 {
    type Output = F4;
    #[inline(always)]
    fn add(self, o: F4) -> F4 {
        // SAFETY: SSE is part of the x86_64 baseline.
        F4(unsafe { std::arch::x86_64::_mm_add_ps(self.0, o.0) })
    }
}

#[cfg(target_arch = "x86_64")]
impl std::ops::Sub for F4 {
    type Output = F4;
    #[inline(always)]
    fn sub(self, o: F4) -> F4 {
        // SAFETY: SSE is part of the x86_64 baseline.
        F4(unsafe { std::arch::x86_64::_mm_sub_ps(self.0, o.0) })
    }
}

#[cfg(target_arch = "x86_64")]
impl std::ops::Mul<f32> for F4 {
    type Output = F4;
    #[inline(always)]
    fn mul(self, k: f32) -> F4 {
        use std::arch::x86_64::*;
        // SAFETY: SSE is part of the x86_64 baseline.
        F4(unsafe { _mm_mul_ps(self.0, _mm_set1_ps(k)) })
    }
}

/// In-register 4x4 transpose: rows in, columns out.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn transpose4([a, b, c, d]: [F4; 4]) -> [F4; 4] {
    use std::arch::x86_64::*;
    // SAFETY: SSE is part of the x86_64 baseline.
    unsafe {
        let t0 = _mm_unpacklo_ps(a.0, b.0);
        let t1 = _mm_unpacklo_ps(c.0, d.0);
        let t2 = _mm_unpackhi_ps(a.0, b.0);
        let t3 = _mm_unpackhi_ps(c.0, d.0);
        [
            F4(_mm_movelh_ps(t0, t1)),
            F4(_mm_movehl_ps(t1, t0)),
            F4(_mm_movelh_ps(t2, t3)),
            F4(_mm_movehl_ps(t3, t2)),
        ]
    }
}

/// rustdct's `Type2And3Butterfly8::process_inplace_dct2` (split radix: a
/// 4-point DCT-II of the sums, two 2-point stages of the twiddled
/// differences), operation for operation, on lanes: `x[n]` holds input n of
/// eight rows, and on return `x[k]` holds their coefficient k.
#[inline(always)]
fn dct2_lanes<L: Lanes>(x: &mut [L; 8], tw: &Twiddles) {
    let frac = std::f32::consts::FRAC_1_SQRT_2;
    // Evens: 4-point DCT-II of the sums (Type2And3Butterfly4).
    let s = [x[0] + x[7], x[1] + x[6], x[2] + x[5], x[3] + x[4]];
    let lower = s[0] - s[3];
    let upper = s[2] - s[1];
    let s0 = s[0] + s[3];
    let s2 = s[2] + s[1];
    let e0 = s0 + s2;
    let e2 = (s0 - s2) * frac;
    let e1 = lower * tw.t4.0 - upper * tw.t4.1;
    let e3 = upper * tw.t4.0 + lower * tw.t4.1;
    // Odds: twiddled differences, then a 2-point DCT-II and DST-II.
    let d = [x[0] - x[7], x[3] - x[4], x[1] - x[6], x[2] - x[5]];
    let (t0, t1) = (tw.t8[0], tw.t8[1]);
    let even = [d[0] * t0.0 + d[1] * t0.1, d[2] * t1.0 + d[3] * t1.1];
    let odd = [d[3] * t1.0 - d[2] * t1.1, d[1] * t0.0 - d[0] * t0.1];
    let even0 = even[0] + even[1];
    let even1 = (even[0] - even[1]) * frac;
    let odd0 = (odd[0] + odd[1]) * frac;
    let odd1 = odd[0] - odd[1];
    *x = [e0, even0, e1, even1 - odd0, e2, even1 + odd0, e3, odd1];
}

/// DCT-II of the eight *columns* of `block` (column j = element j of the
/// eight rows of the transposed data): row n of `block` is lane vector n.
#[cfg(any(test, not(target_arch = "x86_64")))]
#[inline(always)]
fn dct2_columns(block: &mut [f32; 64], tw: &Twiddles) {
    let mut x: [Lanes8; 8] = std::array::from_fn(|n| {
        let mut l = [0.0; 8];
        l.copy_from_slice(&block[8 * n..8 * n + 8]);
        Lanes8(l)
    });
    dct2_lanes(&mut x, tw);
    for (row, l) in block.chunks_exact_mut(8).zip(&x) {
        row.copy_from_slice(&l.0);
    }
}

/// The portable [`Dct8::forward_raw`]: transpose, eight-lane pass,
/// transpose, eight-lane pass (same operations per lane).
#[cfg(any(test, not(target_arch = "x86_64")))]
fn forward_raw_portable(block: &mut [f32; 64], tw: &Twiddles) {
    transpose8(block);
    dct2_columns(block, tw);
    transpose8(block);
    dct2_columns(block, tw);
}

/// [`Dct8::forward_raw`] with SSE, entirely in registers. `r[2y + h]` is
/// row y, columns 4h..4h+4. Pass 1 takes rows 0..4 and 4..8 in turn: 4x4
/// transposes make register n hold element n of four rows, and the
/// butterfly leaves `w[k]` = coefficient k of those rows. Pass 2 takes
/// coefficients 0..4 and 4..8 in turn: transposing `w` back makes register y
/// hold coefficients k..k+4 of row y, and the butterfly over y leaves
/// `z[v]` = coefficient (v, k..k+4), natural order.
#[cfg(target_arch = "x86_64")]
#[inline]
fn forward_raw_sse(block: &mut [f32; 64], tw: &Twiddles) {
    use std::arch::x86_64::*;
    let r: [F4; 16] = std::array::from_fn(|i| {
        // SAFETY: SSE is part of the x86_64 baseline; floats 4i..4i+4 with
        // i < 16 lie inside the 64-float block.
        F4(unsafe { _mm_loadu_ps(block.as_ptr().add(4 * i)) })
    });
    let pass1 = |y: usize| {
        let [a, b, c, d] = transpose4([r[2 * y], r[2 * y + 2], r[2 * y + 4], r[2 * y + 6]]);
        let [e, f, g, h] = transpose4([r[2 * y + 1], r[2 * y + 3], r[2 * y + 5], r[2 * y + 7]]);
        let mut x = [a, b, c, d, e, f, g, h];
        dct2_lanes(&mut x, tw);
        x
    };
    let (w_lo, w_hi) = (pass1(0), pass1(4));
    let pass2 = |k: usize| {
        let [a, b, c, d] = transpose4([w_lo[k], w_lo[k + 1], w_lo[k + 2], w_lo[k + 3]]);
        let [e, f, g, h] = transpose4([w_hi[k], w_hi[k + 1], w_hi[k + 2], w_hi[k + 3]]);
        let mut x = [a, b, c, d, e, f, g, h];
        dct2_lanes(&mut x, tw);
        x
    };
    let (z_lo, z_hi) = (pass2(0), pass2(4));
    for (v, (lo, hi)) in z_lo.iter().zip(&z_hi).enumerate() {
        // SAFETY: SSE is part of the x86_64 baseline; floats 8v..8v+8 with
        // v < 8 lie inside the 64-float block.
        unsafe {
            _mm_storeu_ps(block.as_mut_ptr().add(8 * v), lo.0);
            _mm_storeu_ps(block.as_mut_ptr().add(8 * v + 4), hi.0);
        }
    }
}

impl Clone for Dct8 {
    fn clone(&self) -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for Dct8 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Dct8").finish_non_exhaustive()
    }
}

impl Default for Dct8 {
    fn default() -> Self {
        Self::new()
    }
}

/// In-place 8x8 transpose. On x86_64 (where SSE is part of the baseline,
/// so no runtime detection is needed) as four 4x4 register transposes.
#[inline]
fn transpose8(b: &mut [f32; 64]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE is always available on x86_64; every load and store
        // addresses 4 floats at (row, col) with row < 8 and col in {0, 4}
        // inside the 64-float array.
        unsafe {
            let p = b.as_mut_ptr();
            let load = |r: usize, c: usize| _mm_loadu_ps(p.add(r * 8 + c));
            // Quadrant (R, C) holds rows 4R..4R+4, columns 4C..4C+4.
            let mut q = [[[_mm_setzero_ps(); 4]; 2]; 2];
            for (qr, quad_row) in q.iter_mut().enumerate() {
                for (qc, quad) in quad_row.iter_mut().enumerate() {
                    let [r0, r1, r2, r3] = [0, 1, 2, 3].map(|i| load(4 * qr + i, 4 * qc));
                    let t0 = _mm_unpacklo_ps(r0, r1);
                    let t1 = _mm_unpacklo_ps(r2, r3);
                    let t2 = _mm_unpackhi_ps(r0, r1);
                    let t3 = _mm_unpackhi_ps(r2, r3);
                    *quad = [
                        _mm_movelh_ps(t0, t1),
                        _mm_movehl_ps(t1, t0),
                        _mm_movelh_ps(t2, t3),
                        _mm_movehl_ps(t3, t2),
                    ];
                }
            }
            // Transposed quadrant (R, C) goes to (C, R).
            for (qr, quad_row) in q.iter().enumerate() {
                for (qc, quad) in quad_row.iter().enumerate() {
                    for (i, v) in quad.iter().enumerate() {
                        _mm_storeu_ps(p.add((4 * qc + i) * 8 + 4 * qr), *v);
                    }
                }
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    for r in 0..8 {
        for c in (r + 1)..8 {
            b.swap(r * 8 + c, c * 8 + r);
        }
    }
}

impl Dct8 {
    /// Builds the 8-point transform (once) and allocates its scratch.
    pub fn new() -> Self {
        let plan = Type2And3Butterfly8::new();
        let scratch = vec![0.0; plan.get_scratch_len()];
        let twiddles = Twiddles::of(&plan);
        Self {
            plan,
            scratch,
            twiddles,
        }
    }

    /// Unscaled 2-D DCT-II of a natural-order block, output in natural
    /// order (`v * 8 + u`): bit for bit the transpose of
    /// [`Dct8::forward_raw_transposed`], eight rows per butterfly (module docs).
    #[inline]
    pub(crate) fn forward_raw(&self, block: &mut [f32; 64]) {
        #[cfg(target_arch = "x86_64")]
        forward_raw_sse(block, &self.twiddles);
        #[cfg(not(target_arch = "x86_64"))]
        forward_raw_portable(block, &self.twiddles);
    }

    /// Unscaled 2-D DCT-II of a natural-order block; output transposed.
    /// One scalar butterfly call per row: the reference for [`Dct8::forward_raw`].
    #[inline]
    pub(crate) fn forward_raw_transposed(&mut self, block: &mut [f32; 64]) {
        for row in block.chunks_exact_mut(8) {
            self.plan.process_dct2_with_scratch(row, &mut self.scratch);
        }
        transpose8(block);
        for row in block.chunks_exact_mut(8) {
            self.plan.process_dct2_with_scratch(row, &mut self.scratch);
        }
    }

    /// Unscaled 2-D DCT-III of pre-scaled, transposed coefficients; output in
    /// natural spatial order.
    #[inline]
    pub(crate) fn inverse_raw_transposed(&mut self, block: &mut [f32; 64]) {
        for row in block.chunks_exact_mut(8) {
            self.plan.process_dct3_with_scratch(row, &mut self.scratch);
        }
        transpose8(block);
        for row in block.chunks_exact_mut(8) {
            self.plan.process_dct3_with_scratch(row, &mut self.scratch);
        }
    }

    /// JPEG-orthonormal forward DCT in place: spatial `f[y * 8 + x]` in,
    /// coefficients `F[v * 8 + u]` out (v vertical, u horizontal frequency).
    pub fn forward(&mut self, block: &mut [f32; 64]) {
        self.forward_raw(block);
        for v in 0..8 {
            for u in 0..8 {
                block[v * 8 + u] *= FORWARD_AXIS_SCALE[u] * FORWARD_AXIS_SCALE[v];
            }
        }
    }

    /// JPEG-orthonormal inverse DCT in place: coefficients `F[v * 8 + u]` in,
    /// spatial `f[y * 8 + x]` out.
    pub fn inverse(&mut self, block: &mut [f32; 64]) {
        for v in 0..8 {
            for u in 0..8 {
                block[v * 8 + u] *= INVERSE_AXIS_SCALE[u] * INVERSE_AXIS_SCALE[v];
            }
        }
        transpose8(block);
        self.inverse_raw_transposed(block);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustdct::DctPlanner;

    #[test]
    fn static_butterfly_equals_the_planned_transform() {
        let mut planner = DctPlanner::<f32>::new();
        let planned = planner.plan_dct2(8);
        let mut scratch = vec![0.0; planned.get_scratch_len()];
        let mut ours = Dct8::new();
        let mut state = 12345u32;
        for _ in 0..100 {
            let mut a = [0f32; 8];
            for v in &mut a {
                state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
                *v = (state >> 16) as f32 / 256.0 - 128.0;
            }
            let mut b = a;
            let mut c = a;
            let mut d = a;
            planned.process_dct2_with_scratch(&mut b, &mut scratch);
            ours.plan
                .process_dct2_with_scratch(&mut c, &mut ours.scratch);
            assert_eq!(b, c);
            planned.process_dct3_with_scratch(&mut a, &mut scratch);
            ours.plan
                .process_dct3_with_scratch(&mut d, &mut ours.scratch);
            assert_eq!(a, d);
        }
    }

    #[test]
    fn transpose_is_a_transpose() {
        let mut b: [f32; 64] = std::array::from_fn(|i| i as f32);
        transpose8(&mut b);
        for r in 0..8 {
            for c in 0..8 {
                assert_eq!(b[r * 8 + c], (c * 8 + r) as f32);
            }
        }
    }

    #[test]
    fn forward_then_inverse_is_identity() {
        let mut dct = Dct8::new();
        let orig: [f32; 64] = std::array::from_fn(|i| ((i * 37) % 256) as f32 - 128.0);
        let mut b = orig;
        dct.forward(&mut b);
        dct.inverse(&mut b);
        for (x, y) in b.iter().zip(orig.iter()) {
            assert!((x - y).abs() < 1e-3);
        }
    }

    #[test]
    fn twiddles_are_the_butterflys_constants() {
        let tw = Dct8::new().twiddles;
        let c = |k: f64| {
            (
                (k * std::f64::consts::PI / 16.0).cos() as f32,
                (k * std::f64::consts::PI / 16.0).sin() as f32,
            )
        };
        let close =
            |a: (f32, f32), b: (f32, f32)| (a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6;
        // single_twiddle(1, 16).conj(), single_twiddle(1 and 3, 32).conj().
        assert!(close(tw.t4, c(2.0)), "{:?}", tw.t4);
        assert!(close(tw.t8[0], c(1.0)), "{:?}", tw.t8[0]);
        assert!(close(tw.t8[1], c(3.0)), "{:?}", tw.t8[1]);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 2048,
            ..proptest::prelude::ProptestConfig::default()
        })]

        /// The eight-rows-at-once forward DCT is bit for bit the transpose
        /// of the scalar butterfly path, for level-shifted pixel blocks and
        /// arbitrary finite values (including ±0 and tiny or huge ones).
        #[test]
        fn forward_raw_equals_the_scalar_butterfly(
            pixels in proptest::array::uniform32(-128i32..=127),
            more in proptest::array::uniform32(-128i32..=127),
            values in proptest::collection::vec(
                proptest::prop_oneof![
                    -1e6f32..1e6,
                    proptest::sample::select(vec![0.0f32, -0.0, 1e-30, -3e38, 0.5]),
                ],
                64,
            ),
        ) {
            let mut dct = Dct8::new();
            let pixel_block: [f32; 64] =
                std::array::from_fn(|i| if i < 32 { pixels[i] } else { more[i - 32] } as f32);
            let value_block: [f32; 64] = std::array::from_fn(|i| values[i]);
            for block in [pixel_block, value_block] {
                let mut fast = block;
                let mut scalar = block;
                let mut portable = block;
                dct.forward_raw(&mut fast);
                forward_raw_portable(&mut portable, &dct.twiddles);
                dct.forward_raw_transposed(&mut scalar);
                transpose8(&mut scalar);
                proptest::prop_assert_eq!(fast.map(f32::to_bits), scalar.map(f32::to_bits));
                proptest::prop_assert_eq!(portable.map(f32::to_bits), scalar.map(f32::to_bits));
            }
        }
    }
}
