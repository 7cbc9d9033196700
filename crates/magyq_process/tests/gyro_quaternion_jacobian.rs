//! The MAGYQ process model: F of Eq 32 against central finite differences, Qd of math §6, and
//! one propagation step against Eqs 19, 30, 31 and 28.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use magyq_ekf::Ekf;
use magyq_ekf::numdiff::jacobian_central;
use magyq_geometry::{Quat, gyro_quaternion, normalize, quat, quat_mul};
use magyq_process::{AttitudeProcess, GyroQuaternionSpec};
use magyq_sensors::{Epoch, ImuSample};
use magyq_spec::KeyPath;
use nalgebra::{DMatrix, Matrix4, Vector3};

fn model() -> magyq_process::GyroQuaternionModel {
    GyroQuaternionSpec::default().build_model(&KeyPath::root()).unwrap()
}

/// Captures what `write` puts into an n×n writer.
fn capture(n: usize, write: impl FnOnce(&mut magyq_ekf::MatWriter<'_>)) -> DMatrix<f64> {
    let layout = model().layout().clone();
    let mut ekf = Ekf::new(layout, 3);
    let mut out = DMatrix::zeros(n, n);
    ekf.predict_with("capture", |_x, f, _q| {
        write(f);
        for i in 0..n {
            for j in 0..n {
                out[(i, j)] = f.get(i, j);
            }
        }
        Ok(())
    })
    .unwrap();
    out
}

/// Eqs 29–31 and 28 with the unnormalised one-step rotation q_yg − b_qω, whose derivative the
/// paper's F is (math §11 item 4).
fn propagate(x: &[f64], q_yg: &Quat, beta: &Vector3<f64>, dt: f64) -> Vec<f64> {
    let q = quat(x[0], x[1], x[2], x[3]);
    let b = quat(x[4], x[5], x[6], x[7]);
    let q_next = quat_mul(&q, &(q_yg - b));
    let mut out = x.to_vec();
    out[..4].copy_from_slice(q_next.as_slice());
    for i in 0..3 {
        out[8 + i] = (1.0 - beta[i] * dt) * x[8 + i];
    }
    out
}

#[test]
fn transition_matches_finite_differences_at_random_states() {
    let m = model();
    let dt = 0.01;
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for trial in 0..20 {
        let q = normalize(&quat(rnd(), rnd(), rnd(), rnd())).unwrap();
        let b = quat(0.0, 1e-4 * rnd(), 1e-4 * rnd(), 1e-4 * rnd());
        let gyro = Vector3::new(3.0 * rnd(), 3.0 * rnd(), 3.0 * rnd());
        let q_yg = gyro_quaternion(&gyro, dt);
        let q_w_unnormalised = q_yg - b;
        let mut x = vec![0.0; 11];
        x[..4].copy_from_slice(q.as_slice());
        x[4..8].copy_from_slice(b.as_slice());
        x[8..].copy_from_slice(&[0.01 * rnd(), 0.02 * rnd(), -0.01 * rnd()]);
        let f = capture(11, |w| m.write_transition(&q, &q_w_unnormalised, dt, w));
        let beta = *m.beta();
        let fd = jacobian_central(
            |xs, out| out.copy_from_slice(&propagate(xs, &q_yg, &beta, dt)),
            &x,
            11,
            1e-6,
        );
        let err = (&f - &fd).abs().max();
        assert!(err < 1e-8, "trial {trial}: |F − FD| = {err:e}\nF = {f}\nFD = {fd}");
    }
}

#[test]
fn noise_is_the_spec_closed_form() {
    let spec = GyroQuaternionSpec { gyro_noise_rad_s_sqrt_hz: [2e-3; 3], ..Default::default() };
    let m = spec.build_model(&KeyPath::root()).unwrap();
    let q = normalize(&quat(0.9, 0.1, -0.2, 0.35)).unwrap();
    let dt = 0.01;
    let qd = capture(11, |w| m.write_noise(&q, dt, w));
    // equal σ on the three axes: M Σ_qω Mᵀ = σ_qω² (I − q qᵀ), σ_qω² = N² Ts / 4
    let s2 = 2e-3f64.powi(2) * dt / 4.0;
    let expected = (Matrix4::identity() - q * q.transpose()) * s2;
    for i in 0..4 {
        for j in 0..4 {
            assert!((qd[(i, j)] - expected[(i, j)]).abs() < 1e-18, "({i},{j})");
        }
    }
    assert_eq!(qd[(4, 4)], 0.0, "b_qω[0] pinned");
    let rw = spec.gyro_bias_rw_rad_s_sqrt_s[0];
    assert!((qd[(5, 5)] - (dt / 2.0).powi(2) * rw * rw * dt).abs() < 1e-24);
    let beta = 1.0 / spec.accel_bias_tau_s[2];
    let s = spec.accel_bias_std_m_s2[2];
    assert!((qd[(10, 10)] - 2.0 * beta * s * s * dt).abs() < 1e-20);
    assert!((qd.clone() - qd.transpose()).abs().max() == 0.0);
}

#[test]
fn one_step_follows_eqs_19_to_31() {
    let mut m = model();
    let layout = m.layout().clone();
    let mut ekf = Ekf::new(layout, 3);
    let q0 = normalize(&quat(0.9, 0.1, -0.2, 0.35)).unwrap();
    let b = [0.0, 2e-5, -1e-5, 3e-5];
    ekf.x_mut()[..4].copy_from_slice(q0.as_slice());
    ekf.x_mut()[4..8].copy_from_slice(&b);
    ekf.x_mut()[8] = 0.1;
    let gyro = Vector3::new(0.3, -0.5, 0.8);
    let prev = ImuSample { t_ns: 0, gyro_b: Some(gyro), ..ImuSample::default() };
    let now = ImuSample { t_ns: 10_000_000, ..ImuSample::default() };
    let epoch =
        Epoch { index: 1, dt_s: 0.01, sample: now, previous: Some(prev), ..Epoch::default() };
    ekf.predict(&mut m, &epoch).unwrap();
    let q_w = normalize(&(gyro_quaternion(&gyro, 0.01) - quat(b[0], b[1], b[2], b[3]))).unwrap();
    let expected = normalize(&quat_mul(&q0, &q_w)).unwrap();
    // testvectors.json: q_w_hat(normalised) and q ⊗ q_w_hat
    let tv_qw = quat(
        0.9999879243222063,
        0.0014799941329694457,
        -0.002489990225682727,
        0.003969984358652173,
    );
    assert!((q_w - tv_qw).norm() < 1e-12);
    for i in 0..4 {
        assert!((ekf.x()[i] - expected[i]).abs() < 1e-14);
    }
    let beta = m.beta()[0];
    assert!((ekf.x()[8] - 0.1 * (1.0 - beta * 0.01)).abs() < 1e-15);
    let rec = m.propagation().unwrap();
    assert_eq!(rec.increment, q_w);
    let decay = rec.accel_bias_decay.unwrap();
    assert_eq!(decay, m.beta() * 0.01, "βTs of Eq 28 for AGU (Eq 46)");
    let used = rec.gyro_quat_bias.unwrap();
    assert_eq!((used.bias, used.scale, rec.dt_s), (quat(b[0], b[1], b[2], b[3]), 1.0, 0.01));
    let e = ekf.predict(&mut m, &Epoch { dt_s: 0.0, ..epoch }).unwrap_err();
    assert!(e.to_string().contains("not > 0"), "{e}");
}

/// One `predict` of the model (x, F, Q as the engine receives them).
fn predict_capture(
    m: &mut magyq_process::GyroQuaternionModel,
    x0: &[f64],
    epoch: &Epoch,
) -> (Vec<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut ekf = Ekf::new(m.layout().clone(), 3);
    ekf.x_mut().copy_from_slice(x0);
    let (mut f_out, mut q_out, mut x_out) =
        (DMatrix::zeros(11, 11), DMatrix::zeros(11, 11), vec![]);
    ekf.predict_with("capture", |x, f, q| {
        use magyq_ekf::ProcessModel as _;
        m.predict(epoch, x, f, q)?;
        for i in 0..11 {
            for j in 0..11 {
                f_out[(i, j)] = f.get(i, j);
                q_out[(i, j)] = q.get(i, j);
            }
        }
        x_out = x.to_vec();
        Ok(())
    })
    .unwrap();
    (x_out, f_out, q_out)
}

/// `gyro_sample = "previous"` builds q_yg (Eq 19) from y_g(t_{k−1}), `"current"` from y_g(t_k);
/// for both the F written by `predict` is the derivative of Eqs 31 and 28 under the paper's
/// error model q_ω = q̂_ω − δb_qω (Eq 32, at the normalised q̂_ω), and Qd the closed form of
/// math §6.
#[test]
fn both_gyro_samples_propagate_their_reading_with_eq_32_and_spec_qd() {
    use magyq_process::GyroSample;
    let q0 = normalize(&quat(0.3, -0.5, 0.7, 0.4)).unwrap();
    let b = quat(0.0, 3e-5, -2e-5, 1e-5);
    let mut x0 = vec![0.0; 11];
    x0[..4].copy_from_slice(q0.as_slice());
    x0[4..8].copy_from_slice(b.as_slice());
    x0[8..].copy_from_slice(&[0.02, -0.01, 0.03]);
    let (g_prev, g_now) = (Vector3::new(2.0, -1.0, 0.5), Vector3::new(-0.4, 1.5, 2.5));
    let dt = 1.0 / 285.714;
    let sample = |t_ns, g| ImuSample { t_ns, gyro_b: Some(g), ..ImuSample::default() };
    let epoch = Epoch {
        index: 1,
        dt_s: dt,
        sample: sample(3_500_000, g_now),
        previous: Some(sample(0, g_prev)),
        ..Epoch::default()
    };
    let mut qds = Vec::new();
    for (which, used, other) in
        [(GyroSample::Previous, g_prev, g_now), (GyroSample::Current, g_now, g_prev)]
    {
        let spec = GyroQuaternionSpec { gyro_sample: which, ..Default::default() };
        let mut m = spec.build_model(&KeyPath::root()).unwrap();
        assert_eq!(m.gyro_sample(), which);
        let (x1, f, qd) = predict_capture(&mut m, &x0, &epoch);
        let q_w = normalize(&(gyro_quaternion(&used, dt) - b)).unwrap();
        let want = quat_mul(&q0, &q_w);
        assert!((quat(x1[0], x1[1], x1[2], x1[3]) - want).norm() < 1e-15, "{which:?}");
        let wrong = quat_mul(&q0, &normalize(&(gyro_quaternion(&other, dt) - b)).unwrap());
        assert!((quat(x1[0], x1[1], x1[2], x1[3]) - wrong).norm() > 1e-3, "{which:?}");
        let rec = m.propagation().unwrap();
        assert_eq!(rec.increment, q_w, "MARU/AGU see the propagated increment");
        assert_eq!(rec.gyro_quat_bias.map(|u| u.bias), Some(b));
        // F against central differences of x ↦ [q ⊗ (q̂_ω − (b − b̂)), b, (I − βTs) b_a]
        let beta = *m.beta();
        let fd = jacobian_central(
            |xs, out| {
                let db = quat(xs[4], xs[5], xs[6], xs[7]) - b;
                let q = quat(xs[0], xs[1], xs[2], xs[3]);
                out.copy_from_slice(xs);
                out[..4].copy_from_slice(quat_mul(&q, &(q_w - db)).as_slice());
                for i in 0..3 {
                    out[8 + i] = (1.0 - beta[i] * dt) * xs[8 + i];
                }
            },
            &x0,
            11,
            1e-6,
        );
        let err = (&f - &fd).abs().max();
        assert!(err < 1e-9, "{which:?}: |F − FD| = {err:e}");
        let closed = capture(11, |w| m.write_noise(&q0, dt, w));
        assert_eq!(qd, closed, "{which:?}: Qd of math §6");
        qds.push(qd);
    }
    assert_eq!(qds[0], qds[1], "Qd does not depend on which reading is held");
}

/// With `"current"` an epoch without its own gyroscope reading holds the last one (counted),
/// and the first epoch after initialisation may hold the static window's mean rate.
#[test]
fn current_gyro_sample_holds_when_the_epoch_has_none() {
    use magyq_process::{GyroSample, InitialConditions};
    use magyq_sensors::StaticWindow;
    let spec = GyroQuaternionSpec { gyro_sample: GyroSample::Current, ..Default::default() };
    let mut m = spec.build_model(&KeyPath::root()).unwrap();
    let q0 = normalize(&quat(0.9, 0.1, -0.2, 0.35)).unwrap();
    let window = StaticWindow {
        acc_mean_b: Vector3::new(0.0, 0.0, -9.81),
        mag_mean_b_ut: None,
        gyro_mean_b: Vector3::new(0.0, 0.0, 0.1),
        n_samples: 10,
        duration_s: 0.1,
        from_rest: true,
    };
    let mut x = vec![0.0; 11];
    let mut p0 = DMatrix::zeros(11, 11);
    m.initialise(
        &InitialConditions { q_nav_from_body: &q0, window: &window, dt_s: 0.01 },
        &mut x,
        &mut p0,
    );
    let no_gyro = |k: i64| Epoch {
        index: k as u64,
        dt_s: 0.01,
        sample: ImuSample { t_ns: k * 10_000_000, ..ImuSample::default() },
        previous: Some(ImuSample {
            t_ns: (k - 1) * 10_000_000,
            gyro_b: Some(Vector3::new(9.0, 9.0, 9.0)), // ignored with "current"
            ..ImuSample::default()
        }),
        ..Epoch::default()
    };
    let (x1, _, _) = predict_capture(&mut m, &x, &no_gyro(1));
    let b = quat(x[4], x[5], x[6], x[7]);
    let q_w = normalize(&(gyro_quaternion(&window.gyro_mean_b, 0.01) - b)).unwrap();
    assert!((quat(x1[0], x1[1], x1[2], x1[3]) - quat_mul(&q0, &q_w)).norm() < 1e-15);
    assert_eq!(m.held_gyro_samples(), 1);
}
