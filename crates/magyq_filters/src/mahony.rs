//! Mahony's explicit complementary filter with gyroscope bias estimation (R. Mahony, T. Hamel,
//! J.-M. Pflimlin, "Nonlinear complementary filters on the special orthogonal group", IEEE TAC
//! 53(5), 2008, explicit complementary filter with bias correction, in quaternion form).
//!
//! Per sample, in the earth frame E (x magnetic north, z up; see [`crate::complementary`]), with
//! q = q_e_from_body and R its rotation matrix:
//!
//! - predicted directions v̂_i = Rᵀ v_0i of the reference vectors: gravity v_0a = (0, 0, 1), and
//!   the earth field v_0m = b = (√(h_x² + h_y²), 0, h_z) built from the measurement itself with
//!   h = q ⊗ m̂ ⊗ q* (the reference construction of Madgwick's implementation of the filter);
//! - correction ω_mes = Σ k_i v_i × v̂_i with k_a = k_m = 1 (the paper's ω_mes for two vectors);
//! - bias estimate b̂ ← b̂ − k_I ω_mes Δt (the paper's ḃ = −k_I ω_mes), integrated before use;
//! - q̇ = ½ q ⊗ (0, ω − b̂ + k_P ω_mes), then q ← normalize(q + q̇ Δt).
//!
//! This is exactly the update of Madgwick's MahonyAHRS.c (the BROAD case study's Mahony), whose
//! `twoKp = 2 k_P`, `twoKi = 2 k_I` multiply half-vectors: no factor-2 issue there. As in that
//! code, the bias is held (not integrated) in samples without an accelerometer, and with k_I = 0
//! it is zero. Without a usable magnetometer the sample uses gravity alone (counted).

use magyq_geometry::{Quat, rotate_inv};
use magyq_sensors::InitSpec;
use magyq_spec::{KeyPath, SpecError, finite_each};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::Filter;
use crate::complementary::{
    Complementary, Correction, InitMode, ShellSpec, UpdateInputs, earth_field_reference, gain,
    rate_of,
};
use crate::config::{BuildContext, FilterSpec};
use crate::diagnostics::{Diagnostics, Slot, Slots};

/// Spec of `kind = "mahony"`.
///
/// ```toml
/// [filter]
/// kind = "mahony"
/// kp = 0.74
/// ki = 0.0012
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MahonySpec {
    /// Proportional gain k_P, rad/s per unit of ω_mes (1/s): the rate of the attitude
    /// correction. 0 = no correction. Default 0.74 (BROAD's TAGP; MahonyAHRS.c ships 0.5).
    pub kp: f64,
    /// Integral gain k_I of the bias estimate, 1/s² (b̂̇ = −k_I ω_mes). 0 = no bias estimate.
    /// Default 0.0012 (BROAD's TAGP).
    pub ki: f64,
    /// Initial gyroscope bias estimate b̂(0), body frame, rad/s. Default zero.
    pub initial_bias_rad_s: [f64; 3],
    /// Use the magnetometer. False: gravity only, the heading is free. Default true.
    pub use_magnetometer: bool,
    /// How the first attitude is found. Default `"first_sample"`.
    pub init: InitMode,
    /// Rest detector and timeout used when `init = "static_window"` (validated always).
    pub static_window: InitSpec,
}

impl Default for MahonySpec {
    fn default() -> Self {
        Self {
            kp: 0.74,
            ki: 0.0012,
            initial_bias_rad_s: [0.0; 3],
            use_magnetometer: true,
            init: InitMode::FirstSample,
            static_window: InitSpec::default(),
        }
    }
}

impl magyq_spec::Kind for MahonySpec {
    const KIND: &'static str = "mahony";
}

magyq_spec::inventory::submit!(crate::filter_part::<MahonySpec>(
    "Mahony nonlinear complementary filter (Kp, Ki)"
));

#[typetag::serde(name = "mahony")]
impl FilterSpec for MahonySpec {
    fn build(&self, ctx: &BuildContext, path: &KeyPath) -> Result<Box<dyn Filter>, SpecError> {
        Ok(Box::new(Mahony::new(self, ctx, path)?))
    }
}

/// Mahony's correction: proportional feedback k_P ω_mes on the rate and the integral bias
/// estimate b̂ (TAC 2008, explicit complementary filter).
#[derive(Debug, Clone)]
pub struct PiFeedback {
    kp: f64,
    ki: f64,
    bias_b: Vector3<f64>,
    correction_norm: Slot,
    bias_slots: Slots,
}

/// The Mahony filter (see the module documentation): the complementary shell around
/// [`PiFeedback`].
pub type Mahony = Complementary<PiFeedback>;

/// What [`PiFeedback`] keeps from one sample to the next.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PiMemory {
    bias_b: Vector3<f64>,
}

impl Mahony {
    /// Validates `spec` (errors name keys under `path`) and builds the filter.
    pub fn new(spec: &MahonySpec, ctx: &BuildContext, path: &KeyPath) -> Result<Self, SpecError> {
        let kp = gain(path, "kp", spec.kp)?;
        let ki = gain(path, "ki", spec.ki)?;
        finite_each(path, "initial_bias_rad_s", &spec.initial_bias_rad_s)?;
        let bias_b =
            if ki > 0.0 { Vector3::from(spec.initial_bias_rad_s) } else { Vector3::zeros() };
        let shell = ShellSpec {
            init: spec.init,
            static_window: &spec.static_window,
            use_magnetometer: spec.use_magnetometer,
        };
        Complementary::build(ctx, path, shell, spec, |b| PiFeedback {
            kp,
            ki,
            bias_b,
            correction_norm: b.slot("correction_norm", f64::NAN),
            bias_slots: b.slots(
                ["gyro_bias_x_rad_s", "gyro_bias_y_rad_s", "gyro_bias_z_rad_s"]
                    .into_iter()
                    .zip(bias_b.iter().copied()),
            ),
        })
    }

    /// The gyroscope bias estimate b̂, body frame, rad/s.
    pub fn gyro_bias_b(&self) -> Vector3<f64> {
        self.correction().bias_b
    }
}

impl Correction for PiFeedback {
    const KIND: &'static str = "mahony";
    type Memory = PiMemory;

    /// q + ½ q ⊗ (0, ω − b̂ + k_P ω_mes) Δt, with b̂ integrated first.
    fn step(&mut self, q: &Quat, u: &UpdateInputs, dt_s: f64, diag: &mut Diagnostics) -> Quat {
        let mut omega = u.gyro_b;
        diag.set(self.correction_norm, f64::NAN);
        if let Some(a) = u.acc_unit_b {
            let mut omega_mes = a.cross(&rotate_inv(q, &Vector3::z()));
            if let Some(m) = u.mag_unit_b {
                let (bx, bz) = earth_field_reference(q, &m);
                omega_mes += m.cross(&rotate_inv(q, &Vector3::new(bx, 0.0, bz)));
            }
            if self.ki > 0.0 {
                self.bias_b -= omega_mes * (self.ki * dt_s);
            }
            omega += omega_mes * self.kp;
            diag.set(self.correction_norm, omega_mes.norm());
        }
        omega -= self.bias_b;
        diag.slice_mut(self.bias_slots).copy_from_slice(self.bias_b.as_slice());
        q + rate_of(q, &omega) * dt_s
    }

    fn memory(&self) -> PiMemory {
        PiMemory { bias_b: self.bias_b }
    }

    fn restore(&mut self, memory: PiMemory) {
        self.bias_b = memory.bias_b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::complementary::testing::{
        DT_NS, attitude, ctx, error, path, perturbed, sample, tilt_error, to_e,
    };
    use magyq_geometry::angle_between;
    use magyq_geometry::{Frame, normalize};

    fn filter(spec: MahonySpec, frame: Frame) -> Mahony {
        Mahony::new(&spec, &ctx(frame), &path()).unwrap()
    }

    fn counter(f: &Mahony, name: &str) -> u64 {
        f.summary().counters.iter().find(|(n, _)| n == name).map(|c| c.1).unwrap()
    }

    #[test]
    fn static_input_at_the_true_attitude_stays_put() {
        let q_true = attitude();
        for frame in [Frame::Ned, Frame::Enu] {
            let mut f = filter(MahonySpec::default(), frame);
            for i in 0..500 {
                let q = f.step(&sample(i, &q_true, Vector3::zeros())).unwrap().q_nav_from_body;
                assert!(error(&q.unwrap(), frame, &q_true) < 1e-9, "{frame} sample {i}");
            }
            assert!(f.gyro_bias_b().norm() < 1e-12, "no error, no bias");
            assert_eq!(f.named_diagnostics().by_name("magnetometer_used"), Some(1.0));
        }
    }

    #[test]
    fn the_feedback_removes_a_tilt_and_heading_error() {
        let q_true = attitude();
        for (use_mag, axis) in [(false, Vector3::y()), (true, Vector3::y()), (true, Vector3::z())] {
            let spec =
                MahonySpec { kp: 1.0, ki: 0.0, use_magnetometer: use_mag, ..Default::default() };
            let mut f = filter(spec, Frame::Enu);
            f.step(&sample(0, &perturbed(&q_true, axis, 0.3), Vector3::zeros())).unwrap();
            let mut last = f64::INFINITY;
            // heading converges slowest: the field's horizontal share is cos²(dip) ≈ 0.14
            for i in 1..12_000 {
                let est = f.step(&sample(i, &q_true, Vector3::zeros())).unwrap();
                let q_e = to_e(&est.q_nav_from_body.unwrap(), Frame::Enu);
                let e =
                    if use_mag { angle_between(&q_e, &q_true) } else { tilt_error(&q_e, &q_true) };
                if i % 10 == 0 {
                    assert!(e < last || e < 1e-9, "{use_mag} {axis:?}: {e} after {last} at {i}");
                    last = e;
                }
            }
            assert!(last < 1e-3, "{use_mag} {axis:?}: final error {last}");
        }
    }

    #[test]
    fn zero_gains_are_gyro_integration() {
        let omega = Vector3::new(-0.4, 0.25, 0.1);
        let q0 = attitude();
        let dt = DT_NS as f64 * 1e-9;
        let spec = MahonySpec {
            kp: 0.0,
            ki: 0.0,
            initial_bias_rad_s: [0.1, 0.0, 0.0],
            ..Default::default()
        };
        let mut f = filter(spec, Frame::Ned);
        assert_eq!(f.gyro_bias_b(), Vector3::zeros(), "ki = 0: no bias term");
        let mut euler = q0;
        for i in 0..600 {
            let est = f.step(&sample(i, &q0, omega)).unwrap();
            if i > 0 {
                euler = normalize(&(euler + rate_of(&euler, &omega) * dt)).unwrap();
            }
            assert!(error(&est.q_nav_from_body.unwrap(), Frame::Ned, &euler) < 1e-10, "{i}");
        }
        assert!(angle_between(&q0, &euler) > 1.0, "it did turn");
    }

    #[test]
    fn the_integral_estimates_a_constant_gyro_bias() {
        let q_true = attitude();
        let bias = Vector3::new(0.01, -0.02, 0.015);
        let spec = MahonySpec { kp: 2.0, ki: 0.5, ..MahonySpec::default() };
        let mut f = filter(spec, Frame::Ned);
        let mut q = None;
        // the heading axis is the slow one: its loop gain is scaled by cos²(dip) ≈ 0.14
        for i in 0..12_000 {
            q = f.step(&sample(i, &q_true, bias)).unwrap().q_nav_from_body;
        }
        assert!((f.gyro_bias_b() - bias).norm() < 1e-6, "{}", f.gyro_bias_b());
        let e = error(&q.unwrap(), Frame::Ned, &q_true);
        assert!(e < 1e-4, "{e}");
        let d = f.named_diagnostics();
        let shown = ["x", "y", "z"].map(|c| d.by_name(&format!("gyro_bias_{c}_rad_s")).unwrap());
        assert_eq!(&shown[..], f.gyro_bias_b().as_slice());
        // without the integral a constant bias leaves an attitude offset ≈ bias / kp
        let spec = MahonySpec { kp: 2.0, ki: 0.0, ..MahonySpec::default() };
        let mut f = filter(spec, Frame::Ned);
        for i in 0..6000 {
            q = f.step(&sample(i, &q_true, bias)).unwrap().q_nav_from_body;
        }
        assert!(error(&q.unwrap(), Frame::Ned, &q_true) > 0.5 * bias.norm() / 2.0);
    }

    #[test]
    fn a_nan_magnetometer_sample_gets_the_imu_update_and_is_counted() {
        let q_true = attitude();
        let (kp, ki) = (0.74, 0.0012);
        let mut f = filter(MahonySpec::default(), Frame::Enu);
        f.step(&sample(0, &perturbed(&q_true, Vector3::x(), 0.2), Vector3::zeros())).unwrap();
        for i in 1..5 {
            f.step(&sample(i, &q_true, Vector3::zeros())).unwrap();
        }
        let (q, b) = (f.q_e_from_body().unwrap(), f.gyro_bias_b());
        let omega = Vector3::new(0.01, 0.02, -0.03);
        let mut s = sample(5, &q_true, omega);
        let acc = s.acc_b.unwrap().normalize();
        s.mag_b_ut = Some(Vector3::new(f64::NAN, 1.0, 2.0));
        f.step(&s).unwrap();
        let omega_mes = acc.cross(&rotate_inv(&q, &Vector3::z()));
        let b = b - omega_mes * (ki * 0.01);
        let expected = normalize(&(q + rate_of(&q, &(omega + omega_mes * kp - b)) * 0.01)).unwrap();
        assert!(angle_between(&f.q_e_from_body().unwrap(), &expected) < 1e-14);
        assert!((f.gyro_bias_b() - b).norm() < 1e-18);
        assert_eq!(f.named_diagnostics().by_name("magnetometer_used"), Some(0.0));
        assert_eq!(counter(&f, "non_finite_mag"), 1);
        assert_eq!(counter(&f, "imu_update_without_mag"), 1);
        // without an accelerometer: gyro minus the held bias, the bias is not integrated
        s.t_ns += DT_NS;
        s.acc_b = None;
        let (q, b) = (f.q_e_from_body().unwrap(), f.gyro_bias_b());
        f.step(&s).unwrap();
        let expected = normalize(&(q + rate_of(&q, &(omega - b)) * 0.01)).unwrap();
        assert!(angle_between(&f.q_e_from_body().unwrap(), &expected) < 1e-14);
        assert_eq!(f.gyro_bias_b(), b);
        assert_eq!(counter(&f, "no_correction_without_acc"), 1);
    }

    #[test]
    fn bad_values_are_rejected_with_their_key_path() {
        let build = |spec: MahonySpec| Mahony::new(&spec, &ctx(Frame::Ned), &path()).err();
        let e = build(MahonySpec { kp: -1.0, ..MahonySpec::default() }).unwrap();
        assert_eq!(e.path.as_str(), "filter.kp");
        let e = build(MahonySpec { ki: f64::NAN, ..MahonySpec::default() }).unwrap();
        assert_eq!(e.path.as_str(), "filter.ki");
        assert!(e.reason.contains(">= 0"), "{e}");
        let spec =
            MahonySpec { initial_bias_rad_s: [0.0, f64::INFINITY, 0.0], ..Default::default() };
        assert_eq!(build(spec).unwrap().path.as_str(), "filter.initial_bias_rad_s[1]");
        let mut spec = MahonySpec::default();
        spec.static_window.rest.max_gyro_rad_s = 0.0;
        assert_eq!(build(spec).unwrap().path.as_str(), "filter.static_window.rest.max_gyro_rad_s");
        let e = toml::from_str::<MahonySpec>("k_p = 1.0").unwrap_err().to_string();
        assert!(e.contains("k_p"), "{e}");
        let d: MahonySpec = toml::from_str("").unwrap();
        assert_eq!(d, MahonySpec::default());
        assert_eq!((d.kp, d.ki, d.use_magnetometer), (0.74, 0.0012, true));
    }
}
