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

/// The outcome causes in the order they are stacked (held at the bottom), with their
/// colours; trials that could not run come last, as `error`.
const CAUSE_COLOURS: &[(&str, RGBColor)] = &[
    ("held", RGBColor(60, 160, 80)),
    ("slipped", RGBColor(240, 180, 40)),
    ("dropped", RGBColor(220, 90, 40)),
    ("unreachable", RGBColor(150, 110, 200)),
    ("approach_failed", RGBColor(90, 170, 210)),
    ("no_grasp", RGBColor(140, 140, 140)),
    ("physics_error", RGBColor(40, 40, 40)),
    ("error", RGBColor(200, 40, 140)),
];

/// Draws, per σ, one bar per loop mode (open, closed) with the share of each outcome
/// cause stacked, over all scenes of the sweep.
pub(super) fn sweep_causes_png(
    path: &Path,
    title: &str,
    summaries: &[crate::stats::SweepSummary],
) -> Result<(), String> {
    register_font()?;
    let n = summaries.len().max(1);
    let width = (260 + 110 * n as u32).max(760);
    let root = BitMapBackend::new(path, (width, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (title_area, body) = root.split_vertically(40);
    title_area
        .draw(&Text::new(
            title.to_string(),
            (14, 10),
            ("sans-serif", 20.0).into_font(),
        ))
        .map_err(|e| e.to_string())?;
    let (plot_area, legend_area) = body.split_horizontally(width - 170);
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..(3 * n) as f64, -0.09..1.0)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_labels(6)
        .light_line_style(TRANSPARENT)
        .x_desc("per-finger positioning error σ [mm] (o: open loop, c: closed loop)")
        .y_desc("share of trials")
        .y_label_formatter(&|y| {
            if *y < 0.0 {
                String::new()
            } else {
                format!("{:.0} %", y * 100.0)
            }
        })
        .label_style(("sans-serif", 14.0))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, s) in summaries.iter().enumerate() {
        for (j, m) in s.summary.modes.iter().enumerate() {
            let x0 = (3 * i) as f64 + 0.5 + j as f64;
            let x1 = x0 + 0.9;
            let counts = m.causes.by_name();
            let total = m.trials.max(1) as f64;
            let mut y = 0.0;
            for (name, colour) in CAUSE_COLOURS {
                let share = counts.get(name).copied().unwrap_or(0) as f64 / total;
                if share > 0.0 {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x0, y), (x1, y + share)],
                            colour.filled(),
                        )))
                        .map_err(|e| e.to_string())?;
                }
                y += share;
            }
            let tag = if m.loop_mode == LoopMode::Open {
                "o"
            } else {
                "c"
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    tag.to_string(),
                    (x0 + 0.32, -0.015),
                    ("sans-serif", 13.0).into_font(),
                )))
                .map_err(|e| e.to_string())?;
        }
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{}", s.finger_sigma_mm),
                ((3 * i) as f64 + 1.2, -0.055),
                ("sans-serif", 15.0).into_font(),
            )))
            .map_err(|e| e.to_string())?;
    }
    for (k, (name, colour)) in CAUSE_COLOURS.iter().enumerate() {
        let y = 30 + 26 * k as i32;
        legend_area
            .draw(&Rectangle::new([(8, y), (26, y + 16)], colour.filled()))
            .map_err(|e| e.to_string())?;
        legend_area
            .draw(&Text::new(
                name.replace('_', " "),
                (34, y),
                ("sans-serif", 15.0).into_font(),
            ))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Draws the prediction's confusion matrices as a table: per σ and loop mode, the
/// prediction at the squeeze against the hold test (counts), its agreement, and the
/// planned grasp's agreement. Agreeing cells are tinted green, disagreeing ones red, by
/// their share of the row.
pub(super) fn confusion_png(
    path: &Path,
    title: &str,
    summaries: &[crate::stats::SweepSummary],
) -> Result<(), String> {
    register_font()?;
    let header = [
        "σ [mm]",
        "loop",
        "squeezed",
        "pred. held, held",
        "pred. held, failed",
        "pred. failed, held",
        "pred. failed, failed",
        "agreement",
        "planned grasp's",
    ];
    let widths = [70, 70, 90, 130, 140, 140, 140, 100, 120];
    let rows: usize = summaries.iter().map(|s| s.summary.modes.len()).sum();
    let (row_h, top) = (26i32, 64i32);
    let width: i32 = widths.iter().sum::<i32>() + 20;
    let height = top + row_h * (rows as i32 + 1) + 40;
    let root = BitMapBackend::new(path, (width as u32, height as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let text = |s: &str, x: i32, y: i32, size: f64| {
        root.draw(&Text::new(
            s.to_string(),
            (x, y),
            ("sans-serif", size).into_font(),
        ))
        .map_err(|e| e.to_string())
    };
    text(title, 10, 12, 20.0)?;
    text(
        "the prediction at the squeeze (quasi-static stiffness model) against the hold test",
        10,
        38,
        14.0,
    )?;
    let mut x = 10;
    for (h, w) in header.iter().zip(widths) {
        text(h, x + 4, top + 5, 13.0)?;
        x += w;
    }
    let mut y = top + row_h;
    for s in summaries {
        for m in &s.summary.modes {
            let c = &m.confusion_at_squeeze;
            let predicted = c.predicted_held_and_held
                + c.predicted_held_but_failed
                + c.predicted_failed_but_held
                + c.predicted_failed_and_failed;
            let share = |k: usize| k as f64 / predicted.max(1) as f64;
            let pct = |a: f64| {
                if a.is_finite() {
                    format!("{:.1} %", a * 100.0)
                } else {
                    "–".to_string()
                }
            };
            let cells: [(String, Option<(bool, f64)>); 9] = [
                (format!("{}", s.finger_sigma_mm), None),
                (m.loop_mode.as_str().to_string(), None),
                (predicted.to_string(), None),
                (
                    c.predicted_held_and_held.to_string(),
                    Some((true, share(c.predicted_held_and_held))),
                ),
                (
                    c.predicted_held_but_failed.to_string(),
                    Some((false, share(c.predicted_held_but_failed))),
                ),
                (
                    c.predicted_failed_but_held.to_string(),
                    Some((false, share(c.predicted_failed_but_held))),
                ),
                (
                    c.predicted_failed_and_failed.to_string(),
                    Some((true, share(c.predicted_failed_and_failed))),
                ),
                (pct(c.agreement()), None),
                (pct(m.confusion.agreement()), None),
            ];
            let mut x = 10;
            for ((cell, tint), w) in cells.iter().zip(widths) {
                if let Some((agree, share)) = tint {
                    let a = 0.15 + 0.6 * share;
                    let base = if *agree {
                        RGBColor(60, 160, 80)
                    } else {
                        RGBColor(220, 60, 40)
                    };
                    root.draw(&Rectangle::new(
                        [(x + 1, y + 1), (x + w - 2, y + row_h - 2)],
                        base.mix(a).filled(),
                    ))
                    .map_err(|e| e.to_string())?;
                }
                text(cell, x + 6, y + 5, 14.0)?;
                x += w;
            }
            root.draw(&PathElement::new(
                vec![(10, y), (width - 10, y)],
                RGBColor(200, 200, 200),
            ))
            .map_err(|e| e.to_string())?;
            y += row_h;
        }
    }
    text(
        "squeezed: trials that reached the squeeze (the prediction needs its contacts); \
         planned grasp's: agreement of the plan-time prediction over all predicted trials",
        10,
        y + 10,
        12.0,
    )?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
