//! Drawing of the run plot: stacked panels sharing the time axis.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::RunPlotData;
use super::columns::bias_unit;
use super::events::spans;
use crate::plot::legend::{Swatch, plot_box, side_legend};
use crate::plot::lines::segments;
use crate::plot::palette::color;
use magyq_io::publish::Staged;

use crate::plot::svg::{DrawResult, PlotError, msg, render_svg};

const WIDTH: u32 = 1200;
const LABEL_AREA: u32 = 190;
/// Right margin of every panel (holds the legends; equal so the time axes line up).
const RIGHT: u32 = 230;

type Area<'a, DB> = DrawingArea<DB, Shift>;

struct Series<'a> {
    name: String,
    y: &'a [f64],
    style: ShapeStyle,
}

fn time_range(d: &RunPlotData) -> (f64, f64) {
    let (a, b) = d
        .t_s
        .iter()
        .filter(|t| t.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| (a.min(t), b.max(t)));
    if a < b { (a, b) } else { (0.0, 1.0) }
}

/// The y range of the series: their extent padded by 8 %, at least `min_span` wide (and at
/// least half the largest magnitude, so a constant bias still shows as a line mid-panel).
fn y_range(series: &[Series<'_>], min_span: f64) -> (f64, f64) {
    let (a, b) = series
        .iter()
        .flat_map(|s| s.y.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !(a.is_finite() && b.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = (b - a).max(min_span).max(0.5 * a.abs().max(b.abs())).max(1e-12);
    let mid = 0.5 * (a + b);
    (mid - 0.54 * span, mid + 0.54 * span)
}

/// A tick label with as many decimals as the axis span needs.
fn tick(v: f64, span: f64) -> String {
    if v.abs() < span * 1e-9 {
        return "0".to_owned();
    }
    if span < 1e-2 {
        return format!("{v:.2e}");
    }
    let decimals = (1.0 - span.log10().floor()).clamp(0.0, 4.0) as usize;
    format!("{v:.decimals$}")
}

/// What one panel of lines shows.
struct Panel<'a> {
    title: &'a str,
    y_desc: &'a str,
    series: &'a [Series<'a>],
    /// A jump larger than this breaks the line (wrapped angles).
    max_jump: f64,
    /// Smallest y span shown.
    min_span: f64,
}

/// One panel of lines over time `t` (axis range `tr`).
fn line_panel<DB: DrawingBackend>(
    area: &Area<'_, DB>,
    t: &[f64],
    tr: (f64, f64),
    p: &Panel<'_>,
) -> DrawResult {
    let Panel { title, y_desc, series, max_jump, min_span } = *p;
    let (y0, y1) = y_range(series, min_span);
    let span = y1 - y0;
    let fmt = move |v: &f64| tick(*v, span);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .margin_right(RIGHT)
        .x_label_area_size(34)
        .y_label_area_size(LABEL_AREA)
        .build_cartesian_2d(tr.0..tr.1, y0..y1)
        .map_err(msg)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .x_desc("time (s)")
        .y_desc(y_desc)
        .y_label_formatter(&fmt)
        .light_line_style(WHITE)
        .draw()
        .map_err(msg)?;
    for s in series {
        for seg in segments(t, s.y, max_jump) {
            chart.draw_series(LineSeries::new(seg, s.style)).map_err(msg)?;
        }
    }
    let (base, w) = plot_box(&chart);
    let entries: Vec<_> = series.iter().map(|s| (s.name.clone(), Swatch::Line(s.style))).collect();
    side_legend(area, base, w, &entries)
}

/// The event strip: one row per flag and per update, coloured spans.
fn events_panel<DB: DrawingBackend>(
    area: &Area<'_, DB>,
    d: &RunPlotData,
    tr: (f64, f64),
) -> DrawResult {
    let rows: Vec<(String, &[f64], bool)> = d
        .flags
        .iter()
        .map(|(n, v)| (n.clone(), v.as_slice(), false))
        .chain(d.updates.iter().map(|(n, v)| (format!("update {n}"), v.as_slice(), true)))
        .collect();
    let n = rows.len().max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(
            "detector flags (blue = on) and updates (grey = applied, red = gated, black = refused)",
            ("sans-serif", 16),
        )
        .margin(8)
        .margin_right(RIGHT)
        .x_label_area_size(34)
        .y_label_area_size(LABEL_AREA)
        .build_cartesian_2d(tr.0..tr.1, 0.0..n)
        .map_err(msg)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .disable_y_mesh()
        .y_labels(0)
        .x_desc("time (s)")
        .light_line_style(WHITE)
        .draw()
        .map_err(msg)?;
    let flag = RGBColor(31, 119, 180);
    let code_color = |update: bool, code: u8| match (update, code) {
        (false, _) => flag,
        (true, 1) => RGBColor(170, 170, 170),
        (true, 2) => RGBColor(214, 39, 40),
        _ => BLACK,
    };
    for (i, (name, codes, update)) in rows.iter().enumerate() {
        let top = n - i as f64 - 0.15;
        let rects: Vec<Rectangle<(f64, f64)>> = spans(&d.t_s, codes)
            .into_iter()
            .map(|(a, b, c)| {
                Rectangle::new([(a, top), (b, top - 0.7)], code_color(*update, c).filled())
            })
            .collect();
        chart.draw_series(rects).map_err(msg)?;
        let (px, py) = chart.backend_coord(&(tr.0, top - 0.35));
        let (ax, ay) = area.get_base_pixel();
        let (px, py) = (px - ax, py - ay);
        let style = TextStyle::from(("sans-serif", 13).into_font())
            .pos(Pos::new(HPos::Right, VPos::Center));
        area.draw(&Text::new(name.clone(), (px - 6, py), style)).map_err(msg)?;
    }
    Ok(())
}

/// Draws the run plot of `d` for `path` (staged: it appears there when published); `title`
/// names filter and recording.
pub fn write_run_plot(path: &Path, title: &str, d: &RunPlotData) -> Result<Staged, PlotError> {
    let n_events = d.flags.len() + d.updates.len();
    let mut heights = vec![300u32];
    if d.has_truth {
        heights.push(230);
    }
    heights.extend(d.bias.iter().map(|_| 210u32));
    if n_events > 0 {
        heights.push(90 + 24 * n_events as u32);
    }
    let total: u32 = 40 + heights.iter().sum::<u32>();
    render_svg(path, (WIDTH, total), |root| {
        let (head, mut rest) = root.split_vertically(40);
        let style = TextStyle::from(("sans-serif", 22).into_font())
            .pos(Pos::new(HPos::Center, VPos::Center));
        head.draw(&Text::new(title.to_owned(), (WIDTH as i32 / 2, 22), style)).map_err(msg)?;
        let tr = time_range(d);
        let mut areas = Vec::new();
        for h in &heights {
            let (a, b) = rest.split_vertically(*h);
            areas.push(a);
            rest = b;
        }
        let mut areas = areas.into_iter();
        let mut next = || areas.next().ok_or_else(|| "panel layout".to_owned());
        let mut att = Vec::new();
        for (k, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
            let c = color(k);
            if d.has_truth {
                att.push(Series {
                    name: format!("{axis} reference"),
                    y: &d.truth_rpy_deg[k],
                    style: c.mix(0.3).stroke_width(5),
                });
            }
            att.push(Series {
                name: format!("{axis} estimate"),
                y: &d.est_rpy_deg[k],
                style: c.stroke_width(1),
            });
        }
        let att_title = if d.has_truth {
            "attitude: estimate vs reference"
        } else {
            "attitude estimate (no reference)"
        };
        let panel = Panel {
            title: att_title,
            y_desc: "angle (°, ZYX Euler in NED)",
            series: &att,
            max_jump: 300.0,
            min_span: 10.0,
        };
        line_panel(&next()?, &d.t_s, tr, &panel)?;
        if d.has_truth {
            let err = [
                Series {
                    name: "heading error".into(),
                    y: &d.heading_error_deg,
                    style: color(0).stroke_width(1),
                },
                Series {
                    name: "total error".into(),
                    y: &d.total_error_deg,
                    style: color(3).stroke_width(1),
                },
            ];
            let panel = Panel {
                title: "error against the reference (heading: + = east of reference)",
                y_desc: "error (°)",
                series: &err,
                max_jump: 300.0,
                min_span: 1.0,
            };
            line_panel(&next()?, &d.t_s, tr, &panel)?;
        }
        for (group, comps) in &d.bias {
            let s: Vec<Series<'_>> = comps
                .iter()
                .enumerate()
                .map(|(k, (n, v))| Series {
                    name: n.clone(),
                    y: v,
                    style: color(k).stroke_width(1),
                })
                .collect();
            let (title, y_desc) =
                (format!("bias estimate: {group}"), format!("bias ({})", bias_unit(group)));
            let panel = Panel {
                title: &title,
                y_desc: &y_desc,
                series: &s,
                max_jump: f64::INFINITY,
                min_span: 0.0,
            };
            line_panel(&next()?, &d.t_s, tr, &panel)?;
        }
        if n_events > 0 {
            events_panel(&next()?, d, tr)?;
        }
        Ok(())
    })
}
