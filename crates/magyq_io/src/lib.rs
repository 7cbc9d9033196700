//! Sources and sinks of magyq.
//!
//! - [`input`]: [`open_input_with`] recognises a file's layout and returns a [`RecordSource`]:
//!   MCAP ([`McapReader`], ROS 2 `sensor_msgs` in CDR or JSON), any CSV through an
//!   [`InputSpec`] mapping ([`MappedCsvReader`]), and the built-in CSV layouts: BROAD
//!   ([`broad`]), the tyrex merged CSV and the x-io Fusion sample ([`layouts`]).
//! - [`output`]: [`create_output`] writes the estimate CSV contract ([`estimate_csv`]) or an
//!   MCAP file Foxglove can display ([`mcap_out`]), both to a temporary file beside the target.
//! - [`publish`]: finished outputs as [`publish::Staged`] temporaries, published one by one or
//!   all together ([`publish::OutputSet`], which also refuses an output that is an input and
//!   removes the stale temporaries of killed runs).
//!
//! Every reader streams: memory does not grow with the input length. Unit and frame conversions
//! happen in the readers and nowhere else: every [`Record`] carries SI units (µT for the field),
//! nanosecond time stamps and a truth quaternion in a stated [`magyq_geometry::Frame`].

#[cfg(feature = "mcap")]
pub mod bag;
pub mod broad;
pub mod calibration;
pub mod columns;
pub mod csv_map;
pub mod error;
pub mod estimate_csv;
pub mod input;
pub mod input_spec;
pub mod layouts;
mod lines;
#[cfg(feature = "mcap")]
pub mod mcap_in;
#[cfg(feature = "mcap")]
pub mod mcap_out;
pub mod output;
mod preamble;
pub mod publish;
pub mod record;
pub mod score_mask;
pub mod sim_csv;
mod spreadsheet;
pub mod stats;
pub mod sync;
pub mod units;

#[cfg(feature = "mcap")]
pub use bag::BagReader;
pub use broad::BroadReader;
pub use calibration::{Calibrated, Calibration};
pub use columns::{read_columns, read_columns_if_present};
pub use csv_map::{ColumnRef, CsvMapping, MappedCsvReader};
pub use error::IoError;
pub use estimate_csv::{EstimateCsvHeader, EstimateCsvWriter, EstimateTable, read_estimate_csv};
pub use input::{RecordSource, open_input, open_input_with};
pub use input_spec::{InputSpec, McapCrc, StampSource, SyncPolicy, Topics};
#[cfg(feature = "mcap")]
pub use mcap_in::McapReader;
#[cfg(feature = "mcap")]
pub use mcap_out::{EstimateMcapWriter, McapOutputHeader, SimMcapWriter, TrackMcapWriter};
pub use output::{EstimateSink, OutputFormat, OutputHeader, create_output};
pub use record::{Record, Truth};
pub use score_mask::ScoreMask;
pub use sim_csv::{SimCsvHeader, SimCsvReader, SimCsvRow, SimCsvWriter};
pub use stats::ReaderStats;
pub use sync::{ImuSynced, NearestSynced};
