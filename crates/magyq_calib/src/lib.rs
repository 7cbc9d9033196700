//! Sensor calibration fits from a recording, as the corrections `[input.calibration]` applies.
//!
//! - [`ellipsoid`]: magnetometer hard iron h and soft iron S (m_cal = S (m − h)) by the
//!   ellipsoid-specific least squares of Li & Griffiths (2004).
//! - [`coverage`]: how much of the sphere of directions a magnetometer record visits; a fit
//!   from too few directions is refused.
//! - [`six_position`]: accelerometer offset o and per-axis scale s (a_cal = diag(s) (a − o))
//!   from static segments in at least six orientations.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod coverage;
pub mod ellipsoid;
mod error;
pub mod six_position;
#[cfg(test)]
mod test_rng;

pub use coverage::Coverage;
pub use ellipsoid::{EllipsoidFit, EllipsoidOptions, fit_ellipsoid};
pub use error::CalibError;
pub use six_position::{AccFit, AccReading, StaticOptions, StaticSegment, fit_six_position};
