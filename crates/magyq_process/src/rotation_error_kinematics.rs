//! Multiplicative error-state EKF (MEKF) process model, `kind = "rotation_error_kinematics"`
//! (Lefferts, Markley & Shuster 1982; Markley 2003): nominal unit q_b^n with a 3-dim error
//! q = q̂ ⊗ (1, δθ/2) (`BlockKind::RotationError`), and b_ω (3, rad/s).
//!
//! q⁺ = q ⊗ q_ω, q_ω = exp(φ), φ = (ω − b)·Ts; b⁺ = b. Writing the truth as
//! q̂ ⊗ δq ⊗ exp(φ − δb·Ts) and exp(φ + δ) ≈ exp(φ) ⊗ exp(J_r(φ) δ) gives
//!
//! ```text
//! F = | h2(q_ω)ᵀ   −J_r(φ)·Ts |     h2(q_ω)ᵀ = exp(−[φ]×) ≈ I − [ω̂]×Ts,  J_r ≈ I
//!     | 0           I3        |
//! Q = blkdiag( J_r·diag(N²)·J_rᵀ·Ts,  diag(σ_bω²)·Ts )
//! ```

use magyq_ekf::{BlockKind, MatWriter, ModelError, ProcessModel, StateLayout};
use magyq_geometry::{Quat, h2, quat_from_rotation_vector, quat_mul};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError};
use magyq_state::{PartState, StateError};
use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::InitialGyroBias;
use crate::accumulated::AccumulatedTransition;
use crate::attitude::{AttitudeProcess, InitialConditions, ProcessModelSpec};
use crate::rate_hold::{GyroSample, RateHold, checked_dt};
use crate::rate_noise::{self, RateNoise, RateNoiseFields, blocks};
use crate::so3::right_jacobian;
use crate::transition::Transition;

/// Spec of `kind = "rotation_error_kinematics"`. Noise values are continuous densities (σ²·Ts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RotationErrorKinematicsSpec {
    /// Gyro white-noise density N (ARW) per axis, rad/s/√Hz. Default: paper Table 2 read as
    /// °/s/√Hz (0.00413, 0.00445, 0.00442 °/s/√Hz).
    pub gyro_noise_rad_s_sqrt_hz: [f64; 3],
    /// Gyro bias random-walk density σ_bω per axis, rad/s/√s (Eq 15). Default: Table 2 rate
    /// random walk read in degrees (0.00158, 0.00142, 0.00157 °/s/√s).
    pub gyro_bias_rw_rad_s_sqrt_s: [f64; 3],
    /// Which reading is held over [t_{k−1}, t_k]: `"previous"` (default, zero-order hold of
    /// y_g(t_{k−1}), math §10.2) or `"current"` (y_g(t_k), a rate averaged over the interval).
    pub gyro_sample: GyroSample,
    /// Initial std of each component of δθ, rad. Default 2°.
    pub initial_attitude_std_rad: f64,
    /// Initial gyro bias std, rad/s. Default 0.5 °/s.
    pub initial_gyro_bias_std_rad_s: f64,
    /// Where the bias starts: `"static_window"` (default) or `"zero"`.
    pub initial_gyro_bias: InitialGyroBias,
    /// Rate-proportional gyro noise density k, 1/√Hz: each axis' white-noise density becomes
    /// √(N² + (k‖ω̂‖)²), for scale-factor and misalignment errors that grow with the rate.
    /// Default 0.
    pub gyro_scale_noise_sqrt_s: f64,
}

impl Default for RotationErrorKinematicsSpec {
    fn default() -> Self {
        Self {
            gyro_noise_rad_s_sqrt_hz: rate_noise::DEFAULT_GYRO_NOISE,
            gyro_bias_rw_rad_s_sqrt_s: rate_noise::DEFAULT_GYRO_BIAS_RW,
            gyro_sample: GyroSample::Previous,
            initial_attitude_std_rad: rate_noise::DEFAULT_ATTITUDE_STD,
            initial_gyro_bias_std_rad_s: rate_noise::DEFAULT_BIAS_STD,
            initial_gyro_bias: InitialGyroBias::StaticWindow,
            gyro_scale_noise_sqrt_s: 0.0,
        }
    }
}

impl RotationErrorKinematicsSpec {
    /// Validates and builds the concrete model.
    pub fn build_model(&self, path: &KeyPath) -> Result<RotationErrorKinematicsModel, SpecError> {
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
        let layout = StateLayout::new()
            .with_block(blocks::ATTITUDE, BlockKind::RotationError, 4)
            .and_then(|l| l.with_block(blocks::GYRO_BIAS, BlockKind::Vector, 3))
            .map_err(|e| SpecError::new(path.clone(), e.to_string()))?;
        Ok(RotationErrorKinematicsModel {
            noise,
            layout,
            hold: RateHold::new(noise.gyro_sample),
            increment: None,
            accumulated: AccumulatedTransition::default(),
        })
    }
}

impl magyq_spec::Kind for RotationErrorKinematicsSpec {
    const KIND: &'static str = "rotation_error_kinematics";
}

magyq_spec::inventory::submit!(crate::process_part::<RotationErrorKinematicsSpec>(
    "multiplicative error-state (3-D attitude error) with rate bias"
));

#[typetag::serde(name = "rotation_error_kinematics")]
impl ProcessModelSpec for RotationErrorKinematicsSpec {
    fn build(&self, path: &KeyPath) -> Result<Box<dyn AttitudeProcess>, SpecError> {
        Ok(Box::new(self.build_model(path)?))
    }
}

/// The multiplicative-error rate-bias model built from a [`RotationErrorKinematicsSpec`].
#[derive(Debug, Clone)]
pub struct RotationErrorKinematicsModel {
    noise: RateNoise,
    layout: StateLayout,
    hold: RateHold,
    increment: Option<Quat>,
    accumulated: AccumulatedTransition,
}

impl RotationErrorKinematicsModel {
    /// One step from x = [q, b] (nominal, 7) with gyro reading `gyro_b` held for `dt_s`;
    /// F and Q act on the error state [δθ, δb] (6), as in the module docs.
    pub fn transition(
        &self,
        x: &SVector<f64, 7>,
        gyro_b: &Vector3<f64>,
        dt_s: f64,
    ) -> Transition<7, 6> {
        let q = Quat::new(x[0], x[1], x[2], x[3]);
        let b = Vector3::new(x[4], x[5], x[6]);
        let phi = (gyro_b - b) * dt_s;
        let q_w = quat_from_rotation_vector(&phi);
        let mut x_next = *x;
        x_next.fixed_rows_mut::<4>(0).copy_from(&quat_mul(&q, &q_w));
        let g: Matrix3<f64> = right_jacobian(&phi) * (-dt_s);
        let mut f = SMatrix::<f64, 6, 6>::zeros();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&h2(&q_w).transpose());
        f.fixed_view_mut::<3, 3>(0, 3).copy_from(&g);
        f.fixed_view_mut::<3, 3>(3, 3).copy_from(&Matrix3::identity());
        let mut qn = SMatrix::<f64, 6, 6>::zeros();
        qn.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.noise.attitude_q(&g, dt_s, &(gyro_b - b)));
        qn.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.noise.bias_q(dt_s));
        Transition { x_next, f, q: qn, increment: q_w }
    }

    /// Propagations that reused the previous gyroscope reading.
    pub fn held_gyro_samples(&self) -> u64 {
        self.hold.held()
    }
}

/// The memory of a [`RotationErrorKinematicsModel`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RotationErrorMemory {
    hold: RateHold,
    increment: Option<Quat>,
    accumulated: AccumulatedTransition,
}

impl ProcessModel<Epoch> for RotationErrorKinematicsModel {
    fn name(&self) -> &str {
        "rotation_error_kinematics"
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        let m = RotationErrorMemory {
            hold: self.hold.clone(),
            increment: self.increment,
            accumulated: self.accumulated,
        };
        PartState::new(self.name(), 1, &m).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: RotationErrorMemory = magyq_state::load(slot, state, self.name(), 1)?;
        self.hold.restore_from(&m.hold).map_err(|r| StateError::invalid(slot, r))?;
        self.increment = m.increment;
        self.accumulated = m.accumulated;
        Ok(())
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
        let step = self.transition(&SVector::<f64, 7>::from_column_slice(&x[..7]), &gyro_b, dt_s);
        x[..7].copy_from_slice(step.x_next.as_slice());
        f.set_block(0, 0, &step.f);
        q.set_block(0, 0, &step.q);
        self.increment = Some(step.increment);
        Ok(())
    }

    fn accumulates(&self) -> bool {
        true
    }

    /// The mean of [`RotationErrorKinematicsModel::transition`], F and Q folded into the
    /// accumulator (`accumulated.rs`).
    fn accumulate(&mut self, ctx: &Epoch, x: &mut [f64]) -> Result<(), ModelError> {
        let dt_s = checked_dt(ctx)?;
        let gyro_b = self.hold.rate(ctx)?;
        let q = Quat::new(x[0], x[1], x[2], x[3]);
        let u = gyro_b - Vector3::new(x[4], x[5], x[6]);
        let phi = u * dt_s;
        let q_w = quat_from_rotation_vector(&phi);
        x[..4].copy_from_slice(quat_mul(&q, &q_w).as_slice());
        let g: Matrix3<f64> = right_jacobian(&phi) * (-dt_s);
        let q_aa = self.noise.attitude_q(&g, dt_s, &u);
        self.accumulated.push(&h2(&q_w).transpose(), &g, &q_aa, &self.noise.bias_q(dt_s));
        self.increment = Some(q_w);
        Ok(())
    }

    fn take_accumulated(&mut self, f: &mut MatWriter<'_>, q: &mut MatWriter<'_>) {
        self.accumulated.take(f, q);
    }
}

impl AttitudeProcess for RotationErrorKinematicsModel {
    fn layout(&self) -> &StateLayout {
        &self.layout
    }

    fn initialise(&mut self, init: &InitialConditions<'_>, x: &mut [f64], p0: &mut DMatrix<f64>) {
        x[..4].copy_from_slice(init.q_nav_from_body.as_slice());
        x[4..7].copy_from_slice(self.noise.initial_bias(init.window).as_slice());
        p0.fill(0.0);
        for i in 0..3 {
            p0[(i, i)] = self.noise.attitude_std.powi(2);
            p0[(3 + i, 3 + i)] = self.noise.bias_std.powi(2);
        }
        self.hold.reset();
        self.increment = None;
        self.accumulated = AccumulatedTransition::default();
    }

    fn q_nav_from_body(&self, x: &[f64]) -> Quat {
        Quat::new(x[0], x[1], x[2], x[3])
    }

    fn record(&self, epoch: &mut Epoch) {
        epoch.increment = self.increment;
        epoch.accel_bias_before = None;
        epoch.accel_bias_decay = None;
    }
}
