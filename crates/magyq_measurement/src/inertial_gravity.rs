//! Gravity-direction update from the accelerometer low-pass filtered in an almost-inertial
//! frame (`kind = "inertial_gravity"`; the inclination correction of Laidig & Seel 2023, VQF
//! §III-B, as an EKF measurement).
//!
//! The strapdown frame I follows the body with the filter's own one-step rotations q̂_ω
//! (`Propagation::increment`): q_I_b ← q_I_b ⊗ q̂_ω. The specific force is rotated into I, low-pass
//! filtered there (second-order Butterworth, time constant τ), and rotated back into the body
//! frame: f̄_b = h2(q_I_b)ᵀ LP(h2(q_I_b) (y_a − b̂_a)). Gravity is constant in I, while the
//! accelerations of a hand-held motion average out over τ (bounded velocity), so f̄_b is a
//! gravity measurement also during motion. The update is the gravity vector update of
//! Eqs 36–37 on f̄_b, with the reference scaled to ‖f̄_b‖ (only the direction is compared):
//!
//! ```text
//! y = ĝ_n ‖f̄_b‖ − h2(q̂) f̄_b,    H_attitude = ∂(h2(q) f̄_b)/∂(attitude error),
//! R = σ_d² / Δt_u · I3            (Δt_u: time since the previous update of this model)
//! ```
//!
//! σ_d is a noise *density*, so the correction's time constant does not change with the
//! sample rate or the update interval. f̄_b carries no accelerometer-bias columns (b̂_a enters
//! f̄_b through the filter; it is not made observable by this update).
//!
//! **The gyro bias.** I is propagated with the bias-corrected gyro, so a bias error δb turns I
//! by ψ̇ = R_Ib δb (R_Ib = h2(q_I_b)), and the low-pass compares readings taken in differently
//! turned frames. With Φ(t) = ∫ R_Ib dt and M = Φ − LP(Φ) (LP the same filter, on Φ's columns):
//!
//! ```text
//! f̄_b = g_b + R_Ibᵀ [ḡ_I]× M δb,    H_gyro_bias = −h2(q̂) R_Ibᵀ [ḡ_I]× M   (ḡ_I = LP output)
//! ```
//!
//! so the update sees the bias through the rotations of the last τ (what VQF's motion bias
//! estimation uses, §III-E). When the bias estimate changes by Δb, the stored history is
//! re-expressed as if integrated with the new estimate (x ↦ x + [ḡ_I]× Φ̃ Δb on the filter's
//! linear state, Φ̃ = Φ − Φ(t)); without it the same bias error would be seen again at every
//! update. `gyro_bias_jacobian = false` drops both (the earlier model, which then needs the
//! bias block in `consider`).

use magyq_ekf::{MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq_geometry::{Quat, h2, identity, quat_mul, skew};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError, non_negative, positive};
use magyq_state::{PartState, StateError};
use nalgebra::{Matrix3, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::common::{
    AttitudeSlot, EpochSequence, blocks, check_common, check_consider_gain,
    consider_mask_and_heading, optional_vector, require_attitude, vec3_at,
};
use crate::lowpass::Lowpass;
use crate::spec::{BoxedMeasurement, MeasurementModelSpec};

/// Φ is re-based at the latest when an entry reaches this, s (bounds its rounding).
const PHI_REBASE_S: f64 = 100.0;

/// Spec of `kind = "inertial_gravity"`.
///
/// Needs an acceleration detector that gives the Earth's gravity as reference (e.g.
/// `[filter.detectors.acc] kind = "earth_gravity"`, `max_norm_deviation = 0`); the last
/// reference seen is kept for epochs where the detector gives none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InertialGravitySpec {
    /// Time constant τ of the low-pass filter in the strapdown frame, s. Default 3.0 (VQF's
    /// τ_acc).
    pub tau_s: f64,
    /// Noise density σ_d of f̄_b, m/s²·√s: R = σ_d²/Δt_u per axis. Default 0.05.
    pub sigma_density_m_s2_sqrt_s: f64,
    /// Time between two updates, s (0: every epoch). Default 0.
    pub update_interval_s: f64,
    /// No update within this time after the filter (re)starts, s (the low-pass output is the
    /// mean of the readings since the start for the first τ). Default 1.0.
    pub warmup_s: f64,
    /// Largest accepted |‖f̄_b‖ − ‖g‖|, m/s² (0: no test). Default 0.
    pub max_norm_deviation_m_s2: f64,
    /// Chi-square gate on the NIS (3 dof). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2_gate: Option<f64>,
    /// Factor on R. Default 1.0.
    pub r_inflation: f64,
    /// State blocks this update must not correct (Schmidt–Kalman consider states), e.g.
    /// `["gyro_bias"]`, and `"heading"`: the heading direction of the attitude error, so that
    /// the update corrects the tilt only (VQF's inclination correction never turns the
    /// heading; through P's correlations an EKF gravity update would). Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub consider: Vec<String>,
    /// Fraction of their optimal correction the `consider` blocks receive (0: none, the
    /// Schmidt–Kalman update; between 0 and 1 a partial update, Brink 2017): e.g. a bias
    /// learned slowly from a tilt update whose errors are correlated over τ. Default 0.
    pub consider_gain: f64,
    /// Model the low-pass's dependence on the gyro-bias estimate (H_gyro_bias above, and the
    /// history re-expressed when the estimate changes). Default true; without a `gyro_bias`
    /// block there is nothing to model.
    pub gyro_bias_jacobian: bool,
}

impl Default for InertialGravitySpec {
    fn default() -> Self {
        Self {
            tau_s: 3.0,
            sigma_density_m_s2_sqrt_s: 0.05,
            update_interval_s: 0.0,
            warmup_s: 1.0,
            max_norm_deviation_m_s2: 0.0,
            chi2_gate: None,
            r_inflation: 1.0,
            consider: Vec::new(),
            consider_gain: 0.0,
            gyro_bias_jacobian: true,
        }
    }
}

impl InertialGravitySpec {
    /// Validates the spec against `layout` and builds the model.
    pub fn build_model(
        &self,
        path: &KeyPath,
        layout: &StateLayout,
    ) -> Result<InertialGravity, SpecError> {
        positive(path, "tau_s", self.tau_s)?;
        positive(path, "sigma_density_m_s2_sqrt_s", self.sigma_density_m_s2_sqrt_s)?;
        non_negative(path, "update_interval_s", self.update_interval_s)?;
        non_negative(path, "warmup_s", self.warmup_s)?;
        non_negative(path, "max_norm_deviation_m_s2", self.max_norm_deviation_m_s2)?;
        check_common(path, self.chi2_gate, self.r_inflation)?;
        check_consider_gain(path, self.consider_gain)?;
        let consider = consider_mask_and_heading(layout, path, &self.consider)?;
        Ok(InertialGravity {
            consider: consider.0,
            consider_heading: consider.1,
            attitude: require_attitude(layout, path)?,
            accel_bias: optional_vector(layout, path, blocks::ACCEL_BIAS, 3)?.map(|(xo, _)| xo),
            gyro_bias: if self.gyro_bias_jacobian {
                optional_vector(layout, path, blocks::GYRO_BIAS, 3)?
            } else {
                None
            },
            spec: self.clone(),
            lowpass: Lowpass::new(self.tau_s),
            phi_now: Matrix3::zeros(),
            last_gyro_bias: None,
            q_i_from_body: identity(),
            sequence: EpochSequence::default(),
            since_start_s: 0.0,
            since_update_s: 0.0,
            since_reading_s: 0.0,
            reference_nav: None,
        })
    }
}

impl magyq_spec::Kind for InertialGravitySpec {
    const KIND: &'static str = "inertial_gravity";
}

magyq_spec::inventory::submit!(crate::measurement_part::<InertialGravitySpec>(
    "gravity direction from the accelerometer low-passed in a strapdown frame (Eqs 36–37)"
));

#[typetag::serde(name = "inertial_gravity")]
impl MeasurementModelSpec for InertialGravitySpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        Ok(Box::new(self.build_model(path, layout)?))
    }
}

/// The update built from an [`InertialGravitySpec`]; holds the strapdown frame and the filter.
#[derive(Debug, Clone)]
pub struct InertialGravity {
    consider: u64,
    consider_heading: bool,
    attitude: AttitudeSlot,
    accel_bias: Option<usize>,
    /// (x_offset, dx_offset) of the gyro bias, when its Jacobian is modelled.
    gyro_bias: Option<(usize, usize)>,
    spec: InertialGravitySpec,
    /// Channels 0..3: the specific force in I; 3..12: the columns of Φ (the same filter).
    lowpass: Lowpass<12>,
    /// Φ(t) − Φ(t_rebase), s: the integral of R_Ib since the last re-basing.
    phi_now: Matrix3<f64>,
    /// The gyro-bias estimate the history was integrated with.
    last_gyro_bias: Option<Vector3<f64>>,
    q_i_from_body: Quat,
    sequence: EpochSequence,
    since_start_s: f64,
    since_update_s: f64,
    /// Time since the previous accelerometer reading (the low-pass step).
    since_reading_s: f64,
    reference_nav: Option<Vector3<f64>>,
}

impl InertialGravity {
    /// The low-passed specific force in the body frame f̄_b, once the filter has an input.
    pub fn filtered_body(&self) -> Option<Vector3<f64>> {
        self.filtered_strapdown().map(|a_i| h2(&self.q_i_from_body).transpose() * a_i)
    }

    /// The low-passed specific force in the strapdown frame ḡ_I.
    fn filtered_strapdown(&self) -> Option<Vector3<f64>> {
        self.lowpass.value().map(|v| v.fixed_rows::<3>(0).into_owned())
    }

    /// M = Φ − LP(Φ), s (3 × 3, strapdown frame): the low-pass's lag of the integrated
    /// rotation, through which a gyro-bias error shows in f̄_b.
    pub fn bias_lag(&self) -> Option<Matrix3<f64>> {
        let v = self.lowpass.value()?;
        Some(self.phi_now - Matrix3::from_iterator(v.fixed_rows::<9>(3).iter().copied()))
    }

    /// ∂f̄_b/∂δb = R_Ibᵀ [ḡ_I]× M (3 × 3), when the filter has an output.
    pub fn bias_sensitivity(&self) -> Option<Matrix3<f64>> {
        let g_i = self.filtered_strapdown()?;
        Some(h2(&self.q_i_from_body).transpose() * skew(&g_i) * self.bias_lag()?)
    }

    /// The history re-expressed as if integrated with a bias estimate larger by `db`: Φ
    /// re-based to 0 at now, then x ↦ x + [ḡ_I]× Φ̃ db on the filter's state.
    fn rebase_for_bias_change(&mut self, db: &Vector3<f64>) {
        let Some(g_i) = self.filtered_strapdown() else {
            return;
        };
        let mut c = SVector::<f64, 12>::zeros();
        c.fixed_rows_mut::<9>(3).copy_from_slice(self.phi_now.as_slice());
        self.lowpass.shift_history(&(-c));
        self.phi_now = Matrix3::zeros();
        let g_x = skew(&g_i);
        self.lowpass.map_history(|v| {
            let phi = Matrix3::from_iterator(v.fixed_rows::<9>(3).iter().copied());
            let mut out = *v;
            let a = v.fixed_rows::<3>(0) + g_x * (phi * db);
            out.fixed_rows_mut::<3>(0).copy_from(&a);
            out
        });
    }

    /// Advances the strapdown frame and the filter by one epoch; restarts both when an epoch
    /// was skipped or the propagation gave no increment.
    fn advance(&mut self, ctx: &Epoch, x: &[f64]) {
        let consecutive = self.sequence.follows(ctx.index);
        let b_g = self.gyro_bias.map(|(xo, _)| vec3_at(x, xo));
        let increment = ctx.propagation.as_ref().map(|p| p.increment);
        match (consecutive, increment) {
            (true, Some(dq)) => {
                if let (Some(b), Some(b_prev)) = (b_g, self.last_gyro_bias) {
                    let db = b - b_prev;
                    if db != Vector3::zeros() && db.iter().all(|v| v.is_finite()) {
                        self.rebase_for_bias_change(&db);
                    }
                }
                let q = quat_mul(&self.q_i_from_body, &dq);
                self.q_i_from_body = q / q.norm();
                self.since_start_s += ctx.dt_s;
                self.since_update_s += ctx.dt_s;
                self.since_reading_s += ctx.dt_s;
            }
            _ => {
                // I starts at the estimate, so f̄ in I is close to the nav-frame gravity
                self.q_i_from_body = self.attitude.quat(x);
                self.lowpass.reset();
                self.phi_now = Matrix3::zeros();
                self.since_start_s = 0.0;
                self.since_update_s = 0.0;
                self.since_reading_s = 0.0;
            }
        }
        self.last_gyro_bias = b_g;
        let r_ib = h2(&self.q_i_from_body);
        if consecutive && increment.is_some() && self.gyro_bias.is_some() {
            self.phi_now += r_ib * ctx.dt_s;
            if self.phi_now.amax() > PHI_REBASE_S {
                self.rebase_for_bias_change(&Vector3::zeros());
            }
        }
        if let Some(y_a) = ctx.sample.acc_b {
            let b_a = self.accel_bias.map_or_else(Vector3::zeros, |xo| vec3_at(x, xo));
            let a_i = r_ib * (y_a - b_a);
            if a_i.iter().all(|v| v.is_finite()) && self.phi_now.iter().all(|v| v.is_finite()) {
                let mut v = SVector::<f64, 12>::zeros();
                v.fixed_rows_mut::<3>(0).copy_from(&a_i);
                v.fixed_rows_mut::<9>(3).copy_from_slice(self.phi_now.as_slice());
                self.lowpass.push(&v, self.since_reading_s);
                self.since_reading_s = 0.0;
            }
        }
        if ctx.acc.earth_reference
            && let Some(r) = ctx.acc.reference_nav
        {
            self.reference_nav = Some(r);
        }
    }
}

/// The memory of an [`InertialGravity`]: its low-pass in the strapdown frame and clocks.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GravityMemory {
    lowpass: Lowpass<12>,
    phi_now: Matrix3<f64>,
    last_gyro_bias: Option<Vector3<f64>>,
    q_i_from_body: Quat,
    sequence: EpochSequence,
    #[serde(with = "magyq_state::float")]
    since_start_s: f64,
    #[serde(with = "magyq_state::float")]
    since_update_s: f64,
    #[serde(with = "magyq_state::float")]
    since_reading_s: f64,
    reference_nav: Option<Vector3<f64>>,
}

impl MeasurementModel<Epoch> for InertialGravity {
    fn name(&self) -> &str {
        "inertial_gravity"
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        let m = GravityMemory {
            lowpass: self.lowpass.clone(),
            phi_now: self.phi_now,
            last_gyro_bias: self.last_gyro_bias,
            q_i_from_body: self.q_i_from_body,
            sequence: self.sequence,
            since_start_s: self.since_start_s,
            since_update_s: self.since_update_s,
            since_reading_s: self.since_reading_s,
            reference_nav: self.reference_nav,
        };
        PartState::new(self.name(), 1, &m).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: GravityMemory = magyq_state::load(slot, state, self.name(), 1)?;
        self.lowpass.restore_from(&m.lowpass).map_err(|r| StateError::invalid(slot, r))?;
        self.phi_now = m.phi_now;
        self.last_gyro_bias = m.last_gyro_bias;
        self.q_i_from_body = m.q_i_from_body;
        self.sequence = m.sequence;
        self.since_start_s = m.since_start_s;
        self.since_update_s = m.since_update_s;
        self.since_reading_s = m.since_reading_s;
        self.reference_nav = m.reference_nav;
        Ok(())
    }

    fn consider_mask(&self) -> u64 {
        self.consider
    }

    fn consider_gain(&self) -> f64 {
        self.spec.consider_gain
    }

    fn has_consider_direction(&self) -> bool {
        self.consider_heading
    }

    /// The heading direction of the attitude error (`consider = ["heading"]`).
    fn consider_direction(&self, x: &[f64], u: &mut [f64]) -> bool {
        if !self.consider_heading {
            return false;
        }
        let d = self.attitude.yaw_direction(&self.attitude.quat(x));
        let o = self.attitude.dx_offset;
        for (k, v) in d.iter().take(self.attitude.columns()).enumerate() {
            u[o + k] = *v;
        }
        true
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
        self.advance(ctx, x);
        if self.since_start_s < self.spec.warmup_s
            || self.since_update_s < self.spec.update_interval_s
            || self.since_update_s <= 0.0
        {
            return Ok(false);
        }
        let (Some(g_ref), Some(f_b)) = (self.reference_nav, self.filtered_body()) else {
            return Ok(false);
        };
        let dt_u = std::mem::replace(&mut self.since_update_s, 0.0);
        let norm = f_b.norm();
        let g_norm = g_ref.norm();
        if !(norm > 0.0 && g_norm > 0.0) {
            return Ok(false);
        }
        let tol = self.spec.max_norm_deviation_m_s2;
        if tol > 0.0 && (norm - g_norm).abs() > tol {
            return Ok(false);
        }
        let q = self.attitude.quat(x);
        let residual = g_ref * (norm / g_norm) - h2(&q) * f_b;
        y.copy_from_slice(residual.as_slice());
        self.attitude.write_jacobian(h, 0, x, &q, &f_b);
        if let (Some((_, dx)), Some(s_b)) = (self.gyro_bias, self.bias_sensitivity()) {
            // h(x) = h2(q)(f̄_b − ∂f̄_b/∂δb · δb): the bias columns
            h.set_block(0, dx, &(-(h2(&q) * s_b)));
        }
        let sd = self.spec.sigma_density_m_s2_sqrt_s;
        r.set_diagonal_block(0, &[sd * sd / dt_u * self.spec.r_inflation; 3]);
        Ok(true)
    }
}
