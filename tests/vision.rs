//! Vision accuracy against the true polygons, odd frames, and the PNG asset round trip.
//!
//! Every error is computed from the true polygon that was rendered (its
//! vertices mapped through the camera's true pose), never from stored numbers.
//!
//! # Matching rules
//! The *bend* of a vertex is |180° − interior angle|: the issue's "interior
//! angle under 160°" is a bend over 20°, and a reflex corner (interior 270°)
//! bends as sharply as a 90° one, so it is held to the same rule.
//! - A true vertex is *required* when it bends by more than 20°: some
//!   extracted vertex must lie within the accuracy bound (1 px noise-free,
//!   2 px with σ = 8 grey levels of noise).
//! - An extracted vertex is *spurious* when it lies farther than the bound
//!   + 0.5 px from every true vertex bending by more than 10°, or when it is
//!   the second extracted vertex near the same true vertex. True vertices
//!   bending by 10°–20° may or may not be reported (a judgement call for any
//!   detector, so neither outcome is an error), and the 0.5 px margin admits
//!   their poorer localisation along the edge; a bend under 10° (below
//!   vision's default 10° merge angle) counts as a straight edge, so a vertex
//!   reported there is spurious.

use std::f64::consts::PI;

use grasplab::camera::{CameraModel, Disk, RenderScene, Renderer};
use grasplab::geometry::Polygon;
use grasplab::vision::{
    ApproxMode, Extractor, NoObjectReason, VisionError, VisionParams, VisualFeatures,
    draw_features, polygon_from_png, polygon_from_silhouette,
};
use image::GrayImage;
use nalgebra::{Point2, Vector2};

fn poly_mm(pts: &[(f64, f64)]) -> Polygon {
    let p = Polygon::new(
        pts.iter()
            .map(|&(x, y)| Point2::new(x * 1e-3, y * 1e-3))
            .collect(),
    )
    .expect("test polygon is valid");
    let c = p.centroid();
    p.transformed(0.0, -c.coords)
}

/// The test objects, vertices in mm, centred on their centroids.
fn shapes() -> Vec<(&'static str, Polygon)> {
    let hexagon: Vec<(f64, f64)> = (0..6)
        .map(|k| {
            let a = PI / 3.0 * k as f64 + 0.2;
            (24.0 * a.cos(), 24.0 * a.sin())
        })
        .collect();
    vec![
        (
            "box",
            poly_mm(&[(-25.0, -15.0), (25.0, -15.0), (25.0, 15.0), (-25.0, 15.0)]),
        ),
        (
            "triangle",
            poly_mm(&[(-25.0, -18.0), (28.0, -12.0), (-6.0, 24.0)]),
        ),
        ("hexagon", poly_mm(&hexagon)),
        (
            "l_shape",
            poly_mm(&[
                (0.0, 0.0),
                (50.0, 0.0),
                (50.0, 18.0),
                (18.0, 18.0),
                (18.0, 45.0),
                (0.0, 45.0),
            ]),
        ),
        (
            "notched",
            poly_mm(&[
                (-30.0, -18.0),
                (30.0, -18.0),
                (30.0, 18.0),
                (7.0, 18.0),
                (7.0, 6.0),
                (-7.0, 6.0),
                (-7.0, 18.0),
                (-30.0, 18.0),
            ]),
        ),
        (
            "bar",
            poly_mm(&[(-40.0, -4.0), (40.0, -4.0), (40.0, 4.0), (-40.0, 4.0)]),
        ),
        (
            // Mixed convex and reflex vertices, and one gentle 165° bend.
            "irregular",
            poly_mm(&[
                (-28.0, -20.0),
                (5.0, -24.0),
                (30.0, -8.0),
                (22.0, 14.0),
                (4.0, 8.0),
                (-6.0, 26.0),
                (-27.0, 17.0),
                (-31.0, 0.0),
            ]),
        ),
        (
            // 4 mm chamfers: 5.7 mm (9 px) edges between 135° vertices.
            "short_edges",
            poly_mm(&[
                (-21.0, -18.0),
                (21.0, -18.0),
                (25.0, -14.0),
                (25.0, 14.0),
                (21.0, 18.0),
                (-21.0, 18.0),
                (-25.0, 14.0),
                (-25.0, -14.0),
            ]),
        ),
    ]
}

/// Poses (dx mm, dy mm, rotation deg) of the objects on the table.
const POSES: [(f64, f64, f64); 5] = [
    (0.0, 0.0, 0.0),
    (6.0, -4.0, 17.0),
    (-8.0, 5.0, 45.0),
    (3.0, 2.0, -71.3),
    (-5.0, -2.0, 123.7),
];

fn placed(p: &Polygon, pose: (f64, f64, f64)) -> Polygon {
    p.transformed(
        pose.2.to_radians(),
        Vector2::new(pose.0 * 1e-3, pose.1 * 1e-3),
    )
}

/// Interior angles of a CCW polygon, radians.
fn interior_angles(p: &Polygon) -> Vec<f64> {
    let v = p.vertices();
    let n = v.len();
    (0..n)
        .map(|i| {
            let a = v[(i + n - 1) % n];
            let b = v[i];
            let c = v[(i + 1) % n];
            let d1 = b - a;
            let d2 = c - b;
            PI - d1.perp(&d2).atan2(d1.dot(&d2))
        })
        .collect()
}

/// How far a vertex is from straight, radians.
fn bend(interior_rad: f64) -> f64 {
    (PI - interior_rad).abs()
}

#[derive(Debug, Default)]
struct Score {
    /// Largest distance from a required true vertex to its nearest extracted vertex, px.
    worst_required_px: f64,
    missing: usize,
    spurious: usize,
    com_error_px: f64,
}

fn score(v: &VisualFeatures, truth: &Polygon, model: &CameraModel, bound_px: f64) -> Score {
    let true_px: Vec<Point2<f64>> = truth
        .vertices()
        .iter()
        .map(|&p| model.world_to_px_true(p))
        .collect();
    let angles = interior_angles(truth);
    let mut s = Score::default();
    for (t, &a) in true_px.iter().zip(&angles) {
        if bend(a) > 20f64.to_radians() {
            let d = v
                .vlist
                .iter()
                .map(|e| (e.px - t).norm())
                .fold(f64::INFINITY, f64::min);
            s.worst_required_px = s.worst_required_px.max(d);
            if d > bound_px {
                s.missing += 1;
            }
        }
    }
    let radius = bound_px + 0.5;
    let mut claimed = vec![false; true_px.len()];
    for e in &v.vlist {
        let nearest = true_px
            .iter()
            .zip(&angles)
            .enumerate()
            .filter(|(_, (_, a))| bend(**a) > 10f64.to_radians())
            .map(|(k, (t, _))| (k, (e.px - t).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match nearest {
            Some((k, d)) if d <= radius && !claimed[k] => claimed[k] = true,
            _ => s.spurious += 1,
        }
    }
    s.com_error_px = (v.com.px - model.world_to_px_true(truth.centroid())).norm();
    s
}

fn render(model: &CameraModel, scene: &RenderScene, seed: u64) -> GrayImage {
    let mut r = Renderer::new(model).unwrap();
    let mut img = GrayImage::new(1, 1);
    r.render(model, scene, seed, &mut img).unwrap();
    img
}

fn scene_of(objects: Vec<Polygon>) -> RenderScene {
    RenderScene {
        objects,
        ..RenderScene::default()
    }
}

/// Runs every shape at every pose; returns (worst vertex error, worst com error).
fn accuracy_sweep(
    model: &CameraModel,
    params: &VisionParams,
    bound_px: f64,
    seeds: u64,
) -> (f64, f64) {
    let mut renderer = Renderer::new(model).unwrap();
    let mut extractor = Extractor::new();
    let mut frame = GrayImage::new(1, 1);
    let mapping = model.nominal_mapping();
    let (mut worst_v, mut worst_c) = (0.0f64, 0.0f64);
    let mut failures = Vec::new();
    for (name, shape) in shapes() {
        for (pi, &pose) in POSES.iter().enumerate() {
            let truth = placed(&shape, pose);
            for &q in truth.vertices() {
                let p = model.world_to_px_true(q);
                assert!(
                    p.x > 6.0 && p.y > 6.0 && p.x < 170.0 && p.y < 138.0,
                    "{name} pose {pi} leaves the frame"
                );
            }
            for seed in 0..seeds {
                renderer
                    .render(model, &scene_of(vec![truth.clone()]), seed, &mut frame)
                    .unwrap();
                let v = extractor.extract(&frame, &mapping, params).unwrap();
                assert!(
                    !v.notes.partial && v.notes.holes.is_empty() && v.notes.other_blobs.is_empty()
                );
                let s = score(&v, &truth, model, bound_px);
                worst_v = worst_v.max(s.worst_required_px);
                worst_c = worst_c.max(s.com_error_px);
                if s.missing > 0 || s.spurious > 0 {
                    failures.push(format!(
                        "{name} pose {pi} seed {seed}: worst {:.2} px, {} missing, {} spurious ({} vertices)",
                        s.worst_required_px,
                        s.missing,
                        s.spurious,
                        v.vlist.len()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    (worst_v, worst_c)
}

#[test]
fn noise_free_vertices_within_1px_and_com_within_half_px() {
    let model = CameraModel::default();
    for approx in [ApproxMode::SplitMerge, ApproxMode::DouglasPeucker] {
        let params = VisionParams {
            approx,
            ..VisionParams::default()
        };
        let (v, c) = accuracy_sweep(&model, &params, 1.0, 1);
        println!("noise-free {approx:?}: worst required vertex {v:.3} px, worst com {c:.3} px");
        assert!(v <= 1.0);
        assert!(c <= 0.5, "com error {c} px");
    }
}

#[test]
fn noisy_vertices_within_2px() {
    let mut model = CameraModel::default();
    model.sensor.noise_sigma_grey = 8.0;
    let (v, c) = accuracy_sweep(&model, &VisionParams::default(), 2.0, 3);
    println!("sigma 8: worst required vertex {v:.3} px, worst com {c:.3} px");
    assert!(v <= 2.0);
}
