//! The registry entry of a filter.

use magyq_spec::part::{Category, Kind, Part, TomlResult, to_table};

use crate::FilterSpec;

/// The [`Part`] of filter `T`, for `inventory::submit!` beside its typetag impl.
pub const fn filter_part<T>(summary: &'static str) -> Part
where
    T: FilterSpec + Kind + Default + 'static,
{
    filter_part_with::<T>(summary, default_toml::<T>)
}

/// The [`Part`] of filter `T` whose printed default is `default` (a filter without `Default`).
pub const fn filter_part_with<T: Kind>(summary: &'static str, default: fn() -> TomlResult) -> Part {
    Part::of::<T>(Category::Filter, "filter", summary, default)
}

/// `spec` through the filter trait object, as TOML.
pub fn filter_toml(spec: Box<dyn FilterSpec>) -> TomlResult {
    to_table(&spec)
}

fn default_toml<T: FilterSpec + Default + 'static>() -> TomlResult {
    filter_toml(Box::new(T::default()))
}
