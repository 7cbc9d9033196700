//! The estimate CSV contract, read by every later tool.
//!
//! ```text
//! # magyq <version>; filter=<name>; frame=<ned|enu>; t0_ns=<first stamp, integer ns>
//! t_s,qw,qx,qy,qz[,<extra columns>…]
//! <one row per input sample, in input order>
//! ```
//!
//! `t_s` is seconds after `t0_ns`, written as an exact decimal (at most 9 digits after the
//! point): the stamp `t0_ns + t_s` is the sample's to the ns (read back exactly for recordings
//! shorter than about 3 weeks; [`EstimateTable::t_ns`]). A file without `t0_ns` (older
//! versions, other producers) has absolute `t_s` and `t0_ns` = 0.
//!
//! `q` is q_nav_from_body (Hamilton, scalar first) in the stated frame; a sample without an
//! estimate is written `NaN,NaN,NaN,NaN`. Other numbers are written with `{}` (shortest round-trip
//! form of `f64`), `NaN`/`inf`/`-inf` for non-finite values. Further `; key=value` items after
//! `t0_ns=` in the comment line are reserved for later versions and ignored by the reader.

mod header;
mod reader;
mod writer;

pub use header::{BASE_COLUMNS, EstimateCsvHeader};
pub use reader::{EstimateCsvInfo, EstimateTable, read_estimate_csv, read_estimate_header};
pub use writer::EstimateCsvWriter;

#[cfg(test)]
mod tests;
