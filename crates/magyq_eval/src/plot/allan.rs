//! Allan deviation curves on log-log axes, one panel per sensor (`magyq allan --plot`).

use std::path::Path;

use magyq_io::publish::Staged;
use plotters::prelude::*;

use super::legend::{Swatch, legend_margin, plot_box, side_legend};
use super::palette::color;
use super::svg::{DrawResult, PlotError, msg, render_svg};

/// One sensor's panel: its title, the y axis description, and one (τ s, σ) curve per axis.
#[derive(Debug, Clone)]
pub struct AllanPanel {
    /// Panel title, e.g. "gyro".
    pub title: String,
    /// y axis description with the unit, e.g. "σ(τ) (rad/s)".
    pub y_desc: String,
    /// (name, points) per curve; points with a non-positive value are left out.
    pub curves: Vec<(String, Vec<(f64, f64)>)>,
}

/// The panels stacked vertically, τ and σ on log axes.
pub fn allan_curves(path: &Path, title: &str, panels: &[AllanPanel]) -> Result<Staged, PlotError> {
    let height = 60 + 320 * panels.len().max(1) as u32;
    render_svg(path, (900, height), |root| {
        let root = root.titled(title, ("sans-serif", 20)).map_err(msg)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, panel) in areas.iter().zip(panels) {
            draw_panel(area, panel)?;
        }
        Ok(())
    })
}

fn bounds(points: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = points
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    (lo <= hi).then(|| if lo < hi { (lo, hi) } else { (lo / 2.0, hi * 2.0) })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &AllanPanel,
) -> DrawResult {
    let pts = || panel.curves.iter().flat_map(|(_, p)| p.iter().copied());
    let (Some((x0, x1)), Some((y0, y1))) = (bounds(pts().map(|p| p.0)), bounds(pts().map(|p| p.1)))
    else {
        return Ok(());
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(10)
        .margin_right(legend_margin(panel.curves.iter().map(|(n, _)| n.as_str())))
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0 / 1.2..y1 * 1.2).log_scale())
        .map_err(msg)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .x_desc("τ (s)")
        .y_desc(panel.y_desc.as_str())
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| format!("{v}"))
        .draw()
        .map_err(msg)?;
    for (i, (_, p)) in panel.curves.iter().enumerate() {
        let p: Vec<(f64, f64)> = p.iter().copied().filter(|q| q.0 > 0.0 && q.1 > 0.0).collect();
        chart.draw_series(LineSeries::new(p, color(i).stroke_width(2))).map_err(msg)?;
    }
    let (base, w) = plot_box(&chart);
    let entries: Vec<_> = panel
        .curves
        .iter()
        .enumerate()
        .map(|(i, (n, _))| (n.clone(), Swatch::Line(color(i).stroke_width(3))))
        .collect();
    side_legend(area, base, w, &entries)
}
