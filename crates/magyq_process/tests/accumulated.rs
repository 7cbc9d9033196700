//! `rotation_error_kinematics` with a deferred covariance: the mean of `accumulate` is the
//! mean of `predict` bit for bit, and one flush after k steps gives the P of k per-step
//! predictions up to the bias-noise cross terms the accumulator leaves out (`accumulated.rs`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use magyq_ekf::{Ekf, ProcessModel};
use magyq_geometry::{EulerZyx, quat_from_euler_zyx};
use magyq_process::{
    AttitudeProcess, InitialConditions, RotationErrorKinematicsModel, RotationErrorKinematicsSpec,
};
use magyq_sensors::{Epoch, ImuSample, StaticWindow};
use magyq_spec::KeyPath;
use nalgebra::{DMatrix, Vector3};

fn model() -> RotationErrorKinematicsModel {
    let spec = RotationErrorKinematicsSpec {
        gyro_noise_rad_s_sqrt_hz: [5e-4, 7e-4, 3e-4], // anisotropic: Γ Q Γᵀ matters
        gyro_bias_rw_rad_s_sqrt_s: [1e-5; 3],
        gyro_scale_noise_sqrt_s: 0.001,
        ..RotationErrorKinematicsSpec::default()
    };
    spec.build_model(&KeyPath::root()).unwrap()
}

/// Fast turns about a changing axis (up to ≈ 6 rad/s), as the hand-held trials have.
fn gyro(k: u64) -> Vector3<f64> {
    let t = k as f64 * 0.01;
    Vector3::new(3.0 * (1.3 * t).sin(), -2.0 + 4.0 * (0.7 * t).cos(), 5.0 * (2.1 * t).sin())
}

fn epoch(k: u64) -> Epoch {
    let sample = |k: u64| ImuSample {
        t_ns: k as i64 * 10_000_000,
        gyro_b: Some(gyro(k)),
        acc_b: None,
        mag_b_ut: None,
    };
    Epoch {
        index: k,
        dt_s: 0.01,
        sample: sample(k),
        previous: Some(sample(k - 1)),
        ..Epoch::default()
    }
}

fn engine(m: &mut RotationErrorKinematicsModel) -> Ekf {
    let mut ekf = Ekf::new(m.layout().clone(), 3);
    let w = StaticWindow {
        acc_mean_b: Vector3::new(0.0, 0.0, 9.81),
        mag_mean_b_ut: None,
        gyro_mean_b: Vector3::new(0.01, -0.02, 0.005),
        n_samples: 100,
        duration_s: 1.0,
        from_rest: true,
    };
    let q0 = quat_from_euler_zyx(&EulerZyx { roll_rad: 0.3, pitch_rad: -0.4, yaw_rad: 2.0 });
    let mut p0 = DMatrix::zeros(6, 6);
    m.initialise(
        &InitialConditions { q_nav_from_body: &q0, window: &w, dt_s: 0.01 },
        ekf.x_mut(),
        &mut p0,
    );
    for i in 0..6 {
        for j in 0..=i {
            // correlated, so that Φ's bias coupling shows in P
            let v = if i == j { p0[(i, i)] } else { 0.3 * (p0[(i, i)] * p0[(j, j)]).sqrt() };
            ekf.set_p_entry(i, j, v);
        }
    }
    ekf
}

#[test]
fn the_accumulated_propagation_equals_the_per_step_one() {
    let (mut m1, mut m2) = (model(), model());
    let (mut every, mut deferred) = (engine(&mut m1), engine(&mut m2));
    assert!(m2.accumulates());
    for k in 1..=30 {
        every.predict(&mut m1, &epoch(k)).unwrap();
        deferred.predict_deferred(&mut m2, &epoch(k)).unwrap();
        assert_eq!(every.x(), deferred.x(), "step {k}: the mean must be the same bit for bit");
        if k % 10 == 0 {
            deferred.flush(&mut m2).unwrap();
            let scale = (0..6).map(|i| every.p(i, i)).fold(0.0, f64::max);
            for i in 0..6 {
                for j in 0..6 {
                    let (a, b) = (every.p(i, j), deferred.p(i, j));
                    assert!((a - b).abs() <= 1e-9 * scale, "step {k}: P[{i},{j}] {a:e} vs {b:e}");
                }
            }
        }
    }
}

#[test]
fn initialise_forgets_the_accumulated_steps() {
    let mut m = model();
    let mut ekf = engine(&mut m);
    for k in 1..=5 {
        ekf.predict_deferred(&mut m, &epoch(k)).unwrap();
    }
    // a restart: P set anew, the pending propagation and the model's steps forgotten
    let mut restarted = engine(&mut m);
    restarted.predict_deferred(&mut m, &epoch(6)).unwrap();
    restarted.flush(&mut m).unwrap();
    let mut fresh_model = model();
    let mut fresh = engine(&mut fresh_model);
    fresh.predict_deferred(&mut fresh_model, &epoch(6)).unwrap();
    fresh.flush(&mut fresh_model).unwrap();
    for i in 0..6 {
        for j in 0..6 {
            assert_eq!(restarted.p(i, j), fresh.p(i, j), "P[{i},{j}]");
        }
    }
}
