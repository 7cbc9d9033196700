//! The robust parts `inertial_gravity`, `heading_magnetic` and `zero_rate`.
//!
//! - Jacobians through `measure()` against central finite differences of the innovation, for the
//!   three attitude parameterisations the models accept (additive quaternion, rotation error,
//!   ZYX Euler angles; the layouts of `quaternion_kinematics`, `rotation_error_kinematics` and
//!   `euler_kinematics`, rebuilt block for block: this crate cannot depend on magyq_process), and
//!   the heading direction `AttitudeSlot::yaw_direction` against a rotation about nav z.
//! - Behaviour in small synthetic scenarios (noise-free, seeded, no files): oscillating
//!   accelerations in a turning body, epoch gaps, disturbed and new magnetic fields, recovery,
//!   the innovation limit, rest detection.
//! - Spec validation at the key path.
//!
//! The low-pass filter itself is tested in `src/lowpass.rs`.
//!
//! The error state is perturbed as each parameterisation defines it (first order, unnormalised,
//! as in jacobians.rs): q = q̂ + δq, q = q̂ ⊗ (1, δθ/2), e = ê + δe; vector blocks additively.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use common::{Captured, assert_close, capture, config, magyq_layout, unit_quat, vec3};
use magyq_ekf::numdiff::jacobian_central;
use magyq_ekf::{BlockKind, Ekf, MeasurementModel, StateLayout, UpdateOutcome};
use magyq_geometry::{
    Quat, euler_zyx_from_quat, gyro_quaternion, h2, identity, normalize, quat_mul,
};
use magyq_measurement::heading_magnetic::HeadingMagnetic;
use magyq_measurement::{
    AttitudeParam, AttitudeSlot, HeadingMagneticSpec, InertialGravity, InertialGravitySpec,
    Lowpass3, MeasurementModelSpec, ZeroRate, ZeroRateSpec,
};
use magyq_sensors::{Epoch, FieldState, ImuSample, Propagation};
use magyq_spec::{KeyPath, SpecError};
use nalgebra::{DMatrix, Vector3, Vector4};
use proptest::prelude::*;

/// Sample interval, s: exact in binary, so sums of epochs are exact times.
const DT: f64 = 1.0 / 128.0;
/// Epochs per second.
const HZ: usize = 128;
const G: f64 = 9.81;
const STEP: f64 = 1e-6;
const TOL: f64 = 1e-7;

const PARAMS: [AttitudeParam; 3] =
    [AttitudeParam::Quaternion, AttitudeParam::RotationError, AttitudeParam::EulerZyx];

// ---------------------------------------------------------------------------------------------
// Layouts, states, perturbations
// ---------------------------------------------------------------------------------------------

/// attitude + gyro_bias (3): the layouts of `quaternion_kinematics`,
/// `rotation_error_kinematics` and `euler_kinematics`.
fn layout(p: AttitudeParam) -> StateLayout {
    let (kind, len) = match p {
        AttitudeParam::Quaternion => (BlockKind::Quaternion, 4),
        AttitudeParam::RotationError => (BlockKind::RotationError, 4),
        AttitudeParam::EulerZyx => (BlockKind::Vector, 3),
    };
    StateLayout::new()
        .with_block("attitude", kind, len)
        .and_then(|l| l.with_block("gyro_bias", BlockKind::Vector, 3))
        .unwrap()
}

/// The attitude slot of [`layout`].
fn slot(p: AttitudeParam) -> AttitudeSlot {
    AttitudeSlot { x_offset: 0, dx_offset: 0, param: p }
}

/// x of [`layout`]: attitude `q` (Euler: `e`, so that test points near gimbal lock are exact),
/// gyro bias `b`.
fn state_with(p: AttitudeParam, q: &Quat, e: &Vector3<f64>, b: &Vector3<f64>) -> Vec<f64> {
    let mut x = match p {
        AttitudeParam::EulerZyx => e.as_slice().to_vec(),
        _ => q.as_slice().to_vec(),
    };
    x.extend_from_slice(b.as_slice());
    x
}

/// x of [`layout`] for attitude `q` (Euler: its ZYX angles), zero gyro bias.
fn state(p: AttitudeParam, q: &Quat) -> Vec<f64> {
    let e = euler_zyx_from_quat(q);
    state_with(p, q, &Vector3::new(e.roll_rad, e.pitch_rad, e.yaw_rad), &Vector3::zeros())
}

/// x ⊕ δx to first order as each block defines its error, unnormalised.
fn perturb(layout: &StateLayout, x: &[f64], dx: &[f64]) -> Vec<f64> {
    let mut out = x.to_vec();
    for b in layout.blocks() {
        let (xo, d) = (b.x_offset, &dx[b.dx_offset..b.dx_offset + b.dx_len]);
        match b.kind {
            BlockKind::Vector | BlockKind::Quaternion => {
                for (i, v) in d.iter().enumerate() {
                    out[xo + i] += v;
                }
            }
            BlockKind::RotationError => {
                let q = Quat::from_column_slice(&x[xo..xo + 4]);
                let q = quat_mul(&q, &Quat::new(1.0, d[0] / 2.0, d[1] / 2.0, d[2] / 2.0));
                out[xo..xo + 4].copy_from_slice(q.as_slice());
            }
        }
    }
    out
}

/// The retraction the engine uses: [`perturb`], then quaternion blocks normalised.
fn retract(layout: &StateLayout, x: &[f64], dx: &[f64]) -> Vec<f64> {
    let mut out = perturb(layout, x, dx);
    for b in layout.blocks().iter().filter(|b| b.kind != BlockKind::Vector) {
        let q = normalize(&Quat::from_column_slice(&out[b.x_offset..b.x_offset + 4])).unwrap();
        out[b.x_offset..b.x_offset + 4].copy_from_slice(q.as_slice());
    }
    out
}

/// An error-state vector with the attitude columns `t·d` (first `columns` entries of `d`).
fn along(layout: &StateLayout, s: &AttitudeSlot, d: &Vector4<f64>, t: f64) -> Vec<f64> {
    let mut dx = vec![0.0; layout.dx_dim()];
    for i in 0..s.columns() {
        dx[s.dx_offset + i] = t * d[i];
    }
    dx
}

/// Rotation by `a` about the navigation frame's z axis.
fn q_z(a: f64) -> Quat {
    Quat::new((a / 2.0).cos(), 0.0, 0.0, (a / 2.0).sin())
}

/// Rotation by `a` about the navigation frame's x axis.
fn q_x(a: f64) -> Quat {
    Quat::new((a / 2.0).cos(), (a / 2.0).sin(), 0.0, 0.0)
}

fn wrap(a: f64) -> f64 {
    let w = a - TAU * (a / TAU).round();
    if w <= -PI { w + TAU } else { w }
}

/// Euler angles, a quarter of them within 1e-3 … 1e-6 rad of pitch ±90° (as euler_attitude.rs).
fn angles() -> impl Strategy<Value = Vector3<f64>> {
    let general = (-3.2f64..3.2, -1.6f64..1.6, -3.2f64..3.2);
    let near_lock = (-3.2f64..3.2, prop_oneof![Just(-1.0), Just(1.0)], 1e-6f64..1e-3, -3.2f64..3.2)
        .prop_map(|(r, s, off, y)| (r, s * (FRAC_PI_2 - off), y));
    prop_oneof![3 => general, 1 => near_lock].prop_map(|(r, p, y)| Vector3::new(r, p, y))
}

/// A detector state with the Earth's vector `reference` (nav frame) as reference.
fn earth(reference: Vector3<f64>) -> FieldState {
    FieldState {
        in_period: true,
        in_period_prev: true,
        reference_nav: Some(reference),
        earth_reference: true,
        period_id: 1,
    }
}

fn t_ns(index: u64) -> i64 {
    index as i64 * 7_812_500
}

fn dt_of(index: u64) -> f64 {
    if index == 0 { 0.0 } else { DT }
}

fn root() -> KeyPath {
    KeyPath::new("filter.updates[1]")
}

fn counter(model: &dyn MeasurementModel<Epoch>, name: &str) -> u64 {
    model.counters().into_iter().find(|(n, _)| *n == name).map(|(_, v)| v).unwrap()
}

// ---------------------------------------------------------------------------------------------
// inertial_gravity: epochs
// ---------------------------------------------------------------------------------------------

/// The specific force at rest in NED, m/s² (the Earth reference of the gravity detector).
fn g_ned() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -G)
}

/// Epoch `index` with accelerometer reading `acc` (None: no reading), the propagation's
/// one-step rotation `increment` and the Earth's gravity as the detector's reference.
fn acc_epoch(index: u64, acc: Option<Vector3<f64>>, increment: Option<Quat>) -> Epoch {
    Epoch {
        index,
        dt_s: dt_of(index),
        sample: ImuSample { t_ns: t_ns(index), acc_b: acc, ..ImuSample::default() },
        propagation: increment.map(|q| Propagation::rotation_only(q, dt_of(index))),
        acc: earth(g_ned()),
        ..Epoch::default()
    }
}

fn inertial_gravity(spec: &InertialGravitySpec, l: &StateLayout) -> InertialGravity {
    spec.build_model(&root(), l).unwrap()
}

// ---------------------------------------------------------------------------------------------
// 1. Jacobians and the heading direction
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(config(48))]

    /// Perturbing the error state along `yaw_direction` by ε is, to O(ε²), the rotation of the
    /// estimate about nav z by ε: normalize(q̂ + ε d), q̂ ⊗ (1, ε d/2), e + ε d vs q_z(ε) ⊗ q̂.
    /// (A body-axis direction, or a sign error, is off by O(ε).)
    #[test]
    fn yaw_direction_turns_the_estimate_about_nav_z(q in unit_quat(), e in angles()) {
        for p in PARAMS {
            let (l, s) = (layout(p), slot(p));
            let x = state_with(p, &q, &e, &Vector3::zeros());
            let q_hat = s.quat(&x);
            let d = s.yaw_direction(&q_hat);
            prop_assert!(d.iter().skip(s.columns()).all(|v| *v == 0.0), "{p:?}: padding {d}");
            for eps in [1e-3, -1e-3, 1e-4] {
                let turned = s.quat(&retract(&l, &x, &along(&l, &s, &d, eps)));
                let want = quat_mul(&q_z(eps), &q_hat);
                let err = (turned - want).norm().min((turned + want).norm());
                prop_assert!(err <= eps * eps, "{p:?} ε = {eps}: |Δq| = {err:e}, d = {d}");
            }
        }
    }

    /// inertial_gravity: H from `measure()` is −∂y/∂δx by central differences of the model's own
    /// residual at x̂ ⊕ δx, with f̄_b (known: identity increments and a constant reading give
    /// f̄_b = y_a) held fixed, and equals ∂(h2(q) f̄_b)/∂(attitude error) with f̄_b from
    /// `filtered_body()`; no gyro-bias columns with `gyro_bias_jacobian = false` (the bias
    /// columns: `inertial_gravity_bias_columns_against_a_rerun_with_another_bias`).
    #[test]
    fn inertial_gravity_jacobian_against_central_differences(
        q in unit_quat(), e in angles(), y_a in vec3(12.0), b in vec3(0.01)
    ) {
        prop_assume!(y_a.norm() > 1.0);
        for p in PARAMS {
            let (l, s) = (layout(p), slot(p));
            let x = state_with(p, &q, &e, &b);
            let spec = InertialGravitySpec {
                warmup_s: 0.0,
                gyro_bias_jacobian: false,
                ..Default::default()
            };
            let mut m = inertial_gravity(&spec, &l);
            for k in 0..5 {
                capture(&mut m, &l, &x, &acc_epoch(k, Some(y_a), Some(identity())));
            }
            let last = acc_epoch(5, Some(y_a), Some(identity()));
            let run = |x: &[f64]| {
                let mut c = m.clone();
                let out = capture(&mut c, &l, x, &last).expect("applies");
                (out, c.filtered_body().unwrap())
            };
            let (c, f_b) = run(&x);
            prop_assert!((f_b - y_a).norm() <= 1e-12 * y_a.norm(), "{p:?}: f̄_b {f_b} vs {y_a}");
            let num = jacobian_central(
                |d, out| {
                    let (cd, fd) = run(&perturb(&l, &x, d));
                    assert_eq!(fd, f_b, "f̄_b does not depend on the attitude error");
                    for (o, v) in out.iter_mut().zip(cd.y.iter()) {
                        *o = -v;
                    }
                },
                &vec![0.0; l.dx_dim()], 3, STEP,
            );
            assert_close(&c.h, &num, TOL, &format!("{p:?}: H vs −∂y/∂δx"));
            let def = jacobian_central(
                |d, out| {
                    let qd = s.quat(&perturb(&l, &x, d));
                    out.copy_from_slice((h2(&qd) * f_b).as_slice());
                },
                &vec![0.0; l.dx_dim()], 3, STEP,
            );
            assert_close(&c.h, &def, TOL, &format!("{p:?}: H vs ∂(h2(q) f̄_b)/∂δx"));
            prop_assert!(c.h.columns(s.columns(), 3).iter().all(|v| *v == 0.0), "{p:?}: {}", c.h);
            prop_assert!(c.h.amax() > 0.1, "{p:?}: H is not empty");
        }
    }

    /// inertial_gravity with the estimate = the truth (rotating body, increments of the truth,
    /// accelerometer scale off by ±10 %): the reference scaled to ‖f̄_b‖ makes y zero to
    /// rounding (unscaled it would be ~0.1 g); a 1° tilt error gives |y| ≈ g·1°. R = σ_d²/Δt_u.
    #[test]
    fn inertial_gravity_residual_is_zero_at_the_truth(
        q0 in unit_quat(), w in vec3(2.0), scale in 0.9f64..1.1
    ) {
        let dq = gyro_quaternion(&w, DT);
        let spec = InertialGravitySpec { warmup_s: 0.1, ..Default::default() };
        let sd2 = spec.sigma_density_m_s2_sqrt_s.powi(2);
        for p in PARAMS {
            let l = layout(p);
            let mut m = inertial_gravity(&spec, &l);
            let mut q = q0;
            let mut applied = 0;
            for k in 0..40u64 {
                if k > 0 {
                    let n = quat_mul(&q, &dq);
                    q = n / n.norm(); // as the model chains its strapdown frame
                }
                let y_a = h2(&q).transpose() * g_ned() * scale;
                let ep = acc_epoch(k, Some(y_a), Some(dq));
                let tilted = state(p, &quat_mul(&q_x(1f64.to_radians()), &q));
                let off = capture(&mut m.clone(), &l, &tilted, &ep);
                let Some(c) = capture(&mut m, &l, &state(p, &q), &ep) else { continue };
                applied += 1;
                prop_assert!(c.y.amax() < 1e-10 * G, "{p:?} epoch {k}: y = {}", c.y);
                let off = off.unwrap().y.norm();
                let want = G * scale * 1f64.to_radians();
                prop_assert!((off - want).abs() < 1e-3 * want, "{p:?}: 1° tilt gives |y| {off}");
                let dt_u = if applied == 1 { k as f64 * DT } else { DT };
                let r = DMatrix::identity(3, 3) * (sd2 / dt_u);
                assert_close(&(c.r * 1e3), &(r * 1e3), 1e-12, &format!("{p:?} R at epoch {k}"));
            }
            prop_assert_eq!(applied, 40 - 13, "{:?}: warm-up of 0.1 s = 13 epochs", p);
        }
    }

    /// heading_magnetic: H·d = 1 and H·v = 0 for v ⊥ d (H = dᵀ/(dᵀd), d = yaw_direction),
    /// y = −α for an estimate α off in heading, and the central difference of the model's ψ_m
    /// (= ψ_ref − y, and atan2(m_n,y, m_n,x) computed here) along d equals H·d.
    #[test]
    fn heading_magnetic_jacobian_is_the_heading_direction(
        q in unit_quat(), e in angles(), alpha in -2.5f64..2.5, beta in -PI..PI
    ) {
        let m_e = h2(&q_z(beta)) * Vector3::new(20.0, 0.0, 45.0);
        let spec = HeadingMagneticSpec { learn_s: 0.0, min_undisturbed_s: 0.0, ..Default::default() };
        for p in PARAMS {
            let (l, s) = (layout(p), slot(p));
            let x = state_with(p, &q, &e, &Vector3::new(1e-3, -2e-3, 3e-3));
            let q_hat = s.quat(&x);
            // the reading of a body whose true heading is α less than the estimate's
            let y_m = h2(&q_hat).transpose() * h2(&q_z(alpha)) * m_e;
            let mut m = spec.build_model(&root(), &l).unwrap();
            let first = mag_epoch(0, y_m, Vector3::zeros(), m_e);
            prop_assert!(capture(&mut m, &l, &x, &first).is_none(), "no Δt_u at the first epoch");
            let last = mag_epoch(1, y_m, Vector3::zeros(), m_e);
            let run = |x: &[f64]| capture(&mut m.clone(), &l, x, &last).expect("applies");
            let c = run(&x);
            prop_assert!((c.y[0] + alpha).abs() < 1e-9, "{p:?}: y {} for α {alpha}", c.y[0]);
            let n = s.columns();
            let mut h = Vector4::zeros();
            for i in 0..n {
                h[i] = c.h[(0, i)];
            }
            prop_assert!(c.h.columns(n, 3).iter().all(|v| *v == 0.0), "{p:?}: {}", c.h);
            let d = s.yaw_direction(&q_hat);
            prop_assert!((h.dot(&d) - 1.0).abs() < 1e-12, "{p:?}: H·d = {}", h.dot(&d));
            for i in 0..n {
                let mut v = Vector4::zeros();
                v[i] = 1.0;
                let v = v - d * (v.dot(&d) / d.norm_squared());
                prop_assert!(h.dot(&v).abs() < 1e-12, "{p:?}: H·v = {:e}", h.dot(&v));
            }
            let psi_model = |t: f64| -run(&perturb(&l, &x, &along(&l, &s, &d, t))).y[0];
            let fd = (psi_model(STEP) - psi_model(-STEP)) / (2.0 * STEP);
            prop_assert!((fd - h.dot(&d)).abs() < 1e-6, "{p:?}: ∂ψ_m/∂t via y = {fd}");
            let psi = |t: f64| {
                let m_n = h2(&s.quat(&perturb(&l, &x, &along(&l, &s, &d, t)))) * y_m;
                m_n[1].atan2(m_n[0])
            };
            let fd = wrap(psi(STEP) - psi(-STEP)) / (2.0 * STEP);
            prop_assert!((fd - h.dot(&d)).abs() < 1e-6, "{p:?}: ∂atan2/∂t = {fd}");
            let r = spec.sigma_density_rad_sqrt_s.powi(2) / DT;
            prop_assert!((c.r[(0, 0)] - r).abs() < 1e-12 * r, "{p:?}: R {}", c.r[(0, 0)]);
        }
    }
}

/// A body turning about all three axes at up to 1.5 rad/s; the true rate at epoch k.
fn tumbling_rate(k: u64) -> Vector3<f64> {
    let t = k as f64 * DT;
    Vector3::new(1.5 * (0.7 * t).sin(), 1.0 * (1.3 * t + 0.4).cos(), 0.8 * (0.5 * t).sin() + 0.3)
}

/// Runs inertial_gravity on a tumbling body at rest in translation (readings: gravity only,
/// exact) for `epochs` epochs, the propagation using the gyro bias estimate `b_hat(k)` (held
/// in x; the gyro reads the true rate). Returns the model and the last epoch's capture.
fn run_tumbling(
    p: AttitudeParam,
    spec: &InertialGravitySpec,
    epochs: u64,
    b_hat: impl Fn(u64) -> Vector3<f64>,
) -> (InertialGravity, Option<common::Captured>, Quat) {
    let l = layout(p);
    let mut m = inertial_gravity(spec, &l);
    let mut q = identity();
    let mut last = None;
    for k in 0..epochs {
        if k > 0 {
            let n = quat_mul(&q, &gyro_quaternion(&tumbling_rate(k), DT));
            q = n / n.norm();
        }
        let y_a = h2(&q).transpose() * g_ned();
        let dq = gyro_quaternion(&(tumbling_rate(k) - b_hat(k)), DT);
        let e = euler_zyx_from_quat(&q);
        let x = state_with(p, &q, &Vector3::new(e.roll_rad, e.pitch_rad, e.yaw_rad), &b_hat(k));
        last = capture(&mut m, &l, &x, &acc_epoch(k, Some(y_a), Some(dq)));
    }
    (m, last, q)
}

/// The gyro-bias columns of inertial_gravity against a rerun: propagating with a bias estimate
/// larger by ε (a bias error of −ε) changes f̄_b by −S ε, S = `bias_sensitivity()` (the
/// low-pass's lag M of the integrated rotation, turned by gravity), to 2 % (the rerun is
/// exact, S first order in a 1/128 s discretisation); and the H block is −h2(q̂) S. After 8 s
/// (past the warm-up mean) and within the warm-up.
#[test]
fn inertial_gravity_bias_columns_against_a_rerun_with_another_bias() {
    let spec = InertialGravitySpec { warmup_s: 0.0, ..Default::default() };
    let eps = 1e-5;
    for p in PARAMS {
        for epochs in [8 * HZ as u64, HZ as u64] {
            let (m0, c0, q0) = run_tumbling(p, &spec, epochs, |_| Vector3::zeros());
            let (s_b, f0) = (m0.bias_sensitivity().unwrap(), m0.filtered_body().unwrap());
            assert!(s_b.amax() > 0.5, "{p:?}: S = {s_b}");
            for j in 0..3 {
                let d = Vector3::ith(j, eps);
                let (m1, ..) = run_tumbling(p, &spec, epochs, |_| d);
                let got = m1.filtered_body().unwrap() - f0;
                let want = -(s_b * d);
                assert!(
                    (got - want).norm() <= 0.02 * want.norm(),
                    "{p:?} {epochs} epochs, axis {j}: Δf̄_b {got} vs −S ε {want}"
                );
            }
            // H's bias block: −h2(q̂) S (q̂ = the truth here), for the Euler layout through its
            // own attitude columns only
            let h_b = c0.unwrap().h.columns(slot(p).columns(), 3).into_owned();
            let want = -(h2(&q0) * s_b);
            assert!((h_b.clone() - want).amax() <= 1e-9, "{p:?}: H bias block {h_b} vs {want}");
            assert!(h_b.amax() > 0.5, "{p:?}: H bias block {h_b}");
        }
    }
}

/// When the bias estimate changes, the model re-expresses the stored history as if integrated
/// with the new estimate: a run that switches from 0 to ε at 5 s gives f̄_b within 5 % of |S ε|
/// of a run with ε throughout, right after the switch and 2 s later; without the re-basing
/// the difference right after the switch is |S ε| itself.
#[test]
fn inertial_gravity_history_follows_a_changed_bias_estimate() {
    let spec = InertialGravitySpec { warmup_s: 0.0, ..Default::default() };
    let d = Vector3::new(1e-5, -2e-5, 1.5e-5);
    let switch = 5 * HZ as u64;
    for p in PARAMS {
        for epochs in [switch + 1, switch + 2 * HZ as u64] {
            let (all, ..) = run_tumbling(p, &spec, epochs, |_| d);
            let (late, ..) =
                run_tumbling(p, &spec, epochs, |k| if k < switch { Vector3::zeros() } else { d });
            let (none, ..) = run_tumbling(p, &spec, epochs, |_| Vector3::zeros());
            let s_eps = (none.bias_sensitivity().unwrap() * d).norm();
            let diff = (late.filtered_body().unwrap() - all.filtered_body().unwrap()).norm();
            assert!(diff <= 0.05 * s_eps, "{p:?} {epochs}: |Δ| {diff:e} vs |S ε| {s_eps:e}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. inertial_gravity behaviour
// ---------------------------------------------------------------------------------------------

/// A body turning at a constant rate (increments of the truth) under gravity + a 2 Hz horizontal
/// acceleration of 3 m/s²: the raw specific force is up to atan(3/9.81) = 17° off the body-frame
/// gravity, f̄_b within 2° after 10 s. A plain body-frame low-pass of the same readings (no
/// strapdown frame) is far off: the rotation into I matters.
#[test]
fn inertial_gravity_filters_out_an_oscillating_acceleration_in_a_turning_body() {
    let w = Vector3::new(0.4, -0.3, 0.9);
    let dq = gyro_quaternion(&w, DT);
    let spec = InertialGravitySpec::default();
    for p in PARAMS {
        let l = layout(p);
        let mut m = inertial_gravity(&spec, &l);
        let mut body_lp = Lowpass3::new(spec.tau_s);
        let mut q = normalize(&Quat::new(0.9, 0.2, -0.3, 0.1)).unwrap();
        let (mut raw_max, mut filtered_max, mut body_lp_max) = (0.0f64, 0.0f64, 0.0f64);
        let mut first_update = None;
        for k in 0..=(12 * HZ as u64) {
            let t = k as f64 * DT;
            if k > 0 {
                q = normalize(&quat_mul(&q, &dq)).unwrap();
            }
            let a_n = Vector3::new(3.0 * (TAU * 2.0 * t).sin(), 0.0, 0.0);
            let y_a = h2(&q).transpose() * (g_ned() + a_n);
            let truth_b = h2(&q).transpose() * g_ned();
            let c = capture(&mut m, &l, &state(p, &q), &acc_epoch(k, Some(y_a), Some(dq)));
            let lp = body_lp.push(&y_a, dt_of(k));
            raw_max = raw_max.max(y_a.angle(&truth_b));
            if c.is_some() && first_update.is_none() {
                first_update = Some(t);
            }
            if t >= 10.0 {
                filtered_max = filtered_max.max(m.filtered_body().unwrap().angle(&truth_b));
                body_lp_max = body_lp_max.max(lp.angle(&truth_b));
                let c = c.expect("updates run after the warm-up");
                assert!(c.y.norm() < G * 2f64.to_radians(), "{p:?} t = {t}: y {}", c.y);
            }
        }
        let deg = 1f64.to_radians();
        assert!(raw_max > 10.0 * deg, "{p:?}: raw deviation {}°", raw_max / deg);
        assert!(filtered_max < 2.0 * deg, "{p:?}: f̄_b deviation {}°", filtered_max / deg);
        assert!(body_lp_max > 10.0 * deg, "{p:?}: body-frame LP {}°", body_lp_max / deg);
        assert_eq!(first_update, Some(spec.warmup_s), "{p:?}: first update after the warm-up");
    }
}

/// A skipped epoch index, or an epoch without increment, restarts the strapdown frame and the
/// low-pass: f̄_b is the raw reading again, and no update runs for `warmup_s`.
#[test]
fn an_epoch_gap_or_a_missing_increment_restarts_inertial_gravity() {
    let dq = gyro_quaternion(&Vector3::new(0.2, 0.5, -0.4), DT);
    let spec = InertialGravitySpec::default();
    let warmup = (spec.warmup_s * HZ as f64) as u64;
    assert_eq!(warmup, 128);
    for p in PARAMS {
        let l = layout(p);
        let mut m = inertial_gravity(&spec, &l);
        let mut q = normalize(&Quat::new(0.5, -0.5, 0.5, 0.5)).unwrap();
        let reading = |q: &Quat, k: u64| {
            let a_n = Vector3::new(0.0, 2.0 * (TAU * 1.5 * k as f64 * DT).sin(), 0.0);
            h2(q).transpose() * (g_ned() + a_n)
        };
        // one epoch: whether the update applied, and ‖f̄_b − y_a‖
        let step = |m: &mut InertialGravity, q: &mut Quat, index: u64, inc: Option<Quat>| {
            *q = normalize(&quat_mul(q, &dq)).unwrap();
            let y_a = reading(q, index);
            let ep = Epoch { dt_s: DT, ..acc_epoch(index, Some(y_a), inc) };
            let applied = capture(m, &l, &state(p, q), &ep).is_some();
            (applied, (m.filtered_body().unwrap() - y_a).norm())
        };
        let mut applied = Vec::new();
        let mut run = |m: &mut InertialGravity, q: &mut Quat, index: u64, inc: Option<Quat>| {
            let (a, dev) = step(m, q, index, inc);
            if a {
                applied.push(index);
            }
            dev
        };
        for k in 0..=256 {
            run(&mut m, &mut q, k, Some(dq));
        }
        assert!(run(&mut m, &mut q, 257, Some(dq)) > 0.1, "{p:?}: f̄_b is filtered");
        // index 258 skipped
        assert!(run(&mut m, &mut q, 259, Some(dq)) < 1e-12, "{p:?}: restart at the reading");
        for k in 260..600 {
            run(&mut m, &mut q, k, Some(dq));
        }
        // a consecutive epoch without an increment
        assert!(run(&mut m, &mut q, 600, None) < 1e-12, "{p:?}: restart without increment");
        for k in 601..800 {
            run(&mut m, &mut q, k, Some(dq));
        }
        let from = |i0: u64| applied.iter().copied().filter(|i| *i >= i0).collect::<Vec<_>>();
        assert_eq!(applied.first(), Some(&warmup), "{p:?}: first update after the warm-up");
        assert!(from(0).contains(&257), "{p:?}: updates before the gap");
        let after_gap: Vec<u64> = from(259).into_iter().filter(|i| *i < 600).collect();
        assert_eq!(after_gap.first(), Some(&(259 + warmup)), "{p:?}: warm-up after the gap");
        assert_eq!(after_gap.len() as u64, 600 - 259 - warmup, "{p:?}: then every epoch");
        let after = from(600);
        assert_eq!(after.first(), Some(&(600 + warmup)), "{p:?}: warm-up after no increment");
    }
}

/// Regression (found as a suspected bug, fixed). With an accelerometer at half the epoch rate (every second epoch has no
/// reading, as multi-rate input gives), the low-pass is pushed with the epoch's Δt, not the
/// time since the previous reading: its time constant (and the warm-up time) in seconds doubles.
/// A step of 1 m/s² in the horizontal acceleration should be followed alike at either rate.
#[test]
fn inertial_gravity_time_constant_does_not_depend_on_the_accelerometer_rate() {
    let l = layout(AttitudeParam::RotationError);
    let spec = InertialGravitySpec::default();
    let x = state(AttitudeParam::RotationError, &identity());
    let mut at = Vec::new();
    for every in [1u64, 2] {
        let mut m = inertial_gravity(&spec, &l);
        let value_at = |m: &InertialGravity| m.filtered_body().unwrap()[0];
        let mut out = (0.0, 0.0);
        for k in 0..=(16 * HZ as u64) {
            let t = k as f64 * DT;
            let f = g_ned() + Vector3::new(if t >= 8.0 { 1.0 } else { 0.0 }, 0.0, 0.0);
            let acc = (k % every == 0).then_some(f);
            capture(&mut m, &l, &x, &acc_epoch(k, acc, Some(identity())));
            if k == (8 + 3) * HZ as u64 {
                out.0 = value_at(&m);
            }
            if k == 16 * HZ as u64 {
                out.1 = value_at(&m);
            }
        }
        at.push(out);
    }
    let (full, half) = (at[0], at[1]);
    assert!((full.0 - half.0).abs() < 0.05, "step response at τ: {full:?} vs half rate {half:?}");
}

// ---------------------------------------------------------------------------------------------
// 2. heading_magnetic behaviour
// ---------------------------------------------------------------------------------------------

fn mag_epoch(index: u64, y_m: Vector3<f64>, gyro: Vector3<f64>, m_e: Vector3<f64>) -> Epoch {
    Epoch {
        index,
        dt_s: dt_of(index),
        sample: ImuSample {
            t_ns: t_ns(index),
            gyro_b: Some(gyro),
            mag_b_ut: Some(y_m),
            ..ImuSample::default()
        },
        mag: earth(m_e),
        ..Epoch::default()
    }
}

/// An Earth-like field in NED, µT, heading near 180° (so heading differences cross ±π): norm
/// 48.4 µT, dip 65.5°.
fn m_earth() -> Vector3<f64> {
    Vector3::new(-20.0, 1.5, 44.0)
}

/// A tilted true attitude.
fn q_body() -> Quat {
    normalize(&Quat::new(0.95, 0.1, -0.2, 0.2)).unwrap()
}

/// A heading_magnetic model on the rotation-error layout, fed epoch by epoch.
struct HeadingRun {
    model: HeadingMagnetic,
    layout: StateLayout,
    next: u64,
}

impl HeadingRun {
    fn new(spec: HeadingMagneticSpec) -> Self {
        let layout = layout(AttitudeParam::RotationError);
        Self { model: spec.build_model(&root(), &layout).unwrap(), layout, next: 0 }
    }

    /// The next epoch: true attitude `q_true`, the estimate `alpha` ahead in heading
    /// (q̂ = q_z(α) ⊗ q_true), the field `field_n` (nav frame) read by the body, gyro rate `rate`
    /// about body z; and the state x̂.
    fn epoch(
        &mut self,
        q_true: &Quat,
        alpha: f64,
        field_n: Vector3<f64>,
        rate: f64,
    ) -> (Epoch, Vec<f64>) {
        let x = state(AttitudeParam::RotationError, &quat_mul(&q_z(alpha), q_true));
        let y_m = h2(q_true).transpose() * field_n;
        let e = mag_epoch(self.next, y_m, Vector3::new(0.0, 0.0, rate), m_earth());
        self.next += 1;
        (e, x)
    }

    fn step(
        &mut self,
        q_true: &Quat,
        alpha: f64,
        field_n: Vector3<f64>,
        rate: f64,
    ) -> Option<Captured> {
        let (e, x) = self.epoch(q_true, alpha, field_n, rate);
        capture(&mut self.model, &self.layout, &x, &e)
    }

    /// `n` epochs of a still body in `field_n`; the number of updates that applied.
    fn still(&mut self, n: usize, field_n: Vector3<f64>) -> usize {
        (0..n).filter(|_| self.step(&q_body(), 0.0, field_n, 0.0).is_some()).count()
    }

    /// The learning time (5 s by default) in the Earth field, still and without heading error.
    fn learn(&mut self) {
        let n = self.still(5 * HZ + 1, m_earth());
        assert!(n >= 5 * HZ, "every reading is used while learning: {n}");
        let r = self.model.reference().expect("reference learned");
        assert!((r.norm_ut - m_earth().norm()).abs() < 1e-9, "{r:?}");
    }

    fn counter(&self, name: &str) -> u64 {
        counter(&self.model, name)
    }
}

/// (a) A field whose norm is 30 % off the reference (above or below) is rejected and counted;
/// updates resume `min_undisturbed_s` after the field is back.
#[test]
fn heading_magnetic_rejects_a_field_of_the_wrong_norm() {
    for factor in [1.3, 0.7] {
        let mut r = HeadingRun::new(HeadingMagneticSpec::default());
        r.learn();
        assert_eq!(r.counter("rejected"), 0);
        assert_eq!(r.still(HZ, m_earth() * factor), 0, "×{factor}: disturbed field used");
        assert_eq!(r.counter("rejected"), HZ as u64, "×{factor}");
        let resumed = (1..=HZ).find(|_| r.step(&q_body(), 0.0, m_earth(), 0.0).is_some());
        assert_eq!(resumed, Some(HZ / 2), "×{factor}: resumes after min_undisturbed_s = 0.5 s");
        assert_eq!(r.counter("rejected"), HZ as u64, "×{factor}");
        assert_eq!((r.counter("new_fields"), r.counter("recoveries")), (0, 0));
        let norm = r.model.reference().unwrap().norm_ut;
        assert!((norm - m_earth().norm()).abs() < 1e-9, "×{factor}: reference moved to {norm}");
    }
}

/// A field of the right norm whose dip is 20° steeper is rejected as well.
#[test]
fn heading_magnetic_rejects_a_field_of_the_wrong_dip() {
    let mut r = HeadingRun::new(HeadingMagneticSpec::default());
    r.learn();
    let m = m_earth();
    let dip = (m[2] / m.norm()).asin() + 20f64.to_radians();
    let horizontal = Vector3::new(m[0], m[1], 0.0).normalize();
    let tilted = (horizontal * dip.cos() + Vector3::z() * dip.sin()) * m.norm();
    assert_eq!(r.still(HZ, tilted), 0);
    assert_eq!(r.counter("rejected"), HZ as u64);
}

/// (b) After learning: an estimate α ahead in heading with a correct field gives y = wrap(−α)
/// (across ±π too: ψ_ref ≈ 176°); one engine update turns the estimate back towards the truth
/// about nav z only (the body-frame vertical stays put).
#[test]
fn heading_magnetic_innovation_is_the_wrapped_heading_difference() {
    let mut r = HeadingRun::new(HeadingMagneticSpec::default());
    r.learn();
    for alpha in [0.3, -0.3, 1.0, -2.0, 3.0, 3.5, -3.5] {
        let c = r.step(&q_body(), alpha, m_earth(), 0.0).expect("applies");
        assert!((c.y[0] - wrap(-alpha)).abs() < 1e-9, "α {alpha}: y {}", c.y[0]);
    }
    assert_eq!(r.counter("rejected"), 0);

    let alpha = 0.3;
    let (e, x) = r.epoch(&q_body(), alpha, m_earth(), 0.0);
    let mut ekf = Ekf::new(r.layout.clone(), 3);
    ekf.x_mut().copy_from_slice(&x);
    ekf.set_p_diagonal(0, &[0.1, 0.1, 0.1, 1e-6, 1e-6, 1e-6]);
    let rep = ekf.update(&mut r.model, &e).unwrap();
    assert_eq!(rep.outcome, UpdateOutcome::Applied);
    let (q_old, q_new) = (Quat::from_column_slice(&x[..4]), Quat::from_column_slice(&ekf.x()[..4]));
    let y_m = e.sample.mag_b_ut.unwrap();
    let heading = |q: &Quat| {
        let m_n = h2(q) * y_m;
        m_n[1].atan2(m_n[0])
    };
    let psi_ref = m_earth()[1].atan2(m_earth()[0]);
    let after = wrap(heading(&q_new) - psi_ref);
    // P = 0.1, R = σ²/Δt = 0.32: K ≈ 0.24, the error shrinks to ≈ 0.23
    assert!(after > 0.15 && after < 0.28, "heading error 0.3 → {after}");
    let up = |q: &Quat| h2(q).transpose() * Vector3::z();
    assert!((up(&q_new) - up(&q_old)).norm() < 1e-12, "tilt changed");
}

/// (c) A new homogeneous field (norm +30 %) becomes the reference after `new_field_s` (20 s)
/// of turning at ≥ 20°/s (30°/s here), counted in `new_fields`; not while the gyro is still
/// (25 s, below `max_rejection_s` = 60 s), nor while turning slower than 20°/s.
#[test]
fn heading_magnetic_accepts_a_new_field_seen_while_turning() {
    let spec = HeadingMagneticSpec::default();
    assert_eq!((spec.new_field_s, spec.max_rejection_s), (20.0, 60.0));
    let new_field = m_earth() * 1.3;
    for rate_deg in [30.0, 0.0, 15.0] {
        let rate = f64::to_radians(rate_deg);
        let mut r = HeadingRun::new(spec.clone());
        r.learn();
        let mut accepted_at = None;
        for j in 1..=(25 * HZ) {
            let q = quat_mul(&q_z(rate * j as f64 * DT), &q_body());
            let c = r.step(&q, 0.0, new_field, rate);
            if c.is_some() && accepted_at.is_none() {
                accepted_at = Some(j as f64 * DT);
            }
            if accepted_at.is_some() {
                assert!(c.is_some(), "{rate_deg}°/s: the new field stays accepted");
            }
        }
        if rate_deg >= 20.0 {
            let t = accepted_at.expect("new field accepted");
            assert!((20.0..=20.0 + 2.0 * DT).contains(&t), "{rate_deg}°/s: accepted after {t} s");
            assert_eq!(r.counter("new_fields"), 1);
            assert_eq!(r.counter("rejected"), (t / DT) as u64 - 1);
            let norm = r.model.reference().unwrap().norm_ut;
            assert!((norm / new_field.norm() - 1.0).abs() < 0.01, "reference norm {norm}");
        } else {
            assert_eq!(accepted_at, None, "{rate_deg}°/s: new field accepted");
            assert_eq!(r.counter("new_fields"), 0);
            assert_eq!(r.counter("rejected"), 25 * HZ as u64);
        }
        assert_eq!(r.counter("recoveries"), 0);
    }
}

/// The field `field_n` turned by `angle` about nav z (same norm and dip, another heading).
fn turned(field_n: Vector3<f64>, angle: f64) -> Vector3<f64> {
    h2(&q_z(angle)) * field_n
}

/// Turns at 30°/s through a new field (norm +30 %) whose heading relative to the Earth field's
/// is `offset(t)`, for 25 s; when the new field was accepted, s.
fn accepted_new_field(spec: &HeadingMagneticSpec, offset: impl Fn(f64) -> f64) -> Option<f64> {
    let rate = 30f64.to_radians();
    let mut r = HeadingRun::new(spec.clone());
    r.learn();
    let accepted = (1..=(25 * HZ)).find_map(|j| {
        let t = j as f64 * DT;
        let q = quat_mul(&q_z(rate * t), &q_body());
        r.step(&q, 0.0, turned(m_earth() * 1.3, offset(t)), rate).map(|_| t)
    });
    assert_eq!(r.counter("new_fields"), u64::from(accepted.is_some()));
    accepted
}

/// (d) Consistency with the gyro: a new field whose heading wanders (±40° over 8 s, as when
/// walking through a field that varies in space) keeps norm and dip, so without
/// `new_field_heading_tolerance_rad` it is accepted after 20 s; with a 20° tolerance it never
/// is, while a homogeneous one (constant heading offset) still is. With
/// `new_field_max_innovation_rad` = 30°, a homogeneous field turned 60° against the Earth's is
/// not accepted (it would turn the heading by 60°), one turned 20° is.
#[test]
fn heading_magnetic_new_field_must_keep_its_heading() {
    let wander = |t: f64| 0.7 * (TAU * t / 8.0).sin();
    let constant = |a: f64| move |_t: f64| a;
    let in_time = |t: Option<f64>| t.is_some_and(|t| (20.0..=20.0 + 2.0 * DT).contains(&t));
    let default = HeadingMagneticSpec::default();
    assert!(in_time(accepted_new_field(&default, wander)), "no test: accepted at 20 s");
    let tolerant = HeadingMagneticSpec {
        new_field_heading_tolerance_rad: 20f64.to_radians(),
        ..HeadingMagneticSpec::default()
    };
    assert_eq!(accepted_new_field(&tolerant, wander), None, "a wandering heading was accepted");
    assert!(in_time(accepted_new_field(&tolerant, constant(1.05))), "homogeneous field refused");
    let bounded = HeadingMagneticSpec {
        new_field_max_innovation_rad: 30f64.to_radians(),
        ..HeadingMagneticSpec::default()
    };
    assert_eq!(accepted_new_field(&bounded, constant(1.05)), None, "60° offset accepted");
    assert!(in_time(accepted_new_field(&bounded, constant(0.35))), "20° offset refused");
    assert!(in_time(accepted_new_field(&bounded, constant(-0.35))), "−20° offset refused");
}

/// Regression (found as a suspected bug, fixed). A field that drifts gradually (norm +30 % over 2 s, then held) while the
/// sensor turns is accepted as a "new homogeneous field" right away: the candidate tracks the
/// drift (0.5 s running mean within the 10 % tolerance), so it never restarts, and `candidate_s`
/// already holds the turning time spent in the *Earth* field before the drift. The documented
/// rule is that the new field must stay consistent for `new_field_s` (20 s).
#[test]
fn heading_magnetic_does_not_accept_a_drifting_field_before_new_field_s() {
    let rate = 30f64.to_radians();
    let mut r = HeadingRun::new(HeadingMagneticSpec::default());
    r.learn();
    let mut j = 0usize;
    let mut turn = |r: &mut HeadingRun, field: Vector3<f64>| {
        j += 1;
        let q = quat_mul(&q_z(rate * j as f64 * DT), &q_body());
        r.step(&q, 0.0, field, rate).is_some()
    };
    // 25 s of turning in the Earth field: every reading used
    assert!((0..25 * HZ).all(|_| turn(&mut r, m_earth())));
    // 2 s ramp to +30 %, then 5 s held: 7 s < new_field_s
    let (mut used, mut first) = (0, None);
    for i in 1..=(7 * HZ) {
        let f = 1.0 + 0.3 * (i as f64 / (2 * HZ) as f64).min(1.0);
        used += usize::from(turn(&mut r, m_earth() * f));
        if r.counter("new_fields") > 0 && first.is_none() {
            first = Some((i as f64 * DT, f));
        }
    }
    assert_eq!(
        r.counter("new_fields"),
        0,
        "new field(s) accepted within 7 s, the first {first:?} (s into the drift, norm factor); \
         {used} of {} drifting readings used",
        7 * HZ
    );
}

/// (d) After `max_rejection_s` of continuous rejection the current field becomes the reference
/// (counted in `recoveries`), and the following readings are used.
#[test]
fn heading_magnetic_recovers_after_max_rejection_s() {
    let spec = HeadingMagneticSpec { max_rejection_s: 3.0, ..Default::default() };
    let mut r = HeadingRun::new(spec);
    r.learn();
    let disturbed = m_earth() * 1.3;
    let recovered = (1..=(5 * HZ)).find(|_| r.step(&q_body(), 0.0, disturbed, 0.0).is_some());
    assert_eq!(recovered, Some(3 * HZ), "recovery after 3 s of rejection");
    assert_eq!(r.counter("recoveries"), 1);
    assert_eq!(r.counter("rejected"), 3 * HZ as u64 - 1);
    assert_eq!(r.counter("new_fields"), 0);
    assert_eq!(r.still(HZ, disturbed), HZ, "the recovered field is used");
    let norm = r.model.reference().unwrap().norm_ut;
    assert!((norm / disturbed.norm() - 1.0).abs() < 1e-6, "reference norm {norm}");
}

/// Regression (found on the tyrex phones, fixed): the disturbance timers counted epochs with
/// a reading, so with the magnetometer at half the epoch rate every time (learning, rejection,
/// recovery) took twice as long. Readings every other epoch: the recovery comes after 3 s of
/// time, not after 3 s worth of readings.
#[test]
fn heading_magnetic_timers_run_in_time_when_readings_are_slower_than_epochs() {
    let spec = HeadingMagneticSpec { max_rejection_s: 3.0, ..Default::default() };
    let mut r = HeadingRun::new(spec);
    let mut used = 0;
    for k in 0..(5 * HZ + 2) {
        let (mut e, x) = r.epoch(&q_body(), 0.0, m_earth(), 0.0);
        if k % 2 == 1 {
            e.sample.mag_b_ut = None;
        }
        used += usize::from(capture(&mut r.model, &r.layout, &x, &e).is_some());
    }
    assert!(r.model.reference().is_some(), "learned within 5 s of time");
    assert!(used >= 5 * HZ / 2, "readings used while learning: {used}");
    let disturbed = m_earth() * 1.3;
    let mut recovered = None;
    for k in 0..(8 * HZ) {
        let (mut e, x) = r.epoch(&q_body(), 0.0, disturbed, 0.0);
        if k % 2 == 1 {
            e.sample.mag_b_ut = None;
        }
        if capture(&mut r.model, &r.layout, &x, &e).is_some() {
            recovered = Some(k);
            break;
        }
    }
    let k = recovered.expect("recovers");
    assert!((3 * HZ - 2..=3 * HZ).contains(&k), "recovery at epoch {k}, expected ≈ {}", 3 * HZ);
    assert_eq!(r.counter("recoveries"), 1);
}

/// `shape_tau_s`: a field whose norm flickers across the tolerance at every reading (1.0 and
/// 1.16 × the reference, mean 1.08) is rejected at every other reading without the low-pass,
/// so `min_undisturbed_s` is never reached and only the first reading after learning is used;
/// with τ = 0.2 s its low-passed norm stays ≈ 8 % off and nearly every reading is used.
#[test]
fn heading_magnetic_shape_low_pass_smooths_a_flickering_norm() {
    for (tau, expect_used) in [(0.0, false), (0.2, true)] {
        let mut r = HeadingRun::new(HeadingMagneticSpec { shape_tau_s: tau, ..Default::default() });
        r.learn();
        let used = (0..(2 * HZ))
            .filter(|k| {
                let f = if k % 2 == 0 { 1.0 } else { 1.16 };
                r.step(&q_body(), 0.0, m_earth() * f, 0.0).is_some()
            })
            .count();
        if expect_used {
            assert!(used >= 2 * HZ - HZ / 2, "τ = {tau}: {used} of {} used", 2 * HZ);
        } else {
            assert!(used <= 1, "τ = {tau}: {used} used (only the first, right after learning)");
        }
    }
}

/// `disturbed_r_factor`: right after learning the rejection count is full, so a disturbed
/// field is used at once with R × factor (counted in `reduced` and `rejected`), never as the
/// new reference; after the field has been accepted for max_rejection_s / 2 the count is
/// empty and a disturbance is rejected again until it lasts max_rejection_s.
#[test]
fn heading_magnetic_disturbed_r_factor_uses_long_disturbances_with_a_larger_r() {
    let spec =
        HeadingMagneticSpec { max_rejection_s: 2.0, disturbed_r_factor: 4.0, ..Default::default() };
    let sd2 = spec.sigma_density_rad_sqrt_s.powi(2);
    let mut r = HeadingRun::new(spec);
    r.learn();
    let disturbed = m_earth() * 1.3;
    let c = r.step(&q_body(), 0.0, disturbed, 0.0).expect("used at once after learning");
    assert!((c.r[(0, 0)] / (4.0 * sd2 / DT) - 1.0).abs() < 1e-9, "R × 4: {:e}", c.r[(0, 0)]);
    assert_eq!((r.counter("reduced"), r.counter("rejected")), (1, 1));
    let norm = r.model.reference().unwrap().norm_ut;
    assert!((norm - m_earth().norm()).abs() < 1e-9, "the reference stays: {norm}");
    // 1 s accepted (used after min_undisturbed_s = 0.5 s) empties the 2 s count (−2Δt per
    // reading) ...
    assert_eq!(r.still(HZ, m_earth()), HZ / 2 + 1);
    // ... so the next disturbance is rejected for 2 s, then used with R × 4
    let first = (1..=(3 * HZ)).find(|_| r.step(&q_body(), 0.0, disturbed, 0.0).is_some());
    assert_eq!(first, Some(2 * HZ + 1), "used after max_rejection_s");
    assert_eq!(r.counter("recoveries"), 0, "no recovery to the disturbed field");
}

/// Regression (found as a suspected bug, fixed). R = σ_d²/Δt_u where Δt_u includes the time the readings were rejected as
/// disturbed: the first update after a 3 s disturbance has R = σ_d²/3.5 s, the weight of 448
/// readings, from a single reading 0.5 s after the disturbance. (Readings skipped for a large
/// innovation do reset Δt_u.) Expected: no credit for rejected time, R ≥ σ_d²/(min_undisturbed_s
/// + 2 Δt).
#[test]
fn heading_magnetic_r_after_a_disturbance_gets_no_credit_for_rejected_time() {
    let spec = HeadingMagneticSpec::default();
    let sd2 = spec.sigma_density_rad_sqrt_s.powi(2);
    let floor = sd2 / (spec.min_undisturbed_s + 2.0 * DT);
    let mut r = HeadingRun::new(spec);
    r.learn();
    assert_eq!(r.still(3 * HZ, m_earth() * 1.3), 0);
    let c = (0..HZ).find_map(|_| r.step(&q_body(), 0.0, m_earth(), 0.0)).expect("resumes");
    assert!(c.r[(0, 0)] >= floor, "R {:e} < {floor:e} (σ²/Δt = {:e})", c.r[(0, 0)], sd2 / DT);
}

/// (e) `max_innovation_rad`: an innovation above it is skipped (counted), a small one resets the
/// persistence timer, and a large innovation that persists for `innovation_recovery_s` is used.
#[test]
fn heading_magnetic_innovation_limit_and_its_recovery() {
    let spec = HeadingMagneticSpec {
        max_innovation_rad: 0.2,
        innovation_recovery_s: 1.0,
        ..Default::default()
    };
    let sd2 = spec.sigma_density_rad_sqrt_s.powi(2);
    let mut r = HeadingRun::new(spec);
    r.learn();
    let q = q_body();
    assert!((0..10).all(|_| r.step(&q, 0.1, m_earth(), 0.0).is_some()), "small innovations");
    assert!(r.step(&q, 0.5, m_earth(), 0.0).is_none(), "one large innovation is skipped");
    assert_eq!(r.counter("large_innovations"), 1);
    let c = r.step(&q, 0.0, m_earth(), 0.0).expect("a small one is used");
    assert!(c.y[0].abs() < 1e-9);
    let used = (1..=(2 * HZ)).find(|_| r.step(&q, 0.5, m_earth(), 0.0).is_some());
    assert_eq!(used, Some(HZ), "used once it persisted 1 s");
    assert_eq!(r.counter("large_innovations"), 1 + HZ as u64 - 1);
    let c = r.step(&q, 0.5, m_earth(), 0.0).expect("and from then on");
    assert!((c.y[0] + 0.5).abs() < 1e-9, "y {}", c.y[0]);
    assert!((c.r[(0, 0)] - sd2 / DT).abs() < 1e-12 * sd2 / DT, "skipped readings reset Δt_u");
    assert_eq!((r.counter("rejected"), r.counter("recoveries")), (0, 0));
}

// ---------------------------------------------------------------------------------------------
// 3. zero_rate behaviour
// ---------------------------------------------------------------------------------------------

fn imu_epoch(index: u64, gyro: Vector3<f64>, acc: Vector3<f64>) -> Epoch {
    Epoch {
        index,
        dt_s: dt_of(index),
        sample: ImuSample {
            t_ns: t_ns(index),
            gyro_b: Some(gyro),
            acc_b: Some(acc),
            ..ImuSample::default()
        },
        ..Epoch::default()
    }
}

/// Constant gyro bias b of [`at_rest`], rad/s (‖b‖ = 1.3°/s).
fn bias() -> Vector3<f64> {
    Vector3::new(0.01, -0.02, 0.005)
}

/// Readings at rest at epoch k: gyro b + a 0.1°/s wiggle at 3–7 Hz, accelerometer gravity + a
/// 0.02 m/s² wiggle.
fn at_rest(k: u64) -> (Vector3<f64>, Vector3<f64>) {
    let t = k as f64 * DT;
    let wiggle = Vector3::new((TAU * 3.1 * t).sin(), (TAU * 5.3 * t).cos(), (TAU * 7.0 * t).sin());
    (bias() + wiggle * 0.002, Vector3::new(0.1, -0.2, -9.8) + wiggle * 0.02)
}

fn zero_rate(l: &StateLayout) -> ZeroRate {
    ZeroRateSpec::default().build_model(&root(), l).unwrap()
}

/// At rest with a constant gyro bias b: no update for `min_rest_s` (1.5 s = 192 epochs), then
/// y = LP(y_g) − b̂ (the same low-pass run here) ≈ b − b̂, H = I on the `gyro_bias` columns
/// only, R = σ_d²/Δt_u I (Δt_u = 1.5 s at the first update, Δt after). An engine update moves
/// b̂ towards b.
#[test]
fn zero_rate_at_rest_measures_the_gyro_bias() {
    let spec = ZeroRateSpec::default();
    let sd2 = spec.sigma_density_rad_s_sqrt_s.powi(2);
    let b_hat = Vector3::new(0.008, -0.015, 0.0);
    for p in PARAMS {
        let l = layout(p);
        let bias_block = l.block("gyro_bias").unwrap().clone();
        let mut x = state(p, &q_body());
        x[bias_block.x_offset..bias_block.x_offset + 3].copy_from_slice(b_hat.as_slice());
        let mut m = zero_rate(&l);
        let mut lp = Lowpass3::new(spec.tau_s);
        let mut first = None;
        for k in 0..=(3 * HZ as u64) {
            let (g, a) = at_rest(k);
            let e = imu_epoch(k, g, a);
            let c = capture(&mut m, &l, &x, &e);
            let g_lp = lp.push(&g, e.dt_s);
            let Some(c) = c else {
                assert!(first.is_none(), "{p:?}: rest lost at {k}");
                continue;
            };
            first.get_or_insert(k);
            let y = Vector3::new(c.y[0], c.y[1], c.y[2]);
            assert_eq!(y, g_lp - b_hat, "{p:?} epoch {k}: y = LP(y_g) − b̂");
            assert!((y - (bias() - b_hat)).amax() < 3e-4, "{p:?} epoch {k}: y {y}");
            let mut h = DMatrix::zeros(3, l.dx_dim());
            h.view_mut((0, bias_block.dx_offset), (3, 3)).fill_with_identity();
            assert_eq!(c.h, h, "{p:?}");
            let dt_u = if first == Some(k) { 1.5 } else { DT };
            let r = DMatrix::identity(3, 3) * (sd2 / dt_u);
            assert_close(&(c.r / sd2), &(r / sd2), 1e-12, &format!("{p:?} R at {k}"));
        }
        assert_eq!(first, Some(192), "{p:?}: first update after min_rest_s");

        let (g, a) = at_rest(3 * HZ as u64 + 1);
        let mut ekf = Ekf::new(l.clone(), 3);
        ekf.x_mut().copy_from_slice(&x);
        ekf.set_p_diagonal(bias_block.dx_offset, &[1e-4; 3]);
        let rep = ekf.update(&mut m, &imu_epoch(3 * HZ as u64 + 1, g, a)).unwrap();
        assert_eq!(rep.outcome, UpdateOutcome::Applied);
        let b_new = Vector3::from_column_slice(&ekf.x()[bias_block.x_offset..][..3]);
        assert!((b_new - bias()).norm() < 0.1 * (b_hat - bias()).norm(), "{p:?}: b̂ {b_new}");
    }
}

/// Regression (found on the iPhone 4S, accelerometer at 90 Hz on a 100 Hz grid): an epoch
/// without an accelerometer reading ended the rest period, so a slower accelerometer never
/// rested. Now the last reading's verdict holds for up to `tau_s`: with the accelerometer in two
/// epochs of three, rest is found after `min_rest_s` as at full rate; without any accelerometer
/// reading for longer than `tau_s` it is not.
#[test]
fn zero_rate_rests_with_an_accelerometer_slower_than_the_epochs() {
    let l = layout(AttitudeParam::RotationError);
    let x = state(AttitudeParam::RotationError, &q_body());
    let mut m = zero_rate(&l);
    let first = (0..(3 * HZ as u64)).find(|&k| {
        let (g, a) = at_rest(k);
        let mut e = imu_epoch(k, g, a);
        if k % 3 == 2 {
            e.sample.acc_b = None;
        }
        capture(&mut m, &l, &x, &e).is_some()
    });
    assert_eq!(first, Some(192), "first update after min_rest_s");
    let mut m = zero_rate(&l);
    let used = (0..(3 * HZ as u64)).filter(|&k| {
        let (g, a) = at_rest(k);
        let mut e = imu_epoch(k, g, a);
        if k > 10 {
            e.sample.acc_b = None;
        }
        capture(&mut m, &l, &x, &e).is_some()
    });
    assert_eq!(used.count(), 0, "no accelerometer for 3 s: no rest");
}

/// A steady turn of 5°/s (constant readings: only the rate test can tell) is not rest.
#[test]
fn zero_rate_a_steady_turn_is_not_rest() {
    let l = layout(AttitudeParam::RotationError);
    let x = state(AttitudeParam::RotationError, &identity());
    let mut m = zero_rate(&l);
    let turn = bias() + Vector3::new(0.0, 0.0, 5f64.to_radians());
    let acc = Vector3::new(0.0, 0.0, -G);
    let used = (0..(5 * HZ as u64))
        .filter(|k| capture(&mut m, &l, &x, &imu_epoch(*k, turn, acc)).is_some());
    assert_eq!(used.count(), 0);
    // the same readings without the turn are rest after 1.5 s
    let mut m = zero_rate(&l);
    let used = (0..(5 * HZ as u64))
        .filter(|k| capture(&mut m, &l, &x, &imu_epoch(*k, bias(), acc)).is_some());
    assert_eq!(used.count(), 5 * HZ - 192);
}

/// A one-sample spike of 10°/s restarts the rest timer: updates stop and resume `min_rest_s`
/// after it (the rest time counts from the epoch after the spike, as from the first epoch).
#[test]
fn zero_rate_a_gyro_spike_restarts_the_rest_timer() {
    let l = layout(AttitudeParam::Quaternion);
    let x = state(AttitudeParam::Quaternion, &q_body());
    let mut m = zero_rate(&l);
    let spike = 2 * HZ as u64;
    let mut used = Vec::new();
    for k in 0..(5 * HZ as u64) {
        let (mut g, a) = at_rest(k);
        if k == spike {
            g += Vector3::new(10f64.to_radians(), 0.0, 0.0);
        }
        if capture(&mut m, &l, &x, &imu_epoch(k, g, a)).is_some() {
            used.push(k);
        }
    }
    assert_eq!(used.first(), Some(&192));
    assert!(used.contains(&(spike - 1)), "at rest before the spike");
    let after: Vec<u64> = used.iter().copied().filter(|k| *k >= spike).collect();
    assert_eq!(after.first(), Some(&(spike + 192)), "rest timer restarted by the spike");
    assert_eq!(after.len() as u64, 5 * HZ as u64 - (spike + 192));
}

/// Regression (found as a suspected bug, fixed). R = σ_d²/Δt_u with Δt_u the time since the previous update, motion included:
/// after 10 s of motion the first rest update has R = σ_d²/11.5 s, although LP(y_g) has only
/// seen 1.5 s of rest (and τ = 0.5 s). Expected: R ≥ σ_d²/(min_rest_s + 2 Δt).
#[test]
fn zero_rate_r_after_motion_gets_no_credit_for_the_motion() {
    let spec = ZeroRateSpec::default();
    let sd2 = spec.sigma_density_rad_s_sqrt_s.powi(2);
    let l = layout(AttitudeParam::RotationError);
    let x = state(AttitudeParam::RotationError, &identity());
    let mut m = zero_rate(&l);
    let acc = Vector3::new(0.0, 0.0, -G);
    let turn = Vector3::new(0.0, 0.0, 30f64.to_radians());
    for k in 0..(10 * HZ as u64) {
        assert!(capture(&mut m, &l, &x, &imu_epoch(k, turn, acc)).is_none());
    }
    let c = (10 * HZ as u64..15 * HZ as u64)
        .find_map(|k| capture(&mut m, &l, &x, &imu_epoch(k, bias(), acc)))
        .expect("rest detected");
    let floor = sd2 / (spec.min_rest_s + 2.0 * DT);
    assert!(
        c.r[(0, 0)] >= floor,
        "R {:e} < {floor:e}: Δt_u = {} s",
        c.r[(0, 0)],
        sd2 / c.r[(0, 0)]
    );
}

/// On MAGYQ's layout (`gyro_quaternion`: gyro_quat_bias, no `gyro_bias`) zero_rate is a
/// SpecError at the update's key path, naming the missing block.
#[test]
fn zero_rate_needs_a_gyro_bias_block() {
    let e = ZeroRateSpec::default().build_model(&root(), &magyq_layout()).expect_err("fails");
    assert_eq!(e.path, root());
    assert!(e.reason.contains("gyro_bias"), "{e}");
    assert!(e.to_string().contains("filter.updates[1]"), "{e}");
    let spec: Box<dyn MeasurementModelSpec> = toml::from_str("kind = \"zero_rate\"").unwrap();
    let e = spec.build(&root(), &magyq_layout()).err().expect("fails");
    assert_eq!(e.path, root(), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Spec validation
// ---------------------------------------------------------------------------------------------

fn build_err(text: &str, l: &StateLayout) -> SpecError {
    let spec: Box<dyn MeasurementModelSpec> = toml::from_str(text).unwrap();
    spec.build(&root(), l).err().unwrap_or_else(|| panic!("built: {text}"))
}

#[test]
fn the_three_kinds_parse_and_build_with_defaults_and_reject_misspelled_keys() {
    let l = layout(AttitudeParam::RotationError);
    for kind in ["inertial_gravity", "heading_magnetic", "zero_rate"] {
        let spec: Box<dyn MeasurementModelSpec> =
            toml::from_str(&format!("kind = \"{kind}\"")).unwrap();
        let model = spec.build(&root(), &l).unwrap();
        assert_eq!(model.name(), kind);
        let bad = format!("kind = \"{kind}\"\ntau = 1.0");
        assert!(toml::from_str::<Box<dyn MeasurementModelSpec>>(&bad).is_err(), "{bad}");
    }
}

/// `consider`: the named blocks' error-state components become the model's consider mask;
/// an unknown block or the attitude block fails at `…consider`.
#[test]
fn consider_names_state_blocks() {
    let l = layout(AttitudeParam::RotationError);
    for kind in ["inertial_gravity", "heading_magnetic"] {
        let spec: Box<dyn MeasurementModelSpec> =
            toml::from_str(&format!("kind = \"{kind}\"\nconsider = [\"gyro_bias\"]")).unwrap();
        let model = spec.build(&root(), &l).unwrap();
        assert_eq!(model.consider_mask(), 0b111_000, "{kind}");
        let spec: Box<dyn MeasurementModelSpec> =
            toml::from_str(&format!("kind = \"{kind}\"")).unwrap();
        assert_eq!(spec.build(&root(), &l).unwrap().consider_mask(), 0, "{kind}");
        for (block, says) in
            [("accel_bias", "no state block `accel_bias`"), ("attitude", "attitude")]
        {
            let e = build_err(&format!("kind = \"{kind}\"\nconsider = [\"{block}\"]"), &l);
            assert_eq!(e.path.as_str(), "filter.updates[1].consider", "{e}");
            assert!(e.reason.contains(says), "{e}");
        }
    }
}

#[test]
fn bad_values_fail_at_their_key() {
    let l = layout(AttitudeParam::RotationError);
    let mut cases = Vec::new();
    for v in ["0.0", "-1.0", "nan"] {
        cases.push(("inertial_gravity", "tau_s", v));
        cases.push(("inertial_gravity", "sigma_density_m_s2_sqrt_s", v));
        cases.push(("zero_rate", "tau_s", v));
        cases.push(("zero_rate", "sigma_density_rad_s_sqrt_s", v));
        cases.push(("heading_magnetic", "sigma_density_rad_sqrt_s", v));
    }
    for v in ["0.0", "1.0", "-0.1", "1.5", "nan"] {
        cases.push(("heading_magnetic", "min_horizontal", v));
    }
    for v in ["-0.1", "1.5", "nan"] {
        cases.push(("inertial_gravity", "consider_gain", v));
        cases.push(("heading_magnetic", "consider_gain", v));
    }
    for (kind, key, v) in cases {
        let text = format!("kind = \"{kind}\"\n{key} = {v}");
        let e = build_err(&text, &l);
        assert_eq!(e.path.as_str(), format!("filter.updates[1].{key}"), "{text}: {e}");
    }
    // in range: builds
    for v in ["0.01", "0.5", "0.99"] {
        let text = format!("kind = \"heading_magnetic\"\nmin_horizontal = {v}");
        let spec: Box<dyn MeasurementModelSpec> = toml::from_str(&text).unwrap();
        assert!(spec.build(&root(), &l).is_ok(), "{text}");
    }
    for kind in ["inertial_gravity", "heading_magnetic"] {
        for v in ["0.0", "0.1", "1.0"] {
            let text =
                format!("kind = \"{kind}\"\nconsider = [\"gyro_bias\"]\nconsider_gain = {v}");
            let spec: Box<dyn MeasurementModelSpec> = toml::from_str(&text).unwrap();
            let m = spec.build(&root(), &l).unwrap();
            assert_eq!(m.consider_gain(), v.parse::<f64>().unwrap(), "{text}");
        }
    }
}

/// `consider = ["heading"]` on inertial_gravity: the consider direction turns the estimate
/// about the navigation z axis only (x ⊕ εu gives q_z(ε) ⊗ q̂ to first order) and has no
/// bias components, for every parameterization; heading_magnetic refuses the name.
#[test]
fn inertial_gravity_heading_consider_direction_turns_the_heading_only() {
    for p in PARAMS {
        let l = layout(p);
        let spec = InertialGravitySpec {
            consider: vec!["gyro_bias".into(), "heading".into()],
            ..Default::default()
        };
        let m = spec.build_model(&root(), &l).unwrap();
        assert!(m.has_consider_direction(), "{p:?}");
        let bias = l.block("gyro_bias").unwrap().dx_offset;
        assert_eq!(m.consider_mask(), 0b111 << bias, "{p:?}");
        let plain = InertialGravitySpec::default().build_model(&root(), &l).unwrap();
        assert!(!plain.has_consider_direction());
        for q in [
            normalize(&Quat::new(0.9, 0.1, -0.3, 0.2)).unwrap(),
            normalize(&Quat::new(0.2, 0.7, 0.4, -0.5)).unwrap(),
            quat_mul(&q_z(2.0), &q_x(1.2)),
        ] {
            let x = state(p, &q);
            let mut u = vec![0.0; l.dx_dim()];
            assert!(m.consider_direction(&x, &mut u), "{p:?}");
            assert!(u[bias..bias + 3].iter().all(|v| *v == 0.0), "{p:?}: {u:?}");
            let eps = 1e-6;
            let step: Vec<f64> = u.iter().map(|v| v * eps).collect();
            let q1 = slot(p).quat(&retract(&l, &x, &step));
            let q0 = slot(p).quat(&x);
            let want = quat_mul(&q_z(eps), &q0);
            let d = (q1 - want).norm().min((q1 + want).norm());
            assert!(d < 1e-11, "{p:?}: x ⊕ εu is {q1:?}, q_z(ε) ⊗ q̂ is {want:?}");
        }
    }
    let l = layout(AttitudeParam::RotationError);
    let e = build_err("kind = \"heading_magnetic\"\nconsider = [\"heading\"]", &l);
    assert_eq!(e.path.as_str(), "filter.updates[1].consider", "{e}");
    assert!(e.reason.contains("tilt updates"), "{e}");
}
