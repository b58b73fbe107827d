//! Outer-contour tracing and sub-pixel boundary points.
//!
//! # Tracing
//! The outer boundary of an 8-connected blob is followed along the *cracks*
//! between blob pixels and non-blob pixels (crack following, the inter-pixel
//! form of Moore-neighbour tracing). Starting on the top edge of the blob's
//! top-left pixel and keeping the blob on the right, every step is one crack;
//! the walk ends when it returns to the first crack in the first direction, so
//! Jacob's stopping problem of pixel-based Moore tracing does not arise. The
//! walk is clockwise as seen from above (on screen and in the world); the
//! feature stage reverses it into the world's counter-clockwise convention.
//!
//! # Sub-pixel points
//! For a straight edge and area-coverage anti-aliasing, the summed coverage of
//! a one-pixel strip across the edge equals the distance from the strip's end
//! to where the edge crosses the strip's centre line — exactly, whatever the
//! edge angle, as long as the edge stays inside the window within the strip.
//! A crack whose strip crosses the edge steeply enough (within 60° of
//! perpendicular, judged from the crack chain) therefore yields one sub-pixel
//! edge point: the strip is 6 px long, centred on the crack, and coverage is
//! `(I - B)/(O - B)` with the object and background levels `O`, `B` averaged
//! over 3x2 pixels just beyond the window ends (local, so a lighting gradient
//! does not bias it). Other cracks carry no such measurement and are skipped:
//! an edge gets one point per row (steep), per column (flat), or both (near 45°). Coverage is clamped to `[-0.25, 1.25]`: zero-mean noise is left
//! unbiased, while an impulse (salt or pepper) moves a point by at most 0.25 px.

use nalgebra::Point2;

/// Half length of the coverage window, pixels, on each side of the crack.
const HALF_WINDOW: i32 = 3;
/// Chain steps on each side used to decide a crack's local edge orientation.
const TANGENT_STEPS: usize = 4;
/// Largest run of the edge across one strip (px per px, tan 60°) for the strip to measure it.
const MAX_RUN: f64 = 1.75;

/// One boundary point of the outer contour, pixel coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourPoint {
    /// Position, continuous pixel coordinates.
    pub px: Point2<f64>,
    /// The point lies on the frame border (the object is cut there): it is the
    /// crack midpoint, not a measured edge position.
    pub on_frame_border: bool,
}

/// Directions of a crack step: east, south, west, north (image axes, rows down).
const DX: [i32; 4] = [1, 0, -1, 0];
const DY: [i32; 4] = [0, 1, 0, -1];

/// One step of the crack walk: starting grid corner and direction.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step {
    x: i32,
    y: i32,
    dir: u8,
}

/// Why tracing could not finish (only on internal inconsistency; reported, not panicked).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TraceOverrun;

/// Contour buffers, reused frame to frame.
#[derive(Debug, Default)]
pub(crate) struct Tracer {
    steps: Vec<Step>,
}

struct MaskView<'a> {
    mask: &'a [u8],
    w: i32,
    h: i32,
}

impl MaskView<'_> {
    #[inline]
    fn get(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && x < self.w && y < self.h && self.mask[(y * self.w + x) as usize] != 0
    }
}

/// The frame as the sub-pixel stage reads it.
pub(crate) struct GreyView<'a> {
    pub pixels: &'a [u8],
    /// The traced blob (non-zero inside).
    pub mask: &'a [u8],
    /// Threshold classification of grey levels (true = object class).
    pub fg_lut: &'a [bool; 256],
    pub w: i32,
    pub h: i32,
    /// Global object and background levels (fallback when local ones are unusable).
    pub level_object: f64,
    pub level_background: f64,
}

impl GreyView<'_> {
    /// Grey level, clamped to the frame (the border row repeats outwards).
    #[inline]
    fn at(&self, x: i32, y: i32) -> f64 {
        f64::from(self.pixels[self.clamped(x, y)])
    }
    #[inline]
    fn clamped(&self, x: i32, y: i32) -> usize {
        let x = x.clamp(0, self.w - 1);
        let y = y.clamp(0, self.h - 1);
        (y * self.w + x) as usize
    }
    #[inline]
    fn in_blob(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && x < self.w && y < self.h && self.mask[(y * self.w + x) as usize] != 0
    }
    #[inline]
    fn is_background(&self, x: i32, y: i32) -> bool {
        !self.fg_lut[self.pixels[self.clamped(x, y)] as usize]
    }
    /// Coverage of pixel `(x, y)` from the global levels, clamped to `[0, 1]`.
    #[inline]
    fn coverage(&self, x: i32, y: i32) -> f64 {
        ((self.at(x, y) - self.level_background) / (self.level_object - self.level_background))
            .clamp(0.0, 1.0)
    }
}

impl Tracer {
    /// Follows the outer boundary of the blob painted in `mask` from its top-left pixel `start`.
    pub fn trace(
        &mut self,
        mask: &[u8],
        width: u32,
        height: u32,
        start: (u32, u32),
    ) -> Result<(), TraceOverrun> {
        self.steps.clear();
        let m = MaskView {
            mask,
            w: width as i32,
            h: height as i32,
        };
        let (sx, sy) = (start.0 as i32, start.1 as i32);
        let (mut x, mut y, mut d) = (sx, sy, 0u8);
        // Each crack is visited once; a blob has at most 4 cracks per pixel.
        let limit = 4 * (width as usize) * (height as usize) + 4;
        loop {
            self.steps.push(Step { x, y, dir: d });
            x += DX[d as usize];
            y += DY[d as usize];
            // The two pixels ahead of the corner (x, y), left and right of the heading.
            let (l, r) = match d {
                0 => (m.get(x, y - 1), m.get(x, y)),
                1 => (m.get(x, y), m.get(x - 1, y)),
                2 => (m.get(x - 1, y), m.get(x - 1, y - 1)),
                _ => (m.get(x - 1, y - 1), m.get(x, y - 1)),
            };
            d = if l {
                // 8-connectivity: a diagonal neighbour ahead-left joins the blob.
                (d + 3) % 4
            } else if r {
                d
            } else {
                (d + 1) % 4
            };
            if x == sx && y == sy && d == 0 {
                return Ok(());
            }
            if self.steps.len() > limit {
                return Err(TraceOverrun);
            }
        }
    }

    /// Sub-pixel boundary points of the last traced contour, in walk order.
    ///
    /// A strip whose window or level pixels leave the blob on the object side,
    /// or meet object-class pixels on the background side, would mix in a
    /// second edge (near a sharp corner, across a thin part, next to another
    /// blob): it is skipped. If that leaves fewer than half the cracks'
    /// worth of points (an object thinner than the window everywhere), the
    /// check is dropped rather than returning an empty contour.
    pub fn subpixel_points(&self, grey: &GreyView<'_>, out: &mut Vec<ContourPoint>) {
        self.collect_points(grey, true, out);
        let measured = out.iter().filter(|p| !p.on_frame_border).count();
        let border = out.len() - measured;
        if measured < 8 || 2 * (measured + border) < self.usable_cracks(grey) {
            self.collect_points(grey, false, out);
        }
    }

    /// Cracks that could carry a point (those not on the frame border), halved
    /// for the two strip orientations: the density a clean contour reaches.
    fn usable_cracks(&self, grey: &GreyView<'_>) -> usize {
        self.steps
            .iter()
            .filter(|s| {
                let (_, _, bx, by) = crack_pixels(s);
                bx >= 0 && by >= 0 && bx < grey.w && by < grey.h
            })
            .count()
            / 2
    }

    fn collect_points(&self, grey: &GreyView<'_>, check: bool, out: &mut Vec<ContourPoint>) {
        out.clear();
        let n = self.steps.len();
        if n == 0 {
            return;
        }
        for (k, s) in self.steps.iter().enumerate() {
            let vertical = s.dir % 2 == 1;
            let (fx, fy, bx, by) = crack_pixels(s);
            if bx < 0 || by < 0 || bx >= grey.w || by >= grey.h {
                // Frame border: no edge was imaged there. Keep the crack midpoint.
                let (ex, ey) = (s.x + DX[s.dir as usize], s.y + DY[s.dir as usize]);
                out.push(ContourPoint {
                    px: Point2::new(f64::from(s.x + ex) * 0.5, f64::from(s.y + ey) * 0.5),
                    on_frame_border: true,
                });
                continue;
            }
            // Local edge orientation from the chain: corner positions TANGENT_STEPS away.
            let a = &self.steps[(k + n - TANGENT_STEPS % n) % n];
            let b = &self.steps[(k + TANGENT_STEPS) % n];
            let (tx, ty) = (f64::from((b.x - a.x).abs()), f64::from((b.y - a.y).abs()));
            // A row strip measures an edge whose run across one row is at most
            // MAX_RUN px (the transition then stays inside the 6 px window);
            // edges near 45° are measured by both strip orientations.
            let usable = if vertical {
                tx <= MAX_RUN * ty
            } else {
                ty <= MAX_RUN * tx
            };
            if !usable {
                continue;
            }
            // Strip axis from the object pixel to the background pixel, and across it.
            let (sx, sy) = (bx - fx, by - fy);
            let (qx, qy) = (sy.abs(), sx.abs());
            let reach = HALF_WINDOW + 2;
            let interior = fx.min(bx) >= reach
                && fy.min(by) >= reach
                && fx.max(bx) < grey.w - reach
                && fy.max(by) < grey.h - reach;
            let offset = if interior {
                // Every pixel the strip reads is inside the frame: flat indexing.
                let ds = (sy * grey.w + sx) as isize;
                let dq = (qy * grey.w + qx) as isize;
                match interior_strip(grey, (fy * grey.w + fx) as isize, ds, dq, check) {
                    Some(o) => o,
                    None => continue,
                }
            } else {
                if check && !clean_strip(grey, (fx, fy), (bx, by), (sx, sy), (qx, qy)) {
                    continue;
                }
                strip_offset(grey, (fx, fy), (bx, by), (sx, sy), (qx, qy))
            };
            // Crack midpoint on the strip's centre line, moved along the strip.
            let cx = f64::from(fx) + 0.5 + 0.5 * f64::from(sx);
            let cy = f64::from(fy) + 0.5 + 0.5 * f64::from(sy);
            out.push(ContourPoint {
                px: Point2::new(cx + offset * f64::from(sx), cy + offset * f64::from(sy)),
                on_frame_border: false,
            });
        }
    }

    /// Area and first moments (Σ dA, Σ x dA, Σ y dA, px) to add to a blob's
    /// binary moments so that its boundary pixels count by their grey-level
    /// coverage instead of 0 or 1. Each pixel next to a crack is corrected
    /// once (marked in `mask`, which must be the traced blob's mask).
    pub fn coverage_correction(&self, grey: &GreyView<'_>, mask: &mut [u8]) -> (f64, f64, f64) {
        let (mut da, mut dx, mut dy) = (0.0, 0.0, 0.0);
        let w = grey.w;
        for s in &self.steps {
            let (fx, fy, bx, by) = crack_pixels(s);
            let fi = (fy * w + fx) as usize;
            if mask[fi] == 1 {
                mask[fi] = 2;
                let d = grey.coverage(fx, fy) - 1.0;
                da += d;
                dx += d * (f64::from(fx) + 0.5);
                dy += d * (f64::from(fy) + 0.5);
            }
            if bx >= 0 && by >= 0 && bx < grey.w && by < grey.h {
                let bi = (by * w + bx) as usize;
                if mask[bi] == 0 {
                    mask[bi] = 3;
                    let d = grey.coverage(bx, by);
                    da += d;
                    dx += d * (f64::from(bx) + 0.5);
                    dy += d * (f64::from(by) + 0.5);
                }
            }
        }
        (da, dx, dy)
    }
}

/// The crack's two pixels: `(fx, fy)` inside the blob, `(bx, by)` outside.
#[inline]
fn crack_pixels(s: &Step) -> (i32, i32, i32, i32) {
    match s.dir {
        0 => (s.x, s.y, s.x, s.y - 1),
        1 => (s.x - 1, s.y, s.x, s.y),
        2 => (s.x - 1, s.y - 1, s.x - 1, s.y),
        _ => (s.x, s.y - 1, s.x - 1, s.y - 1),
    }
}

/// Whether the strip through crack `f`|`b` sees a single edge: object-side
/// window and level pixels in the blob, background-side ones not object-class.
fn clean_strip(
    g: &GreyView<'_>,
    f: (i32, i32),
    b: (i32, i32),
    s: (i32, i32),
    q: (i32, i32),
) -> bool {
    for k in 1..=HALF_WINDOW - 1 {
        if !g.in_blob(f.0 - k * s.0, f.1 - k * s.1)
            || !g.is_background(b.0 + k * s.0, b.1 + k * s.1)
        {
            return false;
        }
    }
    for k in HALF_WINDOW..=HALF_WINDOW + 1 {
        for j in -1..=1 {
            let (ox, oy) = (j * q.0, j * q.1);
            if !g.in_blob(f.0 - k * s.0 + ox, f.1 - k * s.1 + oy)
                || !g.is_background(b.0 + k * s.0 + ox, b.1 + k * s.1 + oy)
            {
                return false;
            }
        }
    }
    true
}

/// [`clean_strip`] and [`strip_offset`] for a strip well inside the frame:
/// `f` is the object pixel's index, `ds` the index step along the strip
/// (towards the background pixel `f + ds`), `dq` the step across it.
#[inline]
fn interior_strip(g: &GreyView<'_>, f: isize, ds: isize, dq: isize, check: bool) -> Option<f64> {
    let px = |i: isize| g.pixels[i as usize];
    let b = f + ds;
    if check {
        for k in 1..HALF_WINDOW as isize {
            if g.mask[(f - k * ds) as usize] == 0 || g.fg_lut[px(b + k * ds) as usize] {
                return None;
            }
        }
    }
    let (mut lvl_obj, mut lvl_bg) = (0u32, 0u32);
    for k in HALF_WINDOW as isize..=HALF_WINDOW as isize + 1 {
        for j in -1..=1 {
            let (io, ib) = (f - k * ds + j * dq, b + k * ds + j * dq);
            if check && (g.mask[io as usize] == 0 || g.fg_lut[px(ib) as usize]) {
                return None;
            }
            lvl_obj += u32::from(px(io));
            lvl_bg += u32::from(px(ib));
        }
    }
    let (mut obj, mut bgd) = (f64::from(lvl_obj) / 6.0, f64::from(lvl_bg) / 6.0);
    let global = g.level_object - g.level_background;
    if (obj - bgd) * global.signum() < 0.5 * global.abs() {
        obj = g.level_object;
        bgd = g.level_background;
    }
    let inv = 1.0 / (obj - bgd);
    let mut sum = 0.0;
    for k in 0..HALF_WINDOW as isize {
        sum += ((f64::from(px(f - k * ds)) - bgd) * inv).clamp(-0.25, 1.25);
        sum += ((f64::from(px(b + k * ds)) - bgd) * inv).clamp(-0.25, 1.25);
    }
    Some(sum - f64::from(HALF_WINDOW))
}

/// Edge offset from the crack along `s` (towards the background), pixels:
/// summed coverage of the 6 window pixels minus the 3 on the object side.
fn strip_offset(
    g: &GreyView<'_>,
    f: (i32, i32),
    b: (i32, i32),
    s: (i32, i32),
    q: (i32, i32),
) -> f64 {
    // Local levels: 3 pixels across the strip at two depths beyond each window end.
    let level = |p: (i32, i32), dir: i32| {
        let mut sum = 0.0;
        for k in HALF_WINDOW..=HALF_WINDOW + 1 {
            for j in -1..=1 {
                sum += g.at(p.0 + dir * k * s.0 + j * q.0, p.1 + dir * k * s.1 + j * q.1);
            }
        }
        sum / 6.0
    };
    let (mut obj, mut bgd) = (level(f, -1), level(b, 1));
    let global = g.level_object - g.level_background;
    // Local levels unusable (another edge or a finger beyond the window): use global ones.
    if (obj - bgd) * global.signum() < 0.5 * global.abs() {
        obj = g.level_object;
        bgd = g.level_background;
    }
    let inv = 1.0 / (obj - bgd);
    let mut sum = 0.0;
    for k in 0..HALF_WINDOW {
        let v_obj = g.at(f.0 - k * s.0, f.1 - k * s.1);
        let v_bg = g.at(b.0 + k * s.0, b.1 + k * s.1);
        sum += ((v_obj - bgd) * inv).clamp(-0.25, 1.25);
        sum += ((v_bg - bgd) * inv).clamp(-0.25, 1.25);
    }
    sum - f64::from(HALF_WINDOW)
}
