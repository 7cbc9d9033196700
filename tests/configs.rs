//! Every shipped config parses and builds; bad configs fail at build with the key and reason.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use magyq::eval::FilterConfig;
use magyq::filters::ConfigError;

fn configs_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs")
}

#[test]
fn every_shipped_config_builds() {
    magyq::link_all_parts();
    let mut n = 0;
    for entry in std::fs::read_dir(configs_dir()).expect("configs/ exists") {
        let path = entry.expect("dir entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            let (cfg, filter) = FilterConfig::load_and_build(&path)
                .unwrap_or_else(|e| panic!("{} does not build: {e}", path.display()));
            assert_eq!(filter.name(), cfg.name);
            // the effective config written back parses to the same TOML
            let text = cfg.to_toml().expect("serialises");
            let again = FilterConfig::from_toml_str(&text, "roundtrip").expect("reparses");
            assert_eq!(again.to_toml().expect("serialises"), text, "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 1, "no configs found");
}

fn parse_err(text: &str) -> ConfigError {
    magyq::link_all_parts();
    match FilterConfig::from_toml_str(text, "test.toml") {
        Ok(cfg) => panic!("parsed: {cfg:?}"),
        Err(e) => e,
    }
}

#[test]
fn misspelled_key_is_rejected_naming_the_key() {
    let e = parse_err("name = \"g\"\n[filter]\nkind = \"gyint\"\nbias_from_static_windw = true\n");
    let msg = e.to_string();
    assert!(msg.contains("bias_from_static_windw"), "{msg}");
    assert!(msg.contains("bias_from_static_window"), "expected keys listed: {msg}");
    assert!(msg.starts_with("test.toml:"), "{msg}");

    let e = parse_err("nmae = \"g\"\n[filter]\nkind = \"gyint\"\n");
    match e {
        ConfigError::Parse { line, message, .. } => {
            assert_eq!(line, 1);
            assert!(message.contains("nmae"), "{message}");
        }
        other => panic!("{other:?}"),
    }

    let e =
        parse_err("name = \"g\"\n[filter]\nkind = \"gyint\"\n[filter.init.rest]\nwindow = 0.5\n");
    assert!(e.to_string().contains("`window`"), "{e}");
}

#[test]
fn unknown_kind_is_rejected_listing_the_known_ones() {
    let e = parse_err("name = \"g\"\n[filter]\nkind = \"gyintt\"\n");
    let msg = e.to_string();
    assert!(msg.contains("gyintt") && msg.contains("gyint"), "{msg}");
    let e =
        parse_err("name = \"e\"\n[filter]\nkind = \"ekf\"\n[filter.process]\nkind = \"nope\"\n");
    assert!(e.to_string().contains("gyro_quaternion"), "{e}");
}

#[test]
fn out_of_range_value_fails_at_build_with_its_key_path() {
    magyq::link_all_parts();
    let text = "name = \"g\"\n[filter]\nkind = \"ekf\"\n[filter.process]\nkind = \"gyro_quaternion\"\naccel_bias_tau_s = [18.0, -1.0, 3.0]\n";
    let cfg = FilterConfig::from_toml_str(text, "t.toml").expect("parses");
    let e = cfg.build().err().expect("negative correlation time");
    assert_eq!(e.path.as_str(), "filter.process.accel_bias_tau_s[1]");

    let text = "name = \"g\"\n[filter]\nkind = \"gyint\"\n[filter.init.rest]\nwindow_s = 0.0\n";
    let e =
        FilterConfig::from_toml_str(text, "t.toml").expect("parses").build().err().expect("zero");
    assert_eq!(e.path.as_str(), "filter.init.rest.window_s");

    let text = "name = \"  \"\n[filter]\nkind = \"gyint\"\n";
    let e =
        FilterConfig::from_toml_str(text, "t.toml").expect("parses").build().err().expect("empty");
    assert_eq!(e.path.as_str(), "name");
}

/// Consider states need sequential updates: with `stack_updates = true` the build fails at
/// the update's `consider` key.
#[test]
fn consider_states_with_stacked_updates_fail_at_the_consider_key() {
    magyq::link_all_parts();
    let base = std::fs::read_to_string(configs_dir().join("mekf_robust.toml")).expect("reads");
    assert!(base.contains("consider = [\"gyro_bias\"]"), "the preset uses consider states");
    let text = base.replace("stack_updates = false", "stack_updates = true");
    let e = FilterConfig::from_toml_str(&text, "t.toml").expect("parses").build().err();
    let e = e.expect("stacked updates with consider states");
    assert_eq!(e.path.as_str(), "filter.updates[0].consider", "{e}");
    assert!(e.reason.contains("stack_updates = false"), "{e}");
}

/// A consider direction (`consider = ["heading"]`) alone needs sequential updates too.
#[test]
fn a_heading_consider_direction_with_stacked_updates_fails_at_the_consider_key() {
    magyq::link_all_parts();
    let base = std::fs::read_to_string(configs_dir().join("mekf_robust.toml")).expect("reads");
    assert!(base.contains("consider = [\"gyro_bias\", \"heading\"]"), "the preset uses it");
    let text = base
        .replace("stack_updates = false", "stack_updates = true")
        .replace("consider = [\"gyro_bias\", \"heading\"]", "consider = [\"heading\"]")
        .replace("consider = [\"gyro_bias\"]", "consider = []");
    let e = FilterConfig::from_toml_str(&text, "t.toml").expect("parses").build().err();
    let e = e.expect("stacked updates with a consider direction");
    assert_eq!(e.path.as_str(), "filter.updates[0].consider", "{e}");
    assert!(e.reason.contains("stack_updates = false"), "{e}");
}

/// A type error inside a typetag table ends in "\n\nin `process`" in toml's message: the
/// error is still one line.
#[test]
fn a_type_error_inside_a_part_is_one_line() {
    let e = parse_err(
        "name = \"g\"\n[filter]\nkind = \"ekf\"\n[filter.process]\nkind = \"rotation_error_kinematics\"\ngyro_noise_rad_s_sqrt_hz = \"x\"\n",
    );
    let text = e.to_string();
    assert_eq!(text.lines().count(), 1, "{text}");
    assert!(text.contains("invalid type") && text.contains("process"), "{text}");
}

/// A type error inside a `kind` table names the key path and stands at the key's line, not at
/// the table's: also when `kind` is not the table's first key, inside an array of tables, and
/// for a misspelled key.
#[test]
fn a_type_error_inside_a_part_names_the_key_path_and_its_line() {
    let cases = [
        (
            "name = \"g\"\n[filter]\nkind = \"ekf\"\n[filter.process]\nkind = \"rotation_error_kinematics\"\ngyro_noise_rad_s_sqrt_hz = \"x\"\n",
            6,
            "filter.process.gyro_noise_rad_s_sqrt_hz: invalid type",
        ),
        (
            "name = \"g\"\n[filter]\nkind = \"ekf\"\n[filter.process]\ngyro_noise_rad_s_sqrt_hz = \"x\"\nkind = \"rotation_error_kinematics\"\n",
            5,
            "filter.process.gyro_noise_rad_s_sqrt_hz: invalid type",
        ),
        (
            "name = \"g\"\n[filter]\nkind = \"ekf\"\n[filter.process]\nkind = \"rotation_error_kinematics\"\n[[filter.updates]]\nkind = \"zero_rate\"\n[[filter.updates]]\nkind = \"inertial_gravity\"\ntau_s = \"slow\"\n",
            10,
            "filter.updates[1].tau_s: invalid type: string \"slow\", expected f64",
        ),
        (
            "name = \"g\"\n[filter]\nkind = \"ekf\"\n[filter.process]\nkind = \"rotation_error_kinematics\"\ngyro_noyse = 1\n",
            6,
            "filter.process.gyro_noyse: unknown field `gyro_noyse`",
        ),
    ];
    for (text, want_line, want) in cases {
        match parse_err(text) {
            ConfigError::Parse { line, message, .. } => {
                assert_eq!(line, want_line, "{message}");
                assert!(message.starts_with(want), "{message}");
                assert!(
                    !message.ends_with('`') || message.contains("expected one of"),
                    "{message}"
                );
            }
            other => panic!("{other:?}"),
        }
    }
}

/// A value error found at build time carries the line of its key too.
#[test]
fn a_build_error_carries_the_line_of_its_key() {
    magyq::link_all_parts();
    let text = "name = \"g\"\n[filter]\nkind = \"ekf\"\n[filter.process]\nkind = \"rotation_error_kinematics\"\n[[filter.updates]]\nkind = \"inertial_gravity\"\ntau_s = -1.0\n";
    let cfg = FilterConfig::from_toml_str(text, "t.toml").expect("parses");
    let source = cfg.build().err().expect("tau_s < 0");
    let e = ConfigError::spec("t.toml", text, source);
    assert!(matches!(e, ConfigError::Spec { line: Some(8), .. }), "{e:?}");
    assert!(e.to_string().starts_with("t.toml:8: filter.updates[0].tau_s: "), "{e}");
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("c.toml");
    std::fs::write(&path, text).expect("writes");
    let e = FilterConfig::load_and_build(&path).err().expect("fails");
    assert!(e.to_string().contains("c.toml:8: filter.updates[0].tau_s"), "{e}");
}

#[test]
fn wrong_type_names_the_key() {
    let e = parse_err("name = \"g\"\nframe = \"nwu\"\n[filter]\nkind = \"gyint\"\n");
    assert!(e.to_string().contains("nwu"), "{e}");
    let e = parse_err("name = \"g\"\n[filter]\nkind = \"gyint\"\ngyro_bias_rad_s = \"zero\"\n");
    assert!(
        e.to_string().contains("gyro_bias_rad_s") || e.to_string().contains("invalid type"),
        "{e}"
    );
}
