//! SVG plots (plotters, SVG backend only: no system libraries, no fonts; text is `<text>`).
//!
//! Every plot is titled, has axes with units and a legend; filters keep one colour across all
//! plots of a run ([`palette`], keyed by the position of the config in the run's config list).

pub mod allan;
pub mod bars;
mod legend;
pub mod lines;
pub mod palette;
pub mod run;
mod svg;

pub use allan::{AllanPanel, allan_curves};
pub use bars::{BarGroup, grouped_bars, horizontal_bars};
pub use lines::{Line, error_over_time};
pub use palette::{color, color_hex};
pub use run::{RunPlotData, RunPlotRecorder, write_run_plot};
pub use svg::{PlotError, render_svg};
