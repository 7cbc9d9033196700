//! The registry of parts TOML can name.
//!
//! Each part declares its kind once ([`Kind::KIND`]) and submits one [`Part`] with
//! [`inventory::submit!`] in its own file, next to its `#[typetag::serde]` impl. Lists of parts
//! (`magyq print-default`, the facade's `link_all_parts`) are read from [`parts`]; nothing keeps
//! them by hand. A part is registered only if its crate is linked into the binary.

use std::any::type_name;

/// The `kind` a spec type is named by in TOML: the literal of its `#[typetag::serde(name)]`.
pub trait Kind {
    /// The `kind = "..."` value.
    const KIND: &'static str;
}

/// Which spec trait a part implements (and where it goes in a config).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Category {
    /// `FilterSpec`: `[filter]`.
    Filter,
    /// `ProcessModelSpec`: `[filter.process]` of an `ekf`.
    ProcessModel,
    /// `MeasurementModelSpec`: a `[[filter.updates]]` entry of an `ekf`.
    MeasurementModel,
    /// `DetectorSpec`: `[filter.detectors.mag]` / `[filter.detectors.acc]`.
    Detector,
}

impl Category {
    /// Every category, in listing order.
    pub const ALL: [Category; 4] =
        [Category::Filter, Category::ProcessModel, Category::MeasurementModel, Category::Detector];
}

/// A spec as TOML, or why it does not serialise.
pub type TomlResult = Result<toml::Table, toml::ser::Error>;

/// A part's default spec serialised through its trait object, so with its `kind` tag.
pub type DefaultFn = fn() -> TomlResult;

/// One registered part.
#[derive(Debug)]
pub struct Part {
    /// Its `kind` in TOML.
    pub kind: &'static str,
    /// Its trait.
    pub category: Category,
    /// One line: what it is.
    pub summary: &'static str,
    /// Config table the part goes in (`filter.updates` is an array of tables).
    pub slot: &'static str,
    /// The Rust type holding its fields and their documentation.
    pub type_name: fn() -> &'static str,
    /// The default value, as TOML.
    pub default: DefaultFn,
}

impl Part {
    /// The entry of spec type `T`; the spec traits' crates wrap it (`magyq_measurement::part`).
    pub const fn of<T: Kind>(
        category: Category,
        slot: &'static str,
        summary: &'static str,
        default: DefaultFn,
    ) -> Self {
        Self { kind: T::KIND, category, summary, slot, type_name: type_name::<T>, default }
    }
}

inventory::collect!(Part);

/// Every registered part of the linked crates, by category then kind.
pub fn parts() -> Vec<&'static Part> {
    let mut v: Vec<&'static Part> = inventory::iter::<Part>.into_iter().collect();
    v.sort_by_key(|p| (p.category, p.kind));
    v
}

/// The registered part named `kind`.
pub fn find(kind: &str) -> Option<&'static Part> {
    inventory::iter::<Part>.into_iter().find(|p| p.kind == kind)
}

/// `spec` (a boxed spec trait object) as a TOML table: the [`DefaultFn`] of a part.
pub fn to_table<S: serde::Serialize + ?Sized>(spec: &S) -> TomlResult {
    toml::Table::try_from(spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Probe {
        kind: &'static str,
        x: f64,
    }

    impl Kind for Probe {
        const KIND: &'static str = "__probe";
    }

    fn probe_default() -> TomlResult {
        to_table(&Probe { kind: Probe::KIND, x: 1.5 })
    }

    inventory::submit! {
        Part::of::<Probe>(Category::Detector, "filter.detectors.acc", "test entry", probe_default)
    }

    #[test]
    fn a_submitted_part_is_listed_and_found() {
        let p = find("__probe").expect("submitted above");
        assert_eq!(p.category, Category::Detector);
        assert!((p.type_name)().ends_with("Probe"), "{}", (p.type_name)());
        let t = (p.default)().unwrap();
        assert_eq!(t["kind"].as_str(), Some("__probe"));
        assert_eq!(t["x"].as_float(), Some(1.5));
        assert!(parts().iter().any(|q| q.kind == "__probe"));
        assert!(find("__absent").is_none());
    }
}
