//! The estimate CSV keeps a bag's stamps to the ns: `t_s` counts from the comment line's
//! `t0_ns`, so 1.7e9 s stamps (which an f64 of seconds holds to 0.24 µs) come back exactly.
#![allow(clippy::expect_used)]

mod common;

use assert_cmd::Command;
use common::cli::code;
use common::json_mcap::JsonMcap;

const T0_NS: u64 = 1_700_000_000_123_456_789;

/// `t0_ns` of the comment line (0 without one) plus the exact decimal `t_s`, per row.
fn stamps(text: &str) -> Vec<i128> {
    let mut lines = text.lines();
    let comment = lines.next().expect("comment line");
    let t0: i128 = comment
        .split("; ")
        .find_map(|i| i.strip_prefix("t0_ns="))
        .map_or(0, |v| v.parse().expect("integer"));
    lines.next().expect("column line");
    lines
        .map(|l| {
            let t_s = l.split(',').next().expect("t_s");
            let (int, frac) = t_s.split_once('.').unwrap_or((t_s, ""));
            let frac = format!("{frac:0<9}");
            let ns = int.parse::<i128>().expect("seconds") * 1_000_000_000
                + frac[..9].parse::<i128>().expect("fraction");
            t0 + ns
        })
        .collect()
}

#[test]
fn a_bag_with_epoch_stamps_round_trips_them_to_the_ns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("epoch.mcap");
    let mut w = JsonMcap::create(&input);
    let imu = w.channel("/imu", "sensor_msgs/msg/Imu");
    let mag = w.channel("/imu/mag", "sensor_msgs/msg/MagneticField");
    // 100 Hz with a few ns of jitter, so every digit counts
    let times: Vec<u64> = (0..300u64).map(|k| T0_NS + k * 10_000_000 + (k * 7919) % 13).collect();
    for (k, &t) in (0u32..).zip(&times) {
        w.rest_sample(imu, mag, k, t);
    }
    w.finish();
    let out = dir.path().join("est.csv");
    let mut cmd = Command::cargo_bin("magyq").expect("binary built");
    cmd.args(["run", "--quiet", "--config"]).arg(common::config("gyint.toml"));
    cmd.arg("--input").arg(&input).arg("--output").arg(&out);
    code(&mut cmd, 0);
    let text = std::fs::read_to_string(&out).expect("estimate CSV");
    let want: Vec<i128> = times.iter().map(|&t| i128::from(t)).collect();
    assert_eq!(stamps(&text), want);
    // the library's reader gives the same stamps
    let table = magyq::io::read_estimate_csv(&out).expect("reads");
    let got: Vec<i128> =
        (0..table.rows.len()).map(|i| i128::from(table.t_ns(i).expect("stamp"))).collect();
    assert_eq!(got, want);
    assert_eq!(table.rows[0][0], 0.0, "t_s counts from the first stamp");
}
