//! The registry entry of a measurement model.

use magyq_spec::part::{Category, Kind, Part, TomlResult, to_table};

use crate::MeasurementModelSpec;

/// The [`Part`] of measurement model `T`, for `inventory::submit!` beside its typetag impl.
pub const fn measurement_part<T>(summary: &'static str) -> Part
where
    T: MeasurementModelSpec + Kind + Default + 'static,
{
    Part::of::<T>(Category::MeasurementModel, "filter.updates", summary, default_toml::<T>)
}

fn default_toml<T: MeasurementModelSpec + Default + 'static>() -> TomlResult {
    let spec: Box<dyn MeasurementModelSpec> = Box::new(T::default());
    to_table(&spec)
}
