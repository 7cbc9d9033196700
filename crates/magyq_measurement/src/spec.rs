//! The TOML spec trait of measurement models.

use std::fmt::Debug;

use magyq_ekf::{MeasurementModel, StateLayout};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError};

/// A measurement model as the filter pipeline holds it.
pub type BoxedMeasurement = Box<dyn MeasurementModel<Epoch>>;

/// TOML form of a measurement model (`kind = "..."` in `[[filter.updates]]`).
///
/// Implement it (with `#[typetag::serde(name = "...")]`, a `magyq_spec::Kind` and the
/// registry entry [`measurement_part`](crate::measurement_part)) in any crate to add an update
/// that configs can name; the crate must be linked into the binary (docs/extending.md).
#[typetag::serde(tag = "kind")]
pub trait MeasurementModelSpec: Debug + Send + Sync {
    /// Validates the spec against the filter's state layout and builds the model; errors name
    /// the key under `path` (a missing state block is an error at `path`).
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError>;
}
