//! MARG quaternion EKF process model, `kind = "quaternion_kinematics"` (Marins et al., IROS
//! 2001 style): x = [q_b^n (4, additive error as MAGYQ's Eq 27), b_ω (3, rad/s)].
//!
//! The kinematics q̇ = ½ q ⊗ (0, ω − b) (Eq 10) over one period: q⁺ = q ⊗ exp((ω − b)·Ts)
//! (Eqs 17–18 with the bias-corrected rate), b⁺ = b (Eq 15).
//! Error transition (x = x̂ + δx, derivatives of the unnormalised product, as Eq 32):
//!
//! ```text
//! F = | C(q_ω)   −M(q̂)·J_exp(φ)·Ts |      φ = (ω − b̂)·Ts,  J_exp = ∂exp(φ)/∂φ (4×3)
//!     | 0          I3              |
//! Q = blkdiag( G·diag(N²/Ts)·Gᵀ,  diag(σ_bω²)·Ts ),   G = −M(q̂)·J_exp(φ)·Ts
//! ```

use magyq_ekf::{BlockKind, MatWriter, ModelError, ProcessModel, StateLayout};
use magyq_geometry::{Quat, c_matrix, m_matrix, quat_from_rotation_vector, quat_mul};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError};
use magyq_state::{PartState, StateError};
use nalgebra::{DMatrix, Matrix3, Matrix4, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::InitialGyroBias;
use crate::attitude::{AttitudeProcess, InitialConditions, ProcessModelSpec};
use crate::rate_hold::{GyroSample, RateHold, checked_dt, restore_hold, save_hold};
use crate::rate_noise::{self, RateNoise, RateNoiseFields, blocks};
use crate::so3::exp_jacobian;
use crate::transition::Transition;

/// Spec of `kind = "quaternion_kinematics"`. Noise values are continuous densities (σ²·Ts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuaternionKinematicsSpec {
    /// Gyro white-noise density N (ARW) per axis, rad/s/√Hz. Default: paper Table 2 read as
    /// °/s/√Hz (0.00413, 0.00445, 0.00442 °/s/√Hz).
    pub gyro_noise_rad_s_sqrt_hz: [f64; 3],
    /// Gyro bias random-walk density σ_bω per axis, rad/s/√s (Eq 15). Default: Table 2 rate
    /// random walk read in degrees (0.00158, 0.00142, 0.00157 °/s/√s).
    pub gyro_bias_rw_rad_s_sqrt_s: [f64; 3],
    /// Which reading is held over [t_{k−1}, t_k]: `"previous"` (default, zero-order hold of
    /// y_g(t_{k−1}), math §10.2) or `"current"` (y_g(t_k), a rate averaged over the interval).
    pub gyro_sample: GyroSample,
    /// Initial attitude std, rad, mapped as (σ/2)²(I − q qᵀ). Default 2°.
    pub initial_attitude_std_rad: f64,
    /// Initial gyro bias std, rad/s. Default 0.5 °/s.
    pub initial_gyro_bias_std_rad_s: f64,
    /// Where the bias starts: `"static_window"` (default, mean rate of the static window) or `"zero"`.
    pub initial_gyro_bias: InitialGyroBias,
    /// Rate-proportional gyro noise density k, 1/√Hz: each axis' white-noise density becomes
    /// √(N² + (k‖ω̂‖)²), for scale-factor and misalignment errors that grow with the rate.
    /// Default 0.
    pub gyro_scale_noise_sqrt_s: f64,
}

impl Default for QuaternionKinematicsSpec {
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

impl QuaternionKinematicsSpec {
    /// Validates and builds the concrete model.
    pub fn build_model(&self, path: &KeyPath) -> Result<QuaternionKinematicsModel, SpecError> {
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
            .with_block(blocks::ATTITUDE, BlockKind::Quaternion, 4)
            .and_then(|l| l.with_block(blocks::GYRO_BIAS, BlockKind::Vector, 3))
            .map_err(|e| SpecError::new(path.clone(), e.to_string()))?;
        Ok(QuaternionKinematicsModel {
            noise,
            layout,
            hold: RateHold::new(noise.gyro_sample),
            increment: None,
        })
    }
}

impl magyq_spec::Kind for QuaternionKinematicsSpec {
    const KIND: &'static str = "quaternion_kinematics";
}

magyq_spec::inventory::submit!(crate::process_part::<QuaternionKinematicsSpec>(
    "additive quaternion kinematics with gyro rate bias (MARG EKF)"
));

#[typetag::serde(name = "quaternion_kinematics")]
impl ProcessModelSpec for QuaternionKinematicsSpec {
    fn build(&self, path: &KeyPath) -> Result<Box<dyn AttitudeProcess>, SpecError> {
        Ok(Box::new(self.build_model(path)?))
    }
}

/// The additive-quaternion rate-bias model built from a [`QuaternionKinematicsSpec`].
#[derive(Debug, Clone)]
pub struct QuaternionKinematicsModel {
    noise: RateNoise,
    layout: StateLayout,
    hold: RateHold,
    increment: Option<Quat>,
}

impl QuaternionKinematicsModel {
    /// One step from x = [q, b] with gyro reading `gyro_b` held for `dt_s`: q⁺ unnormalised
    /// (the engine normalises), F and Q as in the module docs.
    pub fn transition(
        &self,
        x: &SVector<f64, 7>,
        gyro_b: &Vector3<f64>,
        dt_s: f64,
    ) -> Transition<7, 7> {
        let q = Quat::new(x[0], x[1], x[2], x[3]);
        let b = Vector3::new(x[4], x[5], x[6]);
        let phi = (gyro_b - b) * dt_s;
        let q_w = quat_from_rotation_vector(&phi);
        let q_next = quat_mul(&q, &q_w);
        let mut x_next = *x;
        x_next.fixed_rows_mut::<4>(0).copy_from(&q_next);
        let g: SMatrix<f64, 4, 3> = m_matrix(&q) * exp_jacobian(&phi) * (-dt_s);
        let mut f = SMatrix::<f64, 7, 7>::zeros();
        f.fixed_view_mut::<4, 4>(0, 0).copy_from(&c_matrix(&q_w));
        f.fixed_view_mut::<4, 3>(0, 4).copy_from(&g);
        f.fixed_view_mut::<3, 3>(4, 4).copy_from(&Matrix3::identity());
        let mut qn = SMatrix::<f64, 7, 7>::zeros();
        qn.fixed_view_mut::<4, 4>(0, 0).copy_from(&self.noise.attitude_q(&g, dt_s, &(gyro_b - b)));
        qn.fixed_view_mut::<3, 3>(4, 4).copy_from(&self.noise.bias_q(dt_s));
        Transition { x_next, f, q: qn, increment: q_w }
    }

    /// Propagations that reused the previous gyroscope reading.
    pub fn held_gyro_samples(&self) -> u64 {
        self.hold.held()
    }
}

impl ProcessModel<Epoch> for QuaternionKinematicsModel {
    fn name(&self) -> &str {
        "quaternion_kinematics"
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
        let step = self.transition(&SVector::<f64, 7>::from_column_slice(&x[..7]), &gyro_b, dt_s);
        x[..7].copy_from_slice(step.x_next.as_slice());
        f.set_block(0, 0, &step.f);
        q.set_block(0, 0, &step.q);
        self.increment = Some(step.increment);
        Ok(())
    }
}

impl AttitudeProcess for QuaternionKinematicsModel {
    fn layout(&self) -> &StateLayout {
        &self.layout
    }

    fn initialise(&mut self, init: &InitialConditions<'_>, x: &mut [f64], p0: &mut DMatrix<f64>) {
        let q = init.q_nav_from_body;
        x[..4].copy_from_slice(q.as_slice());
        x[4..7].copy_from_slice(self.noise.initial_bias(init.window).as_slice());
        p0.fill(0.0);
        let var_q = (self.noise.attitude_std / 2.0).powi(2);
        let tangent = Matrix4::identity() - q * q.transpose();
        p0.view_mut((0, 0), (4, 4)).copy_from(&(tangent * var_q));
        for i in 0..3 {
            p0[(4 + i, 4 + i)] = self.noise.bias_std.powi(2);
        }
        self.hold.reset();
        self.increment = None;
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
