//! The registry: every kind the configs name is in it, kinds are unique, and each entry's
//! default goes through its trait object with `kind` equal to its `KIND` and parses back.

use std::path::{Path, PathBuf};

use magyq_eval::FilterConfig;
use magyq_filters::FilterSpec;
use magyq_measurement::MeasurementModelSpec;
use magyq_process::ProcessModelSpec;
use magyq_sensors::DetectorSpec;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::{Category, Part, find, parts, render};

/// `table` parsed as the trait object `T` (by its `kind` tag) and serialised again.
fn through<T: DeserializeOwned + Serialize>(table: &toml::Table) -> toml::Table {
    let spec: T = toml::Value::Table(table.clone()).try_into().unwrap_or_else(|e| panic!("{e}"));
    toml::Table::try_from(&spec).unwrap()
}

fn through_trait(p: &Part, table: &toml::Table) -> toml::Table {
    match p.category {
        Category::Filter => through::<Box<dyn FilterSpec>>(table),
        Category::ProcessModel => through::<Box<dyn ProcessModelSpec>>(table),
        Category::MeasurementModel => through::<Box<dyn MeasurementModelSpec>>(table),
        Category::Detector => through::<Box<dyn DetectorSpec>>(table),
    }
}

#[test]
fn each_default_is_tagged_with_its_kind_and_parses_back() {
    for p in parts() {
        let table = (p.default)().unwrap_or_else(|e| panic!("{}: {e}", p.kind));
        // `kind` is the typetag literal; `p.kind` is the part's `KIND`: they must agree
        assert_eq!(table["kind"].as_str(), Some(p.kind), "{}", (p.type_name)());
        assert_eq!(through_trait(p, &table), table, "{}", p.kind);
    }
}

#[test]
fn kinds_are_unique_and_every_category_has_parts() {
    let all = parts();
    let mut kinds: Vec<&str> = all.iter().map(|p| p.kind).collect();
    kinds.sort_unstable();
    kinds.dedup();
    assert_eq!(kinds.len(), all.len(), "a kind is registered twice: {kinds:?}");
    for cat in Category::ALL {
        assert!(all.iter().any(|p| p.category == cat), "no {cat:?} registered");
    }
    let slots = ["filter", "filter.process", "filter.updates"];
    for p in &all {
        assert!(slots.contains(&p.slot) || p.slot.starts_with("filter.detectors."), "{p:?}");
    }
}

/// Every `.toml` under `dir`, recursively.
fn tomls(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.is_dir() {
            tomls(&path, out);
        } else if path.extension().is_some_and(|x| x == "toml") {
            out.push(path);
        }
    }
}

/// `(category, kind)` of every part a config's `[filter]` names.
fn kinds_named(filter: &toml::Value) -> Vec<(Category, &str)> {
    fn kind(v: &toml::Value) -> Option<&str> {
        v.get("kind").and_then(toml::Value::as_str)
    }
    let mut v: Vec<(Category, &str)> =
        kind(filter).map(|k| (Category::Filter, k)).into_iter().collect();
    if let Some(k) = filter.get("process").and_then(kind) {
        v.push((Category::ProcessModel, k));
    }
    for u in filter.get("updates").and_then(toml::Value::as_array).into_iter().flatten() {
        v.extend(kind(u).map(|k| (Category::MeasurementModel, k)));
    }
    for d in filter.get("detectors").and_then(toml::Value::as_table).into_iter().flatten() {
        v.extend(kind(d.1).map(|k| (Category::Detector, k)));
    }
    v
}

#[test]
fn every_kind_the_configs_name_is_registered_in_its_category() {
    let mut files = Vec::new();
    tomls(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs"), &mut files);
    let mut named = 0;
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let v: toml::Value = toml::from_str(&text).unwrap_or_else(|e| panic!("{file:?}: {e}"));
        for (cat, kind) in v.get("filter").map(kinds_named).unwrap_or_default() {
            let part = find(kind).unwrap_or_else(|| panic!("{file:?}: {kind:?} is not registered"));
            assert_eq!(part.category, cat, "{file:?}: {kind}");
            named += 1;
        }
    }
    assert!(named > 30, "only {named} kinds found in {} configs", files.len());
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

#[test]
fn every_printed_default_parses_back_and_filters_build() {
    for p in parts() {
        let text = render(p).unwrap_or_else(|e| panic!("{}: {e}", p.kind));
        assert!(text.starts_with(&format!("# `{}`", p.kind)), "{text}");
        let v: toml::Value = toml::from_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let table = table_at(&v, p.slot).as_table().unwrap_or_else(|| panic!("{text}"));
        assert_eq!(table, &(p.default)().unwrap(), "{text}");
        assert_eq!(&through_trait(p, table), table, "{text}");
        if p.category == Category::Filter {
            let cfg = FilterConfig::from_toml_str(&text, p.kind)
                .unwrap_or_else(|e| panic!("{e}\n{text}"));
            cfg.build().unwrap_or_else(|e| panic!("{}: {e}\n{text}", p.kind));
        }
    }
}
