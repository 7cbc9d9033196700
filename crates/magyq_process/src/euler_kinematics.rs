//! Euler-angle (DCM) EKF process model, `kind = "euler_kinematics"` (paper §2.1.1):
//! x = [e = (φ, θ, ψ) ZYX roll/pitch/yaw (rad, `Vector` block `attitude`), b_ω (3, rad/s)],
//! ė = W(e)(ω − b) (see [`crate::euler_rates`]), ḃ = 0 + random walk.
//!
//! Discretisation: explicit midpoint (RK2) with the rate u = ω − b held over the step,
//!
//! ```text
//! e_m = e + ½Ts·W(e)u,   e⁺ = canon(e + Ts·W(e_m)u)
//! ∂e⁺/∂e = D⁺·(I + Ts·A(e_m)(I + ½Ts·A(e)))·D,   ∂e⁺/∂b = −Ts·D⁺·(W(e_m) + ½Ts·A(e_m)W(e))
//! Q = blkdiag( G·diag(N²/Ts)·Gᵀ,  diag(σ_bω²)·Ts ),  G = ∂e⁺/∂b
//! ```
//!
//! with A = ∂(W u)/∂e, and `canon` the equivalent angles with θ ∈ [−90°, 90°], φ, ψ ∈ [−180°,
//! 180°) (D, D⁺ = diag(1, −1, 1) when θ is reflected, else I). The input is canonicalised first
//! because the updates may leave θ past ±90°.
//!
//! **Gimbal lock**: |cos θ| is clamped to ≥ `min_cos_pitch` inside W (sign kept), so the
//! model never produces NaN or Inf. Near ±90° rate errors reach roll and yaw amplified by
//! 1/cos θ, and inside the clamp those rates saturate at |u|/`min_cos_pitch`: the propagated
//! attitude degrades — a property of the parameterization that the gravity and magnetic
//! updates have to repair. Measured on a simulated sweep through the lock (tests/
//! baselines_broad.rs): 20 s of propagation alone 1.17° against 0.12° for the MEKF; with the
//! vector updates 0.52° near the lock against 0.04°.

use magyq_ekf::{BlockKind, MatWriter, ModelError, ProcessModel, StateLayout};
use magyq_geometry::{
    EulerZyx, Quat, euler_zyx_from_quat, quat_from_euler_zyx, quat_from_rotation_vector,
};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError, positive};
use magyq_state::{PartState, StateError};
use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::InitialGyroBias;
use crate::attitude::{AttitudeProcess, InitialConditions, ProcessModelSpec, VarianceCeiling};
use crate::euler_rates::{canonical_euler, euler_rate_jacobian, euler_rate_matrix};
use crate::rate_hold::{GyroSample, RateHold, checked_dt, restore_hold, save_hold};
use crate::rate_noise::{self, RateNoise, RateNoiseFields, blocks};
use crate::transition::Transition;

/// Default variance ceiling of the Euler angles, rad² (σ = 100 rad): far past any angle, so
/// that the updates still treat an angle lost at gimbal lock as unknown. π²/3 (an angle
/// uniform over a turn) slowed the repair after the lock on BROAD trials 28 and 29
/// (4.49° → 7.54°, 2.73° → 3.22° total RMSE); 10⁴ is never reached on the 20 BROAD trials.
pub const DEFAULT_MAX_ANGLE_VARIANCE: f64 = 1e4;

/// Spec of `kind = "euler_kinematics"`. Noise values are continuous densities (σ²·Ts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EulerKinematicsSpec {
    /// Gyro white-noise density N (ARW) per axis, rad/s/√Hz. Default: paper Table 2 read as
    /// °/s/√Hz (0.00413, 0.00445, 0.00442 °/s/√Hz).
    pub gyro_noise_rad_s_sqrt_hz: [f64; 3],
    /// Gyro bias random-walk density σ_bω per axis, rad/s/√s (Eq 15). Default: Table 2 rate
    /// random walk read in degrees (0.00158, 0.00142, 0.00157 °/s/√s).
    pub gyro_bias_rw_rad_s_sqrt_s: [f64; 3],
    /// Which reading is held over [t_{k−1}, t_k]: `"previous"` (default, zero-order hold of
    /// y_g(t_{k−1}), math §10.2) or `"current"` (y_g(t_k), a rate averaged over the interval).
    pub gyro_sample: GyroSample,
    /// Initial std of each Euler angle, rad. Default 2°.
    pub initial_attitude_std_rad: f64,
    /// Initial gyro bias std, rad/s. Default 0.5 °/s.
    pub initial_gyro_bias_std_rad_s: f64,
    /// Where the bias starts: `"static_window"` (default) or `"zero"`.
    pub initial_gyro_bias: InitialGyroBias,
    /// Gimbal-lock clamp: smallest |cos θ| used in W(e) (0 < value ≤ 1); |tan θ| and
    /// |1/cos θ| never exceed its inverse. Default 1e-3 (pitch within 0.057° of ±90°).
    pub min_cos_pitch: f64,
    /// Rate-proportional gyro noise density k, 1/√Hz: each axis' white-noise density becomes
    /// √(N² + (k‖ω̂‖)²), for scale-factor and misalignment errors that grow with the rate.
    /// Default 0.
    pub gyro_scale_noise_sqrt_s: f64,
    /// Variance ceiling of the Euler-angle block, rad²: after every propagation, directions of
    /// the block whose variance passes it are shrunk to it (the others and their correlations
    /// are kept). Near gimbal lock with rejected updates the variances otherwise grow by up to
    /// 1/`min_cos_pitch`² per step until P is numerically singular. Default
    /// [`DEFAULT_MAX_ANGLE_VARIANCE`] (10⁴ rad²).
    pub max_angle_variance_rad2: f64,
}

impl Default for EulerKinematicsSpec {
    fn default() -> Self {
        Self {
            gyro_noise_rad_s_sqrt_hz: rate_noise::DEFAULT_GYRO_NOISE,
            gyro_bias_rw_rad_s_sqrt_s: rate_noise::DEFAULT_GYRO_BIAS_RW,
            gyro_sample: GyroSample::Previous,
            initial_attitude_std_rad: rate_noise::DEFAULT_ATTITUDE_STD,
            initial_gyro_bias_std_rad_s: rate_noise::DEFAULT_BIAS_STD,
            initial_gyro_bias: InitialGyroBias::StaticWindow,
            min_cos_pitch: 1e-3,
            gyro_scale_noise_sqrt_s: 0.0,
            max_angle_variance_rad2: DEFAULT_MAX_ANGLE_VARIANCE,
        }
    }
}

impl EulerKinematicsSpec {
    /// Validates and builds the concrete model.
    pub fn build_model(&self, path: &KeyPath) -> Result<EulerKinematicsModel, SpecError> {
        let noise = RateNoise::new(
            path,
            &RateNoiseFields {
                gyro_noise: self.gyro_noise_rad_s_sqrt_hz,
                bias_rw: self.gyro_bias_rw_rad_s_sqrt_s,
                attitude_std: self.initial_attitude_std_rad,
                bias_std: self.initial_gyro_bias_std_rad_s,
                initial_bias: self.initial_gyro_bias,
                gyro_sample: self.gyro_sample,
                scale_noise: self.gyro_scale_noise_sqrt_s,
            },
        )?;
        positive(path, "min_cos_pitch", self.min_cos_pitch)?;
        if self.min_cos_pitch > 1.0 {
            return Err(SpecError::new(
                path.key("min_cos_pitch"),
                format!("must be ≤ 1 (a cosine), got {}", self.min_cos_pitch),
            ));
        }
        positive(path, "max_angle_variance_rad2", self.max_angle_variance_rad2)?;
        let layout = StateLayout::new()
            .with_block(blocks::ATTITUDE, BlockKind::Vector, 3)
            .and_then(|l| l.with_block(blocks::GYRO_BIAS, BlockKind::Vector, 3))
            .map_err(|e| SpecError::new(path.clone(), e.to_string()))?;
        Ok(EulerKinematicsModel {
            noise,
            min_cos: self.min_cos_pitch,
            max_angle_variance: self.max_angle_variance_rad2,
            layout,
            hold: RateHold::new(noise.gyro_sample),
            increment: None,
        })
    }
}

impl magyq_spec::Kind for EulerKinematicsSpec {
    const KIND: &'static str = "euler_kinematics";
}

magyq_spec::inventory::submit!(crate::process_part::<EulerKinematicsSpec>(
    "roll/pitch/yaw Euler-rate kinematics with rate bias (DCM EKF)"
));

#[typetag::serde(name = "euler_kinematics")]
impl ProcessModelSpec for EulerKinematicsSpec {
    fn build(&self, path: &KeyPath) -> Result<Box<dyn AttitudeProcess>, SpecError> {
        Ok(Box::new(self.build_model(path)?))
    }
}

/// The Euler-angle rate-bias model built from an [`EulerKinematicsSpec`].
#[derive(Debug, Clone)]
pub struct EulerKinematicsModel {
    noise: RateNoise,
    min_cos: f64,
    max_angle_variance: f64,
    layout: StateLayout,
    hold: RateHold,
    increment: Option<Quat>,
}

/// diag(1, −1, 1) when θ was reflected, else I (the Jacobian of [`canonical_euler`]).
fn reflection(flipped: bool) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, if flipped { -1.0 } else { 1.0 }, 1.0))
}

impl EulerKinematicsModel {
    /// The gimbal-lock clamp on |cos θ|.
    pub fn min_cos_pitch(&self) -> f64 {
        self.min_cos
    }

    /// One step from x = [e, b] with gyro reading `gyro_b` held for `dt_s`; x⁺, F and Q as
    /// in the module docs (x⁺ in canonical angles).
    pub fn transition(
        &self,
        x: &SVector<f64, 6>,
        gyro_b: &Vector3<f64>,
        dt_s: f64,
    ) -> Transition<6, 6> {
        let (e, flip_in) = canonical_euler(&Vector3::new(x[0], x[1], x[2]));
        let b = Vector3::new(x[3], x[4], x[5]);
        let u = gyro_b - b;
        let c = self.min_cos;
        let w0 = euler_rate_matrix(&e, c);
        let a0 = euler_rate_jacobian(&e, &u, c);
        let e_m = e + w0 * u * (0.5 * dt_s);
        let w_m = euler_rate_matrix(&e_m, c);
        let a_m = euler_rate_jacobian(&e_m, &u, c);
        let (e_next, flip_out) = canonical_euler(&(e + w_m * u * dt_s));
        let d_out = reflection(flip_out);
        let i3 = Matrix3::identity();
        let f_ee = d_out * (i3 + a_m * (i3 + a0 * (0.5 * dt_s)) * dt_s) * reflection(flip_in);
        let g = d_out * (w_m + a_m * w0 * (0.5 * dt_s)) * (-dt_s);
        let mut x_next = *x;
        x_next.fixed_rows_mut::<3>(0).copy_from(&e_next);
        let mut f = SMatrix::<f64, 6, 6>::zeros();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&f_ee);
        f.fixed_view_mut::<3, 3>(0, 3).copy_from(&g);
        f.fixed_view_mut::<3, 3>(3, 3).copy_from(&i3);
        let mut qn = SMatrix::<f64, 6, 6>::zeros();
        qn.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.noise.attitude_q(&g, dt_s, &u));
        qn.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.noise.bias_q(dt_s));
        Transition { x_next, f, q: qn, increment: quat_from_rotation_vector(&(u * dt_s)) }
    }

    /// Propagations that reused the previous gyroscope reading.
    pub fn held_gyro_samples(&self) -> u64 {
        self.hold.held()
    }
}

impl ProcessModel<Epoch> for EulerKinematicsModel {
    fn name(&self) -> &str {
        "euler_kinematics"
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        save_hold(self.name(), &self.hold, self.increment)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let kind = self.name().to_owned();
        restore_hold(slot, state, &kind, &mut self.hold, &mut self.increment)
    }

    fn predict(
        &mut self,
        ctx: &Epoch,
        x: &mut [f64],
        f: &mut MatWriter<'_>,
        q: &mut MatWriter<'_>,
    ) -> Result<(), ModelError> {
        let dt_s = checked_dt(ctx)?;
        let gyro_b = self.hold.rate(ctx)?;
        let step = self.transition(&SVector::<f64, 6>::from_column_slice(&x[..6]), &gyro_b, dt_s);
        x[..6].copy_from_slice(step.x_next.as_slice());
        f.set_block(0, 0, &step.f);
        q.set_block(0, 0, &step.q);
        self.increment = Some(step.increment);
        Ok(())
    }
}

impl AttitudeProcess for EulerKinematicsModel {
    fn layout(&self) -> &StateLayout {
        &self.layout
    }

    fn initialise(&mut self, init: &InitialConditions<'_>, x: &mut [f64], p0: &mut DMatrix<f64>) {
        let e = euler_zyx_from_quat(init.q_nav_from_body);
        x[..3].copy_from_slice(&[e.roll_rad, e.pitch_rad, e.yaw_rad]);
        x[3..6].copy_from_slice(self.noise.initial_bias(init.window).as_slice());
        p0.fill(0.0);
        for i in 0..3 {
            p0[(i, i)] = self.noise.attitude_std.powi(2);
            p0[(3 + i, 3 + i)] = self.noise.bias_std.powi(2);
        }
        self.hold.reset();
        self.increment = None;
    }

    fn q_nav_from_body(&self, x: &[f64]) -> Quat {
        quat_from_euler_zyx(&EulerZyx { roll_rad: x[0], pitch_rad: x[1], yaw_rad: x[2] })
    }

    fn record(&self, epoch: &mut Epoch) {
        epoch.increment = self.increment;
        epoch.accel_bias_before = None;
        epoch.accel_bias_decay = None;
    }

    fn variance_ceiling(&self) -> Option<VarianceCeiling> {
        Some(VarianceCeiling { dx_offset: 0, max_variance: self.max_angle_variance })
    }
}
