//! Shared helpers of the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use magyq::eval::FilterConfig;
use magyq::eval::{BroadScore, RunReport, run_filter};

/// A file under tests/data/.
pub fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(rel)
}

/// A file under configs/.
pub fn config(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs").join(name)
}

/// The BROAD fixtures shipped in tests/data/broad.
pub const BROAD_FIXTURES: [&str; 4] = [
    "01_undisturbed_slow_rotation_A",
    "15_undisturbed_fast_translation_A",
    "29_disturbed_stationary_magnet_B",
    "33_disturbed_attached_magnet_2cm",
];

/// Runs a config (TOML text) on a BROAD fixture and returns the report.
pub fn run_toml_on_fixture(toml: &str, trial: &str) -> RunReport {
    magyq::link_all_parts();
    let cfg = FilterConfig::from_toml_str(toml, "test").unwrap_or_else(|e| panic!("{e}"));
    let mut filter = cfg.build().unwrap_or_else(|e| panic!("{e}"));
    let path = data(&format!("broad/{trial}.csv.gz"));
    let source = magyq::io::open_input(&path).unwrap_or_else(|e| panic!("{e}"));
    run_filter(filter.as_mut(), source, |_, _, _| Ok(())).unwrap_or_else(|e| panic!("{trial}: {e}"))
}

/// Runs a shipped config on a BROAD fixture and returns its score.
pub fn score_config_on_fixture(config_name: &str, trial: &str) -> BroadScore {
    let text = std::fs::read_to_string(config(config_name)).unwrap_or_else(|e| panic!("{e}"));
    run_toml_on_fixture(&text, trial).score.unwrap_or_else(|| panic!("{trial} has truth"))
}
pub mod cli;
pub mod json_mcap;
pub mod sim;
