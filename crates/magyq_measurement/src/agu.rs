//! Acceleration Gyroscope Update, AGU (paper §6.2, Eqs 44–46), also across multi-rate gaps.

use magyq_ekf::{MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq_geometry::{Quat, conj, h2, h3};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError, non_negative_each, positive};
use nalgebra::{Matrix3, Matrix3x4, Vector3};
use serde::{Deserialize, Serialize};

use crate::common::{
    TwoEpochInputs, blocks, check_common, default_gyro_noise, require_attitude, require_vector,
    two_epoch_inputs, write_two_epoch_r,
};
use crate::spec::{BoxedMeasurement, MeasurementModelSpec};

/// AGU innovation and Jacobians from q̂_ω (or the chained Q over a gap), the accelerometer
/// readings y_a(t−1), y_a(t), the bias b = b̂_a(t−1) before the propagation and the decay
/// d = β·Ts per axis:
///
/// - f̂ = h2(q̄̂_ω)(y_a(t−1) − b) (Eq 44), y = y_a(t) − (f̂ + b) (Eq 45);
/// - H_gyro_quat_bias = −h3(q̂_ω, y_a(t−1) − b), H_accel_bias = I − diag(d) − h2(q̄̂_ω) (Eq 46).
///
/// Both are exact derivatives w.r.t. δb_qω (q_ω = q̂_ω − δb_qω) and δb_a(t−1) when
/// y_a(t) = h2(q̄_ω)(y_a(t−1) − b_a(t−1)) + (I − diag(d)) b_a(t−1) (Eq 28).
#[inline]
pub fn agu_innovation(
    q_w: &Quat,
    y_prev: &Vector3<f64>,
    y_now: &Vector3<f64>,
    bias_prev: &Vector3<f64>,
    decay: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3x4<f64>, Matrix3<f64>) {
    let f_prev = y_prev - bias_prev;
    let rot = h2(&conj(q_w));
    let f_hat = rot * f_prev;
    let innov = y_now - (f_hat + bias_prev);
    let h_accel_bias = Matrix3::identity() - Matrix3::from_diagonal(decay) - rot;
    (innov, -h3(q_w, &f_prev), h_accel_bias)
}

/// Spec of `kind = "agu"`: the AGU update of Eqs 44–46 between an accelerometer reading and
/// the previous one.
///
/// As for MARU the previous reading y_a(t_j) may be several steps old: q̂_ω is the chained
/// rotation Q re-linearised at the current b̂_qω (bias columns −h3(Q, y_a(t_j) − b̂_a(t_j))·J),
/// b̂_a(t_j) is the estimate after the updates of t_j, and βTs of Eq 46 is the compounded
/// decay 1 − Π(1 − β dt) since t_j. Applies when the epoch has a reading, the pipeline passed
/// the previous one (`Epoch::acc_since`, within `max_gap_s`) and the acceleration detector is
/// in one period at both. Needs an `attitude` block, `gyro_quat_bias` (`Vector`, 4) and
/// `accel_bias` (`Vector`, 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AguSpec {
    /// Accelerometer white-noise std σ_a (Eq 12), m/s²; R = 2σ_a² I3 · r_inflation (Eq 46).
    /// Default 0.05.
    pub sigma_m_s2: f64,
    /// Add the gyro-quaternion noise term h3 Σ_qω h3ᵀ to R (math §11 item 6), Σ_qω over the
    /// whole gap (N²·T/4, T = time since the previous reading). Default false.
    pub include_gyro_noise: bool,
    /// Gyro white-noise density N per axis, rad/s/√Hz; Σ_qω = diag(0, N_i²·Ts/4) (Eq 24).
    /// Used only with `include_gyro_noise`. Default: Table 2 ARW read as °/s/√Hz, in rad.
    pub gyro_noise_rad_s_sqrt_hz: [f64; 3],
    /// Chi-square gate on the NIS (3 dof). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2_gate: Option<f64>,
    /// Factor on R (math §11 item 6). Default 1.0, > 0.
    pub r_inflation: f64,
}

impl Default for AguSpec {
    fn default() -> Self {
        Self {
            sigma_m_s2: 0.05,
            include_gyro_noise: false,
            gyro_noise_rad_s_sqrt_hz: default_gyro_noise(),
            chi2_gate: None,
            r_inflation: 1.0,
        }
    }
}

impl AguSpec {
    /// Validates the spec against `layout` and builds the model.
    pub fn build_model(&self, path: &KeyPath, layout: &StateLayout) -> Result<Agu, SpecError> {
        positive(path, "sigma_m_s2", self.sigma_m_s2)?;
        non_negative_each(path, "gyro_noise_rad_s_sqrt_hz", &self.gyro_noise_rad_s_sqrt_hz)?;
        check_common(path, self.chi2_gate, self.r_inflation)?;
        require_attitude(layout, path)?;
        let (gyro_bias_x, gyro_bias_dx) = require_vector(layout, path, blocks::GYRO_QUAT_BIAS, 4)?;
        let (_, accel_bias_dx) = require_vector(layout, path, blocks::ACCEL_BIAS, 3)?;
        Ok(Agu { spec: self.clone(), gyro_bias_x, gyro_bias_dx, accel_bias_dx })
    }
}

impl magyq_spec::Kind for AguSpec {
    const KIND: &'static str = "agu";
}

magyq_spec::inventory::submit!(crate::measurement_part::<AguSpec>(
    "acceleration gradient update (Eqs 44–46)"
));

#[typetag::serde(name = "agu")]
impl MeasurementModelSpec for AguSpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        Ok(Box::new(self.build_model(path, layout)?))
    }
}

/// The AGU update built from an [`AguSpec`].
#[derive(Debug, Clone)]
pub struct Agu {
    spec: AguSpec,
    gyro_bias_x: usize,
    gyro_bias_dx: usize,
    accel_bias_dx: usize,
}

impl MeasurementModel<Epoch> for Agu {
    fn name(&self) -> &str {
        "agu"
    }

    fn dim(&self) -> usize {
        3
    }

    fn chi2_gate(&self) -> Option<f64> {
        self.spec.chi2_gate
    }

    fn measure(
        &mut self,
        ctx: &Epoch,
        x: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        let (reading, since) = (ctx.sample.acc_b, ctx.acc_since.as_ref());
        let inputs = two_epoch_inputs(reading, since, &ctx.acc, x, self.gyro_bias_x, ctx.index)?;
        let Some(TwoEpochInputs { y_now, since, q_w }) = inputs else { return Ok(false) };
        let (y_prev, b, d) = (since.reading, since.accel_bias_b, since.accel_bias_decay);
        let (innov, h_gyro, h_accel) = agu_innovation(&q_w, &y_prev, &y_now, &b, &d);
        y.copy_from_slice(innov.as_slice());
        // −h3(Q, y_a(t_j) − b̂_a)·J, J = −∂Q/∂b_qω (= (dt/Ts₀)·I for one step)
        h.set_block(0, self.gyro_bias_dx, &since.rotation.times_bias_jacobian(&h_gyro));
        h.set_block(0, self.accel_bias_dx, &h_accel);
        let s = &self.spec;
        let f_prev = y_prev - b;
        let gap_s = since.rotation.elapsed_s();
        let noise =
            s.include_gyro_noise.then_some((&q_w, &f_prev, &s.gyro_noise_rad_s_sqrt_hz, gap_s));
        write_two_epoch_r(r, 2.0 * s.sigma_m_s2 * s.sigma_m_s2, noise, s.r_inflation)?;
        Ok(true)
    }
}
