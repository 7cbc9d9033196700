//! `[input] sync` on multi-rate bags: the default `"auto"` chooses `"imu"` when the magnetometer
//! has stamps of its own (and says so), an explicit `"exact"` is refused naming the fix, and
//! `"nearest"` attaches each magnetometer reading to the nearest gyroscope sample.
#![allow(clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::cli::{code, stderr, stdout};
use common::json_mcap::JsonMcap;
use magyq::io::{InputSpec, Record, RecordSource, SyncPolicy, open_input_with};

const T0_NS: u64 = 1_000_000_000;
const PERIOD_NS: u64 = 10_000_000;

/// IMU at 100 Hz (samples `imu`, k ↦ t0 + k·10 ms) at rest; magnetometer at `mag` (ns after t0).
fn bag(path: &Path, imu: impl Iterator<Item = u64>, mag: &[u64]) {
    let mut w = JsonMcap::create(path);
    let imu_ch = w.channel("/imu", "sensor_msgs/msg/Imu");
    let mag_ch = w.channel("/imu/mag", "sensor_msgs/msg/MagneticField");
    let mut mags = mag.iter().copied().peekable();
    for (seq, k) in (0u32..).zip(imu) {
        let t = T0_NS + k * PERIOD_NS;
        while let Some(m) = mags.next_if(|m| T0_NS + m < t) {
            let mx = 2e-5 + (m % 7) as f64 * 1e-10;
            let f = format!("\"magnetic_field\":{{\"x\":{mx},\"y\":1e-6,\"z\":4e-5}}");
            w.message(mag_ch, seq, T0_NS + m, &f);
        }
        let i = "\"angular_velocity\":{\"x\":0.001,\"y\":0,\"z\":0},\
                 \"linear_acceleration\":{\"x\":0.3,\"y\":0,\"z\":9.8}";
        w.message(imu_ch, seq, t, i);
    }
    w.finish();
}

/// 4 s: magnetometer at 25 Hz, 3 ms after every 4th IMU stamp.
fn multirate(path: &Path) -> usize {
    let mag: Vec<u64> = (0..100).map(|k| k * 4 * PERIOD_NS + 3_000_000).collect();
    bag(path, 0..400, &mag);
    mag.len()
}

fn config(dir: &Path, input: &str) -> PathBuf {
    let base = std::fs::read_to_string(common::config("gyint.toml")).expect("gyint.toml");
    let path = dir.join(format!("gyint{}.toml", input.len()));
    std::fs::write(&path, format!("{base}\n[input]\n{input}\n")).expect("config");
    path
}

fn run(config: &Path, input: &Path, output: &Path) -> Command {
    let mut cmd = Command::cargo_bin("magyq").expect("binary built");
    cmd.args(["run", "--config"]).arg(config);
    cmd.arg("--input").arg(input).arg("--output").arg(output);
    cmd
}

#[test]
fn auto_chooses_imu_on_a_multirate_bag_and_says_so() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("multi.mcap");
    let n_mag = multirate(&input);
    let out = dir.path().join("out.csv");
    let text = stdout(&code(&mut run(&config(dir.path(), ""), &input, &out), 0));
    assert!(text.contains("[sync = \"auto\" chose \"imu\": "), "{text}");
    assert!(text.contains(&format!("input mag_attached_to_imu: {n_mag}")), "{text}");
    let table = magyq::io::read_estimate_csv(&out).expect("estimate CSV");
    assert_eq!(table.rows.len(), 400, "one row per IMU message");
}

#[test]
fn explicit_exact_on_a_multirate_bag_is_refused_naming_the_fix() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("multi.mcap");
    multirate(&input);
    let out = dir.path().join("out.csv");
    let cfg = config(dir.path(), "sync = \"exact\"");
    let err = stderr(&code(&mut run(&cfg, &input, &out), 1));
    assert!(err.contains("multi.mcap") && err.contains("[input] sync = \"exact\""), "{err}");
    assert!(err.contains("sync = \"imu\"") && err.contains("\"nearest\""), "{err}");
    assert!(err.contains("first: sample 1, t = 1.003 s"), "{err}");
    assert!(!out.exists());
    // a bag whose magnetometer shares the IMU stamps is read with exact sync
    let same = dir.path().join("same.mcap");
    let mag: Vec<u64> = (0..100).map(|k| k * 4 * PERIOD_NS).collect();
    bag(&same, 0..400, &mag);
    let rows = |p: &Path, sync| {
        let spec = InputSpec { sync, ..InputSpec::default() };
        let src = open_input_with(p, &spec).expect("opens");
        src.collect::<Result<Vec<Record>, _>>().expect("reads").len()
    };
    assert_eq!(rows(&same, SyncPolicy::Exact), 400);
    assert_eq!(rows(&same, SyncPolicy::Auto), 400);
}

#[test]
fn nearest_attaches_to_the_nearest_imu_sample_and_counts_far_readings() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("near.mcap");
    // IMU 0..=9 and 15..=19 (a 60 ms gap); magnetometer 1 ms after sample 2, 4 ms before
    // sample 6, and in the middle of the gap (30 ms from both sides)
    let mag = [2 * PERIOD_NS + 1_000_000, 6 * PERIOD_NS - 4_000_000, 12 * PERIOD_NS];
    bag(&input, (0..10).chain(15..20), &mag);
    let spec = InputSpec { sync: SyncPolicy::Nearest, ..InputSpec::default() };
    let mut src = open_input_with(&input, &spec).expect("opens");
    let rows: Vec<Record> = src.by_ref().collect::<Result<_, _>>().expect("reads");
    assert_eq!(rows.len(), 15, "one sample per IMU message");
    let with_mag: Vec<i64> =
        rows.iter().filter(|r| r.sample.mag_b_ut.is_some()).map(|r| r.sample.t_ns).collect();
    let t = |k: u64| i64::try_from(T0_NS + k * PERIOD_NS).expect("fits");
    assert_eq!(with_mag, [t(2), t(6)], "just after sample 2 stays with it, not sample 3");
    let s = src.stats();
    assert_eq!((s.mag_attached_nearest, s.mag_dropped_far, s.mag_superseded), (2, 1, 0));
    assert!(src.describe().contains("[sync = \"nearest\"]"));
}
