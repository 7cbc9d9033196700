//! `[input.calibration]`: every reader applies ω − b, diag(k)(a − o) and S(m − h); a known
//! distortion comes back out; bad values are refused naming the key.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_io::{InputSpec, open_input_with};
use nalgebra::{Matrix3, Vector3};

const HEADER: &str = "t_s,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,\
mag_x_ut,mag_y_ut,mag_z_ut,truth_qw,truth_qx,truth_qy,truth_qz,pos_n_m,pos_e_m,pos_d_m,\
field_n_ut,field_e_ut,field_d_ut,step,phase";

fn soft_iron() -> Matrix3<f64> {
    // 20 % scale and a 10° skew, as the validation asks
    Matrix3::new(1.2, 0.17, 0.0, 0.17, 0.9, 0.05, 0.0, 0.05, 1.05)
}

/// Samples whose true field is `m_true(k)` read through hard iron h and soft iron S⁻¹.
fn distorted_record(path: &std::path::Path) -> Vec<Vector3<f64>> {
    let (h, s_inv) = (Vector3::new(45.0, -30.0, 12.0), soft_iron().try_inverse().unwrap());
    let mut text = format!(
        "# magyq-sim 0.1.0; scenario=cal; rate_hz=100; seed=1; frame=ned; north=magnetic\n{HEADER}\n"
    );
    let mut truth = Vec::new();
    for k in 0..50 {
        let a = k as f64 * 0.3;
        let m_true = Vector3::new(40.0 * a.cos(), 40.0 * a.sin(), 25.0 * (0.5 * a).cos());
        let m_raw = s_inv * m_true + h;
        truth.push(m_true);
        text += &format!(
            "{},0.011,-0.02,0.003,0.5,-0.25,-9.0,{},{},{},1,0,0,0,0,0,0,20,0,40,0,0\n",
            k as f64 * 0.01,
            m_raw[0],
            m_raw[1],
            m_raw[2]
        );
    }
    std::fs::write(path, text).unwrap();
    truth
}

fn spec(toml_text: &str) -> InputSpec {
    toml::from_str(toml_text).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_known_distortion_is_removed_by_every_reading() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.csv");
    let truth = distorted_record(&path);
    let s = soft_iron();
    let spec = spec(&format!(
        "[calibration.gyro]\nbias_rad_s = [0.001, -0.02, 0.003]\n\
         [calibration.acc]\noffset_m_s2 = [0.5, -0.25, 0.81]\nscale = [1.0, 1.0, 1.02]\n\
         [calibration.mag]\noffset_ut = [45.0, -30.0, 12.0]\n\
         soft_iron = [[{}, {}, {}], [{}, {}, {}], [{}, {}, {}]]\n",
        s[(0, 0)],
        s[(0, 1)],
        s[(0, 2)],
        s[(1, 0)],
        s[(1, 1)],
        s[(1, 2)],
        s[(2, 0)],
        s[(2, 1)],
        s[(2, 2)]
    ));
    let src = open_input_with(&path, &spec).unwrap();
    assert!(src.describe().contains("calibrated: gyro, acc, mag"), "{}", src.describe());
    let records: Vec<_> = src.map(|r| r.unwrap()).collect();
    assert_eq!(records.len(), truth.len());
    for (r, m_true) in records.iter().zip(&truth) {
        let m = r.sample.mag_b_ut.unwrap();
        assert!((m - m_true).norm() < 1e-9, "{m} vs {m_true}");
        let w = r.sample.gyro_b.unwrap();
        assert!((w - Vector3::new(0.01, 0.0, 0.0)).norm() < 1e-12, "{w}");
        let a = r.sample.acc_b.unwrap();
        assert!((a - Vector3::new(0.0, 0.0, -9.81 * 1.02)).norm() < 1e-12, "{a}");
    }
    // without the table the readings are as written
    let raw: Vec<_> =
        open_input_with(&path, &InputSpec::default()).unwrap().map(|r| r.unwrap()).collect();
    assert!((raw[0].sample.gyro_b.unwrap()[0] - 0.011).abs() < 1e-15);
}

#[test]
fn bad_calibration_values_are_refused_naming_the_key() {
    let singular = spec(
        "[calibration.mag]\noffset_ut = [0, 0, 0]\nsoft_iron = [[1, 0, 0], [0, 1, 0], [0, 0, 0]]\n",
    );
    let e = singular.validate().unwrap_err().to_string();
    assert!(e.contains("input.calibration.mag.soft_iron") && e.contains("invertible"), "{e}");
    let scale = spec("[calibration.acc]\noffset_m_s2 = [0, 0, 0]\nscale = [1, -1, 1]\n");
    let e = scale.validate().unwrap_err().to_string();
    assert!(e.contains("input.calibration.acc.scale"), "{e}");
    let unknown: Result<InputSpec, _> = toml::from_str("[calibration.gyro]\nbias = [0, 0, 0]\n");
    assert!(unknown.is_err());
}
