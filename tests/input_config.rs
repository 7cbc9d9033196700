//! The `[input]` table of a filter config: parsed, validated, written back by `to_toml`.
#![allow(clippy::expect_used, clippy::unwrap_used)] // tests: failing loudly is the point

mod common;

use magyq::eval::FilterConfig;
use magyq::io::{ColumnRef, StampSource, SyncPolicy};

const INPUT: &str = r#"
[input]
topics = { imu = "/imu/data", mag = "/imu/mag" }
stamp = "log_time"
sync = "imu"
reorder_window_s = 0.2
[input.csv]
delimiter = ";"
header = false
time = { column = 0, unit = "ns" }
acc = { columns = [1, 2, 3], unit = "g" }
"#;

fn with_input(extra: &str) -> String {
    let text =
        std::fs::read_to_string(common::config("gyint.toml")).unwrap_or_else(|e| panic!("{e}"));
    format!("{text}\n{extra}")
}

#[test]
fn input_table_round_trips_through_the_effective_config() {
    magyq::link_all_parts();
    let cfg =
        FilterConfig::from_toml_str(&with_input(INPUT), "x.toml").unwrap_or_else(|e| panic!("{e}"));
    let input = cfg.input.clone().expect("input table");
    assert_eq!(input.topics.mag.as_deref(), Some("/imu/mag"));
    assert_eq!(
        (input.stamp, input.sync, input.reorder_window_s),
        (StampSource::LogTime, SyncPolicy::Imu, 0.2)
    );
    let csv = input.csv.as_ref().expect("csv");
    assert_eq!(csv.time.column, ColumnRef::Index(0));
    assert!(input.validate().is_ok());
    let text = cfg.to_toml().unwrap_or_else(|e| panic!("{e}"));
    let back = FilterConfig::from_toml_str(&text, "effective.toml")
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back.input, cfg.input);
    assert!(back.build().is_ok());
    // without [input] nothing is written
    let plain =
        FilterConfig::from_file(&common::config("gyint.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(plain.input.is_none());
    assert!(!plain.to_toml().unwrap_or_default().contains("[input"));
}

#[test]
fn misspelled_input_keys_are_rejected_with_the_key() {
    magyq::link_all_parts();
    for (bad, key) in [
        ("[input]\ntopics = { imu = \"/a\", magnetometer = \"/b\" }", "magnetometer"),
        ("[input]\nstamp = \"header_stamp\"", "header_stamp"),
        ("[input.csv]\ntime = { column = 0, units = \"s\" }", "units"),
        (
            "[input.csv]\ntime = { column = 0 }\ngyro = { columns = [1, 2, 3], unit = \"rpm\" }",
            "rpm",
        ),
    ] {
        let e =
            FilterConfig::from_toml_str(&with_input(bad), "x.toml").err().map(|e| e.to_string());
        assert!(
            e.as_deref().is_some_and(|e| e.contains(key) && e.contains("x.toml")),
            "{bad}: {e:?}"
        );
    }
}
