//! magyq: attitude and heading estimation with pluggable filters.
//!
//! This facade re-exports the workspace crates and is **the one place that links every plugin
//! crate**: typetag registers a spec `kind` only if the crate holding it is linked into the
//! binary, so a crate that is a dependency but never referenced would silently lose its kinds.
//! Binaries and tests call [`link_all_parts`] (or use anything from this crate) to be sure.

pub use magyq_cli as cli;
pub use magyq_ekf as ekf;
pub use magyq_eval as eval;
pub use magyq_filters as filters;
pub use magyq_geometry as geometry;
pub use magyq_io as io;
pub use magyq_measurement as measurement;
pub use magyq_process as process;
pub use magyq_sensors as sensors;
pub use magyq_sim as sim;
pub use magyq_spec as spec;
pub use magyq_state as state;
pub use magyq_tune as tune;

/// Forces every crate that registers TOML kinds to be linked, and returns their names.
///
/// Each entry references a concrete item from the crate, so the linker keeps the crate (and
/// with it the typetag registrations) even when nothing else uses it.
pub fn link_all_parts() -> &'static [&'static str] {
    use std::hint::black_box;
    black_box(std::any::type_name::<magyq_sensors::RestSpec>());
    black_box(std::any::type_name::<magyq_process::GyroQuaternionSpec>());
    black_box(std::any::type_name::<dyn magyq_measurement::MeasurementModelSpec>());
    black_box(std::any::type_name::<magyq_filters::GyIntSpec>());
    black_box(std::any::type_name::<magyq_filters::MadgwickSpec>());
    black_box(std::any::type_name::<magyq_filters::MahonySpec>());
    black_box(std::any::type_name::<magyq_filters::EkfSpec>());
    black_box(std::any::type_name::<magyq_sensors::EarthMagneticSpec>());
    black_box(std::any::type_name::<magyq_sensors::EarthGravitySpec>());
    black_box(std::any::type_name::<magyq_process::QuaternionKinematicsSpec>());
    black_box(std::any::type_name::<magyq_process::RotationErrorKinematicsSpec>());
    black_box(std::any::type_name::<magyq_process::EulerKinematicsSpec>());
    black_box(std::any::type_name::<magyq_filters::QuestSpec>());
    &["magyq_sensors", "magyq_process", "magyq_measurement", "magyq_filters"]
}
