//! `measure()` of the four models: what it writes (against the pure functions), when it
//! applies, and one real engine update.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{
    assert_close, attitude_only_layout, capture, dm, magyq_layout, rotation_error_layout,
};
use magyq_ekf::{Ekf, MeasurementModel, StateLayout, UpdateOutcome};
use magyq_geometry::{Quat, gyro_quaternion, normalize};
use magyq_measurement::MeasurementModelSpec as _;
use magyq_measurement::{
    AguSpec, MaruSpec, QsfAccelerationSpec, QsfMagneticSpec, agu_innovation, gyro_quat_noise_cov,
    maru_innovation, qsf_acceleration_innovation, qsf_acceleration_innovation_rotation_error,
    qsf_magnetic_innovation, qsf_magnetic_innovation_rotation_error,
};
use magyq_sensors::{Epoch, FieldState, GyroQuatBiasUsed, ImuSample, Propagation, SinceReading};
use magyq_spec::KeyPath;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

fn q_hat() -> Quat {
    normalize(&Quat::new(0.9, 0.1, -0.2, 0.35)).unwrap()
}

fn q_w() -> Quat {
    gyro_quaternion(&Vector3::new(0.3, -0.5, 0.8), 0.01)
}

const MAG_NOW: [f64; 3] = [18.0, 3.0, -42.0];
const MAG_PREV: [f64; 3] = [18.2, 2.9, -41.9];
const ACC_NOW: [f64; 3] = [0.4, -0.2, -9.7];
const ACC_PREV: [f64; 3] = [0.39, -0.18, -9.72];
const BIAS: [f64; 3] = [0.02, -0.01, 0.03];
const DECAY: [f64; 3] = [5e-4, 2e-4, 5e-5];

/// b̂_qω of [`magyq_x`], the bias the one recorded step subtracted.
fn b_qw() -> Quat {
    Quat::new(0.0, 2e-5, -1e-5, 3e-5)
}

/// The previous reading, one propagation step (q̂_ω, b̂_qω, β·Ts = `decay`) back.
fn since(reading: [f64; 3], state: &FieldState, decay: Option<[f64; 3]>) -> SinceReading {
    let mut s = SinceReading::new(reading.into(), 60_000_000, state, BIAS.into());
    s.push(&Propagation {
        increment: q_w(),
        gyro_quat_bias: Some(GyroQuatBiasUsed { bias: b_qw(), scale: 1.0 }),
        accel_bias_decay: decay.map(Vector3::from),
        dt_s: 0.01,
    });
    s
}

fn field(reference: Vector3<f64>) -> FieldState {
    FieldState {
        in_period: true,
        in_period_prev: true,
        reference_nav: Some(reference),
        earth_reference: true,
        period_id: 3,
    }
}

/// An epoch at which all four updates apply.
fn epoch() -> Epoch {
    let sample = |t_ns, acc: [f64; 3], mag: [f64; 3]| ImuSample {
        t_ns,
        gyro_b: Some(Vector3::new(0.3, -0.5, 0.8)),
        acc_b: Some(acc.into()),
        mag_b_ut: Some(mag.into()),
    };
    let (mag, acc) = (field(Vector3::new(20.0, 1.0, 40.0)), field(Vector3::new(0.1, 0.0, -9.8)));
    Epoch {
        index: 7,
        dt_s: 0.01,
        sample: sample(70_000_000, ACC_NOW, MAG_NOW),
        previous: Some(sample(60_000_000, ACC_PREV, MAG_PREV)),
        propagation: Some(Propagation {
            increment: q_w(),
            gyro_quat_bias: Some(GyroQuatBiasUsed { bias: b_qw(), scale: 1.0 }),
            accel_bias_decay: Some(DECAY.into()),
            dt_s: 0.01,
        }),
        mag,
        acc,
        mag_since: Some(since(MAG_PREV, &mag, None)),
        acc_since: Some(since(ACC_PREV, &acc, Some(DECAY))),
    }
}

/// MAGYQ state: q̂, b̂_qω, b̂_a(t) = (I − βTs) b̂_a(t−1).
fn magyq_x() -> Vec<f64> {
    let b_now = Vector3::from(BIAS).component_mul(&(Vector3::repeat(1.0) - Vector3::from(DECAY)));
    let mut x = q_hat().as_slice().to_vec();
    x.extend_from_slice(&[0.0, 2e-5, -1e-5, 3e-5]);
    x.extend_from_slice(b_now.as_slice());
    x
}

fn rotation_error_x() -> Vec<f64> {
    let mut x = q_hat().as_slice().to_vec();
    x.extend_from_slice(&[1e-3, -2e-3, 5e-4]);
    x.extend_from_slice(&BIAS);
    x
}

fn r_iso(v: f64) -> DMatrix<f64> {
    DMatrix::identity(3, 3) * v
}

fn root() -> KeyPath {
    KeyPath::new("filter.updates[0]")
}

#[test]
fn qsf_magnetic_writes_h1_and_sigma_squared() {
    let (layout, x, e) = (magyq_layout(), magyq_x(), epoch());
    let spec = QsfMagneticSpec { sigma_ut: 2.0, r_inflation: 3.0, ..Default::default() };
    let mut m = spec.build_model(&root(), &layout).unwrap();
    let c = capture(&mut m, &layout, &x, &e).unwrap();
    let y_m = Vector3::from(MAG_NOW);
    let (y, h_att) = qsf_magnetic_innovation(&q_hat(), &y_m, &e.mag.reference_nav.unwrap());
    let mut h = DMatrix::zeros(3, 11);
    h.view_mut((0, 0), (3, 4)).copy_from(&h_att);
    assert_eq!(c.y, DVector::from_column_slice(y.as_slice()));
    assert_eq!(c.h, h);
    assert_eq!(c.r, r_iso(4.0 * 3.0));
}

#[test]
fn qsf_acceleration_writes_attitude_and_bias_blocks() {
    let (layout, x, e) = (magyq_layout(), magyq_x(), epoch());
    let mut m = QsfAccelerationSpec::default().build_model(&root(), &layout).unwrap();
    let c = capture(&mut m, &layout, &x, &e).unwrap();
    let b_a = Vector3::new(x[8], x[9], x[10]);
    let (y, h_att, h_b) =
        qsf_acceleration_innovation(&q_hat(), &ACC_NOW.into(), &b_a, &e.acc.reference_nav.unwrap());
    let mut h = DMatrix::zeros(3, 11);
    h.view_mut((0, 0), (3, 4)).copy_from(&h_att);
    h.view_mut((0, 8), (3, 3)).copy_from(&h_b);
    assert_eq!(c.y, DVector::from_column_slice(y.as_slice()));
    assert_eq!(c.h, h);
    assert_close(&c.r, &r_iso(0.05 * 0.05), 1e-15, "R");
}

#[test]
fn qsf_models_serve_a_rotation_error_attitude() {
    let (layout, x, e) = (rotation_error_layout(), rotation_error_x(), epoch());
    assert_eq!(layout.dx_dim(), 9);
    let mut mag = QsfMagneticSpec::default().build_model(&root(), &layout).unwrap();
    let c = capture(&mut mag, &layout, &x, &e).unwrap();
    let (y, h_att) = qsf_magnetic_innovation_rotation_error(
        &q_hat(),
        &MAG_NOW.into(),
        &e.mag.reference_nav.unwrap(),
    );
    let mut h = DMatrix::zeros(3, 9);
    h.view_mut((0, 0), (3, 3)).copy_from(&h_att);
    assert_eq!(c.y, DVector::from_column_slice(y.as_slice()));
    assert_eq!(c.h, h);

    let mut acc = QsfAccelerationSpec::default().build_model(&root(), &layout).unwrap();
    let c = capture(&mut acc, &layout, &x, &e).unwrap();
    let (y, h_att, h_b) = qsf_acceleration_innovation_rotation_error(
        &q_hat(),
        &ACC_NOW.into(),
        &BIAS.into(),
        &e.acc.reference_nav.unwrap(),
    );
    let mut h = DMatrix::zeros(3, 9);
    h.view_mut((0, 0), (3, 3)).copy_from(&h_att);
    h.view_mut((0, 6), (3, 3)).copy_from(&h_b);
    assert_eq!(c.y, DVector::from_column_slice(y.as_slice()));
    assert_eq!(c.h, h);
}

#[test]
fn qsf_acceleration_works_without_an_accel_bias_block() {
    let layout = attitude_only_layout();
    let x = q_hat().as_slice().to_vec();
    let e = epoch();
    let mut m = QsfAccelerationSpec::default().build_model(&root(), &layout).unwrap();
    let c = capture(&mut m, &layout, &x, &e).unwrap();
    let (y, h_att, _) = qsf_acceleration_innovation(
        &q_hat(),
        &ACC_NOW.into(),
        &Vector3::zeros(),
        &e.acc.reference_nav.unwrap(),
    );
    assert_eq!(c.y, DVector::from_column_slice(y.as_slice()));
    assert_eq!(c.h, dm(&h_att));
}

#[test]
fn maru_writes_minus_h3_on_the_gyro_bias_columns() {
    let (layout, x, e) = (magyq_layout(), magyq_x(), epoch());
    let mut m = MaruSpec::default().build_model(&root(), &layout).unwrap();
    let c = capture(&mut m, &layout, &x, &e).unwrap();
    let (y, h_b) = maru_innovation(&q_w(), &MAG_PREV.into(), &MAG_NOW.into());
    let mut h = DMatrix::zeros(3, 11);
    h.view_mut((0, 4), (3, 4)).copy_from(&h_b);
    // one step: the chained rotation at the current b̂_qω is q̂_ω itself, J = I
    assert_close(&dm(&c.y), &DMatrix::from_column_slice(3, 1, y.as_slice()), 1e-13, "y");
    assert_close(&c.h, &h, 1e-13, "H");
    assert_eq!(c.r, r_iso(2.0));

    // optional gyro-quaternion noise term (math §11 item 6), inflated with R
    let spec = MaruSpec { include_gyro_noise: true, r_inflation: 2.0, ..MaruSpec::default() };
    let mut m = spec.build_model(&root(), &layout).unwrap();
    let c = capture(&mut m, &layout, &x, &e).unwrap();
    let extra = gyro_quat_noise_cov(&q_w(), &MAG_PREV.into(), &spec.gyro_noise_rad_s_sqrt_hz, 0.01);
    assert!(extra.norm() > 0.0);
    assert_close(&c.r, &dm(&((Matrix3::identity() * 2.0 + extra) * 2.0)), 1e-14, "R");
}

#[test]
fn agu_writes_both_bias_blocks() {
    let (layout, x, e) = (magyq_layout(), magyq_x(), epoch());
    let mut m =
        AguSpec { sigma_m_s2: 0.1, ..AguSpec::default() }.build_model(&root(), &layout).unwrap();
    let c = capture(&mut m, &layout, &x, &e).unwrap();
    let (y, h_q, h_b) =
        agu_innovation(&q_w(), &ACC_PREV.into(), &ACC_NOW.into(), &BIAS.into(), &DECAY.into());
    let mut h = DMatrix::zeros(3, 11);
    h.view_mut((0, 4), (3, 4)).copy_from(&h_q);
    h.view_mut((0, 8), (3, 3)).copy_from(&h_b);
    assert_close(&dm(&c.y), &DMatrix::from_column_slice(3, 1, y.as_slice()), 1e-13, "y");
    assert_close(&c.h, &h, 1e-13, "H");
    assert_close(&c.r, &r_iso(2.0 * 0.01), 1e-15, "R");

    // without a recorded decay, βTs = 0
    let e = Epoch { acc_since: Some(since(ACC_PREV, &e.acc, None)), ..e };
    let c = capture(&mut m, &layout, &x, &e).unwrap();
    let (_, _, h_b0) =
        agu_innovation(&q_w(), &ACC_PREV.into(), &ACC_NOW.into(), &BIAS.into(), &Vector3::zeros());
    assert_close(&c.h.view((0, 8), (3, 3)).clone_owned(), &dm(&h_b0), 1e-15, "H_accel, d = 0");
}

/// Each epoch mutation must make `model` return Ok(false).
fn assert_not_applicable(
    model: &mut dyn MeasurementModel<Epoch>,
    layout: &StateLayout,
    x: &[f64],
    cases: &[(&str, Epoch)],
) {
    assert!(
        capture(model, layout, x, &epoch()).is_some(),
        "{}: applies at the base epoch",
        model.name()
    );
    for (what, e) in cases {
        assert!(capture(model, layout, x, e).is_none(), "{}: applies with {what}", model.name());
        let mut ekf = Ekf::new(layout.clone(), 6);
        ekf.x_mut().copy_from_slice(x);
        ekf.set_p_diagonal(0, &vec![1.0; layout.dx_dim()]);
        let rep = ekf.update(model, e).unwrap();
        assert_eq!(rep.outcome, UpdateOutcome::NotApplicable, "{what}");
        assert_eq!(ekf.x(), x, "{what}: state unchanged");
    }
}

fn since_mut(s: &mut Option<SinceReading>) -> &mut SinceReading {
    s.as_mut().unwrap()
}

fn with(f: impl FnOnce(&mut Epoch)) -> Epoch {
    let mut e = epoch();
    f(&mut e);
    e
}

#[test]
fn qsf_updates_apply_only_in_a_period_with_a_reference_and_a_sample() {
    let (layout, x) = (magyq_layout(), magyq_x());
    let mut mag = QsfMagneticSpec::default().build_model(&root(), &layout).unwrap();
    assert_not_applicable(
        &mut mag,
        &layout,
        &x,
        &[
            ("mag outside a period", with(|e| e.mag.in_period = false)),
            ("no mag reference", with(|e| e.mag.reference_nav = None)),
            ("no mag sample", with(|e| e.sample.mag_b_ut = None)),
        ],
    );
    let mut acc = QsfAccelerationSpec::default().build_model(&root(), &layout).unwrap();
    assert_not_applicable(
        &mut acc,
        &layout,
        &x,
        &[
            ("acc outside a period", with(|e| e.acc.in_period = false)),
            ("no acc reference", with(|e| e.acc.reference_nav = None)),
            ("no acc sample", with(|e| e.sample.acc_b = None)),
        ],
    );
    // a relative reference is used by default, refused with only_earth_reference
    let relative = with(|e| {
        e.mag.earth_reference = false;
        e.acc.earth_reference = false;
    });
    assert!(capture(&mut mag, &layout, &x, &relative).is_some());
    assert!(capture(&mut acc, &layout, &x, &relative).is_some());
    let only = QsfMagneticSpec { only_earth_reference: true, ..Default::default() };
    let mut mag = only.build_model(&root(), &layout).unwrap();
    assert_not_applicable(&mut mag, &layout, &x, &[("relative mag reference", relative)]);
    let only = QsfAccelerationSpec { only_earth_reference: true, ..Default::default() };
    let mut acc = only.build_model(&root(), &layout).unwrap();
    assert_not_applicable(&mut acc, &layout, &x, &[("relative acc reference", relative)]);
}

#[test]
fn maru_and_agu_apply_only_between_two_readings_of_one_period() {
    let (layout, x) = (magyq_layout(), magyq_x());
    let mut maru = MaruSpec::default().build_model(&root(), &layout).unwrap();
    assert_not_applicable(
        &mut maru,
        &layout,
        &x,
        &[
            ("mag outside a period", with(|e| e.mag.in_period = false)),
            ("new mag period", with(|e| e.mag.period_id += 1)),
            ("no mag sample", with(|e| e.sample.mag_b_ut = None)),
            ("no previous mag reading", with(|e| e.mag_since = None)),
            (
                "previous reading outside a period",
                with(|e| since_mut(&mut e.mag_since).in_period = false),
            ),
            (
                "no step since the previous reading",
                with(|e| {
                    let s = since_mut(&mut e.mag_since);
                    *s = SinceReading::new(s.reading, s.t_ns, &e.mag, s.accel_bias_b);
                }),
            ),
        ],
    );
    let mut agu = AguSpec::default().build_model(&root(), &layout).unwrap();
    assert_not_applicable(
        &mut agu,
        &layout,
        &x,
        &[
            ("acc outside a period", with(|e| e.acc.in_period = false)),
            ("new acc period", with(|e| e.acc.period_id += 1)),
            ("no acc sample", with(|e| e.sample.acc_b = None)),
            ("no previous acc reading", with(|e| e.acc_since = None)),
            (
                "previous reading outside a period",
                with(|e| since_mut(&mut e.acc_since).in_period = false),
            ),
            (
                "no step since the previous reading",
                with(|e| {
                    let s = since_mut(&mut e.acc_since);
                    *s = SinceReading::new(s.reading, s.t_ns, &e.acc, s.accel_bias_b);
                }),
            ),
        ],
    );
}

#[test]
fn one_engine_update_moves_the_state_by_k_times_y() {
    let (layout, x, e) = (magyq_layout(), magyq_x(), epoch());
    for (name, mut model) in [
        ("maru", MaruSpec::default().build(&root(), &layout).unwrap()),
        ("agu", AguSpec::default().build(&root(), &layout).unwrap()),
    ] {
        let c = capture(model.as_mut(), &layout, &x, &e).unwrap();
        let mut ekf = Ekf::new(layout.clone(), 6);
        ekf.x_mut().copy_from_slice(&x);
        ekf.set_p_diagonal(0, &[1e-6; 11]);
        let rep = ekf.update(model.as_mut(), &e).unwrap();
        assert_eq!(rep.outcome, UpdateOutcome::Applied, "{name}");
        // P = p·I: K = p Hᵀ (p H Hᵀ + R)⁻¹
        let s = &c.h * c.h.transpose() * 1e-6 + &c.r;
        let s_inv = s.clone().try_inverse().unwrap();
        let dx = c.h.transpose() * 1e-6 * &s_inv * &c.y;
        assert!((rep.nis - (c.y.transpose() * &s_inv * &c.y)[(0, 0)]).abs() < 1e-9, "{name} NIS");
        for i in 4..11 {
            let got = ekf.x()[i] - x[i];
            assert!(
                (got - dx[i]).abs() < 1e-12 * (1.0 + dx[i].abs()),
                "{name} δx[{i}] {got} vs {}",
                dx[i]
            );
        }
        assert!(dx.rows(4, 4).norm() > 0.0, "{name} moves the gyro bias");
    }
}

#[test]
fn names_dims_and_gates() {
    let layout = magyq_layout();
    let gate = Some(16.27);
    let models = [
        QsfMagneticSpec { chi2_gate: gate, ..Default::default() }.build(&root(), &layout).unwrap(),
        QsfAccelerationSpec { chi2_gate: gate, ..Default::default() }
            .build(&root(), &layout)
            .unwrap(),
        MaruSpec { chi2_gate: gate, ..Default::default() }.build(&root(), &layout).unwrap(),
        AguSpec { chi2_gate: gate, ..Default::default() }.build(&root(), &layout).unwrap(),
    ];
    let names: Vec<&str> = models.iter().map(|m| m.name()).collect();
    assert_eq!(names, ["qsf_magnetic", "qsf_acceleration", "maru", "agu"]);
    assert!(models.iter().all(|m| m.dim() == 3 && m.chi2_gate() == gate));
    assert_eq!(MaruSpec::default().build(&root(), &layout).unwrap().chi2_gate(), None);
}

#[test]
fn gyro_noise_with_a_bad_time_step_is_an_error() {
    let (layout, x) = (magyq_layout(), magyq_x());
    let mut m = MaruSpec { include_gyro_noise: true, ..Default::default() }
        .build_model(&root(), &layout)
        .unwrap();
    let mut ekf = Ekf::new(layout, 6);
    ekf.x_mut().copy_from_slice(&x);
    // a gap of NaN seconds (the pipeline's clock never produces one)
    let e = with(|e| {
        let s = since_mut(&mut e.mag_since);
        *s = SinceReading::new(s.reading, s.t_ns, &e.mag, s.accel_bias_b);
        s.push(&Propagation::rotation_only(q_w(), f64::NAN));
    });
    assert!(ekf.update(&mut m, &e).is_err());
    assert_eq!(ekf.x(), &x[..]);
}
