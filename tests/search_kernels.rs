//! The fast searches (three-step and diamond) against their original
//! one-candidate-at-a-time implementations (`*_search_reference`): the same
//! result bit for bit (motion, every reported figure, the evaluation count)
//! and the same cost surface, for every kernel of this CPU, on random,
//! textured, edge, flat and two-level frames, with minima on the window
//! border and beyond it, strided windows at the frame's edges, and the
//! search range's limits.

use grasplab::matcher::synth;
use grasplab::matcher::{GrayView, Kernel, MAX_SEARCH_RANGE_PX, MatchParams, Matcher};
use grasplab::rng::SplitMix64;
use image::GrayImage;
use proptest::prelude::*;

/// Bitwise view of a result: `Debug` prints every f64 in shortest
/// round-trip form (and -0.0 apart from 0.0), so equal strings mean
/// identical bits.
fn bits<T: std::fmt::Debug>(r: &T) -> String {
    format!("{r:?}")
}

/// Runs both searches of both implementations on one (block, window) pair
/// and compares results and surfaces.
fn check_pair(
    params: MatchParams,
    kernel: Kernel,
    block: &GrayView,
    window: &GrayView,
) -> Result<(), TestCaseError> {
    let mut fast = Matcher::with_kernel(params, kernel).unwrap();
    let mut slow = Matcher::with_kernel(params, kernel).unwrap();
    let a = fast.three_step_search(block, window).unwrap();
    let b = slow.three_step_search_reference(block, window).unwrap();
    prop_assert_eq!(bits(&a), bits(&b), "three-step, {}", kernel.name());
    prop_assert_eq!(
        fast.cost_surface().raw().to_vec(),
        slow.cost_surface().raw().to_vec()
    );
    let a = fast.diamond_search(block, window).unwrap();
    let b = slow.diamond_search_reference(block, window).unwrap();
    prop_assert_eq!(bits(&a), bits(&b), "diamond, {}", kernel.name());
    prop_assert_eq!(
        fast.cost_surface().raw().to_vec(),
        slow.cost_surface().raw().to_vec()
    );
    Ok(())
}

/// Every kernel of this CPU on one pair.
fn check_all_kernels(
    params: MatchParams,
    block: &GrayView,
    window: &GrayView,
) -> Result<(), TestCaseError> {
    for kernel in Kernel::available() {
        check_pair(params, kernel, block, window)?;
    }
    Ok(())
}

/// Frame kinds: uniform random bytes, texture, a straight edge, each
/// quantised to `levels` grey levels (few levels make ties and plateaus).
fn frame(kind: u8, seed: u64, size: u32, levels: u32) -> GrayImage {
    let mut rng = SplitMix64::new(seed);
    let mut img = match kind {
        0 => {
            let mut img = GrayImage::new(size, size);
            for px in img.pixels_mut() {
                px.0[0] = rng.next_u64() as u8;
            }
            img
        }
        1 => synth::textured_frame(size, size, seed),
        _ => synth::straight_edge_frame(size, size, seed as f64 * 0.37, 60.0, 120.0, 1.5),
    };
    if kind != 0 {
        synth::add_gaussian_noise(&mut img, 2.0, &mut rng);
    }
    let step = 256 / levels;
    for px in img.pixels_mut() {
        px.0[0] = (px.0[0] as u32 / step * step) as u8;
    }
    img
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 4096,
        ..ProptestConfig::default()
    })]

    /// Random frames, block sizes, ranges and placements: the window may sit
    /// anywhere in the frame (its edges included) and the block's content
    /// anywhere from well inside the range to beyond its border.
    #[test]
    fn fast_searches_equal_the_reference(
        kind in 0u8..3,
        seed in any::<u64>(),
        n in prop::sample::select(vec![16usize, 16, 16, 8, 5]),
        p in 1usize..=9,
        levels in prop::sample::select(vec![2u32, 4, 16, 256]),
        block_at in (0usize..=1000, 0usize..=1000),
        shift in (-12i32..=12, -12i32..=12),
    ) {
        let params = MatchParams { block_size_px: n, search_range_px: p, ..MatchParams::default() };
        let size = 72u32;
        let img = frame(kind, seed, size, levels);
        let view = GrayView::from_image(&img).unwrap();
        let w = params.window_size_px();
        let bx = block_at.0 % (size as usize - n + 1);
        let by = block_at.1 % (size as usize - n + 1);
        let place = |b: usize, s: i32| {
            (b as i32 - p as i32 - s).clamp(0, size as i32 - w as i32) as usize
        };
        let block = view.sub_view(bx, by, n, n).unwrap();
        let window = view.sub_view(place(bx, shift.0), place(by, shift.1), w, w).unwrap();
        check_all_kernels(params, &block, &window)?;
    }
}

/// Flat and two-level images: every candidate ties (or most do), so only
/// the tie-breaks decide; both values of a two-level checkerboard too.
#[test]
fn flat_and_tied_images() {
    let params = MatchParams::default();
    let w = params.window_size_px();
    for value in [0u8, 1, 128, 255] {
        let data = vec![value; w * w];
        let window = GrayView::packed(&data, w, w).unwrap();
        let block = window.sub_view(6, 6, 16, 16).unwrap();
        check_all_kernels(params, &block, &window).unwrap();
    }
    // Checkerboards of period 1 and 2, and stripes: periodic surfaces with
    // many equal minima.
    for (period, stripes) in [(1usize, false), (2, false), (1, true), (3, true)] {
        let data: Vec<u8> = (0..w * w)
            .map(|i| {
                let (x, y) = (i % w / period, i / w / period);
                let on = if stripes {
                    x % 2 == 0
                } else {
                    (x + y) % 2 == 0
                };
                if on { 200 } else { 40 }
            })
            .collect();
        let window = GrayView::packed(&data, w, w).unwrap();
        for (bx, by) in [(6, 6), (0, 0), (5, 7), (12, 12)] {
            let block = window.sub_view(bx, by, 16, 16).unwrap();
            check_all_kernels(params, &block, &window).unwrap();
        }
    }
}

/// The range's limits: p = 1 and p = MAX_SEARCH_RANGE_PX, with the true
/// shift at the centre, on the border and beyond it; and every shift within
/// ±(p + 2) at the default p = 6, so each walk reaches the window border
/// from every side.
#[test]
fn range_limits_and_every_shift() {
    let size = 16 + 2 * MAX_SEARCH_RANGE_PX as u32 + 40;
    let clean = synth::textured_frame(size, size, 7);
    let mut reference = clean.clone();
    let mut target = clean;
    let mut rng = SplitMix64::new(3);
    synth::add_gaussian_noise(&mut reference, 1.5, &mut rng);
    synth::add_gaussian_noise(&mut target, 1.5, &mut rng);
    let r = GrayView::from_image(&reference).unwrap();
    let t = GrayView::from_image(&target).unwrap();
    let centre = (size / 2 - 8) as i32;
    let run = |p: usize, shifts: &[(i32, i32)]| {
        let params = MatchParams {
            search_range_px: p,
            ..MatchParams::default()
        };
        let w = params.window_size_px();
        let block = r
            .sub_view(centre as usize, centre as usize, 16, 16)
            .unwrap();
        for &(dx, dy) in shifts {
            let wx = (centre - p as i32 - dx) as usize;
            let wy = (centre - p as i32 - dy) as usize;
            let window = t.sub_view(wx, wy, w, w).unwrap();
            check_all_kernels(params, &block, &window).unwrap();
        }
    };
    let p6: Vec<(i32, i32)> = (-8..=8)
        .flat_map(|dy| (-8..=8).map(move |dx| (dx, dy)))
        .collect();
    run(6, &p6);
    for p in [1usize, 2, MAX_SEARCH_RANGE_PX] {
        let q = p as i32;
        let shifts = [
            (0, 0),
            (q, 0),
            (-q, q),
            (q, -q),
            (0, -q),
            (q + 1, 0),
            (-(q + 1), q + 1),
            (q / 2, -(q / 3)),
        ];
        let limit = (size as i32 - 16) / 2 - q;
        let shifts: Vec<_> = shifts
            .into_iter()
            .map(|(dx, dy): (i32, i32)| (dx.clamp(-limit, limit), dy.clamp(-limit, limit)))
            .collect();
        run(p, &shifts);
    }
}
