//! An overlay of the extracted features on the frame, for a person to check.
//!
//! The frame is enlarged (nearest neighbour) so that sub-pixel geometry is
//! visible: yellow dots are the sub-pixel contour points (orange where the
//! object is cut by the frame), green lines the segments (orange along the
//! frame border), cyan ticks the inward normals at segment midpoints, red
//! circles the vertices and the blue cross the centre of mass.

use image::{GrayImage, RgbImage};
use nalgebra::Point2;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

use super::features::VisualFeatures;

/// Enlargement used by [`draw_features`].
pub const OVERLAY_SCALE: u32 = 4;

/// The overlay at [`OVERLAY_SCALE`].
pub fn draw_features(frame: &GrayImage, features: &VisualFeatures) -> RgbImage {
    draw_features_scaled(frame, features, OVERLAY_SCALE)
}

fn paint(r: u8, g: u8, b: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(r, g, b, 255));
    p.anti_alias = true;
    p
}

/// The overlay enlarged `scale` times (clamped to `1..=16`).
pub fn draw_features_scaled(frame: &GrayImage, features: &VisualFeatures, scale: u32) -> RgbImage {
    let s = scale.clamp(1, 16);
    let (w, h) = frame.dimensions();
    let (ow, oh) = (w.max(1) * s, h.max(1) * s);
    let Some(mut pm) = Pixmap::new(ow, oh) else {
        return RgbImage::new(ow, oh);
    };
    {
        let data = pm.data_mut();
        for y in 0..oh {
            for x in 0..ow {
                let v = frame.get_pixel_checked(x / s, y / s).map_or(0, |p| p.0[0]);
                let o = ((y * ow + x) * 4) as usize;
                data[o..o + 4].copy_from_slice(&[v, v, v, 255]);
            }
        }
    }
    let sf = s as f32;
    let at = |p: Point2<f64>| (p.x as f32 * sf, p.y as f32 * sf);
    let id = Transform::identity();
    let line = |pm: &mut Pixmap, a: Point2<f64>, b: Point2<f64>, width: f32, paint: &Paint| {
        let mut pb = PathBuilder::new();
        let (ax, ay) = at(a);
        let (bx, by) = at(b);
        pb.move_to(ax, ay);
        pb.line_to(bx, by);
        if let Some(path) = pb.finish() {
            let stroke = Stroke {
                width,
                ..Stroke::default()
            };
            pm.stroke_path(&path, paint, &stroke, id, None);
        }
    };
    let dot = |pm: &mut Pixmap, p: Point2<f64>, r: f32, paint: &Paint| {
        let (x, y) = at(p);
        if let Some(path) = PathBuilder::from_circle(x, y, r) {
            pm.fill_path(&path, paint, FillRule::Winding, id, None);
        }
    };

    let contour = paint(255, 230, 0);
    let cut = paint(255, 140, 0);
    for c in &features.contour_px {
        dot(
            &mut pm,
            c.px,
            0.35 * sf,
            if c.on_frame_border { &cut } else { &contour },
        );
    }
    let seg = paint(0, 220, 0);
    let normal = paint(0, 220, 220);
    let m = features.vlist.len();
    for (k, (sg, lp)) in features.slist.iter().zip(&features.llist).enumerate() {
        let a = features.vlist[k].px;
        let b = features.vlist[(k + 1) % m].px;
        line(
            &mut pm,
            a,
            b,
            1.5,
            if sg.on_frame_border { &cut } else { &seg },
        );
        let mid = Point2::from((a.coords + b.coords) * 0.5);
        line(&mut pm, mid, mid + lp.inward_normal_px * 4.0, 1.5, &normal);
    }
    let vertex = paint(255, 40, 40);
    for v in &features.vlist {
        let (x, y) = at(v.px);
        if let Some(path) = PathBuilder::from_circle(x, y, 0.9 * sf) {
            let stroke = Stroke {
                width: 1.5,
                ..Stroke::default()
            };
            pm.stroke_path(&path, &vertex, &stroke, id, None);
        }
        dot(&mut pm, v.px, 0.25 * sf, &vertex);
    }
    let com = paint(60, 120, 255);
    let c = features.com.px;
    let arm = 2.5;
    line(
        &mut pm,
        c - nalgebra::Vector2::new(arm, 0.0),
        c + nalgebra::Vector2::new(arm, 0.0),
        2.0,
        &com,
    );
    line(
        &mut pm,
        c - nalgebra::Vector2::new(0.0, arm),
        c + nalgebra::Vector2::new(0.0, arm),
        2.0,
        &com,
    );

    let mut out = RgbImage::new(ow, oh);
    for (o, p) in out.pixels_mut().zip(pm.data().chunks_exact(4)) {
        // Opaque everywhere (the frame was drawn opaque), so premultiplied = straight.
        o.0 = [p[0], p[1], p[2]];
    }
    out
}
