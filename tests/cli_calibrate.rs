//! `magyq calibrate mag` and `acc` on generated recordings of a known distortion: the printed
//! `[input.calibration]` table, read back by the readers, restores the field and gravity;
//! recordings that cannot determine a calibration are refused with the reason.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use std::path::Path;

use assert_cmd::Command;
use magyq::io::InputSpec;
use magyq::sim::rng::{Normal, Stream};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

const HEADER: &str = "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,\
mag_x_ut,mag_y_ut,mag_z_ut,truth_qw,truth_qx,truth_qy,truth_qz,pos_n_m,pos_e_m,pos_d_m,\
field_n_ut,field_e_ut,field_d_ut,step,phase";

const FIELD_UT: f64 = 50.0;

/// A magyq-sim CSV at 100 Hz of (gyro, acc, mag) rows.
fn write_sim(path: &Path, rows: &[[Vector3<f64>; 3]]) {
    let mut text = format!(
        "# magyq-sim 0.1.0; scenario=calib; rate_hz=100; seed=3; frame=ned; north=magnetic\n{HEADER}\n"
    );
    for (k, [w, a, m]) in rows.iter().enumerate() {
        text += &format!(
            "{},{},{},{},{},{},{},{},{},{},1,0,0,0,0,0,0,20,0,40,0,0\n",
            k as f64 * 0.01,
            w.x,
            w.y,
            w.z,
            a.x,
            a.y,
            a.z,
            m.x,
            m.y,
            m.z
        );
    }
    std::fs::write(path, text).unwrap();
}

/// Symmetric soft iron (scales 1.2, 0.85, 1.05 on axes turned 10°) and a hard iron, µT.
fn mag_distortion() -> (Matrix3<f64>, Vector3<f64>) {
    let q = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 1.0, 0.5)), 0.1745);
    let d = q.matrix()
        * Matrix3::from_diagonal(&Vector3::new(1.2, 0.85, 1.05))
        * q.matrix().transpose();
    (d, Vector3::new(45.0, -30.0, 50.0))
}

/// True fields (µT) and their distorted readings: `n` directions, uniform on the sphere when
/// `flat` is false, a level turn in a field of 60° inclination when true.
fn mag_record(n: usize, flat: bool) -> (Vec<Vector3<f64>>, Vec<[Vector3<f64>; 3]>) {
    let mut g = Normal::new(5, Stream::Analysis);
    let (d, h) = mag_distortion();
    let f_ned = FIELD_UT * Vector3::new(0.5, 0.0, 0.866);
    let truth: Vec<Vector3<f64>> = (0..n)
        .map(|k| {
            if flat {
                Rotation3::from_axis_angle(&Vector3::z_axis(), -(k as f64) * 0.01) * f_ned
            } else {
                FIELD_UT * Vector3::new(g.normal(), g.normal(), g.normal()).normalize()
            }
        })
        .collect();
    let rows = truth
        .iter()
        .map(|m| {
            let noise = 0.3 * Vector3::new(g.normal(), g.normal(), g.normal());
            [Vector3::zeros(), Vector3::new(0.0, 0.0, 9.81), d * m + h + noise]
        })
        .collect();
    (truth, rows)
}

/// The `[input]` table of `magyq calibrate`'s stdout, as the readers take it.
fn parse_input(stdout: &[u8]) -> InputSpec {
    #[derive(serde::Deserialize)]
    struct Doc {
        input: InputSpec,
    }
    let text = String::from_utf8_lossy(stdout);
    toml::from_str::<Doc>(&text).unwrap_or_else(|e| panic!("{e}\n{text}")).input
}

fn calibrate(args: &[&str], input: &Path) -> std::process::Output {
    Command::cargo_bin("magyq")
        .unwrap()
        .arg("calibrate")
        .args(args)
        .arg("--input")
        .arg(input)
        .output()
        .unwrap()
}

#[test]
fn mag_fit_read_back_by_the_reader_restores_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("turned.csv");
    let (truth, rows) = mag_record(3000, false);
    write_sim(&input, &rows);
    let out = calibrate(&["mag", "--field-norm-ut", "50"], &input);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    for line in
        ["Li & Griffiths", "3000 readings used", "residual RMS", "coverage:", "condition number"]
    {
        assert!(text.contains(line), "{line:?} missing:\n{text}");
    }
    let spec = parse_input(&out.stdout);
    let mag = spec.calibration.mag.clone().expect("the mag table");
    let (_, h) = mag_distortion();
    assert!((Vector3::from(mag.offset_ut) - h).norm() < 0.5, "{text}");
    // the reader applies the table: every reading back to its true field
    let source = magyq::io::open_input_with(&input, &spec).unwrap();
    let mut sq = 0.0;
    for (r, m_true) in source.zip(&truth) {
        let m = r.unwrap().sample.mag_b_ut.unwrap();
        sq += (m - m_true).norm_squared();
    }
    let rms = (sq / truth.len() as f64).sqrt();
    assert!(rms < 0.8, "RMS {rms} µT from the true field (noise 0.3 µT per axis)");
    // the JSON report
    let json_path = dir.path().join("fit.json");
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["calibrate", "mag", "--json"])
        .arg(&json_path)
        .arg("--input")
        .arg(&input)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    assert_eq!(json["field_norm_source"], "mean_radius");
    assert_eq!(json["samples_used"], 3000);
    assert!(json["coverage"]["fraction"].as_f64().unwrap() > 0.9);
    // a given F far from the readings' radius is flagged, the given one printed without it
    let warned = calibrate(&["mag", "--field-norm-ut", "80"], &input);
    assert!(String::from_utf8_lossy(&warned.stdout).contains("# WARNING"));
    assert!(!text.contains("WARNING"), "{text}");
}

#[test]
fn mag_refuses_a_flat_turn_too_few_readings_and_bad_flags() {
    let dir = tempfile::tempdir().unwrap();
    let flat = dir.path().join("flat.csv");
    write_sim(&flat, &mag_record(2000, true).1);
    let out = calibrate(&["mag"], &flat);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("of the sphere of directions") && err.contains("rotate the device"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    let few = dir.path().join("few.csv");
    write_sim(&few, &mag_record(40, false).1);
    let out = calibrate(&["mag"], &few);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("at least 50"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for bad in [["--min-coverage=1.5", "--min-coverage"], ["--field-norm-ut=-1", "--field-norm-ut"]]
    {
        let out = calibrate(&["mag", bad[0]], &few);
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(bad[1]));
    }
}

#[test]
fn mag_reads_mapped_columns_and_ignores_the_maps_own_mag_table() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("raw.csv");
    let (_, rows) = mag_record(1500, false);
    let mut text = String::from("t,mx,my,mz\n");
    for (k, [_, _, m]) in rows.iter().enumerate() {
        text += &format!("{},{},{},{}\n", k as f64 * 0.01, m.x, m.y, m.z);
    }
    std::fs::write(&input, text).unwrap();
    let map = dir.path().join("map.toml");
    std::fs::write(
        &map,
        "[input.csv]\ntime = { column = \"t\", unit = \"s\" }\n\
         mag = { columns = [\"mx\", \"my\", \"mz\"], unit = \"uT\" }\n\
         [input.calibration.mag]\noffset_ut = [1000, 0, 0]\n",
    )
    .unwrap();
    let out = Command::cargo_bin("magyq")
        .unwrap()
        .args(["calibrate", "mag", "--input-map"])
        .arg(&map)
        .arg("--input")
        .arg(&input)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("left out"), "{text}");
    let mag = parse_input(&out.stdout).calibration.mag.unwrap();
    assert!((Vector3::from(mag.offset_ut) - mag_distortion().1).norm() < 0.5, "{text}");
}

/// Raw accelerometer of offset o and scale s with `up` pointing up: diag(s)⁻¹ g up + o.
fn acc_raw(up: &Vector3<f64>) -> Vector3<f64> {
    let (o, s) = (Vector3::new(0.25, -0.4, 0.6), Vector3::new(1.02, 0.97, 1.035));
    (9.80665 * up.normalize()).component_div(&s) + o
}

/// 3 s still per orientation, 2 s turning to the next.
fn acc_record(path: &Path, ups: &[Vector3<f64>]) {
    let mut g = Normal::new(8, Stream::Analysis);
    let mut rows = Vec::new();
    for (k, up) in ups.iter().enumerate() {
        for _ in 0..300 {
            let n = |g: &mut Normal, s: f64| s * Vector3::new(g.normal(), g.normal(), g.normal());
            rows.push([
                n(&mut g, 0.003),
                acc_raw(up) + n(&mut g, 0.02),
                Vector3::new(20.0, 0.0, 40.0),
            ]);
        }
        let next = ups[(k + 1) % ups.len()];
        for i in 0..200 {
            let mid = up.lerp(&next, i as f64 / 200.0) + Vector3::new(0.2, 0.3, 0.1);
            rows.push([Vector3::new(1.2, -0.4, 0.3), acc_raw(&mid), Vector3::new(20.0, 0.0, 40.0)]);
        }
    }
    write_sim(path, &rows);
}

fn six() -> Vec<Vector3<f64>> {
    vec![Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y(), Vector3::z(), -Vector3::z()]
}

#[test]
fn acc_six_positions_read_back_give_gravity() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("six.csv");
    acc_record(&input, &six());
    let out = calibrate(&["acc"], &input);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(text.contains("6 static segments in 6 orientations"), "{text}");
    let acc = parse_input(&out.stdout).calibration.acc.unwrap();
    let o = Vector3::from(acc.offset_m_s2);
    assert!((o - Vector3::new(0.25, -0.4, 0.6)).norm() < 0.01, "{text}");
    assert!((Vector3::from(acc.scale) - Vector3::new(1.02, 0.97, 1.035)).norm() < 1e-3, "{text}");
}

#[test]
fn acc_refuses_five_orientations() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("five.csv");
    acc_record(&input, &six()[..5]);
    let out = calibrate(&["acc"], &input);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("5 distinct static orientations") && err.contains("up and down"), "{err}");
    let out = calibrate(&["acc", "--gravity-m-s2", "0"], &input);
    assert_eq!(out.status.code(), Some(2));
}
