//! The TOML that `magyq allan` and `magyq calibrate` print, pasted into shipped configs: accepted
//! by `magyq validate`, and changing `magyq run` as it should (issue 19, "Done when"):
//! - the Allan noise keys in `mekf.toml`'s `[filter.process]`: a larger white-noise density
//!   gives a larger attitude covariance;
//! - the gyro bias table (from a record at rest) under `[input]` of `gyint.toml`: the heading
//!   drift of a turn goes;
//! - the magnetometer table under `[input]` of `mekf.toml`: a level turn in a distorted field
//!   gets its heading back.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use magyq::sim::rng::{Normal, Stream};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

const HEADER: &str = "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,\
mag_x_ut,mag_y_ut,mag_z_ut,truth_qw,truth_qx,truth_qy,truth_qz,pos_n_m,pos_e_m,pos_d_m,\
field_n_ut,field_e_ut,field_d_ut,step,phase";

/// The Earth field of the records, NED, µT.
fn field_ned() -> Vector3<f64> {
    Vector3::new(20.0, 0.0, 40.0)
}

/// One row of a record: rate, specific force, field (body), heading ψ of the level truth.
struct Row {
    gyro: Vector3<f64>,
    acc: Vector3<f64>,
    mag: Vector3<f64>,
    yaw_rad: f64,
}

/// A magyq-sim CSV at 100 Hz; the truth is level with heading `yaw_rad`.
fn write_sim(path: &Path, rows: &[Row]) {
    let mut text = format!(
        "# magyq-sim 0.1.0; scenario=characterise; rate_hz=100; seed=9; frame=ned; north=magnetic\n{HEADER}\n"
    );
    let f = field_ned();
    for (k, r) in rows.iter().enumerate() {
        let (c, s) = ((r.yaw_rad / 2.0).cos(), (r.yaw_rad / 2.0).sin());
        text += &format!(
            "{},{},{},{},{},{},{},{},{},{},{c},0,0,{s},0,0,0,{},{},{},0,0\n",
            k as f64 * 0.01,
            r.gyro.x,
            r.gyro.y,
            r.gyro.z,
            r.acc.x,
            r.acc.y,
            r.acc.z,
            r.mag.x,
            r.mag.y,
            r.mag.z,
            f.x,
            f.y,
            f.z
        );
    }
    std::fs::write(path, text).unwrap();
}

/// `n` samples at rest, level, heading 0: gyro white noise of density `noise` plus `bias`.
fn rest(n: usize, noise: f64, bias: Vector3<f64>) -> Vec<Row> {
    let mut g = Normal::new(31, Stream::Analysis);
    let mut v = move |s: f64| s * Vector3::new(g.normal(), g.normal(), g.normal());
    let per_sample = noise / 0.01f64.sqrt();
    (0..n)
        .map(|_| Row {
            gyro: bias + v(per_sample),
            acc: Vector3::new(0.0, 0.0, -9.81) + v(0.01),
            mag: field_ned() + v(0.05),
            yaw_rad: 0.0,
        })
        .collect()
}

/// `n` samples of a level turn at `rate` rad/s from heading 0: the gyro reads the rate plus
/// `gyro_bias`, the magnetometer `mag_reading(true body field)`.
fn level_turn(
    n: usize,
    rate: f64,
    gyro_bias: Vector3<f64>,
    mag_reading: impl Fn(Vector3<f64>) -> Vector3<f64>,
) -> Vec<Row> {
    (0..n)
        .map(|k| {
            let yaw = rate * k as f64 * 0.01;
            let r = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
            Row {
                gyro: Vector3::new(0.0, 0.0, rate) + gyro_bias,
                acc: Vector3::new(0.0, 0.0, -9.81),
                mag: mag_reading(r.inverse() * field_ned()),
                yaw_rad: yaw,
            }
        })
        .collect()
}

/// A symmetric soft iron (scales 1.2, 0.85, 1.05 on axes turned 10°) and a hard iron, µT.
fn distort(m: &Vector3<f64>) -> Vector3<f64> {
    let q = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 1.0, 0.5)), 0.1745);
    let d = q.matrix()
        * Matrix3::from_diagonal(&Vector3::new(1.2, 0.85, 1.05))
        * q.matrix().transpose();
    d * m + Vector3::new(45.0, -30.0, 50.0)
}

fn magyq(args: &[&str], paths: &[&Path]) -> std::process::Output {
    let mut c = Command::cargo_bin("magyq").unwrap();
    c.args(args);
    for p in paths {
        c.arg(p);
    }
    c.output().unwrap()
}

fn ok(out: &std::process::Output) -> String {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A shipped config with `extra` appended (tables after everything else), validated.
fn config_with(dir: &Path, shipped: &str, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let base =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(shipped)).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, edit(&base)).unwrap();
    ok(&magyq(&["validate"], &[&path]));
    path
}

/// `magyq run`'s heading RMSE against the record's truth (its summary on stdout), °.
fn heading_rmse(config: &Path, input: &Path, output: &Path) -> f64 {
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["run", "--config"])
        .arg(config)
        .arg("--input")
        .arg(input)
        .arg("--output")
        .arg(output)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let at = text.find("heading ").unwrap_or_else(|| panic!("no heading RMSE in:\n{text}"));
    let v = &text[at + 8..];
    v[..v.find('°').unwrap()].parse().unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// The last value of column `name` in an estimate CSV.
fn last_value(path: &Path, name: &str) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name}"));
    lines.next_back().unwrap().split(',').nth(i).unwrap().parse().unwrap()
}

#[test]
fn allan_noise_keys_validate_in_mekf_and_scale_its_covariance() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("rest.csv");
    write_sim(&input, &rest(20_000, 5e-3, Vector3::zeros()));
    let text = ok(&magyq(&["allan", "--max-tau-s", "20", "--input"], &[&input]));
    let line = text
        .lines()
        .find(|l| l.starts_with("gyro_noise_rad_s_sqrt_hz = "))
        .unwrap_or_else(|| panic!("no noise key in:\n{text}"))
        .to_owned();
    let fitted = config_with(dir.path(), "configs/mekf.toml", "fitted.toml", |base| {
        let at = base.find("\ngyro_noise_rad_s_sqrt_hz = ").expect("the key in mekf.toml") + 1;
        let end = at + base[at..].find('\n').unwrap();
        format!("{}{line}{}", &base[..at], &base[end..])
    });
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/mekf.toml");
    let (a, b) = (dir.path().join("shipped.csv"), dir.path().join("fitted.csv"));
    heading_rmse(&shipped, &input, &a);
    heading_rmse(&fitted, &input, &b);
    // 5e-3 against the shipped 5e-4 rad/s/√Hz: a larger Q, a larger steady-state P
    let (p_shipped, p_fitted) = (last_value(&a, "P.attitude[0]"), last_value(&b, "P.attitude[0]"));
    eprintln!("P.attitude[0]: {p_fitted:e} fitted, {p_shipped:e} shipped ({line})");
    assert!(p_fitted > 2.0 * p_shipped, "P {p_fitted:e} (fitted) vs {p_shipped:e} ({line})");
}

#[test]
fn the_gyro_bias_table_removes_the_drift_of_gyro_integration() {
    let dir = tempfile::tempdir().unwrap();
    let bias = Vector3::new(0.002, -0.001, 0.003);
    let rest_rec = dir.path().join("rest.csv");
    write_sim(&rest_rec, &rest(30_000, 1e-4, bias));
    let table = ok(&magyq(&["calibrate", "gyro", "--input"], &[&rest_rec]));
    // the run: 120 s of a level turn from the first sample (no static window for the filter
    // to take the bias from), the same gyro bias
    let turn = level_turn(12_000, 0.3, bias, |m| m);
    let input = dir.path().join("turn.csv");
    write_sim(&input, &turn);
    let calibrated = config_with(dir.path(), "configs/gyint.toml", "gyint_cal.toml", |b| {
        format!("{b}\n{table}")
    });
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/gyint.toml");
    let raw = heading_rmse(&shipped, &input, &dir.path().join("raw.csv"));
    let cal = heading_rmse(&calibrated, &input, &dir.path().join("cal.csv"));
    // 0.003 rad/s about the vertical for 120 s: 0.36 rad at the end, RMSE ≈ 12°
    eprintln!("gyint heading RMSE: {raw:.2}° without, {cal:.3}° with the table");
    assert!(raw > 5.0 && cal < 0.5, "heading RMSE {raw}° without, {cal}° with the table");
}

#[test]
fn the_mag_table_gives_a_level_turn_in_a_distorted_field_its_heading_back() {
    let dir = tempfile::tempdir().unwrap();
    // the fit: readings in all directions
    let mut g = Normal::new(32, Stream::Analysis);
    let turned: Vec<Row> = (0..3000)
        .map(|_| {
            let m = 44.7 * Vector3::new(g.normal(), g.normal(), g.normal()).normalize();
            let noise = 0.2 * Vector3::new(g.normal(), g.normal(), g.normal());
            Row {
                gyro: Vector3::zeros(),
                acc: Vector3::zeros(),
                mag: distort(&m) + noise,
                yaw_rad: 0.0,
            }
        })
        .collect();
    let sphere = dir.path().join("sphere.csv");
    write_sim(&sphere, &turned);
    let table = ok(&magyq(&["calibrate", "mag", "--input"], &[&sphere]));
    // the run: 60 s of a level turn at 0.5 rad/s
    let turn = level_turn(6000, 0.5, Vector3::zeros(), |m| distort(&m));
    let input = dir.path().join("turn.csv");
    write_sim(&input, &turn);
    let calibrated =
        config_with(dir.path(), "configs/mekf.toml", "mekf_cal.toml", |b| format!("{b}\n{table}"));
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/mekf.toml");
    let raw = heading_rmse(&shipped, &input, &dir.path().join("raw.csv"));
    let cal = heading_rmse(&calibrated, &input, &dir.path().join("cal.csv"));
    eprintln!("mekf heading RMSE: {raw:.2}° without, {cal:.3}° with the table");
    assert!(raw > 5.0 && cal < 1.0, "heading RMSE {raw}° without, {cal}° with the table");
}
