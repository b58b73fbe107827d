//! Sum-of-absolute-differences kernels: the scalar reference and x86_64 SIMD paths.
//!
//! Costs are integer SADs, so every kernel returns bit-identical results; MAD
//! (eq. 9) is SAD / N² and is formed only when reported.
//!
//! The SIMD paths are specialised to N = 16, where one block row is one 128-bit
//! register and `psadbw` reduces a whole row against one candidate in one
//! instruction. Other block sizes use the scalar reference.
//!
//! For the AVX2 / AVX-512 full search the window is first *packed*: slot
//! `s * shifts + k` (16 bytes) holds window row `s`, columns `k..k + 16`, where
//! `shifts = 2p + 1`. Candidate `c = dyi * shifts + dxi` then reads, for block
//! row `r`, slot `(r + dyi) * shifts + dxi = r * shifts + c`: consecutive
//! candidates sit in consecutive slots, even across `dy` rows, so one
//! 256/512-bit load feeds 2/4 candidates and almost no lane is wasted.

use crate::imaging::GrayView;

/// Which SAD implementation a [`super::Matcher`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Portable scalar Rust (the reference).
    Scalar,
    /// SSE2 `psadbw`: one instruction per block row per candidate (N = 16 only).
    Sse2,
    /// AVX2 `vpsadbw ymm`: two candidates per instruction (N = 16 only).
    Avx2,
    /// AVX-512BW `vpsadbw zmm`: four candidates per instruction (N = 16 only).
    Avx512Bw,
}

impl Kernel {
    /// The fastest kernel this CPU supports (runtime feature detection).
    pub fn detect() -> Kernel {
        [Kernel::Avx512Bw, Kernel::Avx2, Kernel::Sse2]
            .into_iter()
            .find(|k| k.is_available())
            .unwrap_or(Kernel::Scalar)
    }

    /// Whether this CPU can run the kernel.
    pub fn is_available(self) -> bool {
        match self {
            Kernel::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Sse2 => is_x86_feature_detected!("sse2"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512Bw => {
                is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512bw")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Sse2 => "sse2",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512Bw => "avx512bw",
        }
    }

    /// All kernels available on this CPU, slowest first.
    pub fn available() -> Vec<Kernel> {
        [Kernel::Scalar, Kernel::Sse2, Kernel::Avx2, Kernel::Avx512Bw]
            .into_iter()
            .filter(|k| k.is_available())
            .collect()
    }
}

/// SAD of the `n` x `n` reference against the window block whose top-left is
/// `(ox, oy)` (window coordinates). Scalar reference.
///
/// The caller guarantees `reference` is at least `n` x `n` and the block lies
/// inside `window`.
#[inline]
pub(crate) fn sad_scalar(
    reference: &GrayView,
    window: &GrayView,
    n: usize,
    ox: usize,
    oy: usize,
) -> u32 {
    let mut total = 0u32;
    for y in 0..n {
        let r = &reference.row_unchecked(y)[..n];
        let w = &window.row_unchecked(oy + y)[ox..ox + n];
        // Chunks of 16 summed in u16 (16 · 255 < 2^16) let the compiler use
        // 16-bit vector lanes; the arithmetic is exact either way.
        let mut rc = r.chunks_exact(16);
        let mut wc = w.chunks_exact(16);
        for (a, b) in (&mut rc).zip(&mut wc) {
            total += a
                .iter()
                .zip(b)
                .map(|(&p, &q)| p.abs_diff(q) as u16)
                .sum::<u16>() as u32;
        }
        total += rc
            .remainder()
            .iter()
            .zip(wc.remainder())
            .map(|(&p, &q)| p.abs_diff(q) as u32)
            .sum::<u32>();
    }
    total
}

/// Full cost surface with the scalar reference: `out[dyi * shifts + dxi]` is the
/// SAD at window offset `(dxi, dyi)`, i.e. motion `(dxi - p, dyi - p)`.
pub(crate) fn surface_scalar(
    reference: &GrayView,
    window: &GrayView,
    n: usize,
    shifts: usize,
    out: &mut [u32],
) {
    for dyi in 0..shifts {
        for dxi in 0..shifts {
            out[dyi * shifts + dxi] = sad_scalar(reference, window, n, dxi, dyi);
        }
    }
}

/// Copies the 16x16 reference into a contiguous 256-byte block.
pub(crate) fn pack_block16(reference: &GrayView, block: &mut [u8; 256]) {
    for (y, dst) in block.chunks_exact_mut(16).enumerate() {
        dst.copy_from_slice(&reference.row_unchecked(y)[..16]);
    }
}

/// Number of 16-byte slots the packed window needs (with up to three padding
/// slots so the last 4-candidate group never reads past the end).
pub(crate) fn packed_slots(shifts: usize) -> usize {
    (15 + shifts) * shifts + 4
}

/// Packs a (16 + 2p)² window into the slot layout described in the module docs.
/// `packed` must hold [`packed_slots`] * 16 bytes (checked; a shorter buffer
/// is left untouched); padding slots stay as they are.
pub(crate) fn pack_window16(window: &GrayView, shifts: usize, packed: &mut [u8]) {
    let rows = 15 + shifts;
    if window.width() < rows || window.height() < rows || packed.len() < packed_slots(shifts) * 16 {
        return;
    }
    let src = window.data().as_ptr();
    let stride = window.stride();
    let dst = packed.as_mut_ptr();
    for s in 0..rows {
        for k in 0..shifts {
            // SAFETY: row s < rows <= height and columns k..k+16 <= 15 + shifts
            // <= width lie inside the validated view; slot s * shifts + k <
            // packed_slots(shifts) lies inside `packed` (both checked above).
            unsafe {
                std::ptr::copy_nonoverlapping(
                    src.add(s * stride + k),
                    dst.add((s * shifts + k) * 16),
                    16,
                );
            }
        }
    }
}

/// Sum of the 16x16 reference's pixels and its absolute deviation from a
/// grey level `mean` (used for the block activity): `(Σv, Σ|v − mean|)`.
pub(crate) fn block16_sums(kernel: Kernel, block: &[u8; 256], mean: Option<u8>) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if kernel != Kernel::Scalar {
        // SAFETY: every non-scalar kernel implies SSE2.
        return unsafe { x86::block16_sum_sse2(block, mean) };
    }
    let _ = kernel;
    match mean {
        None => block.iter().map(|&v| v as u32).sum(),
        Some(m) => block.iter().map(|&v| v.abs_diff(m) as u32).sum(),
    }
}

/// Single-candidate SAD for N = 16 with SSE2 (on every x86_64), one call per
/// candidate; used by the fast searches' reference paths (the fast searches
/// themselves go through [`with_sad16`]). Falls back to scalar.
#[inline]
pub(crate) fn sad16(
    kernel: Kernel,
    block: &[u8; 256],
    reference: &GrayView,
    window: &GrayView,
    ox: usize,
    oy: usize,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if kernel != Kernel::Scalar {
        // SAFETY: every non-scalar kernel implies SSE2 (checked when the
        // matcher was built); the caller guarantees the 16x16 block at
        // (ox, oy) lies inside the window.
        return unsafe { x86::sad16_sse2(block, window, ox, oy) };
    }
    let _ = (kernel, block);
    sad_scalar(reference, window, 16, ox, oy)
}

/// Something that runs with a SAD function `(ox, oy) -> SAD of the block at
/// window offset (ox, oy)`: the fast searches. Generic (not `dyn`) so that
/// [`with_sad16`] can compile it, SAD inlined, for the kernel's instruction set.
pub(crate) trait SadUser {
    /// What the run returns.
    type Out;
    /// Runs with `sad`; must be `#[inline(always)]` for the SIMD SAD to
    /// inline into the caller's loop.
    fn run(self, sad: impl FnMut(usize, usize) -> u32) -> Self::Out;
}

/// Runs `user` with the N = 16 single-candidate SAD of `kernel` (same
/// integer SADs as [`sad16`]). The AVX2 path is a `#[target_feature]`
/// function with `user` inlined into it, so the search loop calls no
/// function per candidate. Offsets whose block leaves the window go to the
/// bounds-checked scalar reference, so the SIMD code never reads outside the
/// view whatever `user` asks for.
#[inline(always)]
pub(crate) fn with_sad16<U: SadUser>(
    kernel: Kernel,
    block: &[u8; 256],
    reference: &GrayView,
    window: &GrayView,
    user: U,
) -> U::Out {
    let bound = simd_bound(window);
    #[cfg(target_arch = "x86_64")]
    match kernel {
        Kernel::Scalar => {}
        // The AVX-512 kernel's CPUs have AVX2 too, but that is checked, not
        // assumed (the detection result is cached).
        Kernel::Avx2 | Kernel::Avx512Bw
            if kernel == Kernel::Avx2 || is_x86_feature_detected!("avx2") =>
        {
            // SAFETY: AVX2 is checked when an Avx2 matcher is built, and just
            // above otherwise.
            return unsafe { x86::run_avx2(block, reference, window, user) };
        }
        _ => {
            return user.run(|ox, oy| {
                if ox.max(oy) < bound {
                    // SAFETY: every non-scalar kernel implies SSE2 (checked
                    // when the matcher is built); the block at (ox, oy) lies
                    // inside the window (checked just above).
                    unsafe { x86::sad16_sse2(block, window, ox, oy) }
                } else {
                    sad_scalar(reference, window, 16, ox, oy)
                }
            });
        }
    }
    let _ = (kernel, block, bound);
    user.run(|ox, oy| sad_scalar(reference, window, 16, ox, oy))
}

/// Offsets `ox, oy < simd_bound(window)` put the whole 16x16 block inside
/// `window` (one comparison per candidate in the search loop); 0, so never,
/// when the window is smaller than 16.
fn simd_bound(window: &GrayView) -> usize {
    (window.width().min(window.height()) + 1).saturating_sub(16)
}

/// Full N = 16 cost surface with the chosen kernel. `out` must hold at least
/// `shifts²` rounded up to a multiple of 4 entries; `packed` must hold
/// [`packed_slots`] * 16 bytes. The window must be (15 + shifts)² pixels.
pub(crate) fn surface16(
    kernel: Kernel,
    reference: &GrayView,
    window: &GrayView,
    shifts: usize,
    block: &mut [u8; 256],
    packed: &mut [u8],
    out: &mut [u32],
) {
    let candidates = shifts * shifts;
    let ok = out.len() >= candidates.div_ceil(4) * 4 && packed.len() >= packed_slots(shifts) * 16;
    #[cfg(target_arch = "x86_64")]
    if ok {
        match kernel {
            Kernel::Scalar => {}
            Kernel::Sse2 => {
                pack_block16(reference, block);
                // SAFETY: SSE2 availability was checked when the matcher was
                // built; the window geometry is (15 + shifts)² (checked by the caller).
                unsafe { x86::surface_sse2(block, window, shifts, out) };
                return;
            }
            Kernel::Avx2 => {
                pack_block16(reference, block);
                pack_window16(window, shifts, packed);
                // SAFETY: AVX2 checked at construction; buffer sizes checked above.
                unsafe { x86::surface_avx2(block, packed, shifts, out) };
                return;
            }
            Kernel::Avx512Bw => {
                pack_block16(reference, block);
                pack_window16(window, shifts, packed);
                // SAFETY: AVX-512F/BW checked at construction; buffer sizes checked above.
                unsafe { x86::surface_avx512(block, packed, shifts, out) };
                return;
            }
        }
    }
    let _ = (ok, kernel, block, packed);
    surface_scalar(reference, window, 16, shifts, out);
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::GrayView;
    use std::arch::x86_64::*;

    /// Σv (mean = None) or Σ|v − mean| over the packed 16x16 block, with `psadbw`.
    ///
    /// # Safety
    /// SSE2 must be available.
    #[target_feature(enable = "sse2")]
    pub(super) unsafe fn block16_sum_sse2(block: &[u8; 256], mean: Option<u8>) -> u32 {
        let m = _mm_set1_epi8(mean.unwrap_or(0) as i8);
        let mut acc = _mm_setzero_si128();
        for r in 0..16 {
            // SAFETY: the block has 256 bytes.
            let v = unsafe { _mm_loadu_si128(block.as_ptr().add(16 * r).cast()) };
            acc = _mm_add_epi64(acc, _mm_sad_epu8(v, m));
        }
        let hi = _mm_unpackhi_epi64(acc, acc);
        _mm_cvtsi128_si32(_mm_add_epi64(acc, hi)) as u32
    }

    /// SAD of the packed 16x16 block against the window block at `(ox, oy)`.
    ///
    /// # Safety
    /// SSE2 must be available; the 16x16 block at `(ox, oy)` must lie inside `window`.
    #[target_feature(enable = "sse2")]
    pub(super) unsafe fn sad16_sse2(
        block: &[u8; 256],
        window: &GrayView,
        ox: usize,
        oy: usize,
    ) -> u32 {
        let base = window.data().as_ptr();
        let stride = window.stride();
        let mut acc = _mm_setzero_si128();
        for r in 0..16 {
            // SAFETY: rows oy..oy+16 and columns ox..ox+16 are inside the window.
            unsafe {
                let b = _mm_loadu_si128(block.as_ptr().add(16 * r).cast());
                let w = _mm_loadu_si128(base.add((oy + r) * stride + ox).cast());
                acc = _mm_add_epi64(acc, _mm_sad_epu8(b, w));
            }
        }
        let hi = _mm_unpackhi_epi64(acc, acc);
        _mm_cvtsi128_si32(_mm_add_epi64(acc, hi)) as u32
    }

    /// SAD of the packed 16x16 block against the window block at `(ox, oy)`,
    /// AVX2: each 256-bit `vpsadbw` takes two consecutive window rows (one
    /// per lane) against the two matching block rows, which sit contiguously
    /// in the packed block; two accumulators halve the dependency chain.
    ///
    /// # Safety
    /// AVX2 must be available; the 16x16 block at `(ox, oy)` must lie inside `window`.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn sad16_avx2(
        block: &[u8; 256],
        window: &GrayView,
        ox: usize,
        oy: usize,
    ) -> u32 {
        let stride = window.stride();
        // SAFETY: (ox, oy) lies inside the window (caller contract).
        let mut row = unsafe { window.data().as_ptr().add(oy * stride + ox) };
        let mut acc = [_mm256_setzero_si256(); 2];
        for r in (0..16).step_by(2) {
            // SAFETY: rows oy + r, oy + r + 1 (r + 1 < 16) and columns
            // ox..ox+16 lie inside the window; block bytes 16r..16r+32 lie
            // inside its 256.
            unsafe {
                let w = _mm256_loadu2_m128i(row.add(stride).cast(), row.cast());
                let b = _mm256_loadu_si256(block.as_ptr().add(16 * r).cast());
                let a = &mut acc[(r / 2) % 2];
                *a = _mm256_add_epi64(*a, _mm256_sad_epu8(w, b));
            }
            // Stepping one pointer (rather than indexing rows by multiples of
            // the stride) keeps two registers live instead of sixteen; the
            // last step points one row past the block and is never read.
            row = row.wrapping_add(2 * stride);
        }
        let acc = _mm256_add_epi64(acc[0], acc[1]);
        let s = _mm_add_epi64(
            _mm256_castsi256_si128(acc),
            _mm256_extracti128_si256::<1>(acc),
        );
        _mm_cvtsi128_si32(_mm_add_epi64(s, _mm_unpackhi_epi64(s, s))) as u32
    }

    /// [`super::with_sad16`]'s AVX2 path: `user` inlined into an AVX2
    /// function, with [`sad16_avx2`] inlined into it.
    ///
    /// # Safety
    /// AVX2 must be available.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn run_avx2<U: super::SadUser>(
        block: &[u8; 256],
        reference: &GrayView,
        window: &GrayView,
        user: U,
    ) -> U::Out {
        let bound = super::simd_bound(window);
        user.run(|ox, oy| {
            if ox.max(oy) < bound {
                // SAFETY: AVX2 is available (this function's contract); the
                // block at (ox, oy) lies inside the window (checked above).
                unsafe { sad16_avx2(block, window, ox, oy) }
            } else {
                super::sad_scalar(reference, window, 16, ox, oy)
            }
        })
    }

    /// Full surface, SSE2: one `psadbw` per block row per candidate, reading
    /// the window directly (no packing needed for 16-byte loads).
    ///
    /// # Safety
    /// SSE2 must be available; `window` must be at least (15 + shifts)² pixels
    /// and `out` at least shifts² long.
    #[target_feature(enable = "sse2")]
    pub(super) unsafe fn surface_sse2(
        block: &[u8; 256],
        window: &GrayView,
        shifts: usize,
        out: &mut [u32],
    ) {
        let base = window.data().as_ptr();
        let stride = window.stride();
        let mut rows = [_mm_setzero_si128(); 16];
        for (r, v) in rows.iter_mut().enumerate() {
            // SAFETY: the block has 256 bytes.
            *v = unsafe { _mm_loadu_si128(block.as_ptr().add(16 * r).cast()) };
        }
        for dyi in 0..shifts {
            for dxi in 0..shifts {
                let mut acc = _mm_setzero_si128();
                for (r, v) in rows.iter().enumerate() {
                    // SAFETY: row dyi + r <= 14 + shifts and columns dxi..dxi+16
                    // <= 15 + shifts lie inside the (15 + shifts)² window.
                    let w = unsafe { _mm_loadu_si128(base.add((dyi + r) * stride + dxi).cast()) };
                    acc = _mm_add_epi64(acc, _mm_sad_epu8(*v, w));
                }
                let hi = _mm_unpackhi_epi64(acc, acc);
                out[dyi * shifts + dxi] = _mm_cvtsi128_si32(_mm_add_epi64(acc, hi)) as u32;
            }
        }
    }

    /// Full surface, AVX2: each 256-bit `vpsadbw` compares one block row
    /// (broadcast to both lanes) with two consecutive candidates.
    ///
    /// # Safety
    /// AVX2 must be available; `packed` must hold `packed_slots(shifts)` slots
    /// filled by `pack_window16`, and `out` at least shifts² rounded up to 4.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn surface_avx2(
        block: &[u8; 256],
        packed: &[u8],
        shifts: usize,
        out: &mut [u32],
    ) {
        let groups = (shifts * shifts).div_ceil(2);
        let mut rows = [_mm256_setzero_si256(); 16];
        for (r, v) in rows.iter_mut().enumerate() {
            // SAFETY: the block has 256 bytes.
            *v = unsafe {
                _mm256_broadcastsi128_si256(_mm_loadu_si128(block.as_ptr().add(16 * r).cast()))
            };
        }
        let base = packed.as_ptr();
        for g in 0..groups {
            let c0 = 2 * g;
            let mut acc = _mm256_setzero_si256();
            for (r, v) in rows.iter().enumerate() {
                // SAFETY: the highest slot read is 15 * shifts + 2 * groups - 1,
                // below packed_slots(shifts).
                let w = unsafe { _mm256_loadu_si256(base.add((r * shifts + c0) * 16).cast()) };
                acc = _mm256_add_epi64(acc, _mm256_sad_epu8(*v, w));
            }
            // u64 lanes: [c0 low half, c0 high half, c1 low, c1 high].
            let s = _mm256_add_epi64(acc, _mm256_shuffle_epi32::<0b01_00_11_10>(acc));
            out[c0] = _mm_cvtsi128_si32(_mm256_castsi256_si128(s)) as u32;
            out[c0 + 1] = _mm_cvtsi128_si32(_mm256_extracti128_si256::<1>(s)) as u32;
        }
    }

    /// Full surface, AVX-512BW: each 512-bit `vpsadbw` compares one block row
    /// (broadcast to four lanes) with four consecutive candidates.
    ///
    /// # Safety
    /// AVX-512F and AVX-512BW must be available; `packed` must hold
    /// `packed_slots(shifts)` slots filled by `pack_window16`, and `out` at
    /// least shifts² rounded up to 4.
    #[target_feature(enable = "avx512f,avx512bw")]
    pub(super) unsafe fn surface_avx512(
        block: &[u8; 256],
        packed: &[u8],
        shifts: usize,
        out: &mut [u32],
    ) {
        let groups = (shifts * shifts).div_ceil(4);
        let mut rows = [_mm512_setzero_si512(); 16];
        for (r, v) in rows.iter_mut().enumerate() {
            // SAFETY: the block has 256 bytes.
            *v = unsafe {
                _mm512_broadcast_i32x4(_mm_loadu_si128(block.as_ptr().add(16 * r).cast()))
            };
        }
        let base = packed.as_ptr();
        let mut lanes = [0u64; 8];
        for g in 0..groups {
            let c0 = 4 * g;
            let mut acc = _mm512_setzero_si512();
            for (r, v) in rows.iter().enumerate() {
                // SAFETY: the highest slot read is 15 * shifts + 4 * groups - 1,
                // below packed_slots(shifts).
                let w = unsafe { _mm512_loadu_si512(base.add((r * shifts + c0) * 16).cast()) };
                acc = _mm512_add_epi64(acc, _mm512_sad_epu8(*v, w));
            }
            // Candidate k owns u64 lanes 2k and 2k + 1; fold the pair into lane 2k.
            let s = _mm512_add_epi64(acc, _mm512_shuffle_epi32::<0b01_00_11_10>(acc));
            // SAFETY: `lanes` is 64 bytes.
            unsafe { _mm512_storeu_si512(lanes.as_mut_ptr().cast(), s) };
            out[c0] = lanes[0] as u32;
            out[c0 + 1] = lanes[2] as u32;
            out[c0 + 2] = lanes[4] as u32;
            out[c0 + 3] = lanes[6] as u32;
        }
    }
}
