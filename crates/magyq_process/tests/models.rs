//! The three rate-bias process models through the engine: what `predict` writes is the pure
//! `transition`, initialisation, the recorded increment, the zero-order hold, spec checks, and
//! the Euler model through gimbal lock.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::f64::consts::FRAC_PI_2;

use common::{assert_close, dm};
use magyq_ekf::Ekf;
use magyq_geometry::{
    EulerZyx, Quat, angle_between, conj, quat_from_euler_zyx, quat_from_rotation_vector, quat_mul,
    rotation_vector_from_quat,
};
use magyq_process::{
    AttitudeProcess, EulerKinematicsSpec, InitialConditions, InitialGyroBias,
    QuaternionKinematicsSpec, RotationErrorKinematicsSpec,
};
use magyq_sensors::{Epoch, ImuSample, StaticWindow};
use magyq_spec::KeyPath;
use nalgebra::{DMatrix, Vector3};

fn models() -> Vec<Box<dyn AttitudeProcess>> {
    let p = KeyPath::root();
    vec![
        Box::new(QuaternionKinematicsSpec::default().build_model(&p).unwrap()),
        Box::new(RotationErrorKinematicsSpec::default().build_model(&p).unwrap()),
        Box::new(EulerKinematicsSpec::default().build_model(&p).unwrap()),
    ]
}

fn window(gyro: Vector3<f64>) -> StaticWindow {
    StaticWindow {
        acc_mean_b: Vector3::new(0.0, 0.0, 9.81),
        mag_mean_b_ut: Some(Vector3::new(20.0, 0.0, 40.0)),
        gyro_mean_b: gyro,
        n_samples: 100,
        duration_s: 1.0,
        from_rest: true,
    }
}

fn q0() -> Quat {
    quat_from_euler_zyx(&EulerZyx { roll_rad: 0.3, pitch_rad: -0.4, yaw_rad: 2.0 })
}

fn sample(k: i64, gyro: Option<Vector3<f64>>) -> ImuSample {
    ImuSample { t_ns: k * 10_000_000, gyro_b: gyro, acc_b: None, mag_b_ut: None }
}

fn epoch(k: u64, previous_gyro: Option<Vector3<f64>>) -> Epoch {
    Epoch {
        index: k,
        dt_s: 0.01,
        sample: sample(k as i64, None),
        previous: Some(sample(k as i64 - 1, previous_gyro)),
        ..Epoch::default()
    }
}

/// An engine initialised by `m` at q0 with the static-window bias `bias`.
fn engine(m: &mut dyn AttitudeProcess, bias: Vector3<f64>) -> Ekf {
    let mut ekf = Ekf::new(m.layout().clone(), 3);
    let n = m.layout().dx_dim();
    let mut p0 = DMatrix::zeros(n, n);
    let w = window(bias);
    m.initialise(
        &InitialConditions { q_nav_from_body: &q0(), window: &w, dt_s: 0.01 },
        ekf.x_mut(),
        &mut p0,
    );
    ekf
}

#[test]
fn layouts_name_their_blocks() {
    let names: Vec<Vec<String>> = models().iter().map(|m| m.layout().dx_names()).collect();
    assert_eq!(names[0].len(), 7);
    assert_eq!(names[1].len(), 6);
    assert_eq!(names[2].len(), 6);
    for n in &names {
        assert_eq!(n[0], "attitude[0]");
        assert_eq!(n.last().unwrap(), "gyro_bias[2]");
    }
}

#[test]
fn initialise_reads_back_the_triad_attitude_and_the_window_bias() {
    let bias = Vector3::new(0.01, -0.02, 0.003);
    for mut m in models() {
        let n = m.layout().dx_dim();
        let ekf = engine(m.as_mut(), bias);
        assert!(angle_between(&m.q_nav_from_body(ekf.x()), &q0()) < 1e-12);
        let b = &ekf.x()[ekf.x().len() - 3..];
        assert_eq!(b, bias.as_slice());
        let mut p0 = DMatrix::zeros(n, n);
        let mut x = vec![0.0; m.layout().x_dim()];
        let mut w = window(bias);
        w.from_rest = false; // a forced initialisation gives no bias information
        m.initialise(
            &InitialConditions { q_nav_from_body: &q0(), window: &w, dt_s: 0.01 },
            &mut x,
            &mut p0,
        );
        assert_eq!(&x[x.len() - 3..], &[0.0; 3]);
        let deg = std::f64::consts::PI / 180.0;
        assert!((p0[(n - 1, n - 1)] - (0.5 * deg).powi(2)).abs() < 1e-15);
        assert!(p0[(0, 0)] > 0.0);
    }
    let spec =
        QuaternionKinematicsSpec { initial_gyro_bias: InitialGyroBias::Zero, ..Default::default() };
    let mut m = spec.build_model(&KeyPath::root()).unwrap();
    let ekf = engine(&mut m, bias);
    assert_eq!(&ekf.x()[4..], &[0.0; 3]);
}

#[test]
fn predict_writes_the_transition_and_records_the_increment() {
    let gyro = Vector3::new(0.5, -1.2, 2.0);
    let bias = Vector3::new(0.01, 0.02, -0.01);
    let p = KeyPath::root();
    let qk = QuaternionKinematicsSpec::default().build_model(&p).unwrap();
    let re = RotationErrorKinematicsSpec::default().build_model(&p).unwrap();
    let eu = EulerKinematicsSpec::default().build_model(&p).unwrap();
    let check = |m: &mut dyn AttitudeProcess, x_next: &[f64], f: DMatrix<f64>, q: DMatrix<f64>| {
        // P₀ = 0 → P = Q;  P₀ = I → P = F Fᵀ + Q
        let mut ekf = engine(m, bias);
        assert!(m.propagation().is_none(), "no propagation before the first step");
        let n = m.layout().dx_dim();
        for (p0, want) in [(0.0, q.clone()), (1.0, &f * f.transpose() + &q)] {
            let mut e = ekf.clone();
            e.set_p_zero();
            if p0 > 0.0 {
                e.set_p_diagonal(0, &vec![1.0; n]);
            }
            e.predict(m, &epoch(1, Some(gyro))).unwrap();
            let got = DMatrix::from_fn(n, n, |i, j| e.p(i, j));
            assert_close(&got, &want, 1e-12, "P after predict");
            let xn: Vec<f64> = e.x().to_vec();
            let d = xn.iter().zip(x_next).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(d < 1e-12, "x {xn:?} vs {x_next:?}");
        }
        ekf.predict(m, &epoch(1, Some(gyro))).unwrap();
        let rec = m.propagation().unwrap();
        let want = quat_from_rotation_vector(&((gyro - bias) * 0.01));
        assert!(angle_between(&rec.increment, &want) < 1e-14);
        assert!(rec.gyro_quat_bias.is_none() && rec.accel_bias_decay.is_none());
        assert_eq!(rec.dt_s, 0.01);
    };
    {
        let mut m = qk.clone();
        let x0 = engine(&mut m, bias).x().to_vec();
        let s = m.transition(&nalgebra::SVector::from_column_slice(&x0), &gyro, 0.01);
        let mut xn = s.x_next.as_slice().to_vec();
        let nq = xn[..4].iter().map(|v| v * v).sum::<f64>().sqrt();
        xn[..4].iter_mut().for_each(|v| *v /= nq);
        check(&mut m, &xn, dm(&s.f), dm(&s.q));
    }
    {
        let mut m = re.clone();
        let x0 = engine(&mut m, bias).x().to_vec();
        let s = m.transition(&nalgebra::SVector::from_column_slice(&x0), &gyro, 0.01);
        check(&mut m, s.x_next.as_slice(), dm(&s.f), dm(&s.q));
    }
    {
        let mut m = eu.clone();
        let x0 = engine(&mut m, bias).x().to_vec();
        let s = m.transition(&nalgebra::SVector::from_column_slice(&x0), &gyro, 0.01);
        check(&mut m, s.x_next.as_slice(), dm(&s.f), dm(&s.q));
    }
}

#[test]
fn gyro_is_held_when_missing_and_required_at_first() {
    for mut m in models() {
        let mut ekf = engine(m.as_mut(), Vector3::zeros());
        let e = ekf.predict(m.as_mut(), &epoch(1, None)).unwrap_err();
        assert!(e.to_string().contains("no gyroscope reading"), "{e}");
        ekf.predict(m.as_mut(), &epoch(1, Some(Vector3::new(0.0, 0.0, 1.0)))).unwrap();
        let before = m.q_nav_from_body(ekf.x());
        ekf.predict(m.as_mut(), &epoch(2, None)).unwrap();
        let after = m.q_nav_from_body(ekf.x());
        assert!((angle_between(&before, &after) - 0.01).abs() < 1e-6, "held 1 rad/s for 10 ms");
        let mut bad = epoch(3, Some(Vector3::zeros()));
        bad.dt_s = 0.0;
        let e = ekf.predict(m.as_mut(), &bad).unwrap_err();
        assert!(e.to_string().contains("time step"), "{e}");
    }
}

#[test]
fn all_three_integrate_like_the_exact_quaternion() {
    // 20 s of a smooth 3-axis wobble, no updates: the quaternion models are exact, the Euler
    // model (midpoint rule) close while far from gimbal lock (|pitch| < 60° here)
    let dt = 0.01;
    let rate = |k: usize| {
        let t = k as f64 * dt;
        Vector3::new((1.3 * t).sin(), 0.6 * (0.7 * t).sin(), 0.9 * (0.5 * t).cos())
    };
    let mut truth = q0();
    let mut ms = models();
    let mut ekfs: Vec<Ekf> = ms.iter_mut().map(|m| engine(m.as_mut(), Vector3::zeros())).collect();
    for k in 1..2000 {
        let g = rate(k - 1);
        truth = quat_mul(&truth, &quat_from_rotation_vector(&(g * dt)));
        for (m, e) in ms.iter_mut().zip(ekfs.iter_mut()) {
            e.predict(m.as_mut(), &epoch(k as u64, Some(g))).unwrap();
        }
    }
    let err: Vec<f64> = ms
        .iter()
        .zip(&ekfs)
        .map(|(m, e)| angle_between(&m.q_nav_from_body(e.x()), &truth))
        .collect();
    assert!(err[0] < 1e-10 && err[1] < 1e-10, "{err:?}");
    assert!(err[2] < 1e-4, "Euler midpoint: {err:?}");
}

/// Propagates the Euler model alone along the truth `q_k` (k = 0..=n, 10 ms apart), fed the
/// exact zero-order-hold body rate log(q_k⁻¹ q_{k+1})/Ts; returns (largest |pitch| of the
/// state, largest attitude error against the truth), both in degrees, after checking that x
/// and P stay finite and θ canonical.
fn through_lock(min_cos: f64, truth: impl Fn(u64) -> Quat, n: u64, noise: f64) -> (f64, f64) {
    let dt = 0.01;
    let spec = EulerKinematicsSpec { min_cos_pitch: min_cos, ..Default::default() };
    let mut m = spec.build_model(&KeyPath::root()).unwrap();
    let mut ekf = Ekf::new(m.layout().clone(), 3);
    let mut p0 = DMatrix::zeros(6, 6);
    let w = window(Vector3::zeros());
    let q_start = truth(0);
    m.initialise(
        &InitialConditions { q_nav_from_body: &q_start, window: &w, dt_s: dt },
        ekf.x_mut(),
        &mut p0,
    );
    ekf.x_mut()[3..].fill(0.0);
    let (mut worst, mut max_pitch): (f64, f64) = (0.0, 0.0);
    let mut rng = common::Rng::new(5);
    for k in 1..=n {
        let g = rotation_vector_from_quat(&quat_mul(&conj(&truth(k - 1)), &truth(k))) / dt
            + rng.vec3(noise * 3f64.sqrt()); // uniform, std = noise
        ekf.predict(&mut m, &epoch(k, Some(g))).unwrap();
        let x = ekf.x();
        assert!(x.iter().all(|v| v.is_finite()), "{x:?}");
        assert!(x[1].abs() <= FRAC_PI_2 + 1e-12);
        assert!((0..6).all(|i| ekf.p(i, i).is_finite()));
        max_pitch = max_pitch.max(x[1].abs());
        worst = worst.max(angle_between(&m.q_nav_from_body(x), &truth(k)));
    }
    (max_pitch.to_degrees(), worst.to_degrees())
}

fn euler_path(
    roll: impl Fn(f64) -> f64,
    pitch: impl Fn(f64) -> f64,
    yaw: impl Fn(f64) -> f64,
) -> impl Fn(u64) -> Quat {
    move |k| {
        let t = k as f64 * 0.01;
        quat_from_euler_zyx(&EulerZyx { roll_rad: roll(t), pitch_rad: pitch(t), yaw_rad: yaw(t) })
    }
}

#[test]
fn euler_model_through_gimbal_lock_stays_finite() {
    // (a) pitch-up about body y exactly through +90° with zero roll: roll and yaw rates vanish
    // identically, the propagation stays exact
    for min_cos in [1e-3, 0.05] {
        let path = euler_path(|_| 0.0, |t| 1.2 + t, |_| 0.3);
        let (pitch, err) = through_lock(min_cos, path, 150, 0.0);
        println!("pure pitch, min_cos {min_cos}: max |pitch| {pitch:.3}°, worst error {err:.5}°");
        assert!(pitch > 89.9 && err < 1e-6, "{pitch} {err}");
    }
    // (b) through exactly +90° while roll and yaw change, exact rates: the midpoint rule
    // follows (the body rate itself keeps sφ ω_y + cφ ω_z → 0 at the lock)
    for min_cos in [1e-3, 0.05] {
        let path = euler_path(|t| 0.3 * t.sin(), |t| 1.2 + 0.8 * t, |t| 0.3 + 0.5 * t);
        let (pitch, err) = through_lock(min_cos, path, 150, 0.0);
        println!(
            "through the lock, exact rates, min_cos {min_cos}: max |pitch| {pitch:.3}°, worst error {err:.2}°"
        );
        assert!(pitch > 85.0 && err.is_finite());
    }
    // (b′) the same with gyro noise (σ = 0.01 rad/s per sample): near the lock the noise
    // is divided by cos θ → 0, the clamp keeps every number finite but the attitude is lost
    let path = euler_path(|t| 0.3 * t.sin(), |t| 1.2 + 0.8 * t, |t| 0.3 + 0.5 * t);
    let (pitch, err) = through_lock(1e-3, path, 150, 0.01);
    println!(
        "through the lock, noisy rates, min_cos 0.001: max |pitch| {pitch:.3}°, worst error {err:.2}°"
    );
    assert!(err.is_finite());
    // (c) passing 3° from the lock: finite, and accurate (cos θ ≥ 0.05 is never clamped)
    let path = euler_path(|t| 0.3 * t.sin(), |t| 1.2 + 0.504 * t - 0.2 * t * t, |t| 0.3 + 0.5 * t);
    let (pitch, err) = through_lock(1e-3, path, 150, 0.0);
    println!("3° from the lock, min_cos 0.001: max |pitch| {pitch:.3}°, worst error {err:.3}°");
    assert!(err < 0.5);
}

#[test]
fn bad_spec_values_fail_at_their_key() {
    let p = KeyPath::new("filter.process");
    let e = QuaternionKinematicsSpec {
        gyro_noise_rad_s_sqrt_hz: [1e-4, -1.0, 1e-4],
        ..Default::default()
    }
    .build_model(&p)
    .unwrap_err();
    assert_eq!(e.path.as_str(), "filter.process.gyro_noise_rad_s_sqrt_hz[1]");
    let e = RotationErrorKinematicsSpec { initial_attitude_std_rad: 0.0, ..Default::default() }
        .build_model(&p)
        .unwrap_err();
    assert_eq!(e.path.as_str(), "filter.process.initial_attitude_std_rad");
    let e = RotationErrorKinematicsSpec {
        gyro_bias_rw_rad_s_sqrt_s: [f64::NAN, 0.0, 0.0],
        ..Default::default()
    }
    .build_model(&p)
    .unwrap_err();
    assert_eq!(e.path.as_str(), "filter.process.gyro_bias_rw_rad_s_sqrt_s[0]");
    for bad in [0.0, -0.1, 1.5, f64::INFINITY] {
        let e = EulerKinematicsSpec { min_cos_pitch: bad, ..Default::default() }
            .build_model(&p)
            .unwrap_err();
        assert_eq!(e.path.as_str(), "filter.process.min_cos_pitch");
    }
    let e = EulerKinematicsSpec { initial_gyro_bias_std_rad_s: -1.0, ..Default::default() }
        .build_model(&p)
        .unwrap_err();
    assert_eq!(e.path.as_str(), "filter.process.initial_gyro_bias_std_rad_s");
}

#[test]
fn documented_defaults() {
    let deg = std::f64::consts::PI / 180.0;
    let q = QuaternionKinematicsSpec::default();
    assert!((q.gyro_noise_rad_s_sqrt_hz[0] - 0.00413 * deg).abs() < 1e-18);
    assert!((q.gyro_bias_rw_rad_s_sqrt_s[2] - 0.00157 * deg).abs() < 1e-18);
    assert!((q.initial_attitude_std_rad - 2.0 * deg).abs() < 1e-15);
    assert!((q.initial_gyro_bias_std_rad_s - 0.5 * deg).abs() < 1e-15);
    assert_eq!(q.initial_gyro_bias, InitialGyroBias::StaticWindow);
    assert_eq!(EulerKinematicsSpec::default().min_cos_pitch, 1e-3);
    let r = RotationErrorKinematicsSpec::default();
    assert_eq!(r.gyro_noise_rad_s_sqrt_hz, q.gyro_noise_rad_s_sqrt_hz);
}

#[test]
fn gyro_sample_current_holds_the_epochs_own_reading() {
    let spec = RotationErrorKinematicsSpec {
        gyro_sample: magyq_process::GyroSample::Current,
        ..Default::default()
    };
    let mut m = spec.build_model(&KeyPath::root()).unwrap();
    let mut ekf = engine(&mut m, Vector3::zeros());
    let mut ep = epoch(1, Some(Vector3::new(5.0, 0.0, 0.0))); // previous reading: ignored
    ep.sample.gyro_b = Some(Vector3::new(0.0, 0.0, 1.0));
    ekf.predict(&mut m, &ep).unwrap();
    let want = quat_from_rotation_vector(&Vector3::new(0.0, 0.0, 0.01));
    assert!(angle_between(&m.propagation().unwrap().increment, &want) < 1e-15);
    // an epoch without its own reading holds the last one
    let before = m.q_nav_from_body(ekf.x());
    ekf.predict(&mut m, &epoch(2, Some(Vector3::new(5.0, 0.0, 0.0)))).unwrap();
    assert!((angle_between(&before, &m.q_nav_from_body(ekf.x())) - 0.01).abs() < 1e-9);
    assert_eq!(m.held_gyro_samples(), 1);
}
