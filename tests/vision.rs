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
//!   plus 0.5 px from every true vertex bending by more than 10°, or when it is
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

/// Every object asset the project ships, centred on its centroid.
fn shipped_objects() -> Vec<(&'static str, Polygon)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/objects");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let asset = grasplab::model::ObjectAsset::load(&p).unwrap();
            let c = asset.polygon.centroid();
            let name: &'static str = Box::leak(format!("asset {}", asset.name).into_boxed_str());
            (name, asset.polygon.transformed(0.0, -c.coords))
        })
        .collect()
}

/// Poses (dx mm, dy mm, rotation deg) of the objects on the table.
const POSES: [(f64, f64, f64); 7] = [
    (0.0, 0.0, 0.0),
    (6.0, -4.0, 17.0),
    (-8.0, 5.0, 45.0),
    (3.0, 2.0, -71.3),
    (-5.0, -2.0, 123.7),
    (1.0, 1.0, -20.0),
    (-2.0, 1.0, 160.0),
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
/// `shipped`: sweep the project's shipped object assets too (the accuracy
/// requirement is on every shipped object), not only the test shapes above.
fn accuracy_sweep(
    model: &CameraModel,
    params: &VisionParams,
    bound_px: f64,
    seeds: u64,
    shipped: bool,
    poses: &[(f64, f64, f64)],
) -> (f64, f64) {
    let mut renderer = Renderer::new(model).unwrap();
    let mut extractor = Extractor::new();
    let mut frame = GrayImage::new(1, 1);
    let mapping = model.nominal_mapping();
    let (mut worst_v, mut worst_c) = (0.0f64, 0.0f64);
    let mut failures = Vec::new();
    let mut all = shapes();
    if shipped {
        all.extend(shipped_objects());
    }
    for (name, shape) in all {
        let mut poses_used = 0;
        for (pi, &pose) in poses.iter().enumerate() {
            let truth = placed(&shape, pose);
            // Long objects (the 90 mm bar spans 144 of 176 px) do not fit every pose.
            let inside = truth.vertices().iter().all(|&q| {
                let p = model.world_to_px_true(q);
                p.x > 6.0 && p.y > 6.0 && p.x < 170.0 && p.y < 138.0
            });
            if !inside {
                continue;
            }
            poses_used += 1;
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
        assert!(
            poses_used >= 3,
            "{name}: only {poses_used} poses fit the frame"
        );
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
        let (v, c) = accuracy_sweep(&model, &params, 1.0, 1, true, &POSES);
        println!("noise-free {approx:?}: worst required vertex {v:.3} px, worst com {c:.3} px");
        assert!(v <= 1.0);
        assert!(c <= 0.5, "com error {c} px");
    }
}

#[test]
fn noisy_vertices_within_2px() {
    let mut model = CameraModel::default();
    model.sensor.noise_sigma_grey = 8.0;
    let (v, c) = accuracy_sweep(&model, &VisionParams::default(), 2.0, 20, true, &POSES);
    println!("sigma 8: worst required vertex {v:.3} px, worst com {c:.3} px");
    assert!(v <= 2.0);
}

#[test]
fn features_describe_the_true_polygon_in_pixels_and_world() {
    let model = CameraModel {
        pose: grasplab::camera::CameraPose {
            centre_m: [0.30, -0.12],
            rotation_deg: 30.0,
        },
        ..CameraModel::default()
    };
    let (_, hexagon) = shapes().into_iter().find(|(n, _)| *n == "hexagon").unwrap();
    let truth = hexagon.transformed(0.4, Vector2::new(0.303, -0.118));
    let frame = render(&model, &scene_of(vec![truth.clone()]), 0);
    let v = Extractor::new()
        .extract(&frame, &model.nominal_mapping(), &VisionParams::default())
        .unwrap();
    assert_eq!(v.vlist.len(), 6);
    assert_eq!(v.slist.len(), 6);
    assert_eq!(v.llist.len(), 6);
    let pitch = model.pixel_pitch_m();
    // World vertices: each true vertex has an extracted one within 1 px (in metres).
    for t in truth.vertices() {
        let d = v
            .vlist
            .iter()
            .map(|e| (e.world_m - t).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d <= pitch, "world vertex error {d} m");
    }
    // vlist runs counter-clockwise in the world, so the polygon keeps its order.
    let w: Vec<Point2<f64>> = v.vlist.iter().map(|e| e.world_m).collect();
    let shoelace: f64 = (0..6)
        .map(|i| w[i].coords.perp(&w[(i + 1) % 6].coords))
        .sum();
    assert!(shoelace > 0.0);
    let poly = v.polygon_world().unwrap();
    assert_eq!(poly.vertices(), &w[..]);
    // It has the true area (within a band of a fifth of a pixel).
    let perimeter: f64 = truth.edges().map(|e| e.length_m).sum();
    assert!((poly.area_m2() - truth.area_m2()).abs() < perimeter * pitch * 0.2);
    assert!((v.com.world_m - truth.centroid()).norm() < 0.5 * pitch);
    assert!((v.com.area_m2 - truth.area_m2()).abs() < perimeter * pitch * 0.2);
    for (k, l) in v.llist.iter().enumerate() {
        // Convex object: the com is on the inward side of every edge, at the apothem.
        let apothem = 0.024 * (PI / 6.0).cos();
        assert!(
            (l.com_distance_m - apothem).abs() < pitch,
            "segment {k}: {}",
            l.com_distance_m
        );
        assert!((l.com_distance_px * pitch - l.com_distance_m).abs() < 1e-12);
        assert!(
            (l.length_m - 0.024).abs() < 2.0 * pitch,
            "segment {k} length {}",
            l.length_m
        );
        assert!((l.inward_normal_world.norm() - 1.0).abs() < 1e-9);
        // The world normal points from the segment towards the com.
        let a = v.vlist[v.slist[k].start].world_m;
        let b = v.vlist[v.slist[k].end].world_m;
        let mid = Point2::from((a.coords + b.coords) * 0.5);
        assert!(l.inward_normal_world.dot(&(v.com.world_m - mid)) > 0.0);
        // World orientation agrees with the vertices, and is 90° behind the inward normal.
        let dir = b - a;
        assert!((dir.y.atan2(dir.x) - l.orientation_world_rad).abs() < 1e-9);
        let n = l.inward_normal_world;
        assert!(
            (n.y.atan2(n.x) - l.orientation_world_rad - PI / 2.0).rem_euclid(2.0 * PI) < 1e-9
                || (n.y.atan2(n.x) - l.orientation_world_rad - PI / 2.0).rem_euclid(2.0 * PI)
                    > 2.0 * PI - 1e-9
        );
        assert!((v.vlist[k].interior_angle_rad.to_degrees() - 120.0).abs() < 3.0);
    }
}

#[test]
fn empty_frames_are_no_object() {
    let model = CameraModel::default();
    let mapping = model.nominal_mapping();
    let params = VisionParams::default();
    let mut ex = Extractor::new();
    let blank = render(&model, &RenderScene::default(), 0);
    match ex.extract(&blank, &mapping, &params) {
        Err(VisionError::NoObject {
            reason: NoObjectReason::UniformFrame { level },
        }) => assert_eq!(level, model.intensities.background),
        other => panic!("blank frame gave {other:?}"),
    }
    let mut noisy = model.clone();
    noisy.sensor.noise_sigma_grey = 8.0;
    for seed in 0..5 {
        let frame = render(&noisy, &RenderScene::default(), seed);
        let r = ex.extract(&frame, &mapping, &params);
        assert!(
            matches!(
                r,
                Err(VisionError::NoObject {
                    reason: NoObjectReason::NoContrast { .. }
                })
            ),
            "noise-only frame gave {r:?}"
        );
    }
    let mut salted = model.clone();
    salted.sensor.salt_pepper_fraction = 0.01;
    let frame = render(&salted, &RenderScene::default(), 1);
    let r = ex.extract(&frame, &mapping, &params);
    assert!(
        matches!(r, Err(VisionError::NoObject { .. })),
        "salt-only frame gave {r:?}"
    );
    let tiny = GrayImage::new(2, 2);
    assert!(matches!(
        ex.extract(&tiny, &mapping, &params),
        Err(VisionError::FrameTooSmall { .. })
    ));
    let bad = VisionParams {
        tolerance_px: -1.0,
        ..params
    };
    match ex.extract(&blank, &mapping, &bad) {
        Err(VisionError::InvalidParams { field, .. }) => assert_eq!(field, "tolerance_px"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn object_cut_by_the_border_is_partial_with_border_segments_flagged() {
    let model = CameraModel::default();
    let (_, boxed) = shapes().into_iter().find(|(n, _)| *n == "box").unwrap();
    // The frame spans ±55 mm in x: centre the box at x = -45 mm so its left 15 mm are cut.
    let truth = boxed.transformed(0.2, Vector2::new(-0.045, 0.004));
    let frame = render(&model, &scene_of(vec![truth.clone()]), 0);
    let v = Extractor::new()
        .extract(&frame, &model.nominal_mapping(), &VisionParams::default())
        .unwrap();
    assert!(v.notes.partial);
    assert!(v.notes.cut_sides.left && !v.notes.cut_sides.right);
    assert!(!v.notes.cut_sides.top && !v.notes.cut_sides.bottom);
    let border: Vec<_> = v.slist.iter().filter(|s| s.on_frame_border).collect();
    assert_eq!(border.len(), 1, "one segment runs along the left border");
    // Every true vertex inside the frame (by a margin) is still found within 1 px.
    let mut inside = 0;
    for t in truth.vertices() {
        let p = model.world_to_px_true(*t);
        if p.x > 3.0 {
            inside += 1;
            let d = v
                .vlist
                .iter()
                .map(|e| (e.px - p).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(d <= 1.0, "vertex {p:?}: {d} px");
        }
    }
    assert_eq!(inside, 2);
    // The two vertices where the edges meet the border lie on the border.
    let on_border = v.vlist.iter().filter(|e| e.px.x < 0.6).count();
    assert_eq!(on_border, 2);
}

#[test]
fn several_blobs_give_the_largest_with_the_others_noted() {
    let model = CameraModel::default();
    let all = shapes();
    let big = placed(&all[0].1, (-18.0, 5.0, 10.0)); // box
    let small = all[1].1.transformed(0.0, Vector2::zeros()); // triangle, scaled down below
    let small = Polygon::new(
        small
            .vertices()
            .iter()
            .map(|p| Point2::new(p.x * 0.4 + 0.035, p.y * 0.4 - 0.02))
            .collect(),
    )
    .unwrap();
    let frame = render(&model, &scene_of(vec![small.clone(), big.clone()]), 0);
    let v = Extractor::new()
        .extract(&frame, &model.nominal_mapping(), &VisionParams::default())
        .unwrap();
    let s = score(&v, &big, &model, 1.0);
    assert_eq!((s.missing, s.spurious), (0, 0));
    assert_eq!(v.notes.other_blobs.len(), 1);
    let other = &v.notes.other_blobs[0];
    let px2 = model.pixel_pitch_m().powi(2);
    let true_area_px = small.area_m2() / px2;
    assert!((other.area_px as f64 - true_area_px).abs() < 0.05 * true_area_px);
    assert!((other.centroid_px - model.world_to_px_true(small.centroid())).norm() < 0.5);
    assert!(!other.partial);
}

#[test]
fn a_hole_is_reported_and_removed_from_the_centre_of_mass() {
    let model = CameraModel::default();
    let outer = poly_mm(&[(-30.0, -20.0), (30.0, -20.0), (30.0, 20.0), (-30.0, 20.0)]);
    let hole = Polygon::new(
        [(4.0, -8.0), (20.0, -8.0), (20.0, 10.0), (4.0, 10.0)]
            .iter()
            .map(|&(x, y)| Point2::new(x * 1e-3, y * 1e-3))
            .collect(),
    )
    .unwrap();
    // A washer: the outer render minus the hole's coverage (both anti-aliased).
    let a = render(&model, &scene_of(vec![outer.clone()]), 0);
    let b = render(&model, &scene_of(vec![hole.clone()]), 0);
    let bg = model.intensities.background;
    let frame = GrayImage::from_fn(a.width(), a.height(), |x, y| {
        let va = a.get_pixel(x, y).0[0];
        let vb = b.get_pixel(x, y).0[0];
        image::Luma([va - (vb - bg)])
    });
    let v = Extractor::new()
        .extract(&frame, &model.nominal_mapping(), &VisionParams::default())
        .unwrap();
    assert_eq!(v.notes.holes.len(), 1);
    let px2 = model.pixel_pitch_m().powi(2);
    let h = &v.notes.holes[0];
    let hole_px = hole.area_m2() / px2;
    // The hole's pixel count misses up to half a pixel along its 110 px perimeter.
    assert!(
        (h.area_px as f64 - hole_px).abs() < 60.0,
        "{} vs {hole_px}",
        h.area_px
    );
    assert!((h.centroid_px - model.world_to_px_true(hole.centroid())).norm() < 0.5);
    // The outline is the outer rectangle only.
    assert_eq!(v.vlist.len(), 4);
    // The lamina's com: outer minus hole.
    let (ao, ah) = (outer.area_m2(), hole.area_m2());
    let c = (outer.centroid().coords * ao - hole.centroid().coords * ah) / (ao - ah);
    let c_px = model.world_to_px_true(Point2::from(c));
    assert!(
        (v.com.px - c_px).norm() < 0.5,
        "com {:?} vs {c_px:?}",
        v.com.px
    );
    assert!((v.com.area_m2 - (ao - ah)).abs() < 0.02 * (ao - ah));
}

#[test]
fn fingers_near_the_object_do_not_disturb_it() {
    let model = CameraModel::default();
    let all = shapes();
    let truth = placed(&all[0].1, (0.0, 0.0, 20.0));
    let fingertips = [(-0.036, 0.0), (0.036, 0.012), (0.0, -0.03)]
        .iter()
        .map(|&(x, y)| Disk {
            centre_m: Point2::new(x, y),
            radius_m: 0.006,
        })
        .collect();
    let scene = RenderScene {
        objects: vec![truth.clone()],
        fingertips,
        links: Vec::new(),
    };
    let frame = render(&model, &scene, 0);
    let v = Extractor::new()
        .extract(&frame, &model.nominal_mapping(), &VisionParams::default())
        .unwrap();
    let s = score(&v, &truth, &model, 1.0);
    assert_eq!((s.missing, s.spurious), (0, 0), "{s:?}");
    assert!(s.com_error_px < 0.5);
    assert!(
        v.notes.other_blobs.is_empty(),
        "fingers are darker than the table, not objects"
    );
}

#[test]
fn douglas_peucker_mode_and_unrefined_vertices_work_too() {
    let mut model = CameraModel::default();
    model.sensor.noise_sigma_grey = 8.0;
    let dp = VisionParams {
        approx: ApproxMode::DouglasPeucker,
        ..VisionParams::default()
    };
    let (v, _) = accuracy_sweep(&model, &dp, 2.0, 3, true, &POSES);
    println!("sigma 8, Douglas-Peucker: worst required vertex {v:.3} px");
    // Without the line fits the vertices are contour points near the corners:
    // found, but only to the corner rounding (measured up to about 2 px).
    let raw = VisionParams {
        refine_vertices: false,
        ..VisionParams::default()
    };
    let model = CameraModel::default();
    let (_, hexagon) = &shapes()[2];
    let frame = render(&model, &scene_of(vec![hexagon.clone()]), 0);
    let v = Extractor::new()
        .extract(&frame, &model.nominal_mapping(), &raw)
        .unwrap();
    let s = score(&v, hexagon, &model, 3.0);
    assert_eq!((s.missing, s.spurious), (0, 0), "{s:?}");
}

#[test]
fn png_round_trip_recovers_every_shape() {
    let dir = std::env::temp_dir().join(format!("grasplab-vision-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = CameraModel::default();
    let pitch = model.pixel_pitch_m();
    for (name, shape) in shapes() {
        let frame = render(&model, &scene_of(vec![shape.clone()]), 0);
        let path = dir.join(format!("{name}.png"));
        frame.save(&path).unwrap();
        let poly = polygon_from_png(&path, model.pixel_pitch_mm).unwrap();
        assert_matches_shape(name, &poly, &shape, pitch, 1.0);
    }
    // Dark on light, and a silhouette in the alpha channel.
    let (name, shape) = &shapes()[6];
    let frame = render(&model, &scene_of(vec![shape.clone()]), 0);
    let inverted = GrayImage::from_fn(frame.width(), frame.height(), |x, y| {
        image::Luma([255 - frame.get_pixel(x, y).0[0]])
    });
    let poly = polygon_from_silhouette(&inverted, model.pixel_pitch_mm).unwrap();
    assert_matches_shape(name, &poly, shape, pitch, 1.0);
    let bg = f64::from(model.intensities.background);
    let obj = f64::from(model.intensities.object);
    let rgba = image::RgbaImage::from_fn(frame.width(), frame.height(), |x, y| {
        let c = (f64::from(frame.get_pixel(x, y).0[0]) - bg) / (obj - bg);
        image::Rgba([200, 30, 30, (c.clamp(0.0, 1.0) * 255.0).round() as u8])
    });
    let path = dir.join("alpha.png");
    rgba.save(&path).unwrap();
    let poly = polygon_from_png(&path, model.pixel_pitch_mm).unwrap();
    assert_matches_shape(name, &poly, shape, pitch, 1.0);
    std::fs::remove_dir_all(&dir).ok();
}

/// `poly` (centred on its centroid) against `shape` centred likewise:
/// every required vertex within `bound_px`, no spurious vertex.
fn assert_matches_shape(name: &str, poly: &Polygon, shape: &Polygon, pitch: f64, bound_px: f64) {
    assert!(
        poly.centroid().coords.norm() < 1e-9,
        "{name}: asset is centred on its centroid"
    );
    let truth = shape.transformed(0.0, -shape.centroid().coords);
    let angles = interior_angles(&truth);
    for (t, a) in truth.vertices().iter().zip(&angles) {
        if bend(*a) > 20f64.to_radians() {
            let d = poly
                .vertices()
                .iter()
                .map(|e| (e - t).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                d <= bound_px * pitch,
                "{name}: vertex {t:?} off by {:.2} px",
                d / pitch
            );
        }
    }
    for e in poly.vertices() {
        let d = truth
            .vertices()
            .iter()
            .zip(&angles)
            .filter(|(_, a)| bend(**a) > 10f64.to_radians())
            .map(|(t, _)| (e - t).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d <= (bound_px + 0.5) * pitch,
            "{name}: spurious vertex {e:?}"
        );
    }
    assert!((poly.area_m2() - truth.area_m2()).abs() < 0.02 * truth.area_m2());
}

#[test]
fn silhouettes_that_are_not_one_simple_outline_are_refused() {
    let model = CameraModel::default();
    let all = shapes();
    let cut = render(
        &model,
        &scene_of(vec![all[0].1.transformed(0.0, Vector2::new(-0.045, 0.0))]),
        0,
    );
    assert!(matches!(
        polygon_from_silhouette(&cut, 0.625),
        Err(grasplab::vision::AssetError::CutByBorder)
    ));
    let two = render(
        &model,
        &scene_of(vec![
            all[5].1.transformed(0.0, Vector2::new(0.0, 0.02)),
            all[5].1.transformed(0.0, Vector2::new(0.0, -0.02)),
        ]),
        0,
    );
    assert!(matches!(
        polygon_from_silhouette(&two, 0.625),
        Err(grasplab::vision::AssetError::SeveralBlobs { count: 2 })
    ));
    let frame = render(&model, &scene_of(vec![all[0].1.clone()]), 0);
    assert!(matches!(
        polygon_from_silhouette(&frame, f64::NAN),
        Err(grasplab::vision::AssetError::InvalidScale(_))
    ));
    assert!(matches!(
        polygon_from_png("/nonexistent/grasplab.png", 0.625),
        Err(grasplab::vision::AssetError::Read { .. })
    ));
}

/// Shipped silhouettes: `assets/images/<name>.png` at 0.25 mm/px. They are
/// regenerated from the shapes above when GRASPLAB_WRITE_ASSETS is set, and
/// otherwise must load back into the same polygons.
#[test]
fn shipped_silhouettes_load_into_their_polygons() {
    const MM_PER_PX: f64 = 0.25;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/images");
    let model = CameraModel {
        width_px: 400,
        height_px: 320,
        pixel_pitch_mm: MM_PER_PX,
        intensities: grasplab::camera::Intensities {
            background: 255,
            object: 0,
            fingers: 128,
        },
        ..CameraModel::default()
    };
    for (name, shape) in shapes() {
        let path = dir.join(format!("{name}.png"));
        if std::env::var_os("GRASPLAB_WRITE_ASSETS").is_some() {
            std::fs::create_dir_all(&dir).unwrap();
            render(&model, &scene_of(vec![shape.clone()]), 0)
                .save(&path)
                .unwrap();
        }
        let poly = polygon_from_png(&path, MM_PER_PX).unwrap();
        assert_matches_shape(name, &poly, &shape, MM_PER_PX * 1e-3, 1.0);
    }
}

#[test]
fn overlay_marks_vertices_and_com() {
    let model = CameraModel::default();
    let (_, shape) = &shapes()[0];
    let frame = render(&model, &scene_of(vec![shape.clone()]), 0);
    let v = Extractor::new()
        .extract(&frame, &model.nominal_mapping(), &VisionParams::default())
        .unwrap();
    let overlay = draw_features(&frame, &v);
    let s = grasplab::vision::OVERLAY_SCALE;
    assert_eq!(
        overlay.dimensions(),
        (frame.width() * s, frame.height() * s)
    );
    let at = |p: Point2<f64>| {
        overlay
            .get_pixel((p.x * s as f64) as u32, (p.y * s as f64) as u32)
            .0
    };
    for e in &v.vlist {
        let [r, g, b] = at(e.px);
        assert!(
            r > 200 && g < 100 && b < 100,
            "vertex drawn red, got {:?}",
            [r, g, b]
        );
    }
    let [r, g, b] = at(v.com.px);
    assert!(
        b > 200 && r < 120 && g < 160,
        "com drawn blue, got {:?}",
        [r, g, b]
    );
    // Far from any feature the frame shows through unchanged.
    let [r, g, b] = overlay.get_pixel(2, 2).0;
    assert_eq!([r, g, b], [model.intensities.background; 3]);
}

#[test]
fn extraction_is_deterministic_and_reuses_buffers() {
    let mut model = CameraModel::default();
    model.sensor.noise_sigma_grey = 8.0;
    let all = shapes();
    let mut ex = Extractor::new();
    let mapping = model.nominal_mapping();
    let a = render(&model, &scene_of(vec![all[3].1.clone()]), 5);
    let b = render(&model, &scene_of(vec![all[6].1.clone()]), 6);
    let va = ex.extract(&a, &mapping, &VisionParams::default()).unwrap();
    let _ = ex.extract(&b, &mapping, &VisionParams::default()).unwrap();
    let va2 = ex.extract(&a, &mapping, &VisionParams::default()).unwrap();
    assert_eq!(va, va2);
}

#[test]
fn other_sensor_effects_keep_vertices_within_2px() {
    type Edit = fn(&mut CameraModel);
    let cases: [(&str, Edit); 3] = [
        ("blur 1 px", |m| m.sensor.blur_sigma_px = 1.0),
        ("lighting 60 grey + noise 4", |m| {
            m.sensor.lighting_gradient_grey = 60.0;
            m.sensor.lighting_direction_deg = 30.0;
            m.sensor.noise_sigma_grey = 4.0;
        }),
        ("salt and pepper 0.2 %", |m| {
            m.sensor.salt_pepper_fraction = 0.002;
        }),
    ];
    for (name, edit) in cases {
        let mut model = CameraModel::default();
        edit(&mut model);
        let (v, c) = accuracy_sweep(&model, &VisionParams::default(), 2.0, 3, false, &POSES[..5]);
        println!("{name}: worst required vertex {v:.3} px, worst com {c:.3} px");
        // Measured at most 0.65 px (the lighting ramp biases the coverage
        // correction, which uses the frame's global levels).
        assert!(c < 1.0, "{name}: com error {c} px");
    }
}

#[test]
fn vision_params_read_from_toml() {
    use grasplab::vision::{Polarity, ThresholdMode};
    let p: VisionParams = toml::from_str(
        "threshold = { fixed = 120 }\npolarity = \"dark_object\"\napprox = \"douglas_peucker\"\ntolerance_px = 1.5",
    )
    .unwrap();
    assert_eq!(p.threshold, ThresholdMode::Fixed(120));
    assert_eq!(p.polarity, Polarity::DarkObject);
    assert_eq!(p.approx, ApproxMode::DouglasPeucker);
    assert_eq!(p.tolerance_px, 1.5);
    assert_eq!(p.min_turn_deg, VisionParams::default().min_turn_deg);
    assert!(toml::from_str::<VisionParams>("tolerance = 1.0").is_err());
    let otsu: VisionParams = toml::from_str("threshold = \"otsu\"").unwrap();
    assert_eq!(otsu.threshold, ThresholdMode::Otsu);

    // A fixed threshold gives the same features as Otsu on a clean frame.
    let model = CameraModel::default();
    let (_, shape) = &shapes()[3];
    let frame = render(&model, &scene_of(vec![shape.clone()]), 0);
    let fixed = VisionParams {
        threshold: ThresholdMode::Fixed(135),
        ..VisionParams::default()
    };
    let v = Extractor::new()
        .extract(&frame, &model.nominal_mapping(), &fixed)
        .unwrap();
    let s = score(&v, shape, &model, 1.0);
    assert_eq!((s.missing, s.spurious), (0, 0), "{s:?}");
    assert_eq!(v.notes.threshold, 135);
}
