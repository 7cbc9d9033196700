//! Rest detection and the zero-rate (gyro bias) update (`kind = "zero_rate"`; VQF's rest bias
//! estimation, Laidig & Seel 2023 §III-E, as an EKF measurement).
//!
//! Rest: for at least `min_rest_s`, every gyro and accelerometer reading stays within
//! `max_gyro_deviation_rad_s` / `max_acc_deviation_m_s2` of its low-pass (time constant τ)
//! and the low-passed rate is below `max_rate_rad_s`. At rest the true rate is zero (Earth
//! rotation, 7·10⁻⁵ rad/s, is below any MEMS bias), so the low-passed reading measures b_ω:
//!
//! ```text
//! y = LP(y_g) − b̂_ω,   H_gyro_bias = I3,   R = σ_d² / Δt_u · I3
//! ```

use magyq_ekf::{MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError, non_negative, positive};
use magyq_state::{PartState, StateError};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::common::{EpochSequence, blocks, check_common, require_vector, vec3_at};
use crate::lowpass::Lowpass3;
use crate::spec::{BoxedMeasurement, MeasurementModelSpec};

/// Spec of `kind = "zero_rate"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZeroRateSpec {
    /// Time constant of the low-pass filters of the rest detector, s. Default 0.5.
    pub tau_s: f64,
    /// Time the rest conditions must hold before updates start, s. Default 1.5.
    pub min_rest_s: f64,
    /// Largest ‖y_g − LP(y_g)‖ at rest, rad/s. Default 2°/s.
    pub max_gyro_deviation_rad_s: f64,
    /// Largest ‖y_a − LP(y_a)‖ at rest, m/s². Default 0.5.
    pub max_acc_deviation_m_s2: f64,
    /// Largest ‖LP(y_g)‖ at rest (a slow steady turn is not rest), rad/s. Default 2°/s.
    pub max_rate_rad_s: f64,
    /// Noise density σ_d of LP(y_g), rad/s·√s: R = σ_d²/Δt_u. Default 0.01°/s·√s.
    pub sigma_density_rad_s_sqrt_s: f64,
    /// Time between two updates, s (0: every epoch at rest). Default 0.
    pub update_interval_s: f64,
    /// Chi-square gate on the NIS (3 dof). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2_gate: Option<f64>,
    /// Factor on R. Default 1.0.
    pub r_inflation: f64,
}

impl Default for ZeroRateSpec {
    fn default() -> Self {
        Self {
            tau_s: 0.5,
            min_rest_s: 1.5,
            max_gyro_deviation_rad_s: 2f64.to_radians(),
            max_acc_deviation_m_s2: 0.5,
            max_rate_rad_s: 2f64.to_radians(),
            sigma_density_rad_s_sqrt_s: 0.01f64.to_radians(),
            update_interval_s: 0.0,
            chi2_gate: None,
            r_inflation: 1.0,
        }
    }
}

impl ZeroRateSpec {
    /// Validates the spec against `layout` and builds the model.
    pub fn build_model(&self, path: &KeyPath, layout: &StateLayout) -> Result<ZeroRate, SpecError> {
        positive(path, "tau_s", self.tau_s)?;
        non_negative(path, "min_rest_s", self.min_rest_s)?;
        positive(path, "max_gyro_deviation_rad_s", self.max_gyro_deviation_rad_s)?;
        positive(path, "max_acc_deviation_m_s2", self.max_acc_deviation_m_s2)?;
        positive(path, "max_rate_rad_s", self.max_rate_rad_s)?;
        positive(path, "sigma_density_rad_s_sqrt_s", self.sigma_density_rad_s_sqrt_s)?;
        non_negative(path, "update_interval_s", self.update_interval_s)?;
        check_common(path, self.chi2_gate, self.r_inflation)?;
        let (bias_x, bias_dx) =
            require_vector(layout, path, blocks::GYRO_BIAS, 3).map_err(|e| {
                SpecError::new(
                    e.path,
                    format!(
                        "{}; `zero_rate` corrects a rate bias (MAGYQ's gyro quaternion bias is not \
                     supported)",
                        e.reason
                    ),
                )
            })?;
        Ok(ZeroRate {
            bias_x,
            bias_dx,
            detector: RestDetector::new(self),
            spec: self.clone(),
            since_update_s: 0.0,
        })
    }
}

impl magyq_spec::Kind for ZeroRateSpec {
    const KIND: &'static str = "zero_rate";
}

magyq_spec::inventory::submit!(crate::measurement_part::<ZeroRateSpec>(
    "rest detection and the zero-rate gyro bias update"
));

#[typetag::serde(name = "zero_rate")]
impl MeasurementModelSpec for ZeroRateSpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        Ok(Box::new(self.build_model(path, layout)?))
    }
}

/// The rest detector of [`ZeroRateSpec`]: low-passes gyro and accelerometer and times how long
/// the readings stayed close to them.
#[derive(Debug, Clone)]
pub struct RestDetector {
    gyro_lp: Lowpass3,
    acc_lp: Lowpass3,
    max_gyro_dev: f64,
    max_acc_dev: f64,
    max_rate: f64,
    min_rest_s: f64,
    rest_s: f64,
    /// Whether the latest accelerometer reading was still, and how long ago it came: an
    /// accelerometer slower than the epochs holds its verdict for up to `tau_s`.
    acc_still: bool,
    since_acc_s: f64,
    hold_s: f64,
    sequence: EpochSequence,
}

impl RestDetector {
    fn new(spec: &ZeroRateSpec) -> Self {
        Self {
            gyro_lp: Lowpass3::new(spec.tau_s),
            acc_lp: Lowpass3::new(spec.tau_s),
            max_gyro_dev: spec.max_gyro_deviation_rad_s,
            max_acc_dev: spec.max_acc_deviation_m_s2,
            max_rate: spec.max_rate_rad_s,
            min_rest_s: spec.min_rest_s,
            rest_s: 0.0,
            acc_still: false,
            since_acc_s: 0.0,
            hold_s: spec.tau_s,
            sequence: EpochSequence::default(),
        }
    }

    /// Pushes one epoch; returns the low-passed rate when at rest. A skipped epoch, a missing
    /// gyro reading, or no accelerometer reading for longer than `tau_s` ends the rest period.
    pub fn push(&mut self, ctx: &Epoch) -> Option<Vector3<f64>> {
        let consecutive = self.sequence.follows(ctx.index);
        if !consecutive {
            self.gyro_lp.reset();
            self.acc_lp.reset();
            self.rest_s = 0.0;
            self.acc_still = false;
            self.since_acc_s = 0.0;
        }
        self.since_acc_s += ctx.dt_s;
        if let Some(a) = ctx.sample.acc_b {
            let a_lp = self.acc_lp.push(&a, self.since_acc_s);
            self.acc_still = (a - a_lp).norm() <= self.max_acc_dev;
            self.since_acc_s = 0.0;
        }
        let Some(g) = ctx.sample.gyro_b else {
            self.rest_s = 0.0;
            return None;
        };
        let g_lp = self.gyro_lp.push(&g, ctx.dt_s);
        let still = (g - g_lp).norm() <= self.max_gyro_dev
            && self.acc_still
            && self.since_acc_s <= self.hold_s
            && g_lp.norm() <= self.max_rate;
        self.rest_s = if still { self.rest_s + ctx.dt_s } else { 0.0 };
        (still && self.rest_s >= self.min_rest_s).then_some(g_lp)
    }
}

/// The update built from a [`ZeroRateSpec`].
#[derive(Debug, Clone)]
pub struct ZeroRate {
    bias_x: usize,
    bias_dx: usize,
    detector: RestDetector,
    spec: ZeroRateSpec,
    since_update_s: f64,
}

/// The memory of a [`ZeroRate`]: its rest detector's low-passes and clocks.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ZeroRateMemory {
    gyro_lp: Lowpass3,
    acc_lp: Lowpass3,
    #[serde(with = "magyq_state::float")]
    rest_s: f64,
    acc_still: bool,
    #[serde(with = "magyq_state::float")]
    since_acc_s: f64,
    sequence: EpochSequence,
    #[serde(with = "magyq_state::float")]
    since_update_s: f64,
}

impl MeasurementModel<Epoch> for ZeroRate {
    fn name(&self) -> &str {
        "zero_rate"
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        let d = &self.detector;
        let m = ZeroRateMemory {
            gyro_lp: d.gyro_lp.clone(),
            acc_lp: d.acc_lp.clone(),
            rest_s: d.rest_s,
            acc_still: d.acc_still,
            since_acc_s: d.since_acc_s,
            sequence: d.sequence,
            since_update_s: self.since_update_s,
        };
        PartState::new(self.name(), 1, &m).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: ZeroRateMemory = magyq_state::load(slot, state, self.name(), 1)?;
        let d = &mut self.detector;
        let invalid = |r: String| StateError::invalid(slot, r);
        d.gyro_lp.restore_from(&m.gyro_lp).map_err(invalid)?;
        d.acc_lp.restore_from(&m.acc_lp).map_err(invalid)?;
        d.rest_s = m.rest_s;
        d.acc_still = m.acc_still;
        d.since_acc_s = m.since_acc_s;
        d.sequence = m.sequence;
        self.since_update_s = m.since_update_s;
        Ok(())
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
        self.since_update_s += ctx.dt_s.max(0.0);
        let Some(rate) = self.detector.push(ctx) else {
            // R = σ²/Δt_u credits only time at rest (the rest that is still being timed counts)
            if self.detector.rest_s == 0.0 {
                self.since_update_s = 0.0;
            }
            return Ok(false);
        };
        if self.since_update_s < self.spec.update_interval_s || self.since_update_s <= 0.0 {
            return Ok(false);
        }
        let dt_u = std::mem::replace(&mut self.since_update_s, 0.0);
        y.copy_from_slice((rate - vec3_at(x, self.bias_x)).as_slice());
        h.set_block(0, self.bias_dx, &Matrix3::<f64>::identity());
        let sd = self.spec.sigma_density_rad_s_sqrt_s;
        r.set_diagonal_block(0, &[sd * sd / dt_u * self.spec.r_inflation; 3]);
        Ok(true)
    }
}
