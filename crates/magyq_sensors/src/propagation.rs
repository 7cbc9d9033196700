//! What one propagation t_{k−1} → t_k did, as the updates read it: the record a process model
//! returns after `predict` and the pipeline passes on (`Epoch::propagation`), chained by
//! [`SinceReading`](crate::SinceReading) for MARU and AGU (math §8, Eqs 40–46).

use magyq_geometry::Quat;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The gyroscope quaternion bias a propagation subtracted (math §6, Eq 30).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroQuatBiasUsed {
    /// b̂_qω subtracted from q_yg (Eq 30).
    pub bias: Quat,
    /// dt/Ts₀: b_qω is the bias of one nominal period Ts₀ (Eq 24) and a longer or shorter
    /// step subtracts (dt/Ts₀)·b̂_qω, so ∂q̂_ω/∂b_qω = −(dt/Ts₀) I.
    #[serde(with = "magyq_state::float")]
    pub scale: f64,
}

/// One propagation step: the body rotation it applied and the bias terms it used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Propagation {
    /// q̂_ω, the one-step body rotation (math §6, Eqs 30–31, normalised; exp((ω − b̂)·Ts) for
    /// the rate-bias models).
    pub increment: Quat,
    /// b̂_qω and its scale, when the increment depends on b_qω (MAGYQ model); None otherwise.
    pub gyro_quat_bias: Option<GyroQuatBiasUsed>,
    /// β·Ts per axis of the accelerometer bias model (math §6, Eq 28:
    /// b_a(t_k) = (I − βTs) b_a(t_{k−1})), the decay AGU needs (Eq 46); None without b_a.
    pub accel_bias_decay: Option<Vector3<f64>>,
    /// Duration of the step, s.
    #[serde(with = "magyq_state::float")]
    pub dt_s: f64,
}

impl Propagation {
    /// A step whose increment does not depend on b_qω and that has no b_a (rate-bias models).
    pub fn rotation_only(increment: Quat, dt_s: f64) -> Self {
        Self { increment, gyro_quat_bias: None, accel_bias_decay: None, dt_s }
    }

    /// (scale, b̂_qω) as the chained rotation takes them: (0, 0) without a bias.
    pub fn bias_terms(&self) -> (f64, Quat) {
        self.gyro_quat_bias.map_or((0.0, Quat::zeros()), |b| (b.scale, b.bias))
    }
}
