//! The sweep plots (plotters, bitmap backend): success rate against positioning σ, over
//! all scenes and per group.
//!
//! Text is drawn with DejaVu Sans (assets/fonts, its licence beside it), embedded in the
//! binary so that a headless machine without system fonts still draws labels.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use super::SweepPoint;
use crate::trial::LoopMode;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() -> Result<(), String> {
    let mut result = Ok(());
    REGISTER.call_once(|| {
        result = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .map_err(|_| "the embedded font does not parse".to_string());
    });
    result
}

/// Draws `points` (both loop modes) into a PNG at `path`.
pub(super) fn sweep_png(path: &Path, title: &str, points: &[SweepPoint]) -> Result<(), String> {
    register_font()?;
    let root = BitMapBackend::new(path, (800, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let max_sigma = max_sigma(points);
    sweep_chart(&root, title, points, max_sigma, 1.0)?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Draws one small sweep chart per group (`groups` in order) into a PNG at `path`, all on
/// the same axes.
pub(super) fn sweep_groups_png(
    path: &Path,
    groups: &[(String, Vec<SweepPoint>)],
) -> Result<(), String> {
    register_font()?;
    let cols = 4usize.min(groups.len()).max(1);
    let rows = groups.len().div_ceil(cols).max(1);
    let root = BitMapBackend::new(path, (cols as u32 * 400, rows as u32 * 300)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let max_sigma = groups
        .iter()
        .map(|(_, p)| max_sigma(p))
        .fold(1.0f64, f64::max);
    for ((group, points), area) in groups.iter().zip(root.split_evenly((rows, cols))) {
        let trials = points.first().map_or(0, |p| p.trials);
        let title = format!("{group} ({trials} trials per point)");
        sweep_chart(&area, &title, points, max_sigma, 0.7)?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

fn max_sigma(points: &[SweepPoint]) -> f64 {
    points
        .iter()
        .map(|p| p.finger_sigma_mm)
        .fold(0.0f64, f64::max)
        .max(1.0)
}

fn sweep_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    points: &[SweepPoint],
    max_sigma: f64,
    scale: f64,
) -> Result<(), String> {
    let px = |x: f64| (x * scale).round() as u32;
    let font = |x: f64| ("sans-serif", x * scale);
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(22.0))
        .margin(px(16.0))
        .x_label_area_size(px(48.0))
        .y_label_area_size(px(64.0))
        .build_cartesian_2d(-0.2..max_sigma + 0.2, 0.0..1.02)
        .map_err(|e| e.to_string())?;
    let mut mesh = chart.configure_mesh();
    if scale < 1.0 {
        // Small multiples: the major grid only; the fine grid, drawn ten times over, made
        // most of the image's size and little of its legibility.
        mesh.light_line_style(TRANSPARENT);
    }
    mesh.x_desc("per-finger positioning error σ [mm]")
        .y_desc("grasps held (95 % Wilson interval)")
        .y_label_formatter(&|y| format!("{:.0} %", y * 100.0))
        .label_style(font(15.0))
        .draw()
        .map_err(|e| e.to_string())?;
    for (mode, colour, label) in [
        (LoopMode::Open, RGBColor(200, 60, 40), "open loop"),
        (
            LoopMode::Closed,
            RGBColor(30, 90, 200),
            "closed loop (tactile correction)",
        ),
    ] {
        let mut series: Vec<&SweepPoint> = points.iter().filter(|p| p.loop_mode == mode).collect();
        if series.is_empty() {
            continue;
        }
        series.sort_by(|a, b| a.finger_sigma_mm.total_cmp(&b.finger_sigma_mm));
        // Offset the two series a little so their whiskers do not overlap.
        let dx = if mode == LoopMode::Open { -0.04 } else { 0.04 } * max_sigma / 6.0;
        chart
            .draw_series(LineSeries::new(
                series
                    .iter()
                    .map(|p| (p.finger_sigma_mm + dx, p.success_rate)),
                colour.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(series.iter().map(|p| {
                ErrorBar::new_vertical(
                    p.finger_sigma_mm + dx,
                    p.ci95.0,
                    p.success_rate,
                    p.ci95.1,
                    colour.filled(),
                    px(8.0),
                )
            }))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(series.iter().map(|p| {
                Circle::new(
                    (p.finger_sigma_mm + dx, p.success_rate),
                    px(4.0),
                    colour.filled(),
                )
            }))
            .map_err(|e| e.to_string())?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(font(15.0))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}
