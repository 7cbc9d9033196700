//! The estimate CSV contract, read by every later tool.
//!
//! ```text
//! # magyq <version>; filter=<name>; frame=<ned|enu>
//! t_s,qw,qx,qy,qz[,<extra columns>…]
//! <one row per input sample, in input order>
//! ```
//!
//! `q` is q_nav_from_body (Hamilton, scalar first) in the stated frame; a sample without an
//! estimate is written `NaN,NaN,NaN,NaN`. Numbers are written with `{}` (shortest round-trip
//! form of `f64`), `NaN`/`inf`/`-inf` for non-finite values. Further `; key=value` items after
//! `frame=` in the comment line are reserved for later versions and ignored by the reader.

mod header;
mod reader;
mod writer;

pub use header::{BASE_COLUMNS, EstimateCsvHeader};
pub use reader::{EstimateCsvInfo, EstimateTable, read_estimate_csv, read_estimate_header};
pub use writer::EstimateCsvWriter;

#[cfg(test)]
mod tests;
