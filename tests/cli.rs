//! The `magyq` binary end to end: the output contract, validation, exit codes, atomic output.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use assert_cmd::Command;

fn magyq() -> Command {
    Command::cargo_bin("magyq").expect("binary built")
}

const SMALL: &str = "crates/magyq_io/tests/data/broad_20rows.csv";

fn repo(rel: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[test]
fn run_writes_the_contract_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out.csv");
    let input = common::data("broad/15_undisturbed_fast_translation_A.csv.gz");
    let assert = magyq()
        .args(["run", "--config"])
        .arg(common::config("gyint.toml"))
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&assert.get_output().stdout).to_string();
    assert!(stdout.contains("BROAD RMSE over 30140 movement samples"), "{stdout}");
    let text = std::fs::read_to_string(&out).expect("output written");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            format!("# magyq {}; filter=gyint; frame=ned; t0_ns=0", env!("CARGO_PKG_VERSION"))
                .as_str()
        )
    );
    assert!(lines.next().expect("header").starts_with("t_s,qw,qx,qy,qz"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 52_556, "one row per input sample");
    // in input order, unit quaternions once initialised
    let table = magyq::io::read_estimate_csv(&out).expect("reads back");
    assert_eq!(table.rows.len(), 52_556);
    let mut t_prev = f64::NEG_INFINITY;
    for (i, row) in table.rows.iter().enumerate() {
        assert!(row[0] > t_prev, "row {i} out of order");
        t_prev = row[0];
        if let Some(q) = table.quat(i) {
            assert!((q.norm() - 1.0).abs() < 1e-9, "row {i}");
        }
    }
    assert!(table.quat(table.rows.len() - 1).is_some());
}

#[test]
fn validate_accepts_shipped_configs_and_names_a_misspelled_key() {
    magyq().arg("validate").arg(common::config("gyint.toml")).assert().success();
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\n[filter]\nkind = \"gyint\"\nbias_from_static_windw = true\n",
    )
    .expect("write");
    let out = magyq().arg("validate").arg(&bad).assert().code(2).get_output().clone();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bias_from_static_windw") && err.contains("bad.toml"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");

    std::fs::write(
        &bad,
        "name = \"x\"\n[filter]\nkind = \"gyint\"\n[filter.init]\ntimeout_s = -1.0\n",
    )
    .expect("write");
    let out = magyq().arg("validate").arg(&bad).assert().code(2).get_output().clone();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("filter.init.timeout_s"), "{err}");
}

#[test]
fn a_size_key_out_of_bounds_is_a_config_error_not_an_allocation() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("huge.toml");
    let text =
        "name = \"x\"\n[filter]\nkind = \"gyint\"\n[filter.init.rest]\nmax_rate_hz = 1e300\n";
    std::fs::write(&bad, text).expect("write");
    let out = magyq().arg("validate").arg(&bad).assert().code(2).get_output().clone();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("filter.init.rest.max_rate_hz") && err.contains("huge.toml"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    // the key and its reason once (not "key: reason: key: reason"), the value compact
    assert_eq!(err.matches("needs a buffer").count(), 1, "said once: {err}");
    assert!(err.contains("· 1e300 Hz") && err.len() < 300, "compact value: {err}");
}

#[test]
fn a_failed_run_leaves_an_existing_output_untouched() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out.csv");
    std::fs::write(&out, "previous good output\n").expect("write");
    let out_err = magyq()
        .args(["run", "--config"])
        .arg(common::config("gyint.toml"))
        .arg("--input")
        .arg(repo("crates/magyq_io/tests/data/broad_bad_number_row7.csv"))
        .arg("--output")
        .arg(&out)
        .assert()
        .code(1)
        .get_output()
        .clone();
    let err = String::from_utf8_lossy(&out_err.stderr);
    assert!(err.contains("broad_bad_number_row7.csv:9") && err.contains("acc_y"), "{err}");
    assert_eq!(std::fs::read_to_string(&out).expect("still there"), "previous good output\n");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert_eq!(leftovers.len(), 1, "no temporary file left behind");
}

#[test]
fn errors_have_exit_codes() {
    // missing input file: run error
    magyq()
        .args(["run", "--config"])
        .arg(common::config("gyint.toml"))
        .args(["--input", "does/not/exist.csv", "--output", "x.csv"])
        .assert()
        .code(1);
    // missing config: config error
    magyq().args(["validate", "nope.toml"]).assert().code(2);
    // usage error
    magyq().args(["run", "--bogus"]).assert().code(2);
    // a 20-row file ends before a 0.5 s static period and the 30 s timeout: never initialised,
    // a run error, nothing written (tests/cli_input_checks.rs covers every filter)
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("o.csv");
    magyq()
        .args(["run", "--quiet", "--config"])
        .arg(common::config("gyint.toml"))
        .arg("--input")
        .arg(repo(SMALL))
        .arg("--output")
        .arg(&out)
        .assert()
        .code(1);
    assert!(!out.exists());
}

/// gyint.toml with `extra` appended (an `[input]` table), written to `dir`.
fn config_with(dir: &std::path::Path, extra: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::config("gyint.toml")).expect("config");
    let path = dir.join("with_input.toml");
    std::fs::write(&path, format!("{text}\n{extra}\n")).expect("write");
    path
}

fn run_err(
    config: &std::path::Path,
    input: &std::path::Path,
    out: &std::path::Path,
    code: i32,
) -> String {
    let o = magyq()
        .args(["run", "--config"])
        .arg(config)
        .arg("--input")
        .arg(input)
        .arg("--output")
        .arg(out)
        .assert()
        .code(code)
        .get_output()
        .clone();
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn run_reads_a_ros2_bag_and_writes_mcap_or_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bag = common::data("mcap/broad01_20s_ros2.mcap");
    for name in ["out.mcap", "out.csv"] {
        let out = dir.path().join(name);
        let assert = magyq()
            .args(["run", "--config"])
            .arg(common::config("gyint.toml"))
            .arg("--input")
            .arg(&bag)
            .arg("--output")
            .arg(&out)
            .assert()
            .success();
        let stdout = String::from_utf8_lossy(&assert.get_output().stdout).to_string();
        assert!(stdout.contains("imu: /imu/data") && stdout.contains("5715 rows"), "{stdout}");
        if name.ends_with(".csv") {
            let table = magyq::io::read_estimate_csv(&out).expect("reads back");
            assert_eq!(table.rows.len(), 5715);
        } else {
            let inv = magyq::io::mcap_in::inventory(&out).expect("reads back");
            let diag = inv.channel("/magyq/diagnostics").expect("diagnostics");
            assert_eq!(diag.messages, 5715);
            assert!(inv.channel("/magyq/truth").is_none(), "the bag has no truth");
        }
    }
}

#[test]
fn output_extension_picks_the_format_or_is_a_usage_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let err = run_err(&common::config("gyint.toml"), &repo(SMALL), &dir.path().join("out.txt"), 2);
    assert!(err.contains(".csv") && err.contains(".mcap") && err.contains("out.txt"), "{err}");
}

#[test]
fn missing_topic_and_bad_input_keys_are_reported() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bag = common::data("mcap/broad01_20s_ros2.mcap");
    let cfg = config_with(
        dir.path(),
        "[input]\ntopics = { imu = \"/imu/data\", mag = \"/imu/magnetometer\" }",
    );
    let err = run_err(&cfg, &bag, &dir.path().join("o.mcap"), 1);
    assert!(err.contains("/imu/magnetometer") && err.contains("broad01_20s_ros2.mcap"), "{err}");
    assert!(
        err.contains("/imu/mag (sensor_msgs/msg/MagneticField, cdr)"),
        "lists the channels: {err}"
    );
    let cfg = config_with(dir.path(), "[input]\nstamps = \"header\"");
    let err = run_err(&cfg, &bag, &dir.path().join("o.mcap"), 2);
    assert!(err.contains("stamps"), "{err}");
    let cfg = config_with(dir.path(), "[input]\nreorder_window_s = -1.0");
    let err = run_err(&cfg, &bag, &dir.path().join("o.mcap"), 2);
    assert!(err.contains("input.reorder_window_s"), "{err}");
}

/// A 35 s CSV at 100 Hz, at rest, with the given columns (gyro, acc, and mag when `with_mag`).
fn rest_csv(dir: &std::path::Path, with_mag: bool) -> std::path::PathBuf {
    let path = dir.join("rest.csv");
    let mut text = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..3500 {
        // a changing field: a bit-identical repeat counts as a held, not a new, reading
        let mag =
            if with_mag { format!("{},0,-40", 20.0 + 0.001 * (k % 7) as f64) } else { ",,".into() };
        text.push_str(&format!("{},0.001,0,0,0,0,9.81,{mag}\n", k as f64 * 0.01));
    }
    std::fs::write(&path, text).expect("write");
    path
}

const REST_MAPPING: &str = "[input.csv]\ntime = { column = \"t\" }\ngyro = { columns = [\"gx\", \"gy\", \"gz\"] }\n\
    acc = { columns = [\"ax\", \"ay\", \"az\"] }\nmag = { columns = [\"mx\", \"my\", \"mz\"] }";

#[test]
fn a_sensor_that_never_arrives_is_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cfg = config_with(dir.path(), REST_MAPPING);
    let input = rest_csv(dir.path(), false);
    let err = run_err(&cfg, &input, &dir.path().join("o.csv"), 1);
    assert!(err.contains("initialisation"), "{err}");
    assert!(err.contains("never delivered a magnetometer reading"), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    // with the magnetometer it initialises
    let input = rest_csv(dir.path(), true);
    magyq()
        .args(["run", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(dir.path().join("o.csv"))
        .assert()
        .success();
}

#[test]
fn a_failed_mcap_run_leaves_an_existing_output_untouched() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bytes = std::fs::read(common::data("mcap/broad01_20s_ros2.mcap")).expect("fixture");
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).expect("write");
    let out = dir.path().join("out.mcap");
    std::fs::write(&out, "previous good output\n").expect("write");
    let err = run_err(&common::config("gyint.toml"), &cut, &out, 1);
    assert!(
        err.contains("cut.mcap") && err.contains("truncated") && err.contains("at byte"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&out).expect("still there"), "previous good output\n");
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 2, "no temporary file left");
}

#[test]
fn multirate_input_initialises_with_exact_and_imu_sync() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("multi.csv");
    let mut text = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..3500 {
        let t = k as f64 * 0.01;
        text.push_str(&format!("{t},0.001,0,0,0,0,9.81,,,\n"));
        if k % 4 == 0 {
            text.push_str(&format!(
                "{},,,,,,,{},0,-40\n",
                t + 0.003,
                20.0 + 0.001 * (k % 7) as f64
            ));
        }
    }
    std::fs::write(&input, text).expect("write");
    // exact sync: magnetometer-only rows are samples of their own; the static-period search
    // averages each sensor over its own readings, so initialisation succeeds
    let cfg = config_with(dir.path(), REST_MAPPING);
    let exact_out = dir.path().join("exact.csv");
    magyq()
        .args(["run", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(&exact_out)
        .assert()
        .success();
    let exact = magyq::io::read_estimate_csv(&exact_out).expect("reads");
    assert_eq!(exact.rows.len(), 3500 + 875, "one row per gyro row and per mag-only row");
    assert!(exact.quat(exact.rows.len() - 1).is_some(), "initialised");
    let text = std::fs::read_to_string(common::config("gyint.toml")).expect("config");
    let cfg = dir.path().join("sync.toml");
    std::fs::write(&cfg, format!("{text}\n[input]\nsync = \"imu\"\n{REST_MAPPING}\n"))
        .expect("write");
    magyq()
        .args(["run", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(dir.path().join("o.csv"))
        .assert()
        .success();
}
