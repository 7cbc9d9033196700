//! Checks every value of the spec's `testvectors.json` (copied into tests/data).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;

use magyq_geometry::{
    Quat, c_matrix, conj, gyro_quaternion, h1, h2, h3, m_matrix, normalize, quat, quat_mul, rotate,
    rotate_inv,
};
use nalgebra::{DMatrix, Matrix3, Vector3};
use serde_json::Value;

struct Vectors(Value);

impl Vectors {
    fn load() -> Self {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/testvectors.json");
        let text = std::fs::read_to_string(path).expect("read testvectors.json");
        Vectors(serde_json::from_str(&text).expect("parse testvectors.json"))
    }
    fn get(&self, key: &str) -> &Value {
        self.0.get(key).unwrap_or_else(|| panic!("missing key {key:?}"))
    }
    fn scalar(&self, key: &str) -> f64 {
        self.get(key).as_f64().unwrap()
    }
    fn vector(&self, key: &str) -> Vec<f64> {
        self.get(key).as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
    }
    fn matrix(&self, key: &str) -> DMatrix<f64> {
        let rows: Vec<Vec<f64>> = self
            .get(key)
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect())
            .collect();
        let ncols = rows[0].len();
        assert!(rows.iter().all(|r| r.len() == ncols), "{key}: ragged");
        DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j])
    }
    fn quat(&self, key: &str) -> Quat {
        Quat::from_column_slice(&self.vector(key))
    }
    fn vec3(&self, key: &str) -> Vector3<f64> {
        Vector3::from_column_slice(&self.vector(key))
    }
}

/// Relative-ish closeness: |a − b| ≤ 1e-9 · max(1, |b|) for every entry.
fn check(name: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{name}: length");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        let tol = 1e-9 * w.abs().max(1.0);
        assert!(
            (g - w).abs() <= tol,
            "{name}[{k}]: got {g:.15e}, want {w:.15e} (diff {:.3e})",
            (g - w).abs()
        );
    }
}

fn check_mat<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
    name: &str,
    got: &nalgebra::Matrix<f64, R, C, S>,
    want: &DMatrix<f64>,
) {
    assert_eq!((got.nrows(), got.ncols()), want.shape(), "{name}: shape");
    let g: Vec<f64> = got.iter().copied().collect(); // column-major both
    check(name, &g, want.as_slice());
}

fn q_w_hat(tv: &Vectors) -> Quat {
    let q_yg = gyro_quaternion(&tv.vec3("y_g"), tv.scalar("Ts"));
    normalize(&(q_yg - tv.quat("b_qw"))).unwrap()
}

#[test]
fn input_quaternion_is_the_normalised_spec_input() {
    let tv = Vectors::load();
    let q = normalize(&quat(0.9, 0.1, -0.2, 0.35)).unwrap();
    check("q", q.as_slice(), &tv.vector("q"));
}

#[test]
fn product_matrices() {
    let tv = Vectors::load();
    let q = tv.quat("q");
    check_mat("M(q)", &m_matrix(&q), &tv.matrix("M(q)"));
    check_mat("C(q)", &c_matrix(&q), &tv.matrix("C(q)"));
}

#[test]
fn rotation_matrix_and_rotations() {
    let tv = Vectors::load();
    let (q, x) = (tv.quat("q"), tv.vec3("x"));
    check_mat("h2(q)", &h2(&q), &tv.matrix("h2(q)"));
    check("rot", rotate(&q, &x).as_slice(), &tv.vector("rot(q,x)=q x q*"));
    check("rotT", rotate_inv(&q, &x).as_slice(), &tv.vector("rotT(q,x)=q* x q"));
}

#[test]
fn jacobians_h1_h3() {
    let tv = Vectors::load();
    let (q, x) = (tv.quat("q"), tv.vec3("x"));
    check_mat("h1(q,x)", &h1(&q, &x), &tv.matrix("h1(q,x)"));
    check_mat("h3(q,x)", &h3(&q, &x), &tv.matrix("h3(q,x)"));
}

#[test]
fn spec_section_10_3_rows() {
    // The first rows printed in math §10.3 (12 significant digits).
    let q = normalize(&quat(0.9, 0.1, -0.2, 0.35)).unwrap();
    let x = Vector3::new(18.0, 3.0, -42.0);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-11 * b.abs().max(1.0);
    let r2 = h2(&q).row(0).into_owned();
    let r1 = h1(&q, &x).row(0).into_owned();
    let r3 = h3(&q, &x).row(0).into_owned();
    for (g, w) in r2.iter().zip([0.669211195929, -0.681933842239, -0.295165394402]) {
        assert!(close(*g, w), "h2 row1 {g} vs {w}");
    }
    let h1_row = [47.517614251161, -27.239396704487, -68.401151724601, -26.634076777721];
    for (g, w) in r1.iter().zip(h1_row) {
        assert!(close(*g, w), "h1 row1 {g} vs {w}");
    }
    let h3_row = [17.856937839608, -27.239396704487, 84.139469820527, -15.738318095926];
    for (g, w) in r3.iter().zip(h3_row) {
        assert!(close(*g, w), "h3 row1 {g} vs {w}");
    }
}

#[test]
fn gyroscope_quaternion_and_prediction() {
    let tv = Vectors::load();
    let q_yg = gyro_quaternion(&tv.vec3("y_g"), tv.scalar("Ts"));
    check("q_yg", q_yg.as_slice(), &tv.vector("q_yg"));
    let qw = q_w_hat(&tv);
    check("q_w_hat", qw.as_slice(), &tv.vector("q_w_hat(normalised)"));
    let pred = quat_mul(&tv.quat("q"), &qw);
    check("q*q_w_hat", pred.as_slice(), &tv.vector("q (*) q_w_hat"));
}

#[test]
fn maru_and_agu_blocks() {
    let tv = Vectors::load();
    let qw = q_w_hat(&tv);
    let x = tv.vec3("x");
    check_mat("H_MARU", &(-h3(&qw, &x)), &tv.matrix("H_MARU[:,4:8] = -h3(q_w_hat, x)"));
    let beta_ts = tv.scalar("beta") * tv.scalar("Ts");
    let agu_ba = Matrix3::identity() - (Matrix3::identity() * beta_ts + h2(&conj(&qw)));
    check_mat("H_AGU b_a", &agu_ba, &tv.matrix("H_AGU[:,8:11] = I-(beta Ts I + h2(conj q_w_hat))"));
    let ya_ba = tv.vec3("y_a - b_a");
    check_mat(
        "H_AGU b_qw",
        &(-h3(&qw, &ya_ba)),
        &tv.matrix("H_AGU[:,4:8] = -h3(q_w_hat, y_a-b_a)"),
    );
}

#[test]
fn every_key_is_covered() {
    // Fails if testvectors.json gains a value that these tests do not check.
    let tv = Vectors::load();
    let keys: BTreeSet<&str> = tv.0.as_object().unwrap().keys().map(String::as_str).collect();
    let covered: BTreeSet<&str> = [
        "q",
        "x",
        "Ts",
        "beta",
        "y_g",
        "q_yg",
        "b_qw",
        "q_w_hat(normalised)",
        "M(q)",
        "C(q)",
        "h2(q)",
        "h1(q,x)",
        "h3(q,x)",
        "rot(q,x)=q x q*",
        "rotT(q,x)=q* x q",
        "q (*) q_w_hat",
        "H_MARU[:,4:8] = -h3(q_w_hat, x)",
        "H_AGU[:,8:11] = I-(beta Ts I + h2(conj q_w_hat))",
        "y_a - b_a",
        "H_AGU[:,4:8] = -h3(q_w_hat, y_a-b_a)",
    ]
    .into_iter()
    .collect();
    assert_eq!(keys, covered);
}
