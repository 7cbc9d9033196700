//! Madgwick and Mahony on the real BROAD fixtures, against the published BROAD case-study numbers
//! (TAGP parameters, per trial; tests/data/broad_reference/tagp_per_trial.toml). The check on
//! all 20 developer trials is `examples/broad_published_check.rs`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a failing test panics by design

mod common;

use common::{BROAD_FIXTURES, config, run_toml_on_fixture};
use magyq::eval::BroadScore;

/// Published per-trial (total, heading, inclination) RMSE, degrees.
fn published(filter: &str, trial: &str) -> [f64; 3] {
    let path = common::data("broad_reference/tagp_per_trial.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: toml::Table = toml::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    let t = &v[filter]["trials"][trial];
    let get = |k: &str| t[k].as_float().unwrap_or_else(|| panic!("{filter}.{trial}.{k}"));
    [get("total_rmse_deg"), get("heading_rmse_deg"), get("inclination_rmse_deg")]
}

fn triple(s: &BroadScore) -> [f64; 3] {
    [s.total_rmse_deg, s.heading_rmse_deg, s.inclination_rmse_deg]
}

fn read_config(name: &str) -> String {
    std::fs::read_to_string(config(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Largest accepted |ours − published| per trial and metric for the reference-code configs,
/// degrees. Measured on all 20 developer trials: ≤ 1.3e-4° (Madgwick) and ≤ 5.8e-4° (Mahony);
/// the rest is upstream's float32 arithmetic against our f64.
const REPRODUCTION_TOLERANCE_DEG: f64 = 0.005;

fn assert_reproduces(config_name: &str, filter: &str) {
    let text = read_config(config_name);
    for trial in BROAD_FIXTURES {
        let report = run_toml_on_fixture(&text, trial);
        let s = report.score.expect("truth");
        let (ours, theirs) = (triple(&s), published(filter, trial));
        println!("{config_name} {trial}: ours {ours:.4?} published {theirs:.4?}");
        for (i, metric) in ["total", "heading", "inclination"].iter().enumerate() {
            let d = ours[i] - theirs[i];
            assert!(
                d.abs() < REPRODUCTION_TOLERANCE_DEG,
                "{config_name} {trial} {metric}: ours {:.4} published {:.4}",
                ours[i],
                theirs[i]
            );
        }
        assert_eq!(report.summary.initialised_at, Some(0), "{trial}: started at sample 0");
        assert_eq!(s.n_missing_estimate, 0, "{trial}");
        assert!(s.n_scored > 20_000, "{trial}");
    }
}

#[test]
fn madgwick_reference_code_reproduces_the_published_numbers() {
    assert_reproduces("madgwick_reference_code.toml", "madgwick");
}

#[test]
fn mahony_reproduces_the_published_numbers() {
    assert_reproduces("mahony_reference_code.toml", "mahony");
}

/// Total RMSE of configs/madgwick.toml (the report's math) measured on the fixtures, degrees.
const MADGWICK_MATH_TOTAL_DEG: [f64; 4] = [3.26, 8.69, 5.95, 10.21];

#[test]
fn madgwick_with_the_reports_math_is_not_the_published_code() {
    let text = read_config("madgwick.toml");
    for (trial, measured) in BROAD_FIXTURES.iter().zip(MADGWICK_MATH_TOTAL_DEG) {
        let s = run_toml_on_fixture(&text, trial).score.expect("truth");
        let (ours, theirs) = (triple(&s), published("madgwick", trial));
        println!("madgwick.toml {trial}: ours {ours:.3?} published (b/2 code) {theirs:.3?}");
        assert!((ours[0] - measured).abs() < 0.05, "{trial}: {} vs measured {measured}", ours[0]);
        // the factor 2 in b changes the result by far more than the reproduction tolerance
        assert!((ours[0] - theirs[0]).abs() > 0.5, "{trial}");
    }
}

#[test]
fn estimates_do_not_depend_on_the_output_frame() {
    let ned = read_config("madgwick_reference_code.toml");
    let enu = ned.replace("frame = \"ned\"", "frame = \"enu\"");
    assert_ne!(ned, enu);
    let trial = BROAD_FIXTURES[0];
    let a = triple(&run_toml_on_fixture(&ned, trial).score.expect("truth"));
    let b = triple(&run_toml_on_fixture(&enu, trial).score.expect("truth"));
    for i in 0..3 {
        assert!((a[i] - b[i]).abs() < 1e-9, "{a:?} vs {b:?}");
    }
}

#[test]
fn static_window_start_and_imu_only_variants() {
    let trial = BROAD_FIXTURES[0];
    let marg = read_config("madgwick.toml");
    let base = triple(&run_toml_on_fixture(&marg, trial).score.expect("truth"));

    // start from the first static period: later, but converged long before the movement
    let windowed = marg.replace("init = \"first_sample\"", "init = \"static_window\"");
    assert_ne!(windowed, marg);
    let r = run_toml_on_fixture(&windowed, trial);
    let s = r.score.expect("truth");
    assert!(r.summary.initialised_at.is_some_and(|i| i > 0), "{:?}", r.summary);
    assert_eq!(s.n_missing_estimate, 0);
    let w = triple(&s);
    println!("{trial}: first sample {base:.3?}, static window {w:.3?}");
    assert!((w[0] - base[0]).abs() < 0.05, "{w:?} vs {base:?}");

    // IMU only: the tilt is as good, the heading is the gyro's (started from the TRIAD)
    let imu = marg.replace("use_magnetometer = true", "use_magnetometer = false");
    assert_ne!(imu, marg);
    let r = run_toml_on_fixture(&imu, trial);
    let i = triple(&r.score.expect("truth"));
    println!("{trial}: IMU only {i:.3?}");
    assert!((i[2] - base[2]).abs() < 0.5, "{i:?} vs {base:?}");
    assert!(i[1] > base[1], "{i:?} vs {base:?}");
    let counter = |n: &str| r.summary.counters.iter().find(|c| c.0 == n).map(|c| c.1);
    assert_eq!(counter("imu_update_without_mag"), Some(0), "disabled is not a fallback");
    assert_eq!(counter("non_finite_mag"), Some(0));
}
