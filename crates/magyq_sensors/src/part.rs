//! The registry entry of a detector.

use magyq_spec::part::{Category, Kind, Part, TomlResult, to_table};

use crate::DetectorSpec;

/// Which detector slot of an `ekf` a detector goes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DetectorSlot {
    /// `[filter.detectors.mag]`: it watches the magnetometer.
    Mag,
    /// `[filter.detectors.acc]`: it watches the accelerometer.
    Acc,
}

/// The [`Part`] of detector `T`, for `inventory::submit!` beside its typetag impl.
pub const fn detector_part<T>(slot: DetectorSlot, summary: &'static str) -> Part
where
    T: DetectorSpec + Kind + Default + 'static,
{
    let slot = match slot {
        DetectorSlot::Mag => "filter.detectors.mag",
        DetectorSlot::Acc => "filter.detectors.acc",
    };
    Part::of::<T>(Category::Detector, slot, summary, default_toml::<T>)
}

fn default_toml<T: DetectorSpec + Default + 'static>() -> TomlResult {
    let spec: Box<dyn DetectorSpec> = Box::new(T::default());
    to_table(&spec)
}
