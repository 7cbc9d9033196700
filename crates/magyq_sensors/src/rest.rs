//! Rest detector: the device is still (gyro quiet, specific force and field norms quasi-static).

use magyq_spec::{KeyPath, SpecError, non_negative, positive};
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::detector::{Detector, DetectorInput, DetectorSpec};
use crate::norm_period::{NormPeriod, window_capacity};
use crate::{FieldState, ImuSample};

/// Spec of the rest detector (`kind = "rest"`): all three conditions over `window_s`.
///
/// The accelerometer and magnetometer norms use the Eqs 33–34 period test of [`NormPeriod`];
/// the gyroscope must stay below `max_gyro_rad_s` at every sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RestSpec {
    /// Length N_first of the quiet window that opens a rest period, s. Default 0.5.
    pub window_s: f64,
    /// Largest gyroscope norm accepted at rest, rad/s. Default 0.05.
    pub max_gyro_rad_s: f64,
    /// γ1 of Eq 33 on ‖y_a‖ (RMS deviation from the window mean), m/s². Default 0.2
    /// (≈ 2.5 σ of a MEMS accelerometer norm at rest, math §7).
    pub acc_gamma1_m_s2: f64,
    /// γ2 of Eq 34 on ‖y_a‖ (per-sample deviation), m/s². Default 0.5 (≈ 5 σ).
    pub acc_gamma2_m_s2: f64,
    /// γ1 of Eq 33 on ‖y_m‖, µT; 0 disables the magnetometer test. Default 2.0 (≈ 2.5 σ).
    pub mag_gamma1_ut: f64,
    /// γ2 of Eq 34 on ‖y_m‖, µT. Default 5.0 (≈ 5 σ).
    pub mag_gamma2_ut: f64,
    /// Highest sample rate the window must hold, Hz (sizes the ring buffer; `window_s ·
    /// max_rate_hz` at most 10⁶ samples). Default 2000.
    pub max_rate_hz: f64,
}

impl Default for RestSpec {
    fn default() -> Self {
        Self {
            window_s: 0.5,
            max_gyro_rad_s: 0.05,
            acc_gamma1_m_s2: 0.2,
            acc_gamma2_m_s2: 0.5,
            mag_gamma1_ut: 2.0,
            mag_gamma2_ut: 5.0,
            max_rate_hz: 2000.0,
        }
    }
}

impl RestSpec {
    /// Validates and builds the concrete detector.
    pub fn build_rest(&self, path: &KeyPath) -> Result<RestDetector, SpecError> {
        positive(path, "window_s", self.window_s)?;
        positive(path, "max_gyro_rad_s", self.max_gyro_rad_s)?;
        positive(path, "acc_gamma1_m_s2", self.acc_gamma1_m_s2)?;
        positive(path, "acc_gamma2_m_s2", self.acc_gamma2_m_s2)?;
        non_negative(path, "mag_gamma1_ut", self.mag_gamma1_ut)?;
        non_negative(path, "mag_gamma2_ut", self.mag_gamma2_ut)?;
        positive(path, "max_rate_hz", self.max_rate_hz)?;
        if self.mag_gamma1_ut > 0.0 && self.mag_gamma2_ut <= 0.0 {
            return Err(SpecError::new(
                path.key("mag_gamma2_ut"),
                "must be > 0 when mag_gamma1_ut > 0 (set both to 0 to disable the magnetometer test)",
            ));
        }
        let cap = window_capacity(path, self.window_s, self.max_rate_hz)?;
        Ok(RestDetector {
            spec: self.clone(),
            acc: NormPeriod::new(self.window_s, cap, self.acc_gamma1_m_s2, self.acc_gamma2_m_s2),
            mag: NormPeriod::new(self.window_s, cap, self.mag_gamma1_ut, self.mag_gamma2_ut),
            gyro_quiet_since: None,
            periods: 0,
            was_at_rest: false,
            capacity: cap,
        })
    }
}

impl magyq_spec::Kind for RestSpec {
    const KIND: &'static str = "rest";
}

magyq_spec::inventory::submit!(crate::detector_part::<RestSpec>(
    crate::DetectorSlot::Acc,
    "rest detector: quiet gyro and steady field norms (static periods)"
));

#[typetag::serde(name = "rest")]
impl DetectorSpec for RestSpec {
    fn build(&self, path: &KeyPath) -> Result<Box<dyn Detector>, SpecError> {
        Ok(Box::new(self.build_rest(path)?))
    }
}

/// The rest detector built from a [`RestSpec`].
#[derive(Debug, Clone)]
pub struct RestDetector {
    spec: RestSpec,
    acc: NormPeriod,
    mag: NormPeriod,
    gyro_quiet_since: Option<f64>,
    periods: u64,
    was_at_rest: bool,
    capacity: usize,
}

impl RestDetector {
    /// Length of the quiet window that opens a rest period, s.
    pub fn window_s(&self) -> f64 {
        self.spec.window_s
    }

    /// Samples the window can hold (`window_s · max_rate_hz`, rounded up, plus 2).
    pub fn window_samples(&self) -> usize {
        self.capacity
    }

    /// Largest gyroscope norm accepted at rest, rad/s.
    pub fn max_gyro_rad_s(&self) -> f64 {
        self.spec.max_gyro_rad_s
    }

    /// True when the specific force `acc_b` passes Eq 34 against the open period's reference
    /// norm (|‖a‖ − ξ_ref| < γ2), or when no accelerometer period is open.
    pub fn accepts_acc(&self, acc_b: &Vector3<f64>) -> bool {
        within(self.acc.reference_norm(), acc_b, self.spec.acc_gamma2_m_s2)
    }

    /// As [`Self::accepts_acc`] for the field `mag_b_ut`; true when the magnetometer test is
    /// disabled (`mag_gamma1_ut = 0`).
    pub fn accepts_mag(&self, mag_b_ut: &Vector3<f64>) -> bool {
        self.spec.mag_gamma1_ut <= 0.0
            || within(self.mag.reference_norm(), mag_b_ut, self.spec.mag_gamma2_ut)
    }

    /// Pushes a sample; true when the device is at rest at it (all enabled tests pass and the
    /// gyro has been quiet for the whole window). A missing reading of any sensor is no
    /// evidence: it leaves that sensor's test as it is (multi-rate input).
    pub fn push_sample(&mut self, s: &ImuSample) -> bool {
        let t = s.t_s();
        // a sample without gyro reading (multi-rate input) leaves the gyro test as it is
        match s.gyro_b {
            Some(g) if g.norm() < self.spec.max_gyro_rad_s => {
                self.gyro_quiet_since.get_or_insert(t);
            }
            Some(_) => self.gyro_quiet_since = None,
            None => {}
        }
        // a missing reading (multi-rate, held sample) is no evidence: the period stays as is
        let acc_ok = match s.acc_b {
            Some(a) => self.acc.push(t, a.norm(), &a).in_period(),
            None => self.acc.is_open(),
        };
        let mag_ok = if self.spec.mag_gamma1_ut > 0.0 {
            match s.mag_b_ut {
                Some(m) => self.mag.push(t, m.norm(), &m).in_period(),
                None => self.mag.is_open(),
            }
        } else {
            true
        };
        let gyro_long = self.gyro_quiet_since.is_some_and(|t0| t - t0 >= self.spec.window_s);
        let at_rest = gyro_long && acc_ok && mag_ok;
        if at_rest && !self.was_at_rest {
            self.periods += 1;
        }
        self.was_at_rest = at_rest;
        at_rest
    }
}

/// |‖v‖ − ξ_ref| < γ2 (Eq 34), true without a reference.
fn within(reference: Option<f64>, v: &Vector3<f64>, gamma2: f64) -> bool {
    reference.is_none_or(|xi| (v.norm() - xi).abs() < gamma2)
}

/// The memory of a [`RestDetector`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RestMemory {
    acc: NormPeriod,
    mag: NormPeriod,
    gyro_quiet_since: Option<f64>,
    periods: u64,
    was_at_rest: bool,
}

impl RestDetector {
    /// Its memory, to save.
    pub(crate) fn memory(&self) -> RestMemory {
        RestMemory {
            acc: self.acc.clone(),
            mag: self.mag.clone(),
            gyro_quiet_since: self.gyro_quiet_since,
            periods: self.periods,
            was_at_rest: self.was_at_rest,
        }
    }

    /// Takes a saved memory (the reason when it does not fit this detector).
    pub(crate) fn restore_memory(&mut self, m: &RestMemory) -> Result<(), String> {
        self.acc.restore_from(&m.acc)?;
        self.mag.restore_from(&m.mag)?;
        self.gyro_quiet_since = m.gyro_quiet_since;
        self.periods = m.periods;
        self.was_at_rest = m.was_at_rest;
        Ok(())
    }
}

impl Detector for RestDetector {
    fn name(&self) -> &str {
        "rest"
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        PartState::new("rest", 1, &self.memory()).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: RestMemory = magyq_state::load(slot, state, "rest", 1)?;
        self.restore_memory(&m).map_err(|r| StateError::invalid(slot, r))
    }

    fn push(&mut self, input: &DetectorInput<'_>) -> FieldState {
        let prev = self.was_at_rest;
        let now = self.push_sample(input.sample);
        FieldState {
            in_period: now,
            in_period_prev: prev && now,
            reference_nav: None,
            earth_reference: false,
            period_id: self.periods,
        }
    }

    fn reset(&mut self) {
        self.acc.reset();
        self.mag.reset();
        self.gyro_quiet_since = None;
        self.was_at_rest = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_rate_is_a_spec_error_not_an_allocation() {
        let path = KeyPath::new("filter.init.rest");
        for (window_s, max_rate_hz) in [(0.5, 1e12), (1e9, 2000.0), (0.5, f64::MAX)] {
            let spec = RestSpec { window_s, max_rate_hz, ..RestSpec::default() };
            let e = spec.build_rest(&path).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(
                e.starts_with("filter.init.rest.max_rate_hz:") && e.contains("window_s"),
                "{e}"
            );
        }
        assert!(
            RestSpec { max_rate_hz: 100_000.0, ..RestSpec::default() }.build_rest(&path).is_ok()
        );
    }

    fn sample(i: i64, gyro: f64, acc_z: f64) -> ImuSample {
        ImuSample {
            t_ns: i * 10_000_000,
            gyro_b: Some(Vector3::new(gyro, 0.0, 0.0)),
            acc_b: Some(Vector3::new(0.0, 0.0, acc_z)),
            mag_b_ut: Some(Vector3::new(20.0, 0.0, 40.0)),
        }
    }

    #[test]
    fn detects_rest_after_the_window_and_not_during_rotation() {
        let mut d =
            RestSpec::default().build_rest(&KeyPath::root()).unwrap_or_else(|e| panic!("{e}"));
        let states: Vec<bool> = (0..100).map(|i| d.push_sample(&sample(i, 0.001, 9.81))).collect();
        let first = states.iter().position(|&b| b);
        assert_eq!(first, Some(50), "0.5 s at 100 Hz");
        assert!(states[50..].iter().all(|&b| b));
        assert!(!d.push_sample(&sample(100, 0.5, 9.81)), "rotating");
        assert!(!d.push_sample(&sample(101, 0.001, 9.81)), "window restarts");
    }

    #[test]
    fn a_shaking_accelerometer_is_not_rest() {
        let mut d =
            RestSpec::default().build_rest(&KeyPath::root()).unwrap_or_else(|e| panic!("{e}"));
        let any = (0..200)
            .any(|i| d.push_sample(&sample(i, 0.0, 9.81 + if i % 2 == 0 { 0.6 } else { -0.6 })));
        assert!(!any);
    }

    #[test]
    fn bad_values_are_rejected_with_their_key() {
        let spec = RestSpec { window_s: 0.0, ..RestSpec::default() };
        let e = spec.build_rest(&KeyPath::new("filter.init")).unwrap_err();
        assert_eq!(e.path.as_str(), "filter.init.window_s");
    }
}
