//! [`GyroIntegration`]: gyroscope integration corrected by a nominal bias from a TRIAD start in a
//! static window (paper §8.2.1) — the whole of GyInt, and QUEST between its epochs.

use magyq_geometry::{Frame, Quat, gyro_quaternion, normalize, quat_mul};
use magyq_sensors::{ImuSample, InitSpec, StaticInitializer, StaticWindow};
use magyq_spec::{KeyPath, SpecError, finite_each};
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::FilterError;
use crate::clock::{SampleClock, SanitizeCounts};
use crate::init::initial_attitude;
use crate::state::{FilterState, PartsReader, merged_part, split_part};

/// The attitude q_nav_from_body integrated from the gyroscope, q ← q ⊗ q_yg(y_g − b_ω)
/// (Eqs 19, 29), with its clock, input counters and start.
#[derive(Debug, Clone)]
pub(crate) struct GyroIntegration {
    init: StaticInitializer,
    bias_from_window: bool,
    /// Nominal bias b_ω, body frame, rad/s.
    pub bias_b: Vector3<f64>,
    clock: SampleClock,
    bad: SanitizeCounts,
    /// The attitude, once started.
    pub q: Option<Quat>,
    /// Index of the sample at which it started.
    pub initialised_at: Option<u64>,
    last_gyro_b: Option<Vector3<f64>>,
}

/// The memory of a [`GyroIntegration`] besides its static window (`init`).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct IntegrationMemory {
    bias_b: Vector3<f64>,
    clock: SampleClock,
    bad: SanitizeCounts,
    q: Option<Quat>,
    initialised_at: Option<u64>,
    last_gyro_b: Option<Vector3<f64>>,
}

/// The field names of [`IntegrationMemory`].
const FIELDS: [&str; 6] = ["bias_b", "clock", "bad", "q", "initialised_at", "last_gyro_b"];

/// One sample after the clock and the input counters: the sanitised sample, its index, Δt
/// since the previous one, s, and the previous (sanitised) sample.
pub(crate) type Clocked = (ImuSample, u64, f64, Option<ImuSample>);

impl GyroIntegration {
    /// Validates the static window (`init`) and the bias (`gyro_bias_rad_s`) under `path`.
    pub(crate) fn build(
        init: &InitSpec,
        bias_from_window: bool,
        gyro_bias_rad_s: &[f64; 3],
        path: &KeyPath,
    ) -> Result<Self, SpecError> {
        finite_each(path, "gyro_bias_rad_s", gyro_bias_rad_s)?;
        Ok(Self {
            init: init.build(&path.key("init"))?,
            bias_from_window,
            bias_b: Vector3::from(*gyro_bias_rad_s),
            clock: SampleClock::default(),
            bad: SanitizeCounts::default(),
            q: None,
            initialised_at: None,
            last_gyro_b: None,
        })
    }

    /// Counts bad values and advances the clock.
    pub(crate) fn clock(&mut self, raw: &ImuSample) -> Result<Clocked, FilterError> {
        let sample = self.bad.sanitize(raw);
        let (index, dt_s, previous) = self.clock.advance(&sample)?;
        Ok((sample, index, dt_s, previous))
    }

    /// Feeds the static window before the start; once it is found, starts from its TRIAD
    /// attitude in `frame` (and its mean rate as the bias, when so configured) and returns it.
    pub(crate) fn start(
        &mut self,
        index: u64,
        sample: &ImuSample,
        frame: Frame,
    ) -> Result<Option<(Quat, StaticWindow)>, FilterError> {
        let window = self.init.push(index, sample).map_err(|e| FilterError::Init(e.to_string()))?;
        let Some(w) = window else { return Ok(None) };
        let q0 = initial_attitude(&w, frame, index)?;
        if self.bias_from_window && w.from_rest {
            self.bias_b = w.gyro_mean_b;
        }
        self.q = Some(q0);
        self.initialised_at = Some(index);
        Ok(Some((q0, w)))
    }

    /// `q` propagated over `dt_s` by the rate `reading` less the bias (Eqs 19, 29); without a
    /// reading the last one is held, counted in `gyro_held` (the filter's counter).
    pub(crate) fn propagate(
        &mut self,
        q: &Quat,
        reading: Option<Vector3<f64>>,
        dt_s: f64,
        index: u64,
        gyro_held: &mut u64,
    ) -> Result<Quat, FilterError> {
        let gyro = match reading {
            Some(g) => {
                self.last_gyro_b = Some(g);
                g
            }
            None => {
                *gyro_held += 1;
                self.last_gyro_b.unwrap_or_else(Vector3::zeros)
            }
        };
        normalize(&quat_mul(q, &gyro_quaternion(&(gyro - self.bias_b), dt_s)))
            .map_err(|e| FilterError::Numerical { index, reason: e.to_string() })
    }

    /// Samples so far.
    pub(crate) fn samples(&self) -> u64 {
        self.clock.count()
    }

    /// The input counters, the static window's, and the filter's `gyro_held`.
    pub(crate) fn counters(&self, gyro_held: u64) -> Vec<(String, u64)> {
        let mut counters: Vec<(String, u64)> = self.bad.counters().into();
        counters.extend(self.init.counters());
        counters.push(("gyro_held".to_owned(), gyro_held));
        counters
    }

    /// Why it has not started.
    pub(crate) fn not_started_reason(&self) -> String {
        self.init.not_found_reason()
    }

    /// Saves the static window as `init` and, as the `filter` entry of `kind`, this memory
    /// beside the filter's `own`.
    pub(crate) fn save_into<B: Serialize>(
        &self,
        s: &mut FilterState,
        kind: &str,
        own: &B,
    ) -> Result<(), StateError> {
        s.put("init", Some(self.init.part_state()?));
        let m = IntegrationMemory {
            bias_b: self.bias_b,
            clock: self.clock.clone(),
            bad: self.bad,
            q: self.q,
            initialised_at: self.initialised_at,
            last_gyro_b: self.last_gyro_b,
        };
        let part: PartState = merged_part(kind, &m, own)?;
        s.put("filter", Some(part));
        Ok(())
    }

    /// Restores what [`Self::save_into`] saved and returns the filter's own memory.
    pub(crate) fn restore_from<B: DeserializeOwned>(
        &mut self,
        parts: &mut PartsReader<'_>,
        kind: &str,
    ) -> Result<B, StateError> {
        let (m, own): (IntegrationMemory, B) =
            split_part("filter", parts.take("filter"), kind, &FIELDS)?;
        self.init.restore_part_state("init", parts.take("init"))?;
        self.bias_b = m.bias_b;
        self.clock = m.clock;
        self.bad = m.bad;
        self.q = m.q;
        self.initialised_at = m.initialised_at;
        self.last_gyro_b = m.last_gyro_b;
        Ok(own)
    }
}
