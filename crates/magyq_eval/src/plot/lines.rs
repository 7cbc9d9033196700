//! Line charts over time: one line per filter (the heading error of the demo).

use std::path::Path;

use plotters::prelude::*;

use super::legend::{Swatch, legend_margin, plot_box, side_legend};
use super::palette::color;
use magyq_io::publish::Staged;

use super::svg::{DrawResult, PlotError, msg, render_svg};

/// One line: a name for the legend, its palette index and its points (`NaN` = gap).
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend entry.
    pub name: String,
    /// Palette index (the config's position in the run).
    pub color_index: usize,
    /// x values (time, s).
    pub x: Vec<f64>,
    /// y values; `NaN` breaks the line.
    pub y: Vec<f64>,
}

/// Splits a series at `NaN` values and at jumps larger than `max_jump` (angle wraps).
pub(crate) fn segments(x: &[f64], y: &[f64], max_jump: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (&a, &b) in x.iter().zip(y) {
        if !(a.is_finite() && b.is_finite()) {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            continue;
        }
        if cur.last().is_some_and(|&(_, p)| (b - p).abs() > max_jump) {
            out.push(std::mem::take(&mut cur));
        }
        cur.push((a, b));
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A symmetric y limit holding 99 % of the points (at least 5, at most `cap`), so a diverged
/// filter does not hide the others; points beyond are drawn at the edge.
pub(crate) fn symmetric_limit(lines: &[Line], cap: f64) -> f64 {
    let mut v: Vec<f64> =
        lines.iter().flat_map(|l| l.y.iter().map(|y| y.abs())).filter(|y| y.is_finite()).collect();
    if v.is_empty() {
        return cap.min(5.0);
    }
    v.sort_by(f64::total_cmp);
    let p99 = v[((v.len() - 1) as f64 * 0.99) as usize];
    (p99 * 1.15).clamp(5.0, cap)
}

/// Signed error over time, one line per filter, symmetric y axis (clipped, see title).
pub fn error_over_time(
    path: &Path,
    title: &str,
    y_desc: &str,
    lines: &[Line],
) -> Result<Staged, PlotError> {
    render_svg(path, (1100, 520), |root| draw(root, title, y_desc, lines))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    y_desc: &str,
    lines: &[Line],
) -> DrawResult {
    let lim = symmetric_limit(lines, 180.0);
    let xs = lines.iter().flat_map(|l| l.x.iter().copied()).filter(|x| x.is_finite());
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
    let (x0, x1) = if x0 < x1 { (x0, x1) } else { (0.0, 1.0) };
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .margin_right(legend_margin(lines.iter().map(|l| l.name.as_str())))
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, -lim..lim)
        .map_err(msg)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .x_desc("time (s)")
        .y_desc(y_desc)
        .light_line_style(WHITE)
        .draw()
        .map_err(msg)?;
    for l in lines {
        let c = color(l.color_index);
        let clipped: Vec<f64> = l.y.iter().map(|y| y.clamp(-lim, lim)).collect();
        let segs = segments(&l.x, &clipped, 300.0);
        for s in segs {
            chart.draw_series(LineSeries::new(s, c.stroke_width(1))).map_err(msg)?;
        }
    }
    let (base, w) = plot_box(&chart);
    let entries: Vec<_> = lines
        .iter()
        .map(|l| (l.name.clone(), Swatch::Line(color(l.color_index).stroke_width(3))))
        .collect();
    side_legend(root, base, w, &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_break_at_nan_and_jumps() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [1.0, 2.0, f64::NAN, 170.0, -170.0, -169.0];
        let s = segments(&x, &y, 180.0);
        assert_eq!(s.len(), 3);
        assert_eq!(s[0], vec![(0.0, 1.0), (1.0, 2.0)]);
        assert_eq!(s[2], vec![(4.0, -170.0), (5.0, -169.0)]);
    }

    #[test]
    fn writes_a_plot_with_one_legend_entry_per_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = std::env::var_os("MAGYQ_KEEP_PLOT")
            .map_or_else(|| dir.path().join("e.svg"), Into::into);
        let line = |name: &str, i: usize, k: f64| Line {
            name: name.into(),
            color_index: i,
            x: (0..500).map(|t| t as f64 * 0.1).collect(),
            y: (0..500)
                .map(|t| if t == 250 { f64::NAN } else { k * (t as f64 * 0.05).sin() })
                .collect(),
        };
        let lines = [line("magyq", 0, 3.0), line("gyint", 1, 1000.0)];
        assert!(symmetric_limit(&lines, 180.0) <= 180.0);
        error_over_time(&p, "heading error — trial 01", "heading error (°)", &lines)
            .unwrap()
            .publish()
            .unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(svg.contains("heading error — trial 01") && svg.contains("time (s)"));
        assert_eq!(svg.matches("\nmagyq\n").count(), 1, "one legend entry");
    }
}
