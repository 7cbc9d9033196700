//! The filters crate reads config files without knowing the recording formats (issue 18, item
//! 3): no dependency on magyq_io (and through it mcap, cdr, flate2), and `FilterConfig` keeps the
//! `[input]` table as TOML for whoever reads recordings.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_filters::FilterConfig;

#[test]
fn the_manifest_has_no_io_dependency() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml")).unwrap();
    let manifest: toml::Table = toml::from_str(&text).unwrap();
    let deps = manifest["dependencies"].as_table().expect("[dependencies]");
    for name in ["magyq_io", "mcap", "cdr", "flate2"] {
        assert!(!deps.contains_key(name), "magyq_filters depends on {name}");
    }
}

#[test]
fn the_input_table_is_kept_as_toml_and_the_filter_builds() {
    let text = "name = \"g\"\n[filter]\nkind = \"gyint\"\n[input]\nsync = \"imu\"\n\
                [input.calibration.gyro]\nbias_rad_s = [0.1, 0.0, 0.0]\n";
    let cfg = FilterConfig::from_toml_str(text, "g.toml").unwrap();
    let input = cfg.input.as_ref().expect("the [input] table");
    assert_eq!(input["sync"].as_str(), Some("imu"));
    assert!(input["calibration"]["gyro"]["bias_rad_s"].is_array());
    cfg.build().unwrap();
    // and it round-trips through the effective config
    let back = FilterConfig::from_toml_str(&cfg.to_toml().unwrap(), "effective.toml").unwrap();
    assert_eq!(back.input, cfg.input);
    // without [input]
    let cfg =
        FilterConfig::from_toml_str("name = \"g\"\n[filter]\nkind = \"gyint\"\n", "g").unwrap();
    assert!(cfg.input.is_none());
}
