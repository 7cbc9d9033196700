//! The parts print-default lists: read from the registry every part submits itself to in its
//! own file ([`magyq_spec::part`]), so no list is kept here.

pub use magyq_spec::part::{Category, Part, find, parts};

/// Plural heading of a category in the listing.
pub fn title(category: Category) -> &'static str {
    match category {
        Category::Filter => "filters ([filter] kind)",
        Category::ProcessModel => "process models ([filter.process] kind of an ekf)",
        Category::MeasurementModel => "measurement models ([[filter.updates]] kind of an ekf)",
        Category::Detector => "detectors ([filter.detectors.mag|acc] kind)",
    }
}
