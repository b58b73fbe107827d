//! The block matcher: MAD (eq. 9) over a (2p+1)² search window with full,
//! three-step and diamond search, plus the analysis of the cost surface
//! (sub-pixel minimum, ambiguity, border and weak-match flags).
//!
//! Conventions. The reference block V is `N x N`; the search window S is
//! `(N + 2p) x (N + 2p)`. Pixel `(i, j)` means column `i`, row `j` (image
//! frame: x right, y down). The motion vector `(dx, dy)` minimises
//! `MAD(dx, dy) = 1/N² Σ |V[i, j] - S[p + i + dx, p + j + dy]|`, so the target
//! content that matches V appears displaced by `(+dx, +dy)` from the window
//! centre.

use nalgebra::{Matrix3, Vector2, Vector3};
use thiserror::Error;

use super::analysis::{self, Ambiguity, AmbiguityParams, AmbiguitySource};
use super::sad::{self, Kernel, SadUser};
use crate::imaging::GrayView;

/// Largest supported block side: keeps N² · 255 far inside `u32`.
pub const MAX_BLOCK_SIZE_PX: usize = 256;
/// Largest supported search range.
pub const MAX_SEARCH_RANGE_PX: usize = 64;

/// Marks a surface entry a fast search has not evaluated.
const NOT_EVALUATED: u32 = u32::MAX;

/// Three-step search ring (scaled by the step).
const RING: [(i32, i32); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];
/// Diamond search: the large diamond without its centre.
const LARGE: [(i32, i32); 8] = [
    (0, -2),
    (-1, -1),
    (1, -1),
    (-2, 0),
    (2, 0),
    (-1, 1),
    (1, 1),
    (0, 2),
];
/// Diamond search: the small diamond without its centre.
const SMALL: [(i32, i32); 4] = [(0, -1), (-1, 0), (1, 0), (0, 1)];

/// Why a match could not be computed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MatchError {
    /// The block size is outside `1..=MAX_BLOCK_SIZE_PX`.
    #[error("block size {0} px is outside 1..={MAX_BLOCK_SIZE_PX}")]
    BlockSize(usize),
    /// The search range is outside `1..=MAX_SEARCH_RANGE_PX`.
    #[error("search range {0} px is outside 1..={MAX_SEARCH_RANGE_PX}")]
    SearchRange(usize),
    /// A threshold is negative or not finite.
    #[error("parameter {name} = {value} must be finite and non-negative")]
    Threshold {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
    },
    /// The reference block is not N x N.
    #[error("reference block is {width}x{height} px, expected {expected}x{expected}")]
    ReferenceSize {
        /// Given width.
        width: usize,
        /// Given height.
        height: usize,
        /// N.
        expected: usize,
    },
    /// The search window is not (N + 2p) x (N + 2p).
    #[error("search window is {width}x{height} px, expected {expected}x{expected} (N + 2p)")]
    WindowSize {
        /// Given width.
        width: usize,
        /// Given height.
        height: usize,
        /// N + 2p.
        expected: usize,
    },
    /// The requested SIMD kernel is not supported by this CPU.
    #[error("the {0} kernel is not available on this CPU")]
    KernelUnavailable(&'static str),
}

/// Matcher configuration (seed §5.2: N = 16, p = 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchParams {
    /// Block side N in pixels.
    pub block_size_px: usize,
    /// Search range p: offsets in `[-p, p]²`.
    pub search_range_px: usize,
    /// Ambiguity thresholds.
    pub ambiguity: AmbiguityParams,
    /// A match is weak when min cost / mean cost of the evaluated surface
    /// exceeds this: the best offset is hardly better than a typical one.
    ///
    /// Defaults (0.4 here, 0.6 for `max_residual_ratio`) come from synthetic
    /// textured, polygon-outline and edge frames with independent Gaussian
    /// noise of σ = 1.5 and 4 grey levels per frame: correct matches stayed
    /// below 0.35 / 0.51, and with the border flag 97–100 % of shifts beyond
    /// the range were flagged. Cross-modal pairs (camera vs tactile) leave a
    /// larger residual and may need higher values.
    pub weak_match_ratio: f64,
    /// A match is weak when the min MAD exceeds this fraction of the block's
    /// activity (mean |V − mean V|): the best offset leaves a residual
    /// comparable to the block's own structure, so it explains little.
    pub max_residual_ratio: f64,
}

impl Default for MatchParams {
    fn default() -> Self {
        Self {
            block_size_px: 16,
            search_range_px: 6,
            ambiguity: AmbiguityParams::default(),
            weak_match_ratio: 0.4,
            max_residual_ratio: 0.6,
        }
    }
}

impl MatchParams {
    /// Checks ranges and thresholds.
    pub fn validate(&self) -> Result<(), MatchError> {
        if self.block_size_px == 0 || self.block_size_px > MAX_BLOCK_SIZE_PX {
            return Err(MatchError::BlockSize(self.block_size_px));
        }
        if self.search_range_px == 0 || self.search_range_px > MAX_SEARCH_RANGE_PX {
            return Err(MatchError::SearchRange(self.search_range_px));
        }
        let own = [
            ("weak_match_ratio", self.weak_match_ratio),
            ("max_residual_ratio", self.max_residual_ratio),
        ];
        for (name, value) in self.ambiguity.fields().into_iter().chain(own) {
            if !value.is_finite() || value < 0.0 {
                return Err(MatchError::Threshold { name, value });
            }
        }
        Ok(())
    }

    /// Side of the search window, N + 2p.
    pub fn window_size_px(&self) -> usize {
        self.block_size_px + 2 * self.search_range_px
    }

    /// Number of candidate offsets per axis, 2p + 1.
    pub fn shifts(&self) -> usize {
        2 * self.search_range_px + 1
    }
}

/// How a match was searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SearchMethod {
    /// Every offset in the window (the reference).
    Full,
    /// Three-step search (Koga et al. 1981), steps ⌈(p+1)/2⌉, halving to 1.
    ThreeStep,
    /// Diamond search (Zhu & Ma 2000): large diamond until centred, then small diamond.
    Diamond,
}

/// An integer motion vector in pixels (image frame: x right, y down).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct MotionVector {
    /// Column offset dx.
    pub dx_px: i32,
    /// Row offset dy.
    pub dy_px: i32,
}

/// The outcome of one block match.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchResult {
    /// Search method used.
    pub method: SearchMethod,
    /// Kernel used for the SADs.
    pub kernel: Kernel,
    /// Best integer offset.
    pub motion: MotionVector,
    /// SAD at the best offset.
    pub min_sad: u32,
    /// MAD at the best offset (SAD / N², grey levels).
    pub min_mad: f64,
    /// Motion refined by a parabolic fit per axis, in px. Equals the integer
    /// motion on an axis that is ambiguous, on the border or not convex.
    pub subpixel_px: Vector2<f64>,
    /// Which directions the surface determines.
    pub ambiguity: Ambiguity,
    /// `|dx| = p`: the minimum lies on the left/right window border.
    pub on_border_x: bool,
    /// `|dy| = p`: the minimum lies on the top/bottom window border.
    pub on_border_y: bool,
    /// min cost / mean cost over the evaluated offsets (0 = sharp, 1 = flat).
    pub distinctiveness: f64,
    /// min MAD / block activity (mean |V − mean V|); 1 for a flat block.
    pub residual_ratio: f64,
    /// `distinctiveness > weak_match_ratio` or `residual_ratio > max_residual_ratio`.
    pub weak_match: bool,
    /// The minimum lies at the window's limit along a direction the surface
    /// determines, so the true offset may lie outside `[-p, p]²` (seed:
    /// "launch a new measurement"). With a fully determined surface this is
    /// `|dx| = p` or `|dy| = p`. When only the strong direction n is
    /// determined (an edge), it is whether `n·d` is within one grid step of the
    /// largest `|n·d|` the window reaches: a minimum that drifted along the
    /// edge tangent to the border is noise, not evidence.
    pub out_of_range: bool,
    /// SAD evaluations performed (full search: (2p+1)²).
    pub evaluations: usize,
}

impl MatchResult {
    /// Whether the controller should re-measure instead of correcting:
    /// the minimum is on the border or the match is weak.
    pub fn needs_remeasure(&self) -> bool {
        self.out_of_range || self.weak_match
    }
}

/// Read-only view of the last search's cost surface (SADs).
#[derive(Debug, Clone, Copy)]
pub struct CostSurface<'a> {
    costs: &'a [u32],
    search_range_px: usize,
    block_size_px: usize,
}

impl CostSurface<'_> {
    /// Search range p.
    pub fn search_range_px(&self) -> usize {
        self.search_range_px
    }

    /// SAD at motion `(dx, dy)`, or `None` outside the window or not evaluated.
    pub fn sad(&self, dx_px: i32, dy_px: i32) -> Option<u32> {
        let p = self.search_range_px as i32;
        if dx_px.abs() > p || dy_px.abs() > p {
            return None;
        }
        let shifts = 2 * self.search_range_px + 1;
        let v = self.costs[(dy_px + p) as usize * shifts + (dx_px + p) as usize];
        (v != NOT_EVALUATED).then_some(v)
    }

    /// MAD at motion `(dx, dy)` (grey levels), or `None`.
    pub fn mad(&self, dx_px: i32, dy_px: i32) -> Option<f64> {
        let n2 = (self.block_size_px * self.block_size_px) as f64;
        self.sad(dx_px, dy_px).map(|s| s as f64 / n2)
    }

    /// Raw row-major SADs, `(2p+1)²` entries, row = dy + p, column = dx + p;
    /// `u32::MAX` marks entries a fast search did not evaluate.
    pub fn raw(&self) -> &[u32] {
        self.costs
    }
}

/// A reusable block matcher: owns every buffer a search needs, so a match
/// allocates nothing.
#[derive(Debug, Clone)]
pub struct Matcher {
    params: MatchParams,
    kernel: Kernel,
    surface: Vec<u32>,
    block: [u8; 256],
    packed: Vec<u8>,
    evaluations: usize,
    /// Σ SAD over the entries a fast search evaluated (exact), so the mean
    /// needs no scan of the surface.
    sparse_sum: u64,
    /// Inverse of the cone fit's normal matrix when all eight neighbours are
    /// present: it depends only on the offsets, so it is formed once.
    cone_inverse: Option<Matrix3<f64>>,
}

impl Matcher {
    /// A matcher with the fastest kernel this CPU supports.
    pub fn new(params: MatchParams) -> Result<Self, MatchError> {
        Self::with_kernel(params, Kernel::detect())
    }

    /// A matcher with a specific kernel (e.g. [`Kernel::Scalar`] as reference).
    /// SIMD kernels apply to N = 16; other sizes silently use the scalar code,
    /// which gives the same costs.
    pub fn with_kernel(params: MatchParams, kernel: Kernel) -> Result<Self, MatchError> {
        params.validate()?;
        if !kernel.is_available() {
            return Err(MatchError::KernelUnavailable(kernel.name()));
        }
        let shifts = params.shifts();
        let candidates = shifts * shifts;
        Ok(Self {
            params,
            kernel,
            surface: vec![NOT_EVALUATED; candidates.div_ceil(4) * 4],
            block: [0; 256],
            packed: if params.block_size_px == 16 {
                vec![0; sad::packed_slots(shifts) * 16]
            } else {
                Vec::new()
            },
            evaluations: 0,
            sparse_sum: 0,
            cone_inverse: full_hood_cone_normal_matrix().try_inverse(),
        })
    }

    /// The configuration.
    pub fn params(&self) -> &MatchParams {
        &self.params
    }

    /// The SAD kernel in use.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// The cost surface of the last search.
    pub fn cost_surface(&self) -> CostSurface<'_> {
        let shifts = self.params.shifts();
        CostSurface {
            costs: &self.surface[..shifts * shifts],
            search_range_px: self.params.search_range_px,
            block_size_px: self.params.block_size_px,
        }
    }

    fn check(&self, reference: &GrayView, window: &GrayView) -> Result<(), MatchError> {
        let n = self.params.block_size_px;
        if reference.width() != n || reference.height() != n {
            return Err(MatchError::ReferenceSize {
                width: reference.width(),
                height: reference.height(),
                expected: n,
            });
        }
        let w = self.params.window_size_px();
        if window.width() != w || window.height() != w {
            return Err(MatchError::WindowSize {
                width: window.width(),
                height: window.height(),
                expected: w,
            });
        }
        Ok(())
    }

    /// Exhaustive search over all (2p+1)² offsets; fills the whole cost surface.
    pub fn full_search(
        &mut self,
        reference: &GrayView,
        window: &GrayView,
    ) -> Result<MatchResult, MatchError> {
        self.check(reference, window)?;
        self.fill_surface(reference, window);
        let best = self.argmin_full();
        Ok(self.analyse(SearchMethod::Full, best, reference, window, Path::Fast))
    }

    /// Computes the full SAD surface into the internal buffer without
    /// analysing it (the hot path the benches time).
    pub fn compute_surface(
        &mut self,
        reference: &GrayView,
        window: &GrayView,
    ) -> Result<CostSurface<'_>, MatchError> {
        self.check(reference, window)?;
        self.fill_surface(reference, window);
        Ok(self.cost_surface())
    }

    fn fill_surface(&mut self, reference: &GrayView, window: &GrayView) {
        let shifts = self.params.shifts();
        if self.params.block_size_px == 16 {
            sad::surface16(
                self.kernel,
                reference,
                window,
                shifts,
                &mut self.block,
                &mut self.packed,
                &mut self.surface,
            );
        } else {
            sad::surface_scalar(
                reference,
                window,
                self.params.block_size_px,
                shifts,
                &mut self.surface,
            );
        }
        self.evaluations = shifts * shifts;
    }

    /// Three-step search: evaluate the centre and its 8 neighbours at step s,
    /// move to the best, halve s (rounding up) until a step of 1 has been done.
    /// The first step is ⌈(p+1)/2⌉ (4 for p = 6, as in the classic p = 7 TSS),
    /// so the reachable range s + s/2 + … + 1 covers p.
    pub fn three_step_search(
        &mut self,
        reference: &GrayView,
        window: &GrayView,
    ) -> Result<MatchResult, MatchError> {
        self.fast_search(Walk::ThreeStep, reference, window)
    }

    /// Diamond search: repeat the 9-point large diamond (±2 on the axes, ±1
    /// diagonals) until its centre is the best, then one 5-point small diamond.
    /// Terminates because every move strictly lowers the cost.
    pub fn diamond_search(
        &mut self,
        reference: &GrayView,
        window: &GrayView,
    ) -> Result<MatchResult, MatchError> {
        self.fast_search(Walk::Diamond, reference, window)
    }

    /// The fast searches: the walk (search, then the 3x3 neighbourhood the
    /// analysis needs) runs with the kernel's SAD inlined into it (see
    /// [`sad::with_sad16`]), and the analysis takes the mean from the walk's
    /// running sum and the specialised full-neighbourhood fits. Candidates are
    /// visited in the same order with the same comparisons as the reference
    /// walk, so the surface, the motion and every reported figure are the same.
    fn fast_search(
        &mut self,
        walk: Walk,
        reference: &GrayView,
        window: &GrayView,
    ) -> Result<MatchResult, MatchError> {
        self.check(reference, window)?;
        self.begin_sparse(reference);
        let walker = Walker {
            surface: &mut self.surface,
            p: self.params.search_range_px as i32,
            walk,
        };
        let n = self.params.block_size_px;
        let (best, evaluations, sum) = if n == 16 {
            sad::with_sad16(self.kernel, &self.block, reference, window, walker)
        } else {
            walker.run(|ox, oy| sad::sad_scalar(reference, window, n, ox, oy))
        };
        self.evaluations = evaluations;
        self.sparse_sum = sum;
        Ok(self.analyse(walk.method(), best, reference, window, Path::Fast))
    }

    /// [`Matcher::three_step_search`] as first implemented: one SAD call per
    /// candidate, the mean SAD by a scan of the surface, the general
    /// neighbourhood fits. Same result, bit for bit; kept as the baseline the
    /// equivalence tests and the matching bench compare against.
    #[doc(hidden)]
    pub fn three_step_search_reference(
        &mut self,
        reference: &GrayView,
        window: &GrayView,
    ) -> Result<MatchResult, MatchError> {
        self.check(reference, window)?;
        self.begin_sparse(reference);
        let p = self.params.search_range_px as i32;
        let mut centre = (0i32, 0i32);
        let mut best = self.eval(reference, window, centre.0, centre.1);
        let mut step = (p + 2) / 2;
        loop {
            centre = self.probe(reference, window, centre, &RING, step, &mut best);
            if step == 1 {
                break;
            }
            step = (step + 1) / 2;
        }
        Ok(self.analyse(
            SearchMethod::ThreeStep,
            centre,
            reference,
            window,
            Path::Reference,
        ))
    }

    /// [`Matcher::diamond_search`] as first implemented (see
    /// [`Matcher::three_step_search_reference`]); same result, bit for bit.
    #[doc(hidden)]
    pub fn diamond_search_reference(
        &mut self,
        reference: &GrayView,
        window: &GrayView,
    ) -> Result<MatchResult, MatchError> {
        self.check(reference, window)?;
        self.begin_sparse(reference);
        let mut centre = (0i32, 0i32);
        let mut best = self.eval(reference, window, 0, 0);
        loop {
            let next = self.probe(reference, window, centre, &LARGE, 1, &mut best);
            if next == centre {
                break;
            }
            centre = next;
        }
        let next = self.probe(reference, window, centre, &SMALL, 1, &mut best);
        Ok(self.analyse(
            SearchMethod::Diamond,
            next,
            reference,
            window,
            Path::Reference,
        ))
    }

    fn begin_sparse(&mut self, reference: &GrayView) {
        self.surface.fill(NOT_EVALUATED);
        self.evaluations = 0;
        self.sparse_sum = 0;
        if self.params.block_size_px == 16 {
            sad::pack_block16(reference, &mut self.block);
        }
    }

    /// Memoised SAD at motion (dx, dy), which must lie inside the window.
    /// Evaluates `pattern` (scaled by `step`) around `centre` inside the search range;
    /// returns the best candidate (or `centre`) and lowers `best` to its cost.
    fn probe(
        &mut self,
        reference: &GrayView,
        window: &GrayView,
        centre: (i32, i32),
        pattern: &[(i32, i32)],
        step: i32,
        best: &mut u32,
    ) -> (i32, i32) {
        let p = self.params.search_range_px as i32;
        let mut next = centre;
        for &(ox, oy) in pattern {
            let (x, y) = (centre.0 + ox * step, centre.1 + oy * step);
            if x.abs() > p || y.abs() > p {
                continue;
            }
            let c = self.eval(reference, window, x, y);
            if c < *best {
                *best = c;
                next = (x, y);
            }
        }
        next
    }

    fn eval(&mut self, reference: &GrayView, window: &GrayView, dx: i32, dy: i32) -> u32 {
        let p = self.params.search_range_px as i32;
        let shifts = self.params.shifts();
        let (ox, oy) = ((dx + p) as usize, (dy + p) as usize);
        let idx = oy * shifts + ox;
        let cached = self.surface[idx];
        if cached != NOT_EVALUATED {
            return cached;
        }
        let n = self.params.block_size_px;
        let c = if n == 16 {
            sad::sad16(self.kernel, &self.block, reference, window, ox, oy)
        } else {
            sad::sad_scalar(reference, window, n, ox, oy)
        };
        self.surface[idx] = c;
        self.evaluations += 1;
        self.sparse_sum += c as u64;
        c
    }

    /// Minimum of the full surface; ties go to the smallest |d|², then to
    /// raster order, so the zero vector wins on flat surfaces and every kernel
    /// (which produce identical surfaces) gives the same answer.
    fn argmin_full(&self) -> (i32, i32) {
        let p = self.params.search_range_px as i32;
        let shifts = self.params.shifts();
        let costs = &self.surface[..shifts * shifts];
        // Two passes: a branch-free minimum, then the tie-break among the
        // (few) entries that reach it.
        let min = costs.iter().fold(u32::MAX, |m, &c| m.min(c));
        let mut best = (i32::MAX, 0i32, 0i32);
        for (idx, _) in costs.iter().enumerate().filter(|&(_, &c)| c == min) {
            let dx = (idx % shifts) as i32 - p;
            let dy = (idx / shifts) as i32 - p;
            let r2 = dx * dx + dy * dy;
            if r2 < best.0 {
                best = (r2, dx, dy);
            }
        }
        (best.1, best.2)
    }

    fn analyse(
        &mut self,
        method: SearchMethod,
        best: (i32, i32),
        reference: &GrayView,
        window: &GrayView,
        path: Path,
    ) -> MatchResult {
        let p = self.params.search_range_px as i32;
        let shifts = self.params.shifts();
        let n = self.params.block_size_px;
        let (bx, by) = best;
        let sparse = method != SearchMethod::Full;
        let fast = path == Path::Fast;
        // Fast searches may not have evaluated every neighbour the analysis
        // needs (the fast walk evaluates them itself).
        if !fast {
            for oy in -1..=1 {
                for ox in -1..=1 {
                    let (x, y) = (bx + ox, by + oy);
                    if x.abs() <= p && y.abs() <= p {
                        self.eval(reference, window, x, y);
                    }
                }
            }
        }
        let n2 = (n * n) as f64;
        let mean_sad = if fast && sparse {
            // The same exact integer sum and count as the scan in `mean_sad`.
            if self.evaluations == 0 {
                0.0
            } else {
                self.sparse_sum as f64 / self.evaluations as f64
            }
        } else {
            self.mean_sad()
        };
        let cone_inverse = self.cone_inverse;
        let params = self.params;
        let a = &params.ambiguity;
        let surface = self.cost_surface();
        let min_sad = surface.sad(bx, by).unwrap_or(0);
        let c0 = min_sad as f64 / n2;
        // The 3x3 neighbourhood in MAD, looked up once (None outside the window).
        let inv_n2 = 1.0 / n2;
        let mut hood = [None; 9];
        // Strictly inside the window all eight neighbours exist (evaluated by
        // the walk or the full search): read them by direct index.
        let interior = bx.abs() < p && by.abs() < p;
        let mut full_hood = [0.0; 9];
        if fast && interior {
            let centre = (by + p) as usize * shifts + (bx + p) as usize;
            let rows = &surface.raw()[centre - shifts - 1..centre + shifts + 2];
            for (k, (h, f)) in hood.iter_mut().zip(&mut full_hood).enumerate() {
                let v = rows[k / 3 * shifts + k % 3];
                debug_assert_ne!(v, NOT_EVALUATED);
                *f = v as f64 * inv_n2;
                *h = Some(*f);
            }
        } else {
            for (k, h) in hood.iter_mut().enumerate() {
                let (ox, oy) = (k as i32 % 3 - 1, k as i32 / 3 - 1);
                *h = surface.sad(bx + ox, by + oy).map(|v| v as f64 * inv_n2);
            }
        }
        let at = |ox: i32, oy: i32| hood[((oy + 1) * 3 + ox + 1) as usize];
        // With all eight neighbours the specialised forms skip the Option
        // plumbing and the cone fit's normal matrix and its inverse (constant
        // then); same operations in the same order.
        let (cxx, cyy, cxy, (slope_weak, slope_strong, cone_direction)) =
            match (fast && interior, cone_inverse) {
                (true, Some(inv)) => {
                    let (cxx, cyy, cxy) = local_curvature_full_hood(c0, &full_hood);
                    (cxx, cyy, cxy, cone_fit_full_hood(c0, &full_hood, &inv))
                }
                _ => {
                    let (cxx, cyy, cxy) = analysis::local_curvature(c0, &at);
                    (cxx, cyy, cxy, analysis::cone_fit(c0, &at))
                }
            };

        let (source, spread_weak, spread_strong, weak_direction, weak_ambiguous, all_ambiguous) =
            if method == SearchMethod::Full {
                let mean_delta_sad = mean_sad - min_sad as f64;
                let (sw, ss, dir) = analysis::valley_moments(
                    surface.raw(),
                    shifts,
                    min_sad,
                    (a.valley_fraction * mean_delta_sad) as u32,
                );
                let limit = a.max_spread_px.min(0.5 * shifts as f64 / 12f64.sqrt());
                let all = mean_delta_sad / n2 < a.min_contrast_mad || ss > limit;
                (
                    AmbiguitySource::ValleyMoments,
                    Some(sw),
                    Some(ss),
                    dir,
                    all || sw > limit,
                    all,
                )
            } else {
                let all = slope_strong < a.min_slope_mad;
                let weak = all
                    || slope_weak < a.min_slope_mad
                    || slope_weak < a.min_slope_ratio * slope_strong;
                (
                    AmbiguitySource::LocalConeFit,
                    None,
                    None,
                    cone_direction,
                    weak,
                    all,
                )
            };
        let ambiguous_x =
            all_ambiguous || (weak_ambiguous && weak_direction.x.abs() > a.axis_tolerance);
        let ambiguous_y =
            all_ambiguous || (weak_ambiguous && weak_direction.y.abs() > a.axis_tolerance);
        let ambiguity = Ambiguity {
            source,
            curvature_x_mad: cxx,
            curvature_y_mad: cyy,
            curvature_xy_mad: cxy,
            slope_weak_mad: slope_weak,
            slope_strong_mad: slope_strong,
            spread_weak_px: spread_weak,
            spread_strong_px: spread_strong,
            weak_direction,
            weak_direction_ambiguous: weak_ambiguous,
            all_ambiguous,
            ambiguous_x,
            ambiguous_y,
        };

        // Parabolic sub-pixel fit per axis, only where the axis is determined
        // and the three samples form a convex parabola.
        let refine = |minus: Option<f64>, plus: Option<f64>, ambiguous: bool| -> f64 {
            match (minus, plus) {
                (Some(m), Some(q)) if !ambiguous => {
                    let denom = m - 2.0 * c0 + q;
                    if denom > 0.0 {
                        (0.5 * (m - q) / denom).clamp(-0.5, 0.5)
                    } else {
                        0.0
                    }
                }
                _ => 0.0,
            }
        };
        let sub_x = refine(at(-1, 0), at(1, 0), ambiguous_x);
        let sub_y = refine(at(0, -1), at(0, 1), ambiguous_y);

        let on_border_x = bx.abs() == p;
        let on_border_y = by.abs() == p;
        let out_of_range = if all_ambiguous {
            false
        } else if weak_ambiguous {
            if !ambiguous_x {
                // Tangent along y (within the axis tolerance): x is the normal.
                on_border_x
            } else if !ambiguous_y {
                on_border_y
            } else {
                // Oblique edge: is there a grid step of room beyond n·d?
                let s = ambiguity.strong_direction();
                let u = s.x * bx as f64 + s.y * by as f64;
                let reach = p as f64 * (s.x.abs() + s.y.abs());
                let step = s.x.abs().max(s.y.abs());
                u.abs() > reach - step + 1e-9
            }
        } else {
            on_border_x || on_border_y
        };

        let distinctiveness = if mean_sad <= 0.0 {
            1.0
        } else {
            (min_sad as f64 / mean_sad).min(1.0)
        };
        let activity = if n == 16 {
            // Re-pack: the scalar full search never packs the block (a fast
            // search packed it in `begin_sparse`).
            if !(fast && sparse) {
                sad::pack_block16(reference, &mut self.block);
            }
            let sum = sad::block16_sums(self.kernel, &self.block, None);
            let mean = ((sum + 128) / 256) as u8;
            sad::block16_sums(self.kernel, &self.block, Some(mean)) as f64 / 256.0
        } else {
            block_activity(reference, n)
        };
        let residual_ratio = if activity > 0.0 { c0 / activity } else { 1.0 };
        MatchResult {
            method,
            kernel: self.kernel,
            motion: MotionVector {
                dx_px: bx,
                dy_px: by,
            },
            min_sad,
            min_mad: c0,
            subpixel_px: Vector2::new(bx as f64 + sub_x, by as f64 + sub_y),
            ambiguity,
            on_border_x,
            on_border_y,
            distinctiveness,
            residual_ratio,
            weak_match: distinctiveness > params.weak_match_ratio
                || residual_ratio > params.max_residual_ratio,
            out_of_range,
            evaluations: self.evaluations,
        }
    }

    /// Mean SAD over the evaluated entries (0 if none).
    fn mean_sad(&self) -> f64 {
        let shifts = self.params.shifts();
        let costs = &self.surface[..shifts * shifts];
        let (sum, count) = if self.evaluations == costs.len() {
            // Full surface: a plain (vectorisable) sum.
            (
                costs.iter().map(|&c| c as u64).sum::<u64>(),
                costs.len() as u64,
            )
        } else {
            costs
                .iter()
                .filter(|&&c| c != NOT_EVALUATED)
                .fold((0u64, 0u64), |(s, n), &c| (s + c as u64, n + 1))
        };
        if count == 0 {
            0.0
        } else {
            sum as f64 / count as f64
        }
    }
}

/// Mean absolute deviation of the reference block from its rounded mean
/// (grey levels): the structure a match has to explain. Integer arithmetic,
/// so it equals the `psadbw` version used for N = 16.
fn block_activity(reference: &GrayView, n: usize) -> f64 {
    let mut sum = 0u32;
    for y in 0..n {
        sum += reference.row_unchecked(y)[..n]
            .iter()
            .map(|&v| v as u32)
            .sum::<u32>();
    }
    let n2 = (n * n) as u32;
    let mean = ((sum + n2 / 2) / n2) as u8;
    let mut dev = 0u32;
    for y in 0..n {
        dev += reference.row_unchecked(y)[..n]
            .iter()
            .map(|&v| v.abs_diff(mean) as u32)
            .sum::<u32>();
    }
    dev as f64 / n2 as f64
}

/// Which implementation runs (both give identical results).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Path {
    /// Inlined SADs, running SAD sum, specialised full-neighbourhood analysis.
    Fast,
    /// The original code, one SAD call per candidate, kept as the baseline.
    Reference,
}

/// A fast search's walk over the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Walk {
    ThreeStep,
    Diamond,
}

impl Walk {
    fn method(self) -> SearchMethod {
        match self {
            Walk::ThreeStep => SearchMethod::ThreeStep,
            Walk::Diamond => SearchMethod::Diamond,
        }
    }
}

/// A fast search over a fresh (all [`NOT_EVALUATED`]) surface of range `p`:
/// returns the best motion, the number of SADs evaluated and their sum.
struct Walker<'a> {
    surface: &'a mut [u32],
    p: i32,
    walk: Walk,
}

impl SadUser for Walker<'_> {
    type Out = ((i32, i32), usize, u64);

    /// The walks of [`Matcher::three_step_search_reference`] and
    /// [`Matcher::diamond_search_reference`] over a memoised `eval`, then the
    /// 3x3 neighbourhood of the winner, as the reference's `analyse` does.
    #[inline(always)]
    fn run(self, mut sad: impl FnMut(usize, usize) -> u32) -> Self::Out {
        // Window offsets (o = motion + p) throughout: one unsigned comparison
        // per coordinate tests the range, and the offset is the SAD's argument.
        let p = self.p;
        let span = 2 * p as u32;
        let shifts = (2 * p + 1) as usize;
        let surface = self.surface;
        let mut evaluations = 0usize;
        let mut sum = 0u64;
        let mut eval = |(ox, oy): (u32, u32)| {
            let (ox, oy) = (ox as usize, oy as usize);
            let slot = oy * shifts + ox;
            let cached = surface[slot];
            if cached != NOT_EVALUATED {
                return cached;
            }
            let c = sad(ox, oy);
            surface[slot] = c;
            evaluations += 1;
            sum += c as u64;
            c
        };
        let mut centre = (p as u32, p as u32);
        let mut best = eval(centre);
        let best_offset = match self.walk {
            Walk::ThreeStep => {
                let mut step = (p + 2) / 2;
                loop {
                    centre = probe(&mut eval, span, centre, &RING, step, &mut best);
                    if step == 1 {
                        break centre;
                    }
                    step = (step + 1) / 2;
                }
            }
            Walk::Diamond => {
                loop {
                    let next = probe(&mut eval, span, centre, &LARGE, 1, &mut best);
                    if next == centre {
                        break;
                    }
                    centre = next;
                }
                probe(&mut eval, span, centre, &SMALL, 1, &mut best)
            }
        };
        // The neighbourhood the analysis needs (the centre itself is evaluated).
        for (dx, dy) in RING {
            let o = (
                best_offset.0.wrapping_add_signed(dx),
                best_offset.1.wrapping_add_signed(dy),
            );
            if o.0 <= span && o.1 <= span {
                eval(o);
            }
        }
        let motion = (best_offset.0 as i32 - p, best_offset.1 as i32 - p);
        (motion, evaluations, sum)
    }
}

/// [`Matcher::probe`] over a memoised `eval` of window offsets `0..=span`
/// (motion + p): a fixed-size pattern, and a negative coordinate wraps to a
/// large unsigned one, so one comparison per axis tests the range.
#[inline(always)]
fn probe<const N: usize>(
    eval: &mut impl FnMut((u32, u32)) -> u32,
    span: u32,
    centre: (u32, u32),
    pattern: &[(i32, i32); N],
    step: i32,
    best: &mut u32,
) -> (u32, u32) {
    let mut next = centre;
    for &(dx, dy) in pattern {
        let o = (
            centre.0.wrapping_add_signed(dx * step),
            centre.1.wrapping_add_signed(dy * step),
        );
        if o.0 > span || o.1 > span {
            continue;
        }
        let c = eval(o);
        // Which point wins depends on the data: selects, not branches (a
        // mispredicted winner would also send the next pattern's loads the
        // wrong way).
        let better = c < *best;
        *best = std::hint::select_unpredictable(better, c, *best);
        next = std::hint::select_unpredictable(better, o, next);
    }
    next
}

/// Offsets of the 3x3 neighbourhood in the order the cone fit visits them
/// (row-major, centre skipped), as `(x, y)` in px.
fn hood_offsets() -> impl Iterator<Item = (usize, f64, f64)> {
    (0..9)
        .filter(|&k| k != 4)
        .map(|k| (k, (k % 3) as f64 - 1.0, (k / 3) as f64 - 1.0))
}

/// The cone fit's feature vector (x², 2xy, y²) of offset (x, y).
#[inline]
fn cone_feature(x: f64, y: f64) -> Vector3<f64> {
    Vector3::new(x * x, 2.0 * x * y, y * y)
}

/// Normal matrix Σ f fᵀ of [`analysis::cone_fit`] with all eight neighbours
/// present, accumulated in the same order (its entries are small integers).
fn full_hood_cone_normal_matrix() -> Matrix3<f64> {
    let mut m = Matrix3::<f64>::zeros();
    for (_, x, y) in hood_offsets() {
        let f = cone_feature(x, y);
        m += f * f.transpose();
    }
    m
}

/// [`analysis::cone_fit`] for a complete neighbourhood (`hood[(oy+1)*3 + ox+1]`,
/// MAD), with the inverse of [`full_hood_cone_normal_matrix`]: the same
/// operations in the same order, minus forming and inverting the constant
/// matrix.
#[inline]
fn cone_fit_full_hood(
    c0: f64,
    hood: &[f64; 9],
    inverse: &Matrix3<f64>,
) -> (f64, f64, Vector2<f64>) {
    // ΔMAD² of the neighbours, positive part (row-major, centre skipped).
    let dd = |k: usize| {
        let d = (hood[k] - c0).max(0.0);
        d * d
    };
    let (d0, d1, d2, d3, d5, d6, d7, d8) = (dd(0), dd(1), dd(2), dd(3), dd(5), dd(6), dd(7), dd(8));
    // Σ f · ΔMAD² over the neighbours in the order of the general fit, with
    // f = (x², 2xy, y²), keeping only the terms whose feature is not ±0:
    // the others add a zero to a sum that starts at +0 and never is −0 (a
    // sum is −0 only if both terms are), so they leave it unchanged, and a
    // feature of ±1 or ±2 scales a term exactly. The three sums then form
    // chains of five, three and five additions instead of eight each.
    let r = Vector3::new(
        d0 + d2 + d3 + d5 + d6 + d8,
        2.0 * d0 + -2.0 * d2 + -2.0 * d6 + 2.0 * d8,
        d0 + d1 + d2 + d6 + d7 + d8,
    );
    let a = inverse * r;
    let (lo, hi, weak) = analysis::sym2_eigen(a[0], a[1], a[2]);
    (lo.max(0.0).sqrt(), hi.max(0.0).sqrt(), weak)
}

/// [`analysis::local_curvature`] for a complete neighbourhood: the same
/// expressions, without the missing-neighbour cases.
#[inline]
fn local_curvature_full_hood(c0: f64, hood: &[f64; 9]) -> (f64, f64, f64) {
    let at = |ox: i32, oy: i32| hood[((oy + 1) * 3 + ox + 1) as usize];
    let cxx = at(-1, 0) - 2.0 * c0 + at(1, 0);
    let cyy = at(0, -1) - 2.0 * c0 + at(0, 1);
    let mut sum = 0.0;
    let mut count = 0.0;
    for (sx, sy) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
        sum += (sx * sy) as f64 * (at(sx, sy) - at(sx, 0) - at(0, sy) + c0);
        count += 1.0;
    }
    (cxx, cyy, sum / count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_parameters() {
        let p = MatchParams {
            block_size_px: 0,
            ..MatchParams::default()
        };
        assert_eq!(Matcher::new(p).unwrap_err(), MatchError::BlockSize(0));
        let p = MatchParams {
            search_range_px: 0,
            ..MatchParams::default()
        };
        assert_eq!(Matcher::new(p).unwrap_err(), MatchError::SearchRange(0));
        let p = MatchParams {
            weak_match_ratio: f64::NAN,
            ..MatchParams::default()
        };
        assert!(matches!(
            Matcher::new(p).unwrap_err(),
            MatchError::Threshold { .. }
        ));
    }

    #[test]
    fn rejects_wrong_sizes() {
        let mut m = Matcher::new(MatchParams::default()).unwrap();
        let data = vec![0u8; 28 * 28];
        let window = GrayView::packed(&data, 28, 28).unwrap();
        let small = GrayView::packed(&data, 15, 16).unwrap();
        assert!(matches!(
            m.full_search(&small, &window),
            Err(MatchError::ReferenceSize { .. })
        ));
        let block = GrayView::packed(&data, 16, 16).unwrap();
        let narrow = GrayView::packed(&data, 27, 28).unwrap();
        assert!(matches!(
            m.diamond_search(&block, &narrow),
            Err(MatchError::WindowSize { .. })
        ));
    }

    #[test]
    fn flat_block_is_fully_ambiguous_and_picks_zero() {
        let mut m = Matcher::new(MatchParams::default()).unwrap();
        let data = vec![100u8; 28 * 28];
        let window = GrayView::packed(&data, 28, 28).unwrap();
        let block = window.sub_view(6, 6, 16, 16).unwrap();
        let r = m.full_search(&block, &window).unwrap();
        assert_eq!(r.motion, MotionVector::default());
        assert!(r.ambiguity.all_ambiguous);
        assert!(r.weak_match);
        assert!(!r.out_of_range);
    }

    /// Bitwise view of a result: `Debug` prints every f64 in shortest
    /// round-trip form (and -0.0 apart from 0.0), so equal strings mean
    /// identical bits.
    fn bits(r: &MatchResult) -> String {
        format!("{r:?}")
    }

    /// A frame with `levels` grey levels (few levels make ties and flat
    /// surfaces, which exercise the tie-breaks), textured or an edge.
    fn frame(seed: u64, size: u32, levels: u32, edge: bool) -> image::GrayImage {
        let mut img = if edge {
            super::super::synth::straight_edge_frame(
                size,
                size,
                seed as f64 * 0.37,
                60.0,
                120.0,
                1.5,
            )
        } else {
            super::super::synth::textured_frame(size, size, seed)
        };
        let mut rng = crate::rng::SplitMix64::new(seed ^ 0x5eed);
        super::super::synth::add_gaussian_noise(&mut img, 2.0, &mut rng);
        let step = 256 / levels;
        for px in img.pixels_mut() {
            px.0[0] = (px.0[0] as u32 / step * step) as u8;
        }
        img
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 256,
            ..proptest::prelude::ProptestConfig::default()
        })]

        /// The fast searches (and the full search with the
        /// specialised analysis) give exactly the original results: motion,
        /// every f64 of the analysis, the evaluation count and the cost
        /// surface, for every kernel, block size and range.
        #[test]
        fn fast_searches_equal_the_reference(
            seed in 0u64..1_000_000,
            n in proptest::sample::select(vec![16usize, 16, 16, 8, 5]),
            p in 1usize..=8,
            levels in proptest::sample::select(vec![2u32, 4, 256]),
            edge in proptest::bool::ANY,
            kernel in 0usize..4,
            shift in (-10i32..=10, -10i32..=10),
        ) {
            let kernels = Kernel::available();
            let kernel = kernels[kernel % kernels.len()];
            let params = MatchParams { block_size_px: n, search_range_px: p, ..MatchParams::default() };
            let size = 64u32;
            let img = frame(seed, size, levels, edge);
            let view = GrayView::from_image(&img).unwrap();
            let w = params.window_size_px();
            let (bx, by) = (24usize, 24usize);
            let wx = (bx as i32 - p as i32 - shift.0).clamp(0, size as i32 - w as i32) as usize;
            let wy = (by as i32 - p as i32 - shift.1).clamp(0, size as i32 - w as i32) as usize;
            let block = view.sub_view(bx, by, n, n).unwrap();
            let window = view.sub_view(wx, wy, w, w).unwrap();
            let mut fast = Matcher::with_kernel(params, kernel).unwrap();
            let mut slow = Matcher::with_kernel(params, kernel).unwrap();

            let a = fast.three_step_search(&block, &window).unwrap();
            let b = slow.three_step_search_reference(&block, &window).unwrap();
            proptest::prop_assert_eq!(bits(&a), bits(&b));
            proptest::prop_assert_eq!(fast.cost_surface().raw().to_vec(), slow.cost_surface().raw().to_vec());

            let a = fast.diamond_search(&block, &window).unwrap();
            let b = slow.diamond_search_reference(&block, &window).unwrap();
            proptest::prop_assert_eq!(bits(&a), bits(&b));
            proptest::prop_assert_eq!(fast.cost_surface().raw().to_vec(), slow.cost_surface().raw().to_vec());

            // Full search: the specialised analysis against the general one.
            let a = fast.full_search(&block, &window).unwrap();
            slow.check(&block, &window).unwrap();
            slow.fill_surface(&block, &window);
            let best = slow.argmin_full();
            let b = slow.analyse(SearchMethod::Full, best, &block, &window, Path::Reference);
            proptest::prop_assert_eq!(bits(&a), bits(&b));
        }

        /// The specialised neighbourhood analysis is bit-identical to the
        /// general functions in `analysis` on arbitrary complete
        /// neighbourhoods (including a centre above its neighbours, zeros and
        /// repeated values).
        #[test]
        fn full_hood_analysis_equals_the_general_one(
            hood in proptest::array::uniform9(proptest::prop_oneof![
                0.0f64..300.0,
                proptest::sample::select(vec![0.0f64, 1.0, 2.5, 1e-300]),
            ]),
        ) {
            let c0 = hood[4];
            let at = |ox: i32, oy: i32| Some(hood[((oy + 1) * 3 + ox + 1) as usize]);
            let inv = full_hood_cone_normal_matrix().try_inverse().unwrap();
            let (w0, s0, d0) = analysis::cone_fit(c0, &at);
            let (w1, s1, d1) = cone_fit_full_hood(c0, &hood, &inv);
            proptest::prop_assert_eq!(
                [w0, s0, d0.x, d0.y].map(f64::to_bits),
                [w1, s1, d1.x, d1.y].map(f64::to_bits)
            );
            let (a0, b0, c0_) = analysis::local_curvature(c0, &at);
            let (a1, b1, c1) = local_curvature_full_hood(c0, &hood);
            proptest::prop_assert_eq!([a0, b0, c0_].map(f64::to_bits), [a1, b1, c1].map(f64::to_bits));
        }

        /// The single-candidate SAD that `with_sad16` hands to the fast
        /// searches equals the scalar reference for every kernel, at every
        /// offset of a strided window (and beyond it, where it falls back).
        #[test]
        fn inlined_sads_equal_scalar(seed in 0u64..1_000_000) {
            struct Collect<'a>(&'a [(usize, usize)]);
            impl SadUser for Collect<'_> {
                type Out = Vec<u32>;
                #[inline(always)]
                fn run(self, mut sad: impl FnMut(usize, usize) -> u32) -> Vec<u32> {
                    self.0.iter().map(|&(ox, oy)| sad(ox, oy)).collect()
                }
            }
            let img = frame(seed, 64, 256, false);
            let view = GrayView::from_image(&img).unwrap();
            let block = view.sub_view(5, 9, 16, 16).unwrap();
            let window = view.sub_view(20, 17, 28, 28).unwrap();
            let mut packed = [0u8; 256];
            sad::pack_block16(&block, &mut packed);
            let offsets: Vec<(usize, usize)> =
                (0..=12).flat_map(|oy| (0..=12).map(move |ox| (ox, oy))).collect();
            let expected: Vec<u32> = offsets
                .iter()
                .map(|&(ox, oy)| sad::sad_scalar(&block, &window, 16, ox, oy))
                .collect();
            for kernel in Kernel::available() {
                let got = sad::with_sad16(kernel, &packed, &block, &window, Collect(&offsets));
                proptest::prop_assert_eq!(&got, &expected, "{}", kernel.name());
            }
        }
    }
}
