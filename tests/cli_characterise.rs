//! `magyq allan` on a static recording of known white noise: the gyroscope density comes back
//! in the JSON and in the TOML fragment; a recording without readings is a run error.
//! `magyq calibrate gyro` on the same kind of record gives its bias as `[input.calibration]`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use assert_cmd::Command;
use magyq::sim::rng::{Normal, Stream};

const HEADER: &str = "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,\
mag_x_ut,mag_y_ut,mag_z_ut,truth_qw,truth_qx,truth_qy,truth_qz,pos_n_m,pos_e_m,pos_d_m,\
field_n_ut,field_e_ut,field_d_ut,step,phase";

/// 10 minutes at 100 Hz at rest: gyro white noise of density `n` rad/s/√Hz on every axis.
fn static_record(path: &std::path::Path, n: f64) {
    static_record_with_bias(path, n, [0.0; 3]);
}

/// [`static_record`] with a constant gyro bias, rad/s.
fn static_record_with_bias(path: &std::path::Path, n: f64, bias: [f64; 3]) {
    let mut g = Normal::new(21, Stream::Analysis);
    let mut text = format!(
        "# magyq-sim 0.1.0; scenario=allan; rate_hz=100; seed=21; frame=ned; north=magnetic\n{HEADER}\n"
    );
    let s = n / 0.01f64.sqrt();
    for k in 0..60_000 {
        let gyro = [bias[0] + s * g.normal(), bias[1] + s * g.normal(), bias[2] + s * g.normal()];
        let acc = [0.01 * g.normal(), 0.01 * g.normal(), -9.81 + 0.01 * g.normal()];
        let mag = [20.0 + 0.05 * g.normal(), 0.05 * g.normal(), 40.0 + 0.05 * g.normal()];
        text += &format!(
            "{},{},{},{},{},{},{},{},{},{},1,0,0,0,0,0,0,20,0,40,0,0\n",
            k as f64 * 0.01,
            gyro[0],
            gyro[1],
            gyro[2],
            acc[0],
            acc[1],
            acc[2],
            mag[0],
            mag[1],
            mag[2]
        );
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn allan_recovers_the_gyro_white_noise_density() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("static.csv");
    let n = 2.0e-3;
    static_record(&input, n);
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["allan", "--max-tau-s", "30", "--json", "-", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let axes = json["axes"].as_array().unwrap();
    assert_eq!(axes.len(), 9, "three sensors × three axes");
    for a in axes.iter().filter(|a| a["sensor"] == "gyro") {
        let got = a["fit"]["white_noise"][0].as_f64().expect("white noise fitted");
        assert!((got / n - 1.0).abs() < 0.05, "{}: N = {got} against {n}", a["axis"]);
        assert!(a["curve"].as_array().unwrap().len() > 20);
    }
    // the table and the TOML fragment
    let text = Command::cargo_bin("magyq")
        .unwrap()
        .args(["allan", "--max-tau-s", "30", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("gyro_noise_rad_s_sqrt_hz = [2.0")
            || text.contains("gyro_noise_rad_s_sqrt_hz = [1.9"),
        "{text}"
    );
}

#[test]
fn allan_writes_the_json_and_the_plot_together_and_refuses_a_wrong_extension() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("static.csv");
    static_record(&input, 1.0e-3);
    let (json, svg) = (dir.path().join("a.json"), dir.path().join("a.svg"));
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["allan", "--max-tau-s", "10", "--input"])
        .arg(&input)
        .arg("--json")
        .arg(&json)
        .arg("--plot")
        .arg(&svg)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.contains("gyro") && text.contains("τ (s)"));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["axes"].as_array().unwrap().len(), 9);
    // a plot name without .svg: refused before reading, the existing outputs kept
    let bad = Command::cargo_bin("magyq")
        .unwrap()
        .args(["allan", "--input"])
        .arg(&input)
        .arg("--json")
        .arg(&json)
        .arg("--plot")
        .arg(dir.path().join("a.png"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--plot"));
    assert!(!dir.path().join("a.png").exists());
    assert_eq!(std::fs::read_to_string(&svg).unwrap(), text, "the earlier plot is kept");
}

#[test]
fn allan_on_a_missing_file_is_a_run_error_naming_it() {
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["allan", "--input", "no/such/static.csv"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/static.csv"));
    let bad = Command::cargo_bin("magyq")
        .unwrap()
        .args(["allan", "--max-tau-s", "0", "--input", "x.csv"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

/// A τ range whose clusters would need more memory than the bound is refused before any
/// allocation (it used to size the rings from the flag).
#[test]
fn allan_refuses_a_max_tau_beyond_the_memory_bound() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("static.csv");
    static_record(&input, 1.0e-3);
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["allan", "--max-tau-s", "1e12", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--max-tau-s") && err.contains("at most 1000000"), "{err}");
}

#[test]
fn calibrate_gyro_prints_the_bias_as_an_input_calibration_table() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("rest.csv");
    let bias = [0.004, -0.0025, 0.001];
    static_record_with_bias(&input, 1.0e-3, bias);
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["calibrate", "gyro", "--input"])
        .arg(&input)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let table: toml::Table = toml::from_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let got = table["input"]["calibration"]["gyro"]["bias_rad_s"].as_array().unwrap();
    for (g, b) in got.iter().zip(bias) {
        // white noise 1e-2 rad/s per sample over 60 000 samples: standard error 4e-5
        assert!((g.as_float().unwrap() - b).abs() < 2e-4, "{got:?} vs {bias:?}");
    }
    // a moving recording is refused
    let moving = dir.path().join("moving.csv");
    static_record_with_bias(&moving, 1.0, bias);
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["calibrate", "gyro", "--input"])
        .arg(&moving)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not at rest"));
}
