//! The registry entry of a process model.

use magyq_spec::part::{Category, Kind, Part, TomlResult, to_table};

use crate::ProcessModelSpec;

/// The [`Part`] of process model `T`, for `inventory::submit!` beside its typetag impl.
pub const fn process_part<T>(summary: &'static str) -> Part
where
    T: ProcessModelSpec + Kind + Default + 'static,
{
    Part::of::<T>(Category::ProcessModel, "filter.process", summary, default_toml::<T>)
}

fn default_toml<T: ProcessModelSpec + Default + 'static>() -> TomlResult {
    let spec: Box<dyn ProcessModelSpec> = Box::new(T::default());
    to_table(&spec)
}
