//! The plug-in example: a measurement model defined outside the workspace crates is named by a
//! TOML config and changes the result.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use magyq::spec::Kind;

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

/// `n` samples of a BROAD-layout recording at 100 Hz, at rest, level, with a little noise.
fn resting_broad_csv(n: usize) -> String {
    let mut s = String::from(
        "# BROAD trial resting; sampling_rate_hz=100; t_s = index/sampling_rate\n\
         t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,\
         opt_qw,opt_qx,opt_qy,opt_qz,opt_px,opt_py,opt_pz,movement\n",
    );
    for i in 0..n {
        let t = i as f64 / 100.0;
        let e = ((i * 7919) % 13) as f64 / 13.0 - 0.5; // deterministic, in [-0.5, 0.5)
        let (g, a, m) = (0.002 * e, 0.03 * e, 0.3 * e);
        s.push_str(&format!(
            "{t:.6},{g},{},0.001,{a},0.02,{},{m},20,-40,1,0,0,0,0,0,0,1\n",
            -g,
            9.81 - a
        ));
    }
    s
}

#[test]
fn the_shipped_cli_with_the_part_linked_in_runs_a_toml_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("tilt.toml");
    let input = dir.path().join("rest.csv");
    let output = dir.path().join("out.csv");
    std::fs::write(&config, example::CONFIG).unwrap();
    std::fs::write(&input, resting_broad_csv(300)).unwrap();
    let arg = |p: &std::path::Path| p.to_str().unwrap().to_owned();
    let code = example::magyq_cli([
        "magyq".to_owned(),
        "run".to_owned(),
        "--quiet".to_owned(),
        format!("--config={}", arg(&config)),
        format!("--input={}", arg(&input)),
        format!("--output={}", arg(&output)),
    ]);
    assert_eq!(code, std::process::ExitCode::SUCCESS);
    let csv = std::fs::read_to_string(&output).unwrap();
    let mut lines = csv.lines().skip(1); // the `# magyq …` comment line
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let status = header.iter().position(|c| *c == "upd.0.example_tilt.status").expect("column");
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 300, "one row per sample");
    let applied = rows
        .iter()
        .filter(|r| {
            r.split(',').nth(status) == Some(&magyq::filters::pipeline::status::APPLIED.to_string())
        })
        .count();
    assert!(applied > 200, "the tilt update applied at {applied} of 300 samples");
}

#[test]
fn the_shipped_cli_lists_the_part_and_validates_its_toml() {
    let part = magyq::spec::part::find("example_tilt").expect("registered by the example");
    assert_eq!(part.category, magyq::spec::Category::MeasurementModel);
    let default = (part.default)().unwrap();
    assert_eq!(default["kind"].as_str(), Some(example::TiltSpec::KIND), "typetag name is KIND");
    assert!(magyq::link_all_parts().iter().any(|p| p.kind == "example_tilt"));
    let ok = std::process::ExitCode::SUCCESS;
    assert_eq!(example::magyq_cli(["magyq", "print-default", "example_tilt"]), ok);
    let dir = tempfile::tempdir().unwrap();
    let typo = dir.path().join("typo.toml");
    std::fs::write(&typo, example::CONFIG.replace("sigma_m_s2", "sigma_ms2")).unwrap();
    let code = example::magyq_cli(["magyq".as_ref(), "validate".as_ref(), typo.as_os_str()]);
    assert_eq!(
        code,
        std::process::ExitCode::from(2),
        "a misspelt key of the part is a config error"
    );
}
