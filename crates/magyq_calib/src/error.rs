//! [`CalibError`]: why a calibration fit was refused.

/// A refused fit; each variant carries what was found and what is needed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibError {
    /// Too few finite readings.
    #[error("{found} finite {sensor} readings; at least {needed} are needed")]
    TooFewSamples {
        /// The sensor ("magnetometer", "accelerometer").
        sensor: &'static str,
        /// Finite readings found.
        found: usize,
        /// The minimum.
        needed: usize,
    },
    /// The magnetometer directions cover too little of the sphere.
    #[error(
        "the readings cover {:.0} % of the sphere of directions ({visited} of {bins} bins with \
         ≥ {min_per_bin} readings, largest gap {largest_gap_deg:.0}°), below the minimum \
         {:.0} %: rotate the device through all orientations (every axis up and down, \
         turning about each) while recording",
        100.0 * coverage, 100.0 * threshold
    )]
    InsufficientCoverage {
        /// Fraction of bins visited.
        coverage: f64,
        /// The minimum fraction.
        threshold: f64,
        /// Bins visited.
        visited: usize,
        /// Bins in all.
        bins: usize,
        /// Readings a bin needs to count.
        min_per_bin: usize,
        /// Angular radius of the largest unvisited region, degrees.
        largest_gap_deg: f64,
    },
    /// The magnetometer readings are not on an ellipsoid.
    #[error("the data do not lie on an ellipsoid: {reason}")]
    NotEllipsoid {
        /// What failed.
        reason: String,
    },
    /// Fewer distinct static orientations than the six-position fit needs.
    #[error(
        "{found} distinct static orientations found ({segments} static segments); at least 6 \
         are needed: hold the device still with each axis pointing up and down once"
    )]
    TooFewOrientations {
        /// Distinct orientations found.
        found: usize,
        /// Static segments found.
        segments: usize,
    },
    /// No static segment has one half-axis pointing up or down.
    #[error(
        "no static segment has the {sign}{axis} axis pointing up (within 60°) among {found} \
         orientations: hold the device still with each axis pointing up and down once"
    )]
    MissingAxisDirection {
        /// The axis, `x`, `y` or `z`.
        axis: char,
        /// `+` or `−`.
        sign: char,
        /// Distinct orientations found.
        found: usize,
    },
    /// The iteration did not converge or left a non-physical result.
    #[error("the fit failed: {reason}")]
    FitFailed {
        /// What failed.
        reason: String,
    },
    /// A parameter out of its range.
    #[error("{name} must be {must}, got {value}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its range, in words.
        must: &'static str,
        /// The value given.
        value: f64,
    },
}
