//! Block matching speed: full search per 16x16 block at p = 6 with the scalar
//! reference and every SIMD kernel of this CPU, in the same run; three-step
//! and diamond search. Targets: full search <= 0.6 µs per block (issue 6),
//! three-step and diamond search <= 150 ns per block (issue 14).
//!
//! Criterion reports its own statistics; afterwards a summary measures the
//! median per-block time of each variant over batches of 64 different blocks,
//! in several passes over all variants, and prints the speed-ups against the
//! scalar reference, and of the fast searches against the analysed full search
//! and against their original one-candidate-at-a-time implementation
//! (`*_reference`, same results bit for bit). The full-search target applies
//! to the SAD search itself (`full_surface`); `full_search_analysed` is
//! reported beside it.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use grasplab::matcher::synth;
use grasplab::matcher::{GrayView, Kernel, MatchParams, Matcher};
use grasplab::rng::SplitMix64;
use image::GrayImage;

const BLOCKS: usize = 64;
const TARGET_NS: f64 = 600.0;
const FAST_TARGET_NS: f64 = 150.0;

/// Two QCIF-sized textured frames with independent noise and 64 random
/// (block origin, window origin) pairs with shifts inside ±6.
/// (block x, block y, window x, window y) in frame pixels.
type Pair = (usize, usize, usize, usize);

fn fixture() -> (GrayImage, GrayImage, Vec<Pair>) {
    let clean = synth::textured_frame(176, 144, 42);
    let mut a = clean.clone();
    let mut b = clean;
    let mut rng = SplitMix64::new(1);
    synth::add_gaussian_noise(&mut a, 1.5, &mut rng);
    synth::add_gaussian_noise(&mut b, 1.5, &mut rng);
    let pairs = (0..BLOCKS)
        .map(|_| {
            let bx = rng.range_i32(12, 176 - 12 - 16) as usize;
            let by = rng.range_i32(12, 144 - 12 - 16) as usize;
            let dx = rng.range_i32(-5, 5);
            let dy = rng.range_i32(-5, 5);
            (
                bx,
                by,
                (bx as i32 - 6 - dx) as usize,
                (by as i32 - 6 - dy) as usize,
            )
        })
        .collect();
    (a, b, pairs)
}

type Run = Box<dyn FnMut(&GrayView, &GrayView)>;

fn variants() -> Vec<(String, Run)> {
    let mut out: Vec<(String, Run)> = Vec::new();
    for kernel in Kernel::available() {
        let mut m = Matcher::with_kernel(MatchParams::default(), kernel).unwrap();
        out.push((
            format!("full_surface/{}", kernel.name()),
            Box::new(move |b, w| {
                black_box(m.compute_surface(b, w).unwrap().raw()[0]);
            }),
        ));
    }
    let best = Kernel::detect();
    let mut m = Matcher::with_kernel(MatchParams::default(), best).unwrap();
    out.push((
        format!("full_search_analysed/{}", best.name()),
        Box::new(move |b, w| {
            black_box(m.full_search(b, w).unwrap());
        }),
    ));
    let mut m = Matcher::with_kernel(MatchParams::default(), best).unwrap();
    out.push((
        format!("three_step/{}", best.name()),
        Box::new(move |b, w| {
            black_box(m.three_step_search(b, w).unwrap());
        }),
    ));
    let mut m = Matcher::with_kernel(MatchParams::default(), best).unwrap();
    out.push((
        format!("diamond/{}", best.name()),
        Box::new(move |b, w| {
            black_box(m.diamond_search(b, w).unwrap());
        }),
    ));
    let mut m = Matcher::with_kernel(MatchParams::default(), best).unwrap();
    out.push((
        format!("three_step_reference/{}", best.name()),
        Box::new(move |b, w| {
            black_box(m.three_step_search_reference(b, w).unwrap());
        }),
    ));
    let mut m = Matcher::with_kernel(MatchParams::default(), best).unwrap();
    out.push((
        format!("diamond_reference/{}", best.name()),
        Box::new(move |b, w| {
            black_box(m.diamond_search_reference(b, w).unwrap());
        }),
    ));
    out
}

/// Median per-block time of every variant, sampled in several passes over
/// all variants (each pass: a warm-up, then a run of batches per variant),
/// so a load spike from another process does not land on one variant only.
/// Runs within a pass stay long enough (tens of batches) to amortise the
/// AVX frequency/power-up transitions that a batch-by-batch interleave
/// would charge to every variant.
fn medians_ns(
    runs: &mut [(String, Run)],
    a: &GrayView,
    b: &GrayView,
    pairs: &[Pair],
    passes: usize,
    batches_per_pass: usize,
) -> Vec<f64> {
    let views: Vec<(GrayView, GrayView)> = pairs
        .iter()
        .map(|&(bx, by, wx, wy)| {
            (
                a.sub_view(bx, by, 16, 16).unwrap(),
                b.sub_view(wx, wy, 28, 28).unwrap(),
            )
        })
        .collect();
    let mut samples = vec![Vec::with_capacity(passes * batches_per_pass); runs.len()];
    for _ in 0..passes {
        for ((_, run), s) in runs.iter_mut().zip(samples.iter_mut()) {
            for _ in 0..20 {
                for (blk, win) in &views {
                    run(blk, win);
                }
            }
            for _ in 0..batches_per_pass {
                let t0 = Instant::now();
                for (blk, win) in &views {
                    run(blk, win);
                }
                s.push(t0.elapsed().as_nanos() as f64 / views.len() as f64);
            }
        }
    }
    samples
        .into_iter()
        .map(|mut s| {
            s.sort_by(f64::total_cmp);
            s[s.len() / 2]
        })
        .collect()
}

fn main() {
    let (a, b, pairs) = fixture();
    let av = GrayView::from_image(&a).unwrap();
    let bv = GrayView::from_image(&b).unwrap();

    let mut c = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .configure_from_args();
    for (name, mut run) in variants() {
        let (bx, by, wx, wy) = pairs[0];
        let blk = av.sub_view(bx, by, 16, 16).unwrap();
        let win = bv.sub_view(wx, wy, 28, 28).unwrap();
        c.bench_function(&format!("matching/{name}"), |bench| {
            bench.iter(|| run(black_box(&blk), black_box(&win)));
        });
    }
    c.final_summary();

    println!(
        "\nmedian per 16x16 block, p = 6, batches of {BLOCKS} blocks, 5 passes x 101 batches:"
    );
    let mut runs = variants();
    let medians = medians_ns(&mut runs, &av, &bv, &pairs, 5, 101);
    let scalar_ns = medians[0];
    let median_of = |prefix: &str| {
        runs.iter()
            .zip(&medians)
            .find(|((name, _), _)| name.starts_with(prefix))
            .map(|(_, &ns)| ns)
    };
    let analysed_ns = median_of("full_search_analysed");
    let met = |ns: f64, target: f64| if ns <= target { "met" } else { "MISSED" };
    for ((name, _), &ns) in runs.iter().zip(&medians) {
        let is_full = name.starts_with("full_surface") || name.starts_with("full_search");
        let is_reference = name.contains("_reference/");
        let extra = if is_full && !name.ends_with("/scalar") {
            format!("  target <= {TARGET_NS:.0} ns: {}", met(ns, TARGET_NS))
        } else if let (false, Some(full)) = (is_full, analysed_ns) {
            let family = name.split('/').next().unwrap_or_default();
            let vs_reference = match median_of(&format!("{family}_reference/")) {
                Some(reference) if !is_reference => format!(
                    ", {:.2}x faster than the reference (same run); target <= \
                     {FAST_TARGET_NS:.0} ns: {}",
                    reference / ns,
                    met(ns, FAST_TARGET_NS)
                ),
                _ => String::new(),
            };
            format!(
                "  {:.2}x faster than the analysed full search{vs_reference}",
                full / ns
            )
        } else {
            String::new()
        };
        println!(
            "  {name:<32} {ns:>8.1} ns   speed-up vs scalar full surface {:>5.2}x{extra}",
            scalar_ns / ns
        );
    }
    println!(
        "  (full_surface = the SAD search alone; full_search_analysed adds argmin, \
         sub-pixel fit, ambiguity and flags; fast searches include the same analysis \
         minus the valley moments; *_reference = the fast searches as first implemented, \
         one SAD call per candidate, kept as the baseline)"
    );
}
