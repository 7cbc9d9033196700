//! Rendering to an SVG string, staged beside its target.

use std::path::{Path, PathBuf};

use magyq_io::IoError;
use magyq_io::publish::{Staged, stage_bytes};
use plotters::prelude::*;

/// A plot could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {reason}", path.display())]
pub struct PlotError {
    /// The output file.
    pub path: PathBuf,
    /// Why.
    pub reason: String,
}

/// What the drawing closures return.
pub(crate) type DrawResult = Result<(), String>;

/// Turns any plotters error into a message.
pub(crate) fn msg<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Draws with `draw` on a `width × height` SVG and writes it to a temporary file beside `path`:
/// the [`Staged`] plot appears under `path` when published ([`Staged::publish`], or with the
/// other outputs of a run through a [`magyq_io::publish::OutputSet`]); a failed plot never
/// leaves a half-written file.
pub fn render_svg(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> DrawResult,
) -> Result<Staged, PlotError> {
    let err = |reason: String| PlotError { path: path.to_path_buf(), reason };
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(msg(e)))?;
        draw(&root).map_err(err)?;
        root.present().map_err(|e| err(msg(e)))?;
    }
    stage_bytes(path, text.as_bytes()).map_err(|e| match e {
        IoError::Write { source, .. } => err(source.to_string()),
        other => err(other.to_string()),
    })
}
