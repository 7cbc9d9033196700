//! Bar charts: grouped vertical bars (a few categories) and horizontal bars (many groups).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::legend::{Swatch, legend_margin, plot_box, side_legend};
use super::palette::color;
use magyq_io::publish::Staged;

use super::svg::{DrawResult, PlotError, msg, render_svg};

/// One category of bars: a label and one value per series (`NaN` = no bar).
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// Category label.
    pub label: String,
    /// One value per series, in series order.
    pub values: Vec<f64>,
}

/// The value axis: up to the largest value, but at most 5× the median so one diverged filter
/// does not flatten the others (its bar is cut and labelled with its value).
fn axis_max(groups: &[BarGroup]) -> f64 {
    let mut v: Vec<f64> = groups
        .iter()
        .flat_map(|g| g.values.iter().copied())
        .filter(|x| x.is_finite() && *x >= 0.0)
        .collect();
    if v.is_empty() {
        return 1.0;
    }
    v.sort_by(f64::total_cmp);
    let median = v[v.len() / 2];
    let max = v[v.len() - 1];
    let cap = if median > 0.0 { max.min(5.0 * median) } else { max };
    if cap > 0.0 { cap * 1.08 } else { 1.0 }
}

fn text(size: u32, pos: Pos) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", size).into_font()).pos(pos).color(&BLACK)
}

/// Vertical bars: one cluster per category, one coloured bar per series, legend of series.
pub fn grouped_bars(
    path: &Path,
    title: &str,
    value_desc: &str,
    series: &[String],
    groups: &[BarGroup],
) -> Result<Staged, PlotError> {
    let legend = legend_margin(series.iter().map(String::as_str));
    let width =
        (120 + legend + groups.len() as u32 * (series.len() as u32 * 22 + 40)).clamp(640, 1800);
    render_svg(path, (width, 520), |root| draw_vertical(root, title, value_desc, series, groups))
}

fn draw_vertical<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    value_desc: &str,
    series: &[String],
    groups: &[BarGroup],
) -> DrawResult {
    let y_max = axis_max(groups);
    let n_g = groups.len().max(1) as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .margin_right(legend_margin(series.iter().map(String::as_str)))
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..n_g, 0.0..y_max)
        .map_err(msg)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(WHITE)
        .disable_x_mesh()
        .x_labels(0)
        .y_desc(value_desc)
        .draw()
        .map_err(msg)?;
    let n_s = series.len().max(1) as f64;
    let (pad, w) = (0.12, 0.76 / n_s);
    for j in 0..series.len() {
        let c = color(j);
        let bars: Vec<Rectangle<(f64, f64)>> = groups
            .iter()
            .enumerate()
            .filter_map(|(i, g)| {
                let v = *g.values.get(j)?;
                v.is_finite().then(|| {
                    let x0 = i as f64 + pad + j as f64 * w;
                    Rectangle::new([(x0, 0.0), (x0 + w * 0.92, v.min(y_max))], c.filled())
                })
            })
            .collect();
        chart.draw_series(bars).map_err(msg)?;
    }
    for (i, g) in groups.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
        root.draw(&Text::new(
            g.label.clone(),
            (px, py + 8),
            text(14, Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(msg)?;
        for (j, v) in g.values.iter().enumerate() {
            if v.is_finite() && *v > y_max {
                let x = i as f64 + pad + (j as f64 + 0.46) * w;
                let (px, py) = chart.backend_coord(&(x, y_max));
                let label = format!("{v:.0}↑");
                root.draw(&Text::new(
                    label,
                    (px, py + 2),
                    text(11, Pos::new(HPos::Center, VPos::Top)),
                ))
                .map_err(msg)?;
            }
        }
    }
    let (base, w) = plot_box(&chart);
    let entries: Vec<_> =
        series.iter().enumerate().map(|(j, n)| (n.clone(), Swatch::Box(color(j)))).collect();
    side_legend(root, base, w, &entries)
}

/// Horizontal bars: one row block per category (labels on the left), one bar per series.
pub fn horizontal_bars(
    path: &Path,
    title: &str,
    value_desc: &str,
    series: &[String],
    groups: &[BarGroup],
) -> Result<Staged, PlotError> {
    let row_h = series.len() as u32 * 9 + 14;
    let height = (110 + groups.len() as u32 * row_h).clamp(300, 4000);
    render_svg(path, (1000, height), |root| {
        draw_horizontal(root, title, value_desc, series, groups)
    })
}

fn draw_horizontal<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    value_desc: &str,
    series: &[String],
    groups: &[BarGroup],
) -> DrawResult {
    let x_max = axis_max(groups);
    let n_g = groups.len().max(1) as f64;
    let longest = groups.iter().map(|g| g.label.chars().count()).max().unwrap_or(4) as u32;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .margin_right(legend_margin(series.iter().map(String::as_str)))
        .x_label_area_size(44)
        .y_label_area_size(longest * 8 + 16)
        .build_cartesian_2d(0.0..x_max, 0.0..n_g)
        .map_err(msg)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(WHITE)
        .disable_y_mesh()
        .y_labels(0)
        .x_desc(value_desc)
        .draw()
        .map_err(msg)?;
    let n_s = series.len().max(1) as f64;
    let (pad, h) = (0.1, 0.8 / n_s);
    // row i from the top: its block is [n_g − i − 1, n_g − i]; series j from the block's top
    let top = |i: usize, j: usize| n_g - i as f64 - pad - j as f64 * h;
    for j in 0..series.len() {
        let c = color(j);
        let bars: Vec<Rectangle<(f64, f64)>> = groups
            .iter()
            .enumerate()
            .filter_map(|(i, g)| {
                let v = *g.values.get(j)?;
                v.is_finite().then(|| {
                    Rectangle::new(
                        [(0.0, top(i, j)), (v.min(x_max), top(i, j) - h * 0.9)],
                        c.filled(),
                    )
                })
            })
            .collect();
        chart.draw_series(bars).map_err(msg)?;
    }
    for (i, g) in groups.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(0.0, n_g - i as f64 - 0.5));
        root.draw(&Text::new(
            g.label.clone(),
            (px - 8, py),
            text(14, Pos::new(HPos::Right, VPos::Center)),
        ))
        .map_err(msg)?;
        for (j, v) in g.values.iter().enumerate() {
            if v.is_finite() && *v > x_max {
                let (px, py) = chart.backend_coord(&(x_max, top(i, j) - h * 0.45));
                root.draw(&Text::new(
                    format!("{v:.0}→"),
                    (px + 2, py),
                    text(11, Pos::new(HPos::Left, VPos::Center)),
                ))
                .map_err(msg)?;
            }
        }
    }
    let (base, w) = plot_box(&chart);
    let entries: Vec<_> =
        series.iter().enumerate().map(|(j, n)| (n.clone(), Swatch::Box(color(j)))).collect();
    side_legend(root, base, w, &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn groups() -> Vec<BarGroup> {
        vec![
            BarGroup { label: "total".into(), values: vec![2.0, 3.0, 400.0] },
            BarGroup { label: "heading".into(), values: vec![1.5, f64::NAN, 2.5] },
        ]
    }

    #[test]
    fn a_diverged_value_does_not_set_the_axis() {
        let m = axis_max(&groups());
        assert!(m < 20.0 && m > 2.5, "{m}");
        assert_eq!(axis_max(&[]), 1.0);
    }

    #[test]
    fn writes_titled_svgs_with_legend_and_labels() {
        let dir = tempfile::tempdir().unwrap();
        let series = vec!["magyq".to_owned(), "madgwick".to_owned(), "gyint".to_owned()];
        let p = dir.path().join("v.svg");
        grouped_bars(&p, "BROAD — all trials", "RMSE (°)", &series, &groups())
            .unwrap()
            .publish()
            .unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        for needle in
            ["BROAD — all trials", "RMSE (°)", "magyq", "gyint", "heading", "400↑", "#1F77B4"]
        {
            assert!(svg.to_uppercase().contains(&needle.to_uppercase()), "{needle} missing");
        }
        let p = dir.path().join("h.svg");
        horizontal_bars(&p, "groups", "total RMSE (°)", &series, &groups())
            .unwrap()
            .publish()
            .unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(svg.contains("total RMSE") && svg.contains("madgwick") && svg.contains("400→"));
    }
}
