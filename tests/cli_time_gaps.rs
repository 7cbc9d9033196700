//! A one-hour gap in the time stamps: by default the filter starts afresh after it (counted in
//! the summary, the estimates after the gap come from the new static window, not from an hour
//! of integrated gyro bias); with `[time_gaps] on_gap = "fail"` the run stops naming the sample
//! and its time.
#![allow(clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use common::cli::{code, stderr, stdout};
use magyq::geometry::Quat;

/// Rows of `n` samples at rest from `t0_s`, 100 Hz; `turned` rotates the body 90° about the
/// vertical (the field's horizontal part moves from x to y).
fn rest_rows(text: &mut String, t0_s: f64, n: usize, turned: bool) {
    for k in 0..n {
        let t = t0_s + k as f64 * 0.01;
        let jitter = if k % 2 == 0 { 1e-4 } else { -1e-4 };
        let (mx, my) = if turned { (0.0, -20.0 + jitter) } else { (20.0 + jitter, 0.0) };
        text.push_str(&format!("{t:.2},0.001,-0.002,0.0005,0,0,9.81,{mx},{my},40\n"));
    }
}

const HEADER: &str = "t,gx,gy,gz,ax,ay,az,mx,my,mz\n";

fn config(dir: &Path, extra: &str) -> PathBuf {
    let base = std::fs::read_to_string(common::config("gyint.toml")).expect("gyint.toml");
    let text = format!(
        "{base}\n{extra}\n[input.csv]\ntime = {{ column = \"t\", unit = \"s\" }}\n\
         gyro = {{ columns = [\"gx\", \"gy\", \"gz\"], unit = \"rad/s\" }}\n\
         acc = {{ columns = [\"ax\", \"ay\", \"az\"], unit = \"m/s2\" }}\n\
         mag = {{ columns = [\"mx\", \"my\", \"mz\"], unit = \"uT\" }}\n"
    );
    let path = dir.join(format!("gyint{}.toml", extra.len()));
    std::fs::write(&path, text).expect("config");
    path
}

fn run(config: &Path, input: &Path, output: &Path) -> Command {
    let mut cmd = Command::cargo_bin("magyq").expect("binary built");
    cmd.args(["run", "--config"]).arg(config).arg("--input").arg(input);
    cmd.arg("--output").arg(output);
    cmd
}

fn last_estimate(path: &Path) -> Quat {
    let table = magyq::io::read_estimate_csv(path).expect("estimate CSV");
    table.quat(table.rows.len() - 1).expect("an estimate in the last row")
}

#[test]
fn a_one_hour_gap_restarts_the_filter_by_default_and_fails_with_on_gap_fail() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut gap = String::from(HEADER);
    rest_rows(&mut gap, 0.0, 300, false);
    rest_rows(&mut gap, 3602.99, 300, true);
    let gap_csv = dir.path().join("gap.csv");
    std::fs::write(&gap_csv, gap).expect("csv");
    // the same rest after the gap, alone: where a fresh start puts the estimate
    let mut after = String::from(HEADER);
    rest_rows(&mut after, 3602.99, 300, true);
    let after_csv = dir.path().join("after.csv");
    std::fs::write(&after_csv, after).expect("csv");

    let cfg = config(dir.path(), "");
    let out = dir.path().join("gap_est.csv");
    let text = stdout(&code(&mut run(&cfg, &gap_csv, &out), 0));
    assert!(text.contains("time_gaps.reinitialised: 1"), "{text}");
    assert!(text.contains("time_gaps.samples_without_estimate: 50"), "{text}");
    assert!(text.contains("initialised at sample 50"), "the first start is reported: {text}");
    let fresh = dir.path().join("after_est.csv");
    code(&mut run(&cfg, &after_csv, &fresh), 0);
    let (q, want) = (last_estimate(&out), last_estimate(&fresh));
    let angle_deg = (2.0 * q.dot(&want).abs().min(1.0).acos()).to_degrees();
    assert!(angle_deg < 1e-6, "after the gap the estimate is {angle_deg:.3}° off a fresh start");

    let cfg = config(dir.path(), "[time_gaps]\nmax_s = 2.0\non_gap = \"fail\"");
    let out = dir.path().join("fail.csv");
    let err = stderr(&code(run(&cfg, &gap_csv, &out).arg("--quiet"), 1));
    assert!(err.contains("sample 300") && err.contains("time jumps by 3600.000 s"), "{err}");
    assert!(err.contains("from t = 2.990000 s to t = 3602.990000 s"), "{err}");
    assert!(err.contains("time_gaps.max_s = 2 s"), "{err}");
    assert!(!out.exists(), "a failed run publishes nothing");
}
