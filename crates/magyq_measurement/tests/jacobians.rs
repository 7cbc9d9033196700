//! Every H of the four models against central finite differences of the innovation w.r.t. the
//! error state, at random (also near-singular) states.
//!
//! The innovation is written as a function of the *true* state x = x̂ + δx: the measurements
//! are generated from the truth (noise-free), the model is evaluated at the estimate, and
//! ∂y/∂δx at δx = 0 must equal H.
//!
//! - QSF (Eqs 35–37): the reference is the truth's nav-frame field, h2(q)(y − b_a), with
//!   q = q̂ + δq (Quaternion kind) or q = q̂ ⊗ (1, δθ/2) (RotationError kind), b_a = b̂_a + δb_a.
//! - MARU / AGU (Eqs 40–46): the paper's unnormalised error model δq_ω = −δb_qω, i.e. the true
//!   one-step rotation is q_ω(b) = q_yg − b (Eq 20), and the estimate q̂_ω = q_yg − b̂_qω is taken
//!   *unnormalised* so the FD point is exactly the point where −h3 is evaluated. (The pipeline
//!   feeds a normalised q̂_ω; H is then the same formula evaluated there, math §11 item 4.)
//! - AGU: y_a(t) is generated with (I − βTs) b_a(t−1), and δb_a is taken at epoch t−1 (Eq 46).
//! - Multi-epoch gaps (MARU/AGU through `measure()`): the true rotation over n steps is
//!   Π (q̂_ω,i − s_i δb_qω), the decay compounds as Π (1 − β dt_i).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{assert_close, capture, config, dm, magyq_layout, unit_quat, vec3};
use magyq_ekf::numdiff::jacobian_central;
use magyq_geometry::{Quat, conj, gyro_quaternion, h2, quat_mul};
use magyq_measurement::{
    AguSpec, MaruSpec, agu_innovation, maru_innovation, qsf_acceleration_innovation,
    qsf_acceleration_innovation_rotation_error, qsf_magnetic_innovation,
    qsf_magnetic_innovation_rotation_error, qsf_residual,
};
use magyq_sensors::{Epoch, FieldState, GyroQuatBiasUsed, ImuSample, Propagation, SinceReading};
use magyq_spec::KeyPath;
use nalgebra::{DMatrix, Matrix3, Vector3};
use proptest::prelude::*;

const STEP: f64 = 1e-6;
const TOL: f64 = 1e-7;

fn q_of(s: &[f64]) -> Quat {
    Quat::new(s[0], s[1], s[2], s[3])
}

fn v_of(s: &[f64]) -> Vector3<f64> {
    Vector3::new(s[0], s[1], s[2])
}

/// q̂ ⊗ (1, δθ/2).
fn perturb_rot(q: &Quat, dtheta: &Vector3<f64>) -> Quat {
    quat_mul(q, &Quat::new(1.0, dtheta[0] / 2.0, dtheta[1] / 2.0, dtheta[2] / 2.0))
}

fn fd(f: impl FnMut(&[f64], &mut [f64]), n: usize) -> DMatrix<f64> {
    jacobian_central(f, &vec![0.0; n], 3, STEP)
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn qsf_magnetic_quaternion_kind(q in unit_quat(), y_m in vec3(60.0)) {
        let (_, h) = qsf_magnetic_innovation(&q, &y_m, &(h2(&q) * y_m));
        let num = fd(|d, out| {
            let m_ref = h2(&(q + q_of(d))) * y_m; // truth q = q̂ + δq
            out.copy_from_slice(qsf_residual(&q, &y_m, &m_ref).as_slice());
        }, 4);
        assert_close(&dm(&h), &num, TOL, "h1(q̂, y_m)");
    }

    #[test]
    fn qsf_magnetic_rotation_error_kind(q in unit_quat(), y_m in vec3(60.0)) {
        let (_, h) = qsf_magnetic_innovation_rotation_error(&q, &y_m, &Vector3::zeros());
        let num = fd(|d, out| {
            let m_ref = h2(&perturb_rot(&q, &v_of(d))) * y_m;
            out.copy_from_slice(qsf_residual(&q, &y_m, &m_ref).as_slice());
        }, 3);
        assert_close(&dm(&h), &num, TOL, "−h2(q̂)[y_m]×");
    }

    #[test]
    fn qsf_acceleration_quaternion_kind(q in unit_quat(), y_a in vec3(12.0), b in vec3(0.5)) {
        let (_, h_att, h_b) = qsf_acceleration_innovation(&q, &y_a, &b, &Vector3::zeros());
        let num = fd(|d, out| {
            let f_ref = h2(&(q + q_of(&d[..4]))) * (y_a - b - v_of(&d[4..]));
            let (y, _, _) = qsf_acceleration_innovation(&q, &y_a, &b, &f_ref);
            out.copy_from_slice(y.as_slice());
        }, 7);
        let mut h = DMatrix::zeros(3, 7);
        h.view_mut((0, 0), (3, 4)).copy_from(&h_att);
        h.view_mut((0, 4), (3, 3)).copy_from(&h_b);
        assert_close(&h, &num, TOL, "[h1(q̂, f), −h2(q̂)]");
    }

    #[test]
    fn qsf_acceleration_rotation_error_kind(q in unit_quat(), y_a in vec3(12.0), b in vec3(0.5)) {
        let (_, h_att, h_b) =
            qsf_acceleration_innovation_rotation_error(&q, &y_a, &b, &Vector3::zeros());
        let num = fd(|d, out| {
            let f_ref = h2(&perturb_rot(&q, &v_of(&d[..3]))) * (y_a - b - v_of(&d[3..]));
            let (y, _, _) = qsf_acceleration_innovation_rotation_error(&q, &y_a, &b, &f_ref);
            out.copy_from_slice(y.as_slice());
        }, 6);
        let mut h = DMatrix::zeros(3, 6);
        h.view_mut((0, 0), (3, 3)).copy_from(&h_att);
        h.view_mut((0, 3), (3, 3)).copy_from(&h_b);
        assert_close(&h, &num, TOL, "[−h2(q̂)[f]×, −h2(q̂)]");
    }

    #[test]
    fn maru_against_the_true_bias(
        w in vec3(10.0), b_hat in vec3(1e-3), y_prev in vec3(60.0), b0 in -1e-4f64..1e-4
    ) {
        let q_yg = gyro_quaternion(&w, 0.01);
        let b_hat = Quat::new(b0, b_hat[0], b_hat[1], b_hat[2]);
        let q_w_hat = q_yg - b_hat; // Eq 30, unnormalised (see the file comment)
        let (_, h) = maru_innovation(&q_w_hat, &y_prev, &Vector3::zeros());
        let num = fd(|d, out| {
            let q_w = q_yg - (b_hat + q_of(d)); // Eq 20: q_ω = q_yg − b_qω
            let y_now = h2(&conj(&q_w)) * y_prev; // Eq 39
            out.copy_from_slice(maru_innovation(&q_w_hat, &y_prev, &y_now).0.as_slice());
        }, 4);
        assert_close(&dm(&h), &num, TOL, "−h3(q̂_ω, y_m(t−1))");
    }

    #[test]
    fn agu_against_the_true_biases(
        w in vec3(10.0), bq in vec3(1e-3), y_prev in vec3(12.0), b_a in vec3(0.5),
        decay in vec3(1e-3)
    ) {
        let q_yg = gyro_quaternion(&w, 0.01);
        let b_hat = Quat::new(0.0, bq[0], bq[1], bq[2]);
        let q_w_hat = q_yg - b_hat;
        let (_, h_q, h_b) = agu_innovation(&q_w_hat, &y_prev, &Vector3::zeros(), &b_a, &decay);
        let num = fd(|d, out| {
            let q_w = q_yg - (b_hat + q_of(&d[..4]));
            let b_true = b_a + v_of(&d[4..]); // δb_a at epoch t−1
            let keep = Matrix3::identity() - Matrix3::from_diagonal(&decay); // Eq 28
            let y_now = h2(&conj(&q_w)) * (y_prev - b_true) + keep * b_true;
            let (y, _, _) = agu_innovation(&q_w_hat, &y_prev, &y_now, &b_a, &decay);
            out.copy_from_slice(y.as_slice());
        }, 7);
        let mut h = DMatrix::zeros(3, 7);
        h.view_mut((0, 0), (3, 4)).copy_from(&h_q);
        h.view_mut((0, 4), (3, 3)).copy_from(&h_b);
        assert_close(&h, &num, TOL, "[−h3(q̂_ω, y_a − b), I − βTs − h2(q̄̂_ω)]");
    }
}

/// A previous reading `n` propagation steps back: increments q̂_ω,i = normalize(q_yg,i − s_i b̂)
/// with bias scales s_i = dt_i/Ts₀ and decays β·dt_i, chained as the pipeline does.
fn gap(
    rates: &[Vector3<f64>],
    b_hat: &Quat,
    reading: Vector3<f64>,
    b_a: Vector3<f64>,
    beta: &Vector3<f64>,
) -> (SinceReading, Vec<(Quat, f64)>) {
    let state = FieldState { in_period: true, period_id: 2, ..FieldState::default() };
    let mut since = SinceReading::new(reading, 0, &state, b_a);
    let mut steps = Vec::new();
    for (i, w) in rates.iter().enumerate() {
        let s = 1.0 + 0.1 * i as f64; // jittered steps around Ts₀ = 3.5 ms
        let dt = 0.0035 * s;
        let q_w = magyq_geometry::normalize(&(gyro_quaternion(w, dt) - b_hat * s)).unwrap();
        since.push(&Propagation {
            increment: q_w,
            gyro_quat_bias: Some(GyroQuatBiasUsed { bias: *b_hat, scale: s }),
            accel_bias_decay: Some(beta * dt),
            dt_s: dt,
        });
        steps.push((q_w, s));
    }
    (since, steps)
}

/// The true rotation over the gap for a bias error δb: Π (q̂_ω,i − s_i δb) (Eq 20 per step).
fn chain(steps: &[(Quat, f64)], db: &Quat) -> Quat {
    steps.iter().fold(magyq_geometry::identity(), |acc, (q, s)| quat_mul(&acc, &(q - db * *s)))
}

fn gap_epoch(since: SinceReading, mag: Option<Vector3<f64>>, acc: Option<Vector3<f64>>) -> Epoch {
    let state = FieldState { in_period: true, period_id: 2, ..FieldState::default() };
    Epoch {
        index: 9,
        dt_s: 0.0035,
        sample: ImuSample { t_ns: 1, mag_b_ut: mag, acc_b: acc, ..ImuSample::default() },
        mag: state,
        acc: state,
        mag_since: mag.map(|_| since),
        acc_since: acc.map(|_| since),
        ..Epoch::default()
    }
}

proptest! {
    #![proptest_config(config(32))]

    /// MARU's H from `measure()` over a gap of 2–6 steps against central differences of its
    /// innovation, the field reading generated with the true rotation over the gap.
    #[test]
    fn maru_over_a_multi_epoch_gap(
        rates in proptest::collection::vec(vec3(8.0), 2..7),
        bq in vec3(2e-4), y_prev in vec3(60.0)
    ) {
        let layout = magyq_layout();
        let b_hat = Quat::new(0.0, bq[0], bq[1], bq[2]);
        let (since, steps) = gap(&rates, &b_hat, y_prev, Vector3::zeros(), &Vector3::zeros());
        let mut x = vec![0.0; 11];
        x[..4].copy_from_slice(magyq_geometry::identity().as_slice());
        x[4..8].copy_from_slice(b_hat.as_slice());
        let mut maru = MaruSpec::default().build_model(&KeyPath::root(), &layout).unwrap();
        let y_of = |maru: &mut magyq_measurement::Maru, d: &[f64]| {
            let y_now = h2(&conj(&chain(&steps, &q_of(d)))) * y_prev; // Eq 39 over the gap
            capture(maru, &layout, &x, &gap_epoch(since, Some(y_now), None)).unwrap()
        };
        let c = y_of(&mut maru, &[0.0; 4]);
        prop_assert!(c.y.amax() < 1e-9, "noise-free innovation {}", c.y);
        let num = fd(|d, out| out.copy_from_slice(y_of(&mut maru, d).y.as_slice()), 4);
        assert_close(&c.h.view((0, 4), (3, 4)).clone_owned(), &num, TOL, "−h3(Q, y_m(t_j))·J");
        prop_assert!(c.h.view((0, 4), (3, 4)).amax() > 0.0);
    }

    /// AGU's H over a gap: gyro bias columns and the accelerometer bias block with the
    /// compounded decay, δb_a taken at the previous reading (Eq 46).
    #[test]
    fn agu_over_a_multi_epoch_gap(
        rates in proptest::collection::vec(vec3(8.0), 2..7),
        bq in vec3(2e-4), y_prev in vec3(12.0), b_a in vec3(0.3)
    ) {
        let layout = magyq_layout();
        let b_hat = Quat::new(0.0, bq[0], bq[1], bq[2]);
        let beta = Vector3::new(1.0 / 18.16, 1.0 / 48.05, 1.0 / 197.2);
        let (since, steps) = gap(&rates, &b_hat, y_prev, b_a, &beta);
        let keep = Vector3::repeat(1.0) - since.accel_bias_decay;
        let mut x = vec![0.0; 11];
        x[..4].copy_from_slice(magyq_geometry::identity().as_slice());
        x[4..8].copy_from_slice(b_hat.as_slice());
        x[8..].copy_from_slice(b_a.component_mul(&keep).as_slice());
        let mut agu = AguSpec::default().build_model(&KeyPath::root(), &layout).unwrap();
        let y_of = |agu: &mut magyq_measurement::Agu, d: &[f64]| {
            let b_true = b_a + v_of(&d[4..]);
            let q = chain(&steps, &q_of(&d[..4]));
            let y_now = h2(&conj(&q)) * (y_prev - b_true) + b_true.component_mul(&keep);
            capture(agu, &layout, &x, &gap_epoch(since, None, Some(y_now))).unwrap()
        };
        let c = y_of(&mut agu, &[0.0; 7]);
        // Eq 45 subtracts b̂_a(t_j) itself, not the decayed (1 − d) b̂_a: offset −d·b̂_a (spec
        // §11 item 5)
        let offset = -since.accel_bias_decay.component_mul(&b_a);
        prop_assert!((v_of(c.y.as_slice()) - offset).amax() < 1e-9, "innovation {}", c.y);
        let num = fd(|d, out| out.copy_from_slice(y_of(&mut agu, d).y.as_slice()), 7);
        assert_close(&c.h.view((0, 4), (3, 7)).clone_owned(), &num, TOL, "[−h3(Q, f)·J, I − D − h2(Q̄)]");
    }
}

#[test]
fn qsf_innovation_is_zero_at_the_truth_and_maru_agu_at_a_noise_free_rotation() {
    let q = magyq_geometry::normalize(&Quat::new(0.9, 0.1, -0.2, 0.35)).unwrap();
    let y_m = Vector3::new(18.0, 3.0, -42.0);
    let (y, _) = qsf_magnetic_innovation(&q, &y_m, &(h2(&q) * y_m));
    assert!(y.norm() < 1e-12);
    let q_w = gyro_quaternion(&Vector3::new(0.3, -0.5, 0.8), 0.01);
    let (y, _) = maru_innovation(&q_w, &y_m, &(h2(&conj(&q_w)) * y_m));
    assert!(y.norm() < 1e-12);
    let b = Vector3::new(0.1, -0.2, 0.05);
    let y_now = h2(&conj(&q_w)) * (y_m - b) + b;
    let (y, _, _) = agu_innovation(&q_w, &y_m, &y_now, &b, &Vector3::zeros());
    assert!(y.norm() < 1e-12);
}
