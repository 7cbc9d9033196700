//! magyq: attitude and heading estimation with pluggable filters.
//!
//! This facade re-exports the workspace crates and is **the one place that links every plugin
//! crate**: a part registers its `kind` (with typetag, and in the part registry of
//! [`spec::part`]) only if the crate holding it is linked into the binary, so a crate that is a
//! dependency but never referenced would silently lose its kinds. Binaries and tests call
//! [`link_all_parts`] (or use anything from this crate) to be sure.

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

/// Forces every crate that registers parts to be linked, and returns the registered parts
/// (by category, then kind), read from the part registry.
///
/// Naming an item of each crate makes the linker keep the crate, and with it the parts it
/// registers, even when nothing else uses it. A plugin crate of a user's binary is linked the
/// same way: by naming something of it (`extern crate my_parts;`).
pub fn link_all_parts() -> Vec<&'static spec::Part> {
    use std::hint::black_box;
    black_box(std::any::type_name::<dyn magyq_sensors::DetectorSpec>());
    black_box(std::any::type_name::<dyn magyq_process::ProcessModelSpec>());
    black_box(std::any::type_name::<dyn magyq_measurement::MeasurementModelSpec>());
    black_box(std::any::type_name::<dyn magyq_filters::FilterSpec>());
    spec::part::parts()
}
