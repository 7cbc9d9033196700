//! The registry covers every kind TOML accepts, and every printed default parses back.

use magyq_eval::FilterConfig;
use magyq_filters::FilterSpec;
use magyq_measurement::MeasurementModelSpec;
use magyq_process::ProcessModelSpec;
use magyq_sensors::DetectorSpec;
use serde::de::DeserializeOwned;

use super::{Category, PARTS, render};

/// The kinds a spec trait accepts, read from the deserializer's "expected one of" message
/// (typetag keeps its registry private).
fn accepted_kinds<T: DeserializeOwned>() -> Vec<String> {
    let err = match toml::from_str::<T>("kind = \"__no_such_kind__\"") {
        Ok(_) => panic!("a bogus kind was accepted"),
        Err(e) => e.to_string(),
    };
    let (_, expected) = err.split_once("expected").unwrap_or_else(|| panic!("{err}"));
    expected.split('`').skip(1).step_by(2).map(str::to_owned).collect()
}

fn registered(cat: Category) -> Vec<String> {
    PARTS.iter().filter(|p| p.category == cat).map(|p| p.kind.to_owned()).collect()
}

#[test]
fn every_accepted_kind_is_registered() {
    let cases = [
        (Category::Filter, accepted_kinds::<Box<dyn FilterSpec>>()),
        (Category::ProcessModel, accepted_kinds::<Box<dyn ProcessModelSpec>>()),
        (Category::MeasurementModel, accepted_kinds::<Box<dyn MeasurementModelSpec>>()),
        (Category::Detector, accepted_kinds::<Box<dyn DetectorSpec>>()),
    ];
    for (cat, accepted) in cases {
        assert!(!accepted.is_empty(), "{cat:?}");
        let mut reg = registered(cat);
        let mut acc = accepted.clone();
        reg.sort();
        acc.sort();
        assert_eq!(reg, acc, "{cat:?}: registry vs kinds TOML accepts");
    }
    let mut kinds: Vec<_> = PARTS.iter().map(|p| p.kind).collect();
    kinds.sort_unstable();
    kinds.dedup();
    assert_eq!(kinds.len(), PARTS.len(), "kinds are unique");
}

fn table_at<'a>(v: &'a toml::Value, slot: &str) -> &'a toml::Value {
    let mut cur = v;
    for key in slot.split('.') {
        cur = cur.get(key).unwrap_or_else(|| panic!("no {key} in {slot}"));
    }
    match cur.as_array() {
        Some(a) => a.first().unwrap_or_else(|| panic!("{slot} empty")),
        None => cur,
    }
}

fn same_after_round_trip<T: DeserializeOwned + serde::Serialize>(text: &str, slot: &str) {
    let v: toml::Value = toml::from_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let part = table_at(&v, slot).clone();
    let spec: T = part.clone().try_into().unwrap_or_else(|e| panic!("{e}\n{text}"));
    let again = toml::Value::try_from(&spec).unwrap();
    assert_eq!(again, part, "{text}");
}

#[test]
fn every_default_parses_back_and_filters_build() {
    for p in PARTS {
        let text = render(p).unwrap_or_else(|e| panic!("{}: {e}", p.kind));
        assert!(text.starts_with(&format!("# `{}`", p.kind)), "{text}");
        assert!(text.contains(&format!("kind = \"{}\"", p.kind)), "{text}");
        match p.category {
            Category::Filter => {
                let cfg = FilterConfig::from_toml_str(&text, p.kind)
                    .unwrap_or_else(|e| panic!("{e}\n{text}"));
                cfg.build().unwrap_or_else(|e| panic!("{}: {e}\n{text}", p.kind));
                same_after_round_trip::<Box<dyn FilterSpec>>(&text, "filter");
            }
            Category::ProcessModel => {
                same_after_round_trip::<Box<dyn ProcessModelSpec>>(&text, p.slot)
            }
            Category::MeasurementModel => {
                same_after_round_trip::<Box<dyn MeasurementModelSpec>>(&text, p.slot)
            }
            Category::Detector => same_after_round_trip::<Box<dyn DetectorSpec>>(&text, p.slot),
        }
    }
}
