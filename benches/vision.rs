//! Render + features for one 176x144 frame. Target: under 200 µs for both.
//!
//! Criterion measures each stage; a closing summary prints the medians of
//! render, features and both (clean and with σ = 8 noise), their ratio to the
//! 200 µs target, and their ratio to a baseline measured in the same run (one
//! histogram pass over the frame, the least any vision must do), so that a
//! slow or busy machine shows up in the baseline too.

use std::hint::black_box;
use std::time::Instant;

use criterion::Criterion;
use grasplab::camera::{CameraModel, Disk, RenderScene, Renderer};
use grasplab::geometry::Polygon;
use grasplab::vision::threshold::histogram;
use grasplab::vision::{Extractor, VisionParams};
use image::GrayImage;
use nalgebra::Point2;

const TARGET_US: f64 = 200.0;

fn scene() -> RenderScene {
    let mm = |x: f64, y: f64| Point2::new(x * 1e-3, y * 1e-3);
    let object = Polygon::new(vec![
        mm(-28.0, -20.0),
        mm(5.0, -24.0),
        mm(30.0, -8.0),
        mm(22.0, 14.0),
        mm(4.0, 8.0),
        mm(-6.0, 26.0),
        mm(-27.0, 17.0),
        mm(-31.0, 0.0),
    ])
    .unwrap()
    .transformed(0.3, nalgebra::Vector2::new(0.002, -0.001));
    let tip = |x: f64, y: f64| Disk {
        centre_m: mm(x, y),
        radius_m: 0.005,
    };
    RenderScene {
        objects: vec![object],
        fingertips: vec![tip(-42.0, 0.0), tip(38.0, 14.0), tip(0.0, -36.0)],
        links: Vec::new(),
    }
}

fn noisy(model: &CameraModel) -> CameraModel {
    let mut m = model.clone();
    m.sensor.noise_sigma_grey = 8.0;
    m
}

fn median_us(reps: usize, mut f: impl FnMut()) -> f64 {
    for _ in 0..reps / 10 {
        f();
    }
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

fn criterion_benches(c: &mut Criterion) {
    let clean = CameraModel::default();
    let noisy = noisy(&clean);
    let scene = scene();
    let params = VisionParams::default();
    let mapping = clean.nominal_mapping();
    let mut renderer = Renderer::new(&clean).unwrap();
    let mut extractor = Extractor::new();
    let mut frame = GrayImage::new(clean.width_px, clean.height_px);
    let mut hist = [0u32; 256];

    let mut g = c.benchmark_group("vision_176x144");
    g.bench_function("baseline_histogram", |b| {
        b.iter(|| histogram(black_box(frame.as_raw()), &mut hist))
    });
    for (name, model) in [("clean", &clean), ("noise8", &noisy)] {
        g.bench_function(format!("render_{name}"), |b| {
            b.iter(|| renderer.render(model, &scene, 1, &mut frame).unwrap())
        });
        renderer.render(model, &scene, 1, &mut frame).unwrap();
        g.bench_function(format!("features_{name}"), |b| {
            b.iter(|| {
                extractor
                    .extract(black_box(&frame), &mapping, &params)
                    .unwrap()
            })
        });
        g.bench_function(format!("render_and_features_{name}"), |b| {
            b.iter(|| {
                renderer.render(model, &scene, 1, &mut frame).unwrap();
                extractor.extract(&frame, &mapping, &params).unwrap()
            })
        });
    }
    g.finish();
}

fn summary() {
    let clean = CameraModel::default();
    let noisy = noisy(&clean);
    let scene = scene();
    let params = VisionParams::default();
    let mapping = clean.nominal_mapping();
    let mut renderer = Renderer::new(&clean).unwrap();
    let mut extractor = Extractor::new();
    let mut frame = GrayImage::new(clean.width_px, clean.height_px);
    let mut hist = [0u32; 256];
    let reps = 3000;
    renderer.render(&clean, &scene, 1, &mut frame).unwrap();
    let baseline = median_us(reps, || histogram(black_box(frame.as_raw()), &mut hist));
    println!("\nvision bench summary (medians of {reps} runs, 176x144 frame)");
    println!("  baseline (one histogram pass): {baseline:8.2} µs");
    for (name, model) in [("clean", &clean), ("noise σ=8", &noisy)] {
        let render = median_us(reps, || {
            renderer.render(model, &scene, 1, &mut frame).unwrap();
        });
        renderer.render(model, &scene, 1, &mut frame).unwrap();
        let features = median_us(reps, || {
            black_box(extractor.extract(&frame, &mapping, &params).unwrap());
        });
        let both = median_us(reps, || {
            renderer.render(model, &scene, 1, &mut frame).unwrap();
            black_box(extractor.extract(&frame, &mapping, &params).unwrap());
        });
        println!(
            "  {name:10} render {render:7.1} µs   features {features:7.1} µs   both {both:7.1} µs \
             = {:.2} x target ({TARGET_US} µs), {:.0} x baseline",
            both / TARGET_US,
            both / baseline
        );
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    criterion_benches(&mut c);
    c.final_summary();
    summary();
}
