//! Image difference coding speed: DCT + quantization per 8x8 block (target
//! <= 100 ns, issue 14), full baseline-JPEG encode and decode of a 176x144
//! frame.
//!
//! Baselines in the same run: for the block transform, the codec's previous
//! path (`transform_quantize_reference`: the statically dispatched rustdct
//! butterfly, one call per row; same output bit for bit), a textbook
//! separable DCT with a precomputed cosine table (1024 multiply-adds), rustdct
//! through the planner's `Arc<dyn>` planned once (what the codec replaced
//! with the statically dispatched butterfly), and the planner re-run per
//! block (what "plan once" avoids); for the frame, the `image` crate's JPEG
//! encoder and decoder on the same frame.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use grasplab::coding::{JpegDecoder, JpegEncoder, scaled_luminance_table};
use grasplab::matcher::GrayView;
use grasplab::matcher::synth;
use image::ImageFormat;
use rustdct::{DctPlanner, TransformType2And3};

const BLOCK_TARGET_NS: f64 = 100.0;
const QUALITY: u8 = 90;

fn blocks() -> Vec<[f32; 64]> {
    let frame = synth::camera_like_frame(176, 144, 5, 1.0);
    let mut out = Vec::new();
    for by in 0..18 {
        for bx in 0..22 {
            let mut b = [0f32; 64];
            for y in 0..8 {
                for x in 0..8 {
                    b[y * 8 + x] = frame.get_pixel((bx * 8 + x) as u32, (by * 8 + y) as u32).0[0]
                        as f32
                        - 128.0;
                }
            }
            out.push(b);
        }
    }
    out
}

/// Textbook separable DCT-II with a cosine table, then the same quantizer.
struct NaiveDct {
    cos: [[f32; 8]; 8],
    recip: [f32; 64],
    /// Reciprocal Q times the rustdct-to-JPEG scale, transposed layout.
    recip_scaled: [f32; 64],
}

impl NaiveDct {
    fn new() -> Self {
        let mut cos = [[0f32; 8]; 8];
        for (u, row) in cos.iter_mut().enumerate() {
            let c = if u == 0 {
                std::f32::consts::FRAC_1_SQRT_2
            } else {
                1.0
            };
            for (x, v) in row.iter_mut().enumerate() {
                *v =
                    0.5 * c * (((2 * x + 1) as f32 * u as f32 * std::f32::consts::PI) / 16.0).cos();
            }
        }
        let q = scaled_luminance_table(QUALITY).unwrap();
        let mut recip = [0f32; 64];
        for (r, &q) in recip.iter_mut().zip(q.iter()) {
            *r = 1.0 / q as f32;
        }
        let axis = |k: usize| {
            if k == 0 {
                0.5 * std::f32::consts::FRAC_1_SQRT_2
            } else {
                0.5
            }
        };
        let mut recip_scaled = [0f32; 64];
        for v in 0..8 {
            for u in 0..8 {
                recip_scaled[u * 8 + v] = axis(u) * axis(v) * recip[v * 8 + u];
            }
        }
        Self {
            cos,
            recip,
            recip_scaled,
        }
    }

    fn run(&self, block: &[f32; 64], out: &mut [i16; 64]) {
        let mut tmp = [0f32; 64];
        for y in 0..8 {
            for u in 0..8 {
                tmp[y * 8 + u] = (0..8).map(|x| self.cos[u][x] * block[y * 8 + x]).sum();
            }
        }
        for v in 0..8 {
            for u in 0..8 {
                let f: f32 = (0..8).map(|y| self.cos[v][y] * tmp[y * 8 + u]).sum();
                out[v * 8 + u] = (f * self.recip[v * 8 + u]).round() as i16;
            }
        }
    }
}

/// Appends `samples` timings (ns per call) of `f` to `out`, after a warm-up.
fn sample_ns(out: &mut Vec<f64>, mut f: impl FnMut(), per_call: usize, samples: usize) {
    for _ in 0..10 {
        f();
    }
    out.extend((0..samples).map(|_| {
        let t0 = Instant::now();
        f();
        t0.elapsed().as_nanos() as f64 / per_call as f64
    }));
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Passes over all summary measurements: a load spike from another process
/// then spreads over every measurement instead of landing on one.
const PASSES: usize = 5;

fn main() {
    let blocks = blocks();
    let frame = synth::camera_like_frame(176, 144, 9, 1.0);
    let view = GrayView::from_image(&frame).unwrap();
    let mut enc = JpegEncoder::new(QUALITY).unwrap();
    let mut dec = JpegDecoder::new();
    let mut jpeg = Vec::new();
    let stats = enc.encode_into(&view, &mut jpeg).unwrap();
    let mut pixels = Vec::new();

    let mut c = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .configure_from_args();
    let mut zz = [0i16; 64];
    c.bench_function("coding/dct_quant_8x8/codec", |b| {
        let mut i = 0;
        b.iter(|| {
            i = if i + 1 == blocks.len() { 0 } else { i + 1 };
            let mut blk = blocks[i];
            enc.transform_quantize(black_box(&mut blk), &mut zz);
            black_box(zz[0])
        });
    });
    c.bench_function("coding/dct_quant_8x8/reference_scalar_butterfly", |b| {
        let mut i = 0;
        b.iter(|| {
            i = if i + 1 == blocks.len() { 0 } else { i + 1 };
            let mut blk = blocks[i];
            enc.transform_quantize_reference(black_box(&mut blk), &mut zz);
            black_box(zz[0])
        });
    });
    let naive = NaiveDct::new();
    c.bench_function("coding/dct_quant_8x8/naive_separable", |b| {
        let mut i = 0;
        b.iter(|| {
            i = if i + 1 == blocks.len() { 0 } else { i + 1 };
            let blk = &blocks[i];
            naive.run(black_box(blk), &mut zz);
            black_box(zz[0])
        });
    });
    c.bench_function("coding/encode_176x144_q90", |b| {
        b.iter(|| enc.encode_into(black_box(&view), &mut jpeg).unwrap());
    });
    c.bench_function("coding/decode_176x144_q90", |b| {
        b.iter(|| dec.decode_into(black_box(&jpeg), &mut pixels).unwrap());
    });
    c.final_summary();

    // Summary medians.
    let n = blocks.len();
    // The planner's Arc<dyn TransformType2And3> (dynamic dispatch, planned
    // once), with the same scaling and quantizer as the codec.
    let mut planner = DctPlanner::<f32>::new();
    let planned = planner.plan_dct2(8);
    let mut scratch = vec![0f32; planned.get_scratch_len()];
    let mut dyn_block =
        |blk: &[f32; 64], out: &mut [i16; 64], plan: &dyn TransformType2And3<f32>| {
            let mut b = *blk;
            for row in b.chunks_exact_mut(8) {
                plan.process_dct2_with_scratch(row, &mut scratch);
            }
            for r in 0..8 {
                for c in (r + 1)..8 {
                    b.swap(r * 8 + c, c * 8 + r);
                }
            }
            for row in b.chunks_exact_mut(8) {
                plan.process_dct2_with_scratch(row, &mut scratch);
            }
            for (o, (&c, &r)) in out.iter_mut().zip(b.iter().zip(naive.recip_scaled.iter())) {
                *o = (c * r).round() as i16;
            }
        };
    let mut ours: Vec<f64> = Vec::new();
    let mut reference_ns: Vec<f64> = Vec::new();
    let mut naive_ns: Vec<f64> = Vec::new();
    let mut dyn_ns: Vec<f64> = Vec::new();
    let mut replanned: Vec<f64> = Vec::new();
    let mut encode_ns: Vec<f64> = Vec::new();
    let mut decode_ns: Vec<f64> = Vec::new();
    let mut image_encode_ns: Vec<f64> = Vec::new();
    let mut image_decode_ns: Vec<f64> = Vec::new();
    for _ in 0..PASSES {
        sample_ns(
            &mut ours,
            || {
                for blk in &blocks {
                    let mut b = *blk;
                    enc.transform_quantize(&mut b, &mut zz);
                    black_box(zz[0]);
                }
            },
            n,
            60,
        );
        sample_ns(
            &mut reference_ns,
            || {
                for blk in &blocks {
                    let mut b = *blk;
                    enc.transform_quantize_reference(&mut b, &mut zz);
                    black_box(zz[0]);
                }
            },
            n,
            60,
        );
        sample_ns(
            &mut naive_ns,
            || {
                for blk in &blocks {
                    naive.run(blk, &mut zz);
                    black_box(zz[0]);
                }
            },
            n,
            60,
        );
        sample_ns(
            &mut dyn_ns,
            || {
                for blk in &blocks {
                    dyn_block(blk, &mut zz, planned.as_ref());
                    black_box(zz[0]);
                }
            },
            n,
            60,
        );
        sample_ns(
            &mut replanned,
            || {
                for blk in &blocks[..32] {
                    // A fresh planner and plan per block (what "plan once" avoids).
                    let mut p = DctPlanner::<f32>::new();
                    let plan = p.plan_dct2(8);
                    dyn_block(blk, &mut zz, plan.as_ref());
                    black_box(zz[0]);
                }
            },
            32,
            20,
        );
        sample_ns(
            &mut encode_ns,
            || {
                enc.encode_into(&view, &mut jpeg).unwrap();
            },
            1,
            40,
        );
        sample_ns(
            &mut decode_ns,
            || {
                dec.decode_into(&jpeg, &mut pixels).unwrap();
            },
            1,
            40,
        );
        sample_ns(
            &mut image_encode_ns,
            || {
                let mut out = Vec::with_capacity(jpeg.len() * 2);
                image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, QUALITY)
                    .encode(frame.as_raw(), 176, 144, image::ExtendedColorType::L8)
                    .unwrap();
                black_box(out.len());
            },
            1,
            20,
        );
        sample_ns(
            &mut image_decode_ns,
            || {
                black_box(image::load_from_memory_with_format(&jpeg, ImageFormat::Jpeg).unwrap());
            },
            1,
            20,
        );
    }
    let ours = median(ours);
    let reference_ns = median(reference_ns);
    let naive_ns = median(naive_ns);
    let dyn_ns = median(dyn_ns);
    let replanned = median(replanned);
    let encode_ns = median(encode_ns);
    let decode_ns = median(decode_ns);
    let image_encode_ns = median(image_encode_ns);
    let image_decode_ns = median(image_decode_ns);
    let per_block_encode = encode_ns / 396.0;

    println!("\nmedians (this run):");
    println!(
        "  DCT + quantization per 8x8 block: {ours:.1} ns (target <= {BLOCK_TARGET_NS:.0} ns: {})\n    \
         baselines: previous codec path (scalar butterfly per row, same output) {reference_ns:.1} ns \
         ({:.2}x ours); naive separable {naive_ns:.1} ns ({:.2}x); planner Arc<dyn> planned once \
         {dyn_ns:.1} ns ({:.2}x); planner per block {replanned:.1} ns ({:.2}x)",
        if ours <= BLOCK_TARGET_NS {
            "met"
        } else {
            "MISSED"
        },
        reference_ns / ours,
        naive_ns / ours,
        dyn_ns / ours,
        replanned / ours
    );
    println!(
        "  encode 176x144 q{QUALITY}: {:.1} µs ({per_block_encode:.0} ns per block incl. entropy coding); \
         image crate encoder {:.1} µs ({:.2}x ours)",
        encode_ns / 1e3,
        image_encode_ns / 1e3,
        image_encode_ns / encode_ns
    );
    println!(
        "  decode 176x144 q{QUALITY}: {:.1} µs; image crate decoder {:.1} µs ({:.2}x ours)",
        decode_ns / 1e3,
        image_decode_ns / 1e3,
        image_decode_ns / decode_ns
    );
    println!(
        "  stream: {} bits/frame ({} bytes, {} entropy-coded), {:.3} bpp, compression {:.2}:1",
        stats.bits_per_frame,
        stats.total_bytes,
        stats.entropy_bytes,
        stats.bits_per_pixel,
        stats.compression_ratio
    );
}
