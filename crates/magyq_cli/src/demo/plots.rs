//! The demo's heading-error plots: one per recording with truth, one line per filter.

use std::path::{Path, PathBuf};

use magyq_eval::compare::CompareReport;
use magyq_eval::plot::{Line, error_over_time};

use crate::CliError;
use crate::outputs::Outputs;

/// The heading-error plot of `recording` in `out`.
pub(crate) fn heading_plot_path(out: &Path, recording: &str) -> PathBuf {
    out.join(format!("heading_error_{recording}.svg"))
}

/// Stages `heading_error_<recording>.svg` for every recording with a reference (declared in
/// `outputs`); returns their paths.
pub(crate) fn heading_plots(
    out: &Path,
    report: &CompareReport,
    outputs: &mut Outputs,
) -> Result<Vec<PathBuf>, CliError> {
    let mut written = Vec::new();
    for rec in &report.recordings {
        let lines: Vec<Line> = report
            .configs
            .iter()
            .enumerate()
            .filter_map(|(i, c)| {
                let stats = rec.runs.iter().find(|o| o.config == c.name)?.ok()?;
                stats.broad?;
                let t = stats.trace.as_ref()?;
                Some(Line {
                    name: c.name.clone(),
                    color_index: i,
                    x: t.t_s.clone(),
                    y: t.heading_error_deg.clone(),
                })
            })
            .collect();
        if lines.is_empty() {
            continue;
        }
        let path = heading_plot_path(out, &rec.name);
        let title = format!("Heading error — {}", rec.name);
        let y = "heading error ψ_est − ψ_ref (°, + = east of reference)";
        let staged = error_over_time(&path, &title, y, &lines)
            .map_err(|e| CliError::run(anyhow::anyhow!("cannot write plot {e}")))?;
        outputs.add(staged)?;
        written.push(path);
    }
    Ok(written)
}
