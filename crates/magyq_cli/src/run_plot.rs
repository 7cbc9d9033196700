//! `magyq run --plot FILE.svg`: the run's timeline plot (attitude vs truth, heading error, bias
//! estimates, detector flags and gated updates).

use std::path::Path;

use magyq_eval::plot::{RunPlotRecorder, write_run_plot};
use magyq_geometry::Frame;
use magyq_io::publish::Staged;

use crate::CliError;

/// Points kept per series (the recorder decimates to between this and twice this).
const POINTS: usize = 2000;

/// Checks the plot's name (before the run).
pub(crate) fn check(plot: Option<&Path>) -> Result<(), CliError> {
    match plot {
        Some(path) if !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg")) => {
            Err(CliError::config(anyhow::anyhow!(
                "--plot {}: the plot is SVG, name it *.svg",
                path.display()
            )))
        }
        _ => Ok(()),
    }
}

/// A recorder when a plot is asked for.
pub(crate) fn start(
    plot: Option<&Path>,
    diagnostic_names: &[String],
    frame: Frame,
) -> Option<RunPlotRecorder> {
    plot.map(|_| RunPlotRecorder::new(diagnostic_names, frame, POINTS))
}

/// Draws the plot into a temporary file beside `path`, published with the other outputs.
pub(crate) fn finish(
    path: &Path,
    recorder: RunPlotRecorder,
    title: &str,
) -> Result<Staged, CliError> {
    write_run_plot(path, title, &recorder.finish())
        .map_err(|e| CliError::run(anyhow::anyhow!("cannot write plot {e}")))
}
