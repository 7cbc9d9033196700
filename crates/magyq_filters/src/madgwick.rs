//! Madgwick's gradient-descent MARG filter (S. Madgwick, "An efficient orientation filter for
//! inertial and inertial/magnetic sensor arrays", report, 2010; Madgwick, Harrison, Vaidyanathan,
//! ICORR 2011).
//!
//! Per sample, in the earth frame E (x magnetic north, z up; see [`crate::complementary`]):
//!
//! - gyroscope rate of the attitude, q̇_ω = ½ q ⊗ (0, ω) (report §3.1);
//! - one gradient-descent step on f(q) = [q* ⊗ g ⊗ q − â ; q* ⊗ b ⊗ q − m̂] with g = (0, 0, 1) and
//!   b = (b_x, 0, b_z), ∇f = Jᵀ f, in the report's closed forms of f_g, J_g, f_b, J_b (§3.2);
//! - magnetic distortion compensation: h = q ⊗ m̂ ⊗ q*, b = (√(h_x² + h_y²), 0, h_z) (§3.4);
//! - fusion q̇ = q̇_ω − β ∇f / ‖∇f‖, then q ← normalize(q + q̇ Δt) (§3.3).
//!
//! Without a usable magnetometer the sample gets the IMU form (f_g and J_g only); without a usable
//! accelerometer it is gyroscope integration alone. Both cases are counted.
//!
//! **The factor-2 question.** Madgwick's widely copied C code (MadgwickAHRS.c, also the one in the
//! BROAD example code) computes `_2bx = sqrt(hx² + hy²)` and `_2bz = hz`, so the variables named
//! 2b_x, 2b_z hold b_x, b_z: the code works with the reference field b/2 instead of b (GitHub
//! `dlaidig/broad` issue #1). The attitude minimising ‖f_b‖ on the unit sphere is unchanged, but
//! f_b = −m̂/2 ≠ 0 there, so ∇f keeps a component along q (≈ 0.26–0.30 at the true attitude) that
//! ‖∇f‖ counts and the renormalisation of q discards. Near convergence the step β∇f/‖∇f‖ is then
//! no longer of size β but proportional to the remaining error (a P-like correction), and the
//! magnetometer's share of the gradient is halved. [`MadgwickSpec::reference_code_mag_bug`]
//! reproduces the code — with it the published BROAD Madgwick numbers are matched to < 0.001° per
//! trial; the default follows the report's math (differences up to 3.6° per trial on BROAD).

use magyq_geometry::Quat;
use magyq_sensors::InitSpec;
use magyq_spec::{KeyPath, SpecError};
use nalgebra::{Matrix3x4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::Filter;
use crate::complementary::{
    Complementary, Correction, InitMode, NoMemory, ShellSpec, UpdateInputs, earth_field_reference,
    gain, rate_of,
};
use crate::config::{BuildContext, FilterSpec};
use crate::diagnostics::{Diagnostics, Slot};

/// Spec of `kind = "madgwick"`.
///
/// ```toml
/// [filter]
/// kind = "madgwick"
/// beta = 0.12
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MadgwickSpec {
    /// Filter gain β, rad/s: the magnitude of the gradient-descent correction of the attitude
    /// rate (report §3.3; β = √(3/4) ω̃_β for a gyroscope error ω̃_β). 0 = gyroscope integration.
    /// Default 0.1 (the report's suggestion for MARG); BROAD's TAGP is 0.12.
    pub beta: f64,
    /// Use the magnetometer (MARG). False: IMU form only, the heading is free. Default true.
    pub use_magnetometer: bool,
    /// Reproduce MadgwickAHRS.c: the earth field reference is b/2 (its `_2bx`, `_2bz` hold b_x,
    /// b_z). Default false (the report's math).
    pub reference_code_mag_bug: bool,
    /// How the first attitude is found. Default `"first_sample"`.
    pub init: InitMode,
    /// Rest detector and timeout used when `init = "static_window"` (validated always).
    pub static_window: InitSpec,
}

impl Default for MadgwickSpec {
    fn default() -> Self {
        Self {
            beta: 0.1,
            use_magnetometer: true,
            reference_code_mag_bug: false,
            init: InitMode::FirstSample,
            static_window: InitSpec::default(),
        }
    }
}

impl magyq_spec::Kind for MadgwickSpec {
    const KIND: &'static str = "madgwick";
}

magyq_spec::inventory::submit!(crate::filter_part::<MadgwickSpec>(
    "Madgwick gradient-descent MARG filter (β)"
));

#[typetag::serde(name = "madgwick")]
impl FilterSpec for MadgwickSpec {
    fn build(&self, ctx: &BuildContext, path: &KeyPath) -> Result<Box<dyn Filter>, SpecError> {
        Ok(Box::new(Madgwick::new(self, ctx, path)?))
    }
}

/// Below this ‖∇f‖ the step is skipped: at the exact optimum ∇f is rounding noise, and
/// normalising it would turn the noise into a full-size step of β in a random direction.
const MIN_GRADIENT_NORM: f64 = 1e-12;

/// Madgwick's correction: one normalised gradient-descent step of size β (report §3.3).
#[derive(Debug, Clone)]
pub struct GradientStep {
    beta: f64,
    field_scale: f64,
    gradient_norm: Slot,
    field_dip: Slot,
}

/// The Madgwick filter (see the module documentation): the complementary shell around
/// [`GradientStep`].
pub type Madgwick = Complementary<GradientStep>;

impl Madgwick {
    /// Validates `spec` (errors name keys under `path`) and builds the filter.
    pub fn new(spec: &MadgwickSpec, ctx: &BuildContext, path: &KeyPath) -> Result<Self, SpecError> {
        let beta = gain(path, "beta", spec.beta)?;
        let field_scale = if spec.reference_code_mag_bug { 0.5 } else { 1.0 };
        let shell = ShellSpec {
            init: spec.init,
            static_window: &spec.static_window,
            use_magnetometer: spec.use_magnetometer,
        };
        Complementary::build(ctx, path, shell, spec, |b| GradientStep {
            beta,
            field_scale,
            gradient_norm: b.slot("gradient_norm", f64::NAN),
            field_dip: b.slot("field_dip_rad", f64::NAN),
        })
    }
}

impl Correction for GradientStep {
    const KIND: &'static str = "madgwick";
    type Memory = NoMemory;

    /// q + q̇ Δt with q̇ = q̇_ω − β ∇f / ‖∇f‖ (report §3.3).
    fn step(&mut self, q: &Quat, u: &UpdateInputs, dt_s: f64, diag: &mut Diagnostics) -> Quat {
        let mut q_dot = rate_of(q, &u.gyro_b);
        diag.set(self.gradient_norm, f64::NAN);
        diag.set(self.field_dip, f64::NAN);
        if let Some(a) = u.acc_unit_b {
            let mut grad = gravity_gradient(q, &a);
            if let Some(m) = u.mag_unit_b {
                let (bx, bz) = earth_field_reference(q, &m);
                grad += field_gradient(q, bx * self.field_scale, bz * self.field_scale, &m);
                diag.set(self.field_dip, (-bz).atan2(bx));
            }
            let n = grad.norm();
            diag.set(self.gradient_norm, n);
            if n.is_finite() && n > MIN_GRADIENT_NORM {
                q_dot -= grad * (self.beta / n);
            }
        }
        q + q_dot * dt_s
    }

    fn memory(&self) -> NoMemory {
        NoMemory {}
    }

    fn restore(&mut self, _: NoMemory) {}
}

/// ∇ of ½‖f_g‖² = J_gᵀ f_g for g = (0, 0, 1) (report §3.2, q = (q1, q2, q3, q4) = (w, x, y, z)):
/// f_g = [2(q2q4 − q1q3) − a_x, 2(q1q2 + q3q4) − a_y, 2(½ − q2² − q3²) − a_z],
/// J_g = [[−2q3, 2q4, −2q1, 2q2], [2q2, 2q1, 2q4, 2q3], [0, −4q2, −4q3, 0]].
pub fn gravity_gradient(q: &Quat, acc_unit_b: &Vector3<f64>) -> Vector4<f64> {
    let (q1, q2, q3, q4) = (q[0], q[1], q[2], q[3]);
    let f = Vector3::new(
        2.0 * (q2 * q4 - q1 * q3) - acc_unit_b[0],
        2.0 * (q1 * q2 + q3 * q4) - acc_unit_b[1],
        2.0 * (0.5 - q2 * q2 - q3 * q3) - acc_unit_b[2],
    );
    #[rustfmt::skip]
    let j = Matrix3x4::new(
        -2.0 * q3, 2.0 * q4, -2.0 * q1, 2.0 * q2,
        2.0 * q2, 2.0 * q1, 2.0 * q4, 2.0 * q3,
        0.0, -4.0 * q2, -4.0 * q3, 0.0,
    );
    j.transpose() * f
}

/// ∇ of ½‖f_b‖² = J_bᵀ f_b for b = (b_x, 0, b_z) (report §3.2):
/// f_b = [2b_x(½ − q3² − q4²) + 2b_z(q2q4 − q1q3) − m_x,
///        2b_x(q2q3 − q1q4) + 2b_z(q1q2 + q3q4) − m_y,
///        2b_x(q1q3 + q2q4) + 2b_z(½ − q2² − q3²) − m_z],
/// J_b = [[−2b_z q3, 2b_z q4, −4b_x q3 − 2b_z q1, −4b_x q4 + 2b_z q2],
///        [−2b_x q4 + 2b_z q2, 2b_x q3 + 2b_z q1, 2b_x q2 + 2b_z q4, −2b_x q1 + 2b_z q3],
///        [2b_x q3, 2b_x q4 − 4b_z q2, 2b_x q1 − 4b_z q3, 2b_x q2]].
pub fn field_gradient(q: &Quat, bx: f64, bz: f64, mag_unit_b: &Vector3<f64>) -> Vector4<f64> {
    let (q1, q2, q3, q4) = (q[0], q[1], q[2], q[3]);
    let (bx2, bz2, bx4, bz4) = (2.0 * bx, 2.0 * bz, 4.0 * bx, 4.0 * bz);
    let f = Vector3::new(
        bx2 * (0.5 - q3 * q3 - q4 * q4) + bz2 * (q2 * q4 - q1 * q3) - mag_unit_b[0],
        bx2 * (q2 * q3 - q1 * q4) + bz2 * (q1 * q2 + q3 * q4) - mag_unit_b[1],
        bx2 * (q1 * q3 + q2 * q4) + bz2 * (0.5 - q2 * q2 - q3 * q3) - mag_unit_b[2],
    );
    #[rustfmt::skip]
    let j = Matrix3x4::new(
        -bz2 * q3, bz2 * q4, -bx4 * q3 - bz2 * q1, -bx4 * q4 + bz2 * q2,
        -bx2 * q4 + bz2 * q2, bx2 * q3 + bz2 * q1, bx2 * q2 + bz2 * q4, -bx2 * q1 + bz2 * q3,
        bx2 * q3, bx2 * q4 - bz4 * q2, bx2 * q1 - bz4 * q3, bx2 * q2,
    );
    j.transpose() * f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FilterError;
    use crate::complementary::testing::{
        DT_NS, attitude, ctx, error, path, perturbed, sample, tilt_error, to_e,
    };
    use magyq_geometry::{Frame, normalize, quat_mul};
    use magyq_geometry::{angle_between, gyro_quaternion, rotate_inv};

    fn filter(spec: MadgwickSpec, frame: Frame) -> Madgwick {
        Madgwick::new(&spec, &ctx(frame), &path()).unwrap()
    }

    fn counter(f: &Madgwick, name: &str) -> u64 {
        f.summary().counters.iter().find(|(n, _)| n == name).map(|c| c.1).unwrap()
    }

    #[test]
    fn static_input_at_the_true_attitude_stays_put() {
        let q_true = attitude();
        for bug in [false, true] {
            for frame in [Frame::Ned, Frame::Enu] {
                let spec = MadgwickSpec { reference_code_mag_bug: bug, ..MadgwickSpec::default() };
                let mut f = filter(spec, frame);
                for i in 0..500 {
                    let est = f.step(&sample(i, &q_true, Vector3::zeros())).unwrap();
                    let q = est.q_nav_from_body.unwrap();
                    assert!(error(&q, frame, &q_true) < 1e-9, "bug {bug} {frame} sample {i}");
                }
                assert_eq!(f.summary().initialised_at, Some(0));
                assert_eq!(f.named_diagnostics().by_name("magnetometer_used"), Some(1.0));
            }
        }
    }

    #[test]
    fn closed_form_gradients_are_those_of_the_objectives_on_the_sphere() {
        // On unit q the report's f equal q* ⊗ d ⊗ q − s, so the tangential part of Jᵀf must be
        // the gradient of ½‖rotate_inv(q/‖q‖, d) − s‖².
        let q = perturbed(&attitude(), Vector3::new(1.0, 2.0, -0.5), 0.4);
        let a = Vector3::new(0.2, -0.4, 0.9).normalize();
        let m = Vector3::new(-0.3, 0.5, 0.7).normalize();
        let (bx, bz) = (0.45, -0.8);
        let tangential = |g: Vector4<f64>| g - q * q.dot(&g);
        let numeric = |d: Vector3<f64>, s: Vector3<f64>| {
            let h = |q: Vector4<f64>| 0.5 * (rotate_inv(&(q / q.norm()), &d) - s).norm_squared();
            Vector4::from_fn(|i, _| {
                let e = Vector4::from_fn(|j, _| if i == j { 1e-6 } else { 0.0 });
                (h(q + e) - h(q - e)) / 2e-6
            })
        };
        let g = tangential(gravity_gradient(&q, &a)) - numeric(Vector3::z(), a);
        assert!(g.amax() < 1e-8, "{g}");
        let b = tangential(field_gradient(&q, bx, bz, &m)) - numeric(Vector3::new(bx, 0.0, bz), m);
        assert!(b.amax() < 1e-8, "{b}");
    }

    #[test]
    fn the_correction_removes_a_tilt_and_heading_error() {
        let q_true = attitude();
        for (use_mag, axis) in [(false, Vector3::x()), (true, Vector3::x()), (true, Vector3::z())] {
            let spec = MadgwickSpec { use_magnetometer: use_mag, ..MadgwickSpec::default() };
            let mut f = filter(spec, Frame::Ned);
            // the start sample is that of a body 0.3 rad off about `axis`
            f.step(&sample(0, &perturbed(&q_true, axis, 0.3), Vector3::zeros())).unwrap();
            let mut last = f32::INFINITY as f64;
            for i in 1..600 {
                let est = f.step(&sample(i, &q_true, Vector3::zeros())).unwrap();
                let q_e = to_e(&est.q_nav_from_body.unwrap(), Frame::Ned);
                let e =
                    if use_mag { angle_between(&q_e, &q_true) } else { tilt_error(&q_e, &q_true) };
                if i % 10 == 0 {
                    assert!(e < last || e < 1e-3, "{use_mag} {axis:?}: {e} after {last} at {i}");
                    last = e;
                }
            }
            assert!(last < 2e-3, "{use_mag} {axis:?}: final error {last}");
        }
    }

    #[test]
    fn zero_beta_is_gyro_integration() {
        let omega = Vector3::new(0.3, -0.2, 0.5);
        let q0 = attitude();
        let dt = DT_NS as f64 * 1e-9;
        let mut f = filter(MadgwickSpec { beta: 0.0, ..MadgwickSpec::default() }, Frame::Enu);
        let (mut euler, mut exact) = (q0, q0);
        for i in 0..600 {
            // acc and mag of the start attitude: wrong once turning, and ignored with β = 0
            let est = f.step(&sample(i, &q0, omega)).unwrap();
            if i > 0 {
                euler = normalize(&(euler + rate_of(&euler, &omega) * dt)).unwrap();
                exact = quat_mul(&exact, &gyro_quaternion(&omega, dt));
            }
            let q_e = to_e(&est.q_nav_from_body.unwrap(), Frame::Enu);
            assert!(angle_between(&q_e, &euler) < 1e-10, "sample {i}");
        }
        // the papers' first-order integration against GyInt's exact exponential: the angle of
        // normalize(1, θ/2) is 2·atan(θ/2) ≈ θ − θ³/12, here 599 × 1.95e-8 rad
        let drift = angle_between(&euler, &exact);
        assert!((drift - 599.0 * 1.95e-8).abs() < 1e-6, "{drift}");
        assert!(angle_between(&q0, &exact) > 1.0, "it did turn");
    }

    #[test]
    fn a_nan_magnetometer_sample_gets_the_imu_update_and_is_counted() {
        let q_true = attitude();
        let mut f = filter(MadgwickSpec::default(), Frame::Ned);
        f.step(&sample(0, &perturbed(&q_true, Vector3::y(), 0.2), Vector3::zeros())).unwrap();
        for i in 1..5 {
            f.step(&sample(i, &q_true, Vector3::zeros())).unwrap();
        }
        let q = f.q_e_from_body().unwrap();
        let omega = Vector3::new(0.01, 0.02, -0.03);
        let mut s = sample(5, &q_true, omega);
        let acc = s.acc_b.unwrap().normalize();
        s.mag_b_ut = Some(Vector3::new(1.0, f64::NAN, 2.0));
        f.step(&s).unwrap();
        let g = gravity_gradient(&q, &acc);
        let expected =
            normalize(&(q + (rate_of(&q, &omega) - g * (0.1 / g.norm())) * 0.01)).unwrap();
        assert!(angle_between(&f.q_e_from_body().unwrap(), &expected) < 1e-14);
        assert_eq!(f.named_diagnostics().by_name("magnetometer_used"), Some(0.0));
        // a zero triad (the reference code's "invalid") and a missing one: the same policy
        s.t_ns += DT_NS;
        s.mag_b_ut = Some(Vector3::zeros());
        f.step(&s).unwrap();
        s.t_ns += DT_NS;
        s.mag_b_ut = None;
        f.step(&s).unwrap();
        assert_eq!(counter(&f, "non_finite_mag"), 1);
        assert_eq!(counter(&f, "imu_update_without_mag"), 3);
        // without an accelerometer: gyro only, counted
        s.t_ns += DT_NS;
        s.acc_b = Some(Vector3::new(f64::INFINITY, 0.0, 0.0));
        let q = f.q_e_from_body().unwrap();
        f.step(&s).unwrap();
        let expected = normalize(&(q + rate_of(&q, &omega) * 0.01)).unwrap();
        assert!(angle_between(&f.q_e_from_body().unwrap(), &expected) < 1e-14);
        assert_eq!(counter(&f, "no_correction_without_acc"), 1);
        assert_eq!(counter(&f, "non_finite_acc"), 1);
        // a missing rate is held
        s.t_ns += DT_NS;
        s.gyro_b = None;
        f.step(&s).unwrap();
        assert_eq!(counter(&f, "gyro_held"), 1);
        assert_eq!(f.summary().samples, 10);
    }

    #[test]
    fn frames_are_the_same_attitude() {
        let q_true = attitude();
        let run = |frame| {
            let mut f = filter(MadgwickSpec::default(), frame);
            let omega = Vector3::new(0.2, 0.1, -0.3);
            let mut q = None;
            for i in 0..200 {
                q = f.step(&sample(i, &q_true, omega)).unwrap().q_nav_from_body;
            }
            to_e(&q.unwrap(), frame)
        };
        assert!(angle_between(&run(Frame::Ned), &run(Frame::Enu)) < 1e-12);
    }

    #[test]
    fn static_window_start_waits_for_rest() {
        let q_true = attitude();
        let spec = MadgwickSpec { init: InitMode::StaticWindow, ..MadgwickSpec::default() };
        let mut f = filter(spec, Frame::Ned);
        let mut first = None;
        for i in 0..300 {
            let omega = if i < 100 { Vector3::new(0.5, 0.0, 0.0) } else { Vector3::zeros() };
            let est = f.step(&sample(i, &q_true, omega)).unwrap();
            if let (Some(q), None) = (est.q_nav_from_body, first) {
                first = Some(i);
                assert!(error(&q, Frame::Ned, &q_true) < 1e-9);
            }
        }
        assert_eq!(first, Some(150), "0.5 s of rest after sample 100 at 100 Hz");
        assert_eq!(f.summary().initialised_at, Some(150));
    }

    #[test]
    fn time_must_increase() {
        let mut f = filter(MadgwickSpec::default(), Frame::Ned);
        f.step(&sample(3, &attitude(), Vector3::zeros())).unwrap();
        let e = f.step(&sample(3, &attitude(), Vector3::zeros())).unwrap_err();
        assert!(matches!(e, FilterError::TimeNotIncreasing { index: 1, .. }), "{e:?}");
    }

    #[test]
    fn bad_values_are_rejected_with_their_key_path() {
        let build = |spec: MadgwickSpec| Madgwick::new(&spec, &ctx(Frame::Ned), &path()).err();
        for beta in [-0.1, f64::NAN, f64::INFINITY] {
            let e = build(MadgwickSpec { beta, ..MadgwickSpec::default() }).unwrap();
            assert_eq!(e.path.as_str(), "filter.beta", "{e}");
        }
        let mut spec = MadgwickSpec::default();
        spec.static_window.timeout_s = 0.0;
        assert_eq!(build(spec).unwrap().path.as_str(), "filter.static_window.timeout_s");
        let mut spec = MadgwickSpec::default();
        spec.static_window.rest.window_s = -1.0;
        assert_eq!(build(spec).unwrap().path.as_str(), "filter.static_window.rest.window_s");
        // unknown keys and unknown start modes fail at parse time, naming the key or value
        let e = toml::from_str::<MadgwickSpec>("betta = 0.1").unwrap_err().to_string();
        assert!(e.contains("betta"), "{e}");
        let e = toml::from_str::<MadgwickSpec>("init = \"first\"").unwrap_err().to_string();
        assert!(e.contains("first_sample"), "{e}");
        // documented defaults
        let d: MadgwickSpec = toml::from_str("").unwrap();
        assert_eq!(d, MadgwickSpec::default());
        assert_eq!((d.beta, d.use_magnetometer, d.reference_code_mag_bug), (0.1, true, false));
        assert_eq!(d.init, InitMode::FirstSample);
    }
}
