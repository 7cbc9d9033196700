//! `magyq run` checks the input against the filter: an MCAP without a usable IMU topic, a
//! mapping without a sensor the filter needs (both before the run), and a filter that never
//! initialises (a run error after it); none of them publishes an output.
#![allow(clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::cli::{code, stderr};
use common::json_mcap::JsonMcap;

fn magyq() -> Command {
    Command::cargo_bin("magyq").expect("binary built")
}

fn run(config: &Path, input: &Path, output: &Path) -> Command {
    let mut cmd = magyq();
    cmd.args(["run", "--quiet", "--config"]).arg(config);
    cmd.arg("--input").arg(input).arg("--output").arg(output);
    cmd
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

/// A JSON bag: 300 magnetometer messages on `/imu/mag` and 300 messages on `/imu` with
/// `imu_schema`.
fn bag_with_odd_imu(path: &Path, imu_schema: &str) {
    let mut w = JsonMcap::create(path);
    let mag = w.channel("/imu/mag", "sensor_msgs/msg/MagneticField");
    let imu = w.channel("/imu", imu_schema);
    for k in 0..300u32 {
        let t = 1_000_000_000 + u64::from(k) * 10_000_000;
        w.message(mag, k, t, "\"magnetic_field\":{\"x\":2e-5,\"y\":0,\"z\":4e-5}");
        w.message(imu, k, t, "\"vector\":{\"x\":0,\"y\":0,\"z\":9.8}");
    }
    w.finish();
}

#[test]
fn default_mapping_refuses_an_mcap_whose_imu_topic_has_another_schema() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bag = dir.path().join("odd.mcap");
    bag_with_odd_imu(&bag, "geometry_msgs/msg/Vector3Stamped");
    let out = dir.path().join("o.csv");
    let err = stderr(&code(&mut run(&common::config("gyint.toml"), &bag, &out), 1));
    assert!(err.contains("odd.mcap") && err.contains("topics.imu"), "{err}");
    assert!(err.contains("/imu (geometry_msgs/msg/Vector3Stamped, json): 300 messages"), "{err}");
    assert!(err.contains("/imu/mag (sensor_msgs/msg/MagneticField, json): 300 messages"), "{err}");
    assert!(!out.exists(), "no output");
}

/// 35 s at rest, 100 Hz, with gyro, acc and mag columns.
fn rest_csv(dir: &Path) -> PathBuf {
    let mut text = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..3500 {
        let m = 20.0 + 0.001 * f64::from(k % 7);
        text.push_str(&format!("{},0.001,0,0,0,0,9.81,{m},0,-40\n", f64::from(k) * 0.01));
    }
    write(dir, "rest.csv", &text)
}

/// `[input.csv]` mapping the given sensors of [`rest_csv`].
fn mapping(sensors: &[&str]) -> String {
    let mut m = String::from("[input.csv]\ntime = { column = \"t\" }\n");
    for s in sensors {
        let c = match *s {
            "gyro" => "[\"gx\", \"gy\", \"gz\"]",
            "acc" => "[\"ax\", \"ay\", \"az\"]",
            _ => "[\"mx\", \"my\", \"mz\"]",
        };
        m.push_str(&format!("{s} = {{ columns = {c} }}\n"));
    }
    m
}

#[test]
fn every_filter_refuses_a_mapping_without_a_sensor_it_needs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = rest_csv(dir.path());
    let out = dir.path().join("o.csv");
    // (shipped config, sensors mapped, the missing one it must name)
    let cases = [
        ("gyint.toml", &["gyro", "acc"][..], "magnetometer"),
        ("quest.toml", &["gyro", "acc"][..], "magnetometer"),
        ("magyq.toml", &["gyro", "acc"][..], "magnetometer"),
        ("marg_ekf.toml", &["acc", "mag"][..], "gyroscope"),
        ("madgwick.toml", &["acc", "mag"][..], "gyroscope"),
        ("madgwick.toml", &["gyro", "acc"][..], "magnetometer"),
        ("mahony.toml", &["gyro", "mag"][..], "accelerometer"),
    ];
    for (config, sensors, missing) in cases {
        let text = std::fs::read_to_string(common::config(config)).expect("config");
        let cfg = write(dir.path(), "c.toml", &format!("{text}\n{}", mapping(sensors)));
        let err = stderr(&code(&mut run(&cfg, &input, &out), 1));
        let name = config.trim_end_matches(".toml");
        assert!(err.contains(&format!("filter {name} needs the {missing}")), "{config}: {err}");
        assert!(err.contains("rest.csv") && err.contains("[input]"), "{config}: {err}");
        assert!(!out.exists(), "{config}: no output");
    }
    // an IMU-only Madgwick needs no magnetometer
    let text = std::fs::read_to_string(common::config("madgwick.toml")).expect("config");
    let text = text.replace("use_magnetometer = true", "use_magnetometer = false");
    let cfg = write(dir.path(), "c.toml", &format!("{text}\n{}", mapping(&["gyro", "acc"])));
    code(&mut run(&cfg, &input, &out), 0);
    assert!(out.exists());
}

#[test]
fn a_filter_that_never_initialises_is_a_run_error_without_output() {
    let dir = tempfile::tempdir().expect("tempdir");
    // 20 rows (0.07 s): shorter than any static window and than the 30 s timeout
    let input = common::data("../../crates/magyq_io/tests/data/broad_20rows.csv");
    let out = dir.path().join("o.csv");
    for config in ["gyint.toml", "quest.toml", "magyq.toml", "marg_ekf.toml", "euler_dcm.toml"] {
        let err = stderr(&code(&mut run(&common::config(config), &input, &out), 1));
        let name = config.trim_end_matches(".toml");
        assert!(err.contains(&format!("filter {name} never initialised over 20 samples")), "{err}");
        assert!(err.contains("no static period") && err.contains("timeout_s = "), "{err}");
        assert!(!out.exists(), "{config}: no output");
    }
    // a complementary filter waiting for a static window says the same
    let text = std::fs::read_to_string(common::config("mahony.toml")).expect("config");
    let text = text.replace("init = \"first_sample\"", "init = \"static_window\"");
    let cfg = write(dir.path(), "m.toml", &text);
    let err = stderr(&code(&mut run(&cfg, &input, &out), 1));
    assert!(
        err.contains("filter mahony never initialised") && err.contains("no static period"),
        "{err}"
    );
    // an existing output stays as it was
    std::fs::write(&out, "previous\n").expect("write");
    code(&mut run(&common::config("gyint.toml"), &input, &out), 1);
    assert_eq!(std::fs::read_to_string(&out).expect("kept"), "previous\n");
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 2, "no temporary left");
}

/// `compare` (and `eval`, through the same runner) records a filter that never initialised as
/// a failed run naming the reason, not as a row of empty scores; the other filters' runs stand.
#[test]
fn compare_records_a_filter_that_never_initialises_as_a_failed_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = common::data("../../crates/magyq_io/tests/data/broad_20rows.csv");
    let json = dir.path().join("c.json");
    let mut cmd = magyq();
    cmd.args(["compare", "--quiet", "--configs"]);
    cmd.arg(common::config("gyint.toml")).arg(common::config("madgwick.toml"));
    cmd.arg("--input").arg(&input).arg("--json").arg(&json);
    let err = stderr(&code(&mut cmd, 1));
    assert!(err.contains("1 of 2 runs failed") && err.contains("never initialised"), "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json written")).expect("json");
    let runs = report["recordings"][0]["runs"].as_array().expect("runs");
    let gyint = runs.iter().find(|r| r["config"] == "gyint").expect("gyint run");
    let why = gyint["error"].as_str().expect("an error");
    assert!(why.contains("filter gyint never initialised over 20 samples"), "{why}");
    assert!(gyint.get("stats").is_none_or(serde_json::Value::is_null), "no stats: {gyint}");
    let madgwick = runs.iter().find(|r| r["config"] == "madgwick").expect("madgwick run");
    assert!(madgwick["error"].is_null() && madgwick["stats"]["rows"] == 20, "{madgwick}");
}
