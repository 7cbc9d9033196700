//! MAGYQ gyroscope quaternion process model (paper §3.3–§4, Eqs 19–21, 26–32).
//!
//! The propagation t_{k−1} → t_k builds q_yg (Eq 19) from one gyroscope reading held over the
//! interval: `gyro_sample = "previous"` (default) holds y_g(t_{k−1}), the zero-order hold of
//! math §10.2 step 6; `"current"` uses y_g(t_k), for recordings whose sample k is the mean rate
//! over [t_{k−1}, t_k] (BROAD behaves so). F (Eq 32) and Qd (math §6) have the same form for
//! both; MARU and AGU read the increment q̂_ω that was actually propagated (Eqs 40, 44), so they
//! follow whichever reading the propagation used.

use magyq_ekf::{BlockKind, MatWriter, ModelError, ProcessModel, StateLayout};
use magyq_geometry::{Quat, c_matrix, gyro_quaternion, m_matrix, normalize, quat_mul};
use magyq_sensors::{Epoch, GyroQuatBiasUsed, Propagation, blocks};
use magyq_spec::{KeyPath, SpecError, non_negative, non_negative_each, positive, positive_each};
use magyq_state::{PartState, StateError};
use nalgebra::{DMatrix, Matrix4, SMatrix, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::attitude::{AttitudeProcess, InitialConditions, ProcessModelSpec};
use crate::rate_hold::{GyroSample, RateHold, checked_dt};
use crate::slots::BlockSlot;

/// How the gyroscope quaternion bias starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialGyroBias {
    /// From the mean rate of the static window (b_qω ≈ (Ts/2)(0, ȳ_g), Eq 24).
    #[default]
    StaticWindow,
    /// Zero.
    Zero,
}

/// Spec of `kind = "gyro_quaternion"`. Noise values are continuous densities; the model
/// discretises them as σ²·Ts (math §6, Eq 28).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GyroQuaternionSpec {
    /// Gyro white-noise density N (ARW) per axis, rad/s/√Hz; σ_qω² = N²·Ts/4 (Eq 24).
    /// Default: Table 2 read as °/s/√Hz (0.00413, 0.00445, 0.00442 °/s/√Hz).
    pub gyro_noise_rad_s_sqrt_hz: [f64; 3],
    /// Gyro bias random-walk density σ_bω per axis, rad/s/√s; σ_bqω = (Ts/2)·σ_bω (Eq 21, 24).
    /// Default: Table 2 rate random walk read in degrees (0.00158, 0.00142, 0.00157 °/s/√s).
    pub gyro_bias_rw_rad_s_sqrt_s: [f64; 3],
    /// Which reading q_yg (Eq 19) is built from for [t_{k−1}, t_k]: `"previous"` (default,
    /// y_g(t_{k−1}), math §10.2) or `"current"` (y_g(t_k), a rate averaged over the interval).
    pub gyro_sample: GyroSample,
    /// Accelerometer bias correlation time T_c per axis, s; β = 1/T_c (Eq 13, Table 1).
    pub accel_bias_tau_s: [f64; 3],
    /// Steady-state std σ_GM of the accelerometer bias per axis, m/s²; Q = 2βσ_GM²·Ts
    /// (Table 1 "correlated noise", mg → m/s²).
    pub accel_bias_std_m_s2: [f64; 3],
    /// Keep b_qω[0] at zero (math §11 item 2). Default true.
    pub pin_scalar_bias: bool,
    /// Initial attitude std, rad (per axis, mapped to the quaternion as σ/2 on I − q qᵀ).
    pub initial_attitude_std_rad: f64,
    /// Initial gyro rate bias std, rad/s (mapped to b_qω as (Ts/2)·σ).
    pub initial_gyro_bias_std_rad_s: f64,
    /// Initial accelerometer bias std, m/s².
    pub initial_accel_bias_std_m_s2: f64,
    /// Where the gyro bias starts: `"static_window"` (default) or `"zero"`.
    pub initial_gyro_bias: InitialGyroBias,
}

const DEG: f64 = std::f64::consts::PI / 180.0;
const G0: f64 = 9.80665;

impl Default for GyroQuaternionSpec {
    fn default() -> Self {
        Self {
            gyro_noise_rad_s_sqrt_hz: [0.00413 * DEG, 0.00445 * DEG, 0.00442 * DEG],
            gyro_bias_rw_rad_s_sqrt_s: [0.00158 * DEG, 0.00142 * DEG, 0.00157 * DEG],
            gyro_sample: GyroSample::Previous,
            accel_bias_tau_s: [18.16, 48.05, 197.2],
            accel_bias_std_m_s2: [0.1484e-3 * G0, 0.0373e-3 * G0, 0.0881e-3 * G0],
            pin_scalar_bias: true,
            initial_attitude_std_rad: 2.0 * DEG,
            initial_gyro_bias_std_rad_s: 0.5 * DEG,
            initial_accel_bias_std_m_s2: 0.05,
            initial_gyro_bias: InitialGyroBias::StaticWindow,
        }
    }
}

impl GyroQuaternionSpec {
    /// Validates and builds the concrete model.
    pub fn build_model(&self, path: &KeyPath) -> Result<GyroQuaternionModel, SpecError> {
        non_negative_each(path, "gyro_noise_rad_s_sqrt_hz", &self.gyro_noise_rad_s_sqrt_hz)?;
        non_negative_each(path, "gyro_bias_rw_rad_s_sqrt_s", &self.gyro_bias_rw_rad_s_sqrt_s)?;
        positive_each(path, "accel_bias_tau_s", &self.accel_bias_tau_s)?;
        non_negative_each(path, "accel_bias_std_m_s2", &self.accel_bias_std_m_s2)?;
        positive(path, "initial_attitude_std_rad", self.initial_attitude_std_rad)?;
        non_negative(path, "initial_gyro_bias_std_rad_s", self.initial_gyro_bias_std_rad_s)?;
        non_negative(path, "initial_accel_bias_std_m_s2", self.initial_accel_bias_std_m_s2)?;
        let layout = StateLayout::new()
            .with_block(blocks::ATTITUDE, BlockKind::Quaternion, 4)
            .and_then(|l| l.with_block(blocks::GYRO_QUAT_BIAS, BlockKind::Vector, 4))
            .and_then(|l| l.with_block(blocks::ACCEL_BIAS, BlockKind::Vector, 3))
            .map_err(|e| SpecError::new(path.clone(), e.to_string()))?;
        let beta = Vector3::from_fn(|i, _| 1.0 / self.accel_bias_tau_s[i]);
        Ok(GyroQuaternionModel {
            spec: self.clone(),
            attitude: BlockSlot::of(&layout, blocks::ATTITUDE, path)?,
            gyro_quat_bias: BlockSlot::of(&layout, blocks::GYRO_QUAT_BIAS, path)?,
            accel_bias: BlockSlot::of(&layout, blocks::ACCEL_BIAS, path)?,
            layout,
            beta,
            hold: RateHold::new(self.gyro_sample),
            propagation: None,
            nominal_dt_s: None,
        })
    }
}

impl magyq_spec::Kind for GyroQuaternionSpec {
    const KIND: &'static str = "gyro_quaternion";
}

magyq_spec::inventory::submit!(crate::process_part::<GyroQuaternionSpec>(
    "MAGYQ gyroscope quaternion model: [q, b_qω, b_a] (Eqs 19–32)"
));

#[typetag::serde(name = "gyro_quaternion")]
impl ProcessModelSpec for GyroQuaternionSpec {
    fn build(&self, path: &KeyPath) -> Result<Box<dyn AttitudeProcess>, SpecError> {
        Ok(Box::new(self.build_model(path)?))
    }
}

/// The MAGYQ process model: x = [q_b^n, b_qω, b_a] (Eq 26), propagated by Eqs 29–31 and 28,
/// error transition F of Eq 32, and Qd of math §6.
#[derive(Debug, Clone)]
pub struct GyroQuaternionModel {
    spec: GyroQuaternionSpec,
    layout: StateLayout,
    /// Where q_b^n, b_qω and b_a sit (the layout is [attitude, gyro_quat_bias, accel_bias],
    /// contiguous: F and Qd write the bias rows as one run of the diagonal).
    attitude: BlockSlot,
    gyro_quat_bias: BlockSlot,
    accel_bias: BlockSlot,
    beta: Vector3<f64>,
    hold: RateHold,
    /// What the last propagation did (q̂_ω, b̂_qω and dt/Ts₀ of Eq 30, βTs of Eq 28).
    propagation: Option<Propagation>,
    nominal_dt_s: Option<f64>,
}

impl GyroQuaternionModel {
    /// β = 1/T_c per axis, 1/s.
    pub fn beta(&self) -> &Vector3<f64> {
        &self.beta
    }

    /// Propagations that reused the previous gyroscope reading because the sample had none.
    pub fn held_gyro_samples(&self) -> u64 {
        self.hold.held()
    }

    /// Which gyroscope reading the propagation holds over [t_{k−1}, t_k].
    pub fn gyro_sample(&self) -> GyroSample {
        self.hold.which()
    }

    /// The error-state transition F of Eq 32 for attitude `q`, one-step rotation `q_w` and
    /// period `dt_s`, written into `f` (11×11, zeroed).
    pub fn write_transition(&self, q: &Quat, q_w: &Quat, dt_s: f64, f: &mut MatWriter<'_>) {
        self.write_scaled_transition(q, q_w, dt_s, 1.0, f);
    }

    /// F of Eq 32 for a step of `k` = dt/Ts₀ nominal periods: the b_qω block is −k·M(q̂),
    /// since the step subtracts k·b_qω (Eq 30). `f` is zeroed: only the non-zeros are written.
    fn write_scaled_transition(
        &self,
        q: &Quat,
        q_w: &Quat,
        dt_s: f64,
        k: f64,
        f: &mut MatWriter<'_>,
    ) {
        // rows of the attitude: [C(q̂_ω) | −k M(q̂)], one block (b_qω follows the attitude)
        let (c, m) = (c_matrix(q_w), -m_matrix(q));
        let m = if k == 1.0 { m } else { m * k };
        let a = self.attitude.dx;
        f.set_block(
            a,
            a,
            &SMatrix::<f64, 4, 8>::from_fn(|i, j| if j < 4 { c[(i, j)] } else { m[(i, j - 4)] }),
        );
        // I4 for b_qω, (I − βTs) for b_a (Eq 28): one run of the diagonal over both blocks
        let b = &self.beta;
        let decay = [1.0 - b[0] * dt_s, 1.0 - b[1] * dt_s, 1.0 - b[2] * dt_s];
        let run = [1.0, 1.0, 1.0, 1.0, decay[0], decay[1], decay[2]];
        f.set_diagonal_block(self.gyro_quat_bias.dx, &run);
    }

    /// Discrete process noise Qd of math §6 for attitude `q` and period `dt_s`, into `q_out`.
    pub fn write_noise(&self, q: &Quat, dt_s: f64, q_out: &mut MatWriter<'_>) {
        let s = &self.spec;
        // Σ_qω = diag(0, σ²), σ_qω² = N²·Ts/4 (Eq 24 with σ_d² = N²/Ts)
        let sigma_qw = Vector4::new(
            0.0,
            s.gyro_noise_rad_s_sqrt_hz[0].powi(2) * dt_s / 4.0,
            s.gyro_noise_rad_s_sqrt_hz[1].powi(2) * dt_s / 4.0,
            s.gyro_noise_rad_s_sqrt_hz[2].powi(2) * dt_s / 4.0,
        );
        // M Σ_qω Mᵀ = Σ_k σ_k m_k m_kᵀ over the columns m_k of M(q̂) (σ_0 = 0); each entry
        // sums (m_ik m_jk) σ_k (for i ≤ j, mirrored), so the block is exactly symmetric (P
        // stays symmetric before the engine's own symmetrisation)
        let m = m_matrix(q);
        let mut q_att = Matrix4::zeros();
        for i in 0..4 {
            for j in i..4 {
                let v = (m[(i, 1)] * m[(j, 1)]) * sigma_qw[1]
                    + (m[(i, 2)] * m[(j, 2)]) * sigma_qw[2]
                    + (m[(i, 3)] * m[(j, 3)]) * sigma_qw[3];
                (q_att[(i, j)], q_att[(j, i)]) = (v, v);
            }
        }
        q_out.set_block(self.attitude.dx, self.attitude.dx, &q_att);
        let half_dt2 = (dt_s / 2.0).powi(2);
        // b_qω[0] (zero when pinned; Q is zeroed), b_qω[1..4], b_a: one run of the diagonal
        let b0 = if s.pin_scalar_bias {
            0.0
        } else {
            let mean_rw2 = s.gyro_bias_rw_rad_s_sqrt_s.iter().map(|v| v * v).sum::<f64>() / 3.0;
            half_dt2 * mean_rw2 * dt_s
        };
        let rw = |i: usize| half_dt2 * s.gyro_bias_rw_rad_s_sqrt_s[i].powi(2) * dt_s;
        let gm = |i: usize| 2.0 * self.beta[i] * s.accel_bias_std_m_s2[i].powi(2) * dt_s;
        let run = [b0, rw(0), rw(1), rw(2), gm(0), gm(1), gm(2)];
        q_out.set_diagonal_block(self.gyro_quat_bias.dx, &run);
    }
}

/// The memory of a [`GyroQuaternionModel`] (what its next propagation and the updates read).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GyroQuaternionMemory {
    hold: RateHold,
    propagation: Option<Propagation>,
    nominal_dt_s: Option<f64>,
}

/// Version of [`GyroQuaternionMemory`] (2: the [`Propagation`] record).
const MEMORY_VERSION: u32 = 2;

impl ProcessModel<Epoch> for GyroQuaternionModel {
    fn name(&self) -> &str {
        "gyro_quaternion"
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        let m = GyroQuaternionMemory {
            hold: self.hold.clone(),
            propagation: self.propagation,
            nominal_dt_s: self.nominal_dt_s,
        };
        PartState::new(self.name(), MEMORY_VERSION, &m).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: GyroQuaternionMemory = magyq_state::load(slot, state, self.name(), MEMORY_VERSION)?;
        self.hold.restore_from(&m.hold).map_err(|r| StateError::invalid(slot, r))?;
        self.propagation = m.propagation;
        self.nominal_dt_s = m.nominal_dt_s;
        Ok(())
    }

    fn predict(
        &mut self,
        ctx: &Epoch,
        x: &mut [f64],
        f: &mut MatWriter<'_>,
        q_out: &mut MatWriter<'_>,
    ) -> Result<(), ModelError> {
        let dt_s = checked_dt(ctx)?;
        // y_g(t_{k−1}) (math §10.2 step 6) or y_g(t_k), held over [t_{k−1}, t_k]
        let gyro_b = self.hold.rate(ctx)?;
        let q = self.attitude.quat(x);
        let b_qw = self.gyro_quat_bias.quat(x);
        let q_yg = gyro_quaternion(&gyro_b, dt_s); // Eq 19
        // b_qω belongs to the nominal period Ts₀ (Eq 24: b_qω ≈ (Ts/2)(0, b_ω)); a longer or
        // shorter step (jitter, gaps, multi-rate input) subtracts it in proportion
        let ts0 = *self.nominal_dt_s.get_or_insert(dt_s);
        let k = dt_s / ts0;
        let q_w = normalize(&(q_yg - b_qw * k)) // Eq 30, normalised (math §6)
            .map_err(|e| ModelError::new(format!("sample {}: q_yg − b_qω: {e}", ctx.index)))?;
        self.propagation = Some(Propagation {
            increment: q_w,
            gyro_quat_bias: Some(GyroQuatBiasUsed { bias: b_qw, scale: k }),
            accel_bias_decay: Some(self.beta * dt_s),
            dt_s,
        });

        self.write_scaled_transition(&q, &q_w, dt_s, k, f);
        self.write_noise(&q, dt_s, q_out);

        let q_next = quat_mul(&q, &q_w); // Eq 31 (normalised by the engine's retraction)
        self.attitude.set_quat(x, &q_next);
        let ab = self.accel_bias.x;
        for i in 0..3 {
            x[ab + i] *= 1.0 - self.beta[i] * dt_s; // Eq 28
        }
        Ok(())
    }
}

impl AttitudeProcess for GyroQuaternionModel {
    fn layout(&self) -> &StateLayout {
        &self.layout
    }

    fn initialise(&mut self, init: &InitialConditions<'_>, x: &mut [f64], p0: &mut DMatrix<f64>) {
        let s = &self.spec;
        let q = init.q_nav_from_body;
        let (a, g, ab) = (self.attitude, self.gyro_quat_bias, self.accel_bias);
        a.set_quat(x, q);
        let half_dt = init.dt_s / 2.0;
        let b = match s.initial_gyro_bias {
            InitialGyroBias::StaticWindow => init.window.gyro_mean_b * half_dt,
            InitialGyroBias::Zero => Vector3::zeros(),
        };
        // b_qω = (0, b): the scalar part pinned at 0 (math §11 item 2)
        g.set_quat(x, &Quat::new(0.0, b[0], b[1], b[2]));
        ab.set_vec3(x, &Vector3::zeros());
        p0.fill(0.0);
        // attitude: (σ_θ/2)² on the tangent space, (σ_θ/2)² (I − q qᵀ)
        let var_q = (s.initial_attitude_std_rad / 2.0).powi(2);
        let tangent = Matrix4::identity() - q * q.transpose();
        p0.view_mut((a.dx, a.dx), (4, 4)).copy_from(&(tangent * var_q));
        let var_b = (half_dt * s.initial_gyro_bias_std_rad_s).powi(2);
        p0[(g.dx, g.dx)] = if s.pin_scalar_bias { 0.0 } else { var_b };
        for i in 0..3 {
            p0[(g.dx + 1 + i, g.dx + 1 + i)] = var_b;
            p0[(ab.dx + i, ab.dx + i)] = s.initial_accel_bias_std_m_s2.powi(2);
        }
        self.nominal_dt_s = Some(init.dt_s);
        // the static window's mean rate is the reading to hold if the first step after
        // initialisation starts from a sample without gyroscope (multi-rate input)
        self.hold.reset();
        self.hold.seed(init.window.gyro_mean_b);
        self.propagation = None;
    }

    fn q_nav_from_body(&self, x: &[f64]) -> Quat {
        self.attitude.quat(x)
    }

    fn propagation(&self) -> Option<Propagation> {
        self.propagation
    }
}
