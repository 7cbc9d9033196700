//! Magnetic Angular Rate Update, MARU (paper §6.2, Eqs 39–43), also across multi-rate gaps.

use magyq_ekf::{MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq_geometry::{Quat, conj, h2, h3};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError, non_negative_each, positive};
use nalgebra::{Matrix3x4, Vector3};
use serde::{Deserialize, Serialize};

use crate::common::{
    TwoEpochInputs, blocks, check_common, default_gyro_noise, require_attitude, require_vector,
    two_epoch_inputs, write_two_epoch_r,
};
use crate::spec::{BoxedMeasurement, MeasurementModelSpec};

/// MARU innovation and Jacobian from the rotation q̂_ω between two magnetometer readings (one
/// step, or the chained rotation Q over a multi-rate gap):
/// m̂ = h2(q̄̂_ω) y_m(t−1) (Eq 40), y = y_m(t) − m̂ (Eq 41), and
/// H_gyro_quat_bias = −h3(q̂_ω, y_m(t−1)) (Eq 42 with m^b(t) ← y_m(t), math §11 item 7).
///
/// H is the exact derivative of y w.r.t. δb_qω when the true one-step rotation is
/// q_ω = q̂_ω − δb_qω (Eq 20, δq_ω = −δb_qω), at any (also unnormalised) q̂_ω.
#[inline]
pub fn maru_innovation(
    q_w: &Quat,
    y_prev: &Vector3<f64>,
    y_now: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3x4<f64>) {
    let m_hat = h2(&conj(q_w)) * y_prev;
    (y_now - m_hat, -h3(q_w, y_prev))
}

/// Spec of `kind = "maru"`: the MARU update of Eqs 40–42 between a magnetometer reading and
/// the previous one.
///
/// The previous reading y_m(t_j) may be several propagation steps old (a slower magnetometer,
/// held or dropped samples): q̂_ω is then the chained rotation Q = q̂_ω,j+1 ⊗ … ⊗ q̂_ω,k,
/// re-linearised at the current b̂_qω, and the bias columns are −h3(Q, y_m(t_j))·J with
/// J = −∂Q/∂b_qω ([`magyq_sensors::AccumulatedRotation`]); for one step this is Eq 42.
/// Applies when the epoch has a reading, the pipeline passed the previous one
/// (`Epoch::mag_since`, within the filter's `max_gap_s`), and the magnetic detector is in
/// one period at both. Needs an `attitude` block and `gyro_quat_bias` (`Vector`, 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaruSpec {
    /// Magnetometer white-noise std σ_m (Eq 11), µT; R = 2σ_m² I3 · r_inflation (Eq 42).
    /// Default 1.0.
    pub sigma_ut: f64,
    /// Add the gyro-quaternion noise term h3 Σ_qω h3ᵀ to R (math §11 item 6), Σ_qω over the
    /// whole gap (N²·T/4, T = time since the previous reading). Default false.
    pub include_gyro_noise: bool,
    /// Gyro white-noise density N per axis, rad/s/√Hz; Σ_qω = diag(0, N_i²·Ts/4) (Eq 24).
    /// Used only with `include_gyro_noise`. Default: Table 2 ARW read as °/s/√Hz
    /// (0.00413, 0.00445, 0.00442 °/s/√Hz in rad).
    pub gyro_noise_rad_s_sqrt_hz: [f64; 3],
    /// Chi-square gate on the NIS (3 dof). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2_gate: Option<f64>,
    /// Factor on R (math §11 item 6). Default 1.0, > 0.
    pub r_inflation: f64,
}

impl Default for MaruSpec {
    fn default() -> Self {
        Self {
            sigma_ut: 1.0,
            include_gyro_noise: false,
            gyro_noise_rad_s_sqrt_hz: default_gyro_noise(),
            chi2_gate: None,
            r_inflation: 1.0,
        }
    }
}

impl MaruSpec {
    /// Validates the spec against `layout` and builds the model.
    pub fn build_model(&self, path: &KeyPath, layout: &StateLayout) -> Result<Maru, SpecError> {
        positive(path, "sigma_ut", self.sigma_ut)?;
        non_negative_each(path, "gyro_noise_rad_s_sqrt_hz", &self.gyro_noise_rad_s_sqrt_hz)?;
        check_common(path, self.chi2_gate, self.r_inflation)?;
        require_attitude(layout, path)?;
        let (bias_x, bias_dx) = require_vector(layout, path, blocks::GYRO_QUAT_BIAS, 4)?;
        Ok(Maru { spec: self.clone(), bias_x, bias_dx })
    }
}

impl magyq_spec::Kind for MaruSpec {
    const KIND: &'static str = "maru";
}

magyq_spec::inventory::submit!(crate::measurement_part::<MaruSpec>(
    "magnetic angular rate update (Eqs 39–43)"
));

#[typetag::serde(name = "maru")]
impl MeasurementModelSpec for MaruSpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        Ok(Box::new(self.build_model(path, layout)?))
    }
}

/// The MARU update built from a [`MaruSpec`].
#[derive(Debug, Clone)]
pub struct Maru {
    spec: MaruSpec,
    /// Offset of `gyro_quat_bias` in x.
    bias_x: usize,
    /// First error-state column of `gyro_quat_bias`.
    bias_dx: usize,
}

impl MeasurementModel<Epoch> for Maru {
    fn name(&self) -> &str {
        "maru"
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
        let (reading, since) = (ctx.sample.mag_b_ut, ctx.mag_since.as_ref());
        let inputs = two_epoch_inputs(reading, since, &ctx.mag, x, self.bias_x, ctx.index)?;
        let Some(TwoEpochInputs { y_now, since, q_w }) = inputs else { return Ok(false) };
        let y_prev = since.reading;
        let (innov, h_bias) = maru_innovation(&q_w, &y_prev, &y_now);
        y.copy_from_slice(innov.as_slice());
        // −h3(Q, y_prev)·J, J = −∂Q/∂b_qω (= (dt/Ts₀)·I for one step)
        h.set_block(0, self.bias_dx, &since.rotation.times_bias_jacobian(&h_bias));
        let s = &self.spec;
        let gap_s = since.rotation.elapsed_s();
        let noise =
            s.include_gyro_noise.then_some((&q_w, &y_prev, &s.gyro_noise_rad_s_sqrt_hz, gap_s));
        write_two_epoch_r(r, 2.0 * s.sigma_ut * s.sigma_ut, noise, s.r_inflation)?;
        Ok(true)
    }
}
