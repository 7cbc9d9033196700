//! The plug-in example: a measurement model defined outside the workspace crates is named by a
//! TOML config and changes the result.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "../examples/custom_measurement_model.rs"]
#[allow(dead_code)]
mod example;

#[test]
fn a_config_naming_the_plugged_in_kind_builds_and_corrects_inclination() {
    let report = example::run_on(&common::data("broad/01_undisturbed_slow_rotation_A.csv.gz"))
        .unwrap_or_else(|e| panic!("{e}"));
    let tilt = report.score.expect("truth");
    let gyint = common::score_config_on_fixture("gyint.toml", common::BROAD_FIXTURES[0]);
    println!(
        "tilt inclination {:.2}°, gyint {:.2}°",
        tilt.inclination_rmse_deg, gyint.inclination_rmse_deg
    );
    assert!(
        tilt.inclination_rmse_deg < 0.5 * gyint.inclination_rmse_deg,
        "the tilt update must correct inclination: {:.2} vs {:.2}",
        tilt.inclination_rmse_deg,
        gyint.inclination_rmse_deg
    );
    let applied = report
        .summary
        .counters
        .iter()
        .find(|(n, _)| n == "update.0.example_tilt.applied")
        .map(|(_, c)| *c)
        .expect("counter of the plugged-in update");
    assert!(applied > 1000, "{applied}");
}

#[test]
fn the_kind_is_registered_and_validated() {
    magyq::link_all_parts();
    let bad = example::CONFIG.replace("sigma_m_s2 = 0.5", "sigma_m_s2 = -0.5");
    let cfg = magyq::eval::FilterConfig::from_toml_str(&bad, "t.toml").expect("parses");
    let e = cfg.build().err().expect("negative sigma");
    assert_eq!(e.path.as_str(), "filter.updates[0].sigma_m_s2");
    let typo = example::CONFIG.replace("sigma_m_s2", "sigma_ms2");
    let e = magyq::eval::FilterConfig::from_toml_str(&typo, "t.toml").expect_err("typo");
    assert!(e.to_string().contains("sigma_ms2"), "{e}");
}
