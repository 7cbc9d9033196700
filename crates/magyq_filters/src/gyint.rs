//! GyInt: gyroscope integration corrected by a nominal bias (paper §8.2.1).

use magyq_geometry::{Frame, Quat, gyro_quaternion, normalize, quat_mul};
use magyq_sensors::{ImuSample, InitSpec, SensorNeed, StaticInitializer};
use magyq_spec::{KeyPath, SpecError, finite_each};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::clock::{SampleClock, SanitizeCounts};
use crate::config::{BuildContext, FilterSpec};
use crate::diagnostics::{Diagnostics, DiagnosticsBuilder, Slot};
use crate::init::{initial_attitude, static_triad_needs};
use crate::state::{FilterState, config_fingerprint, restore_or_roll_back};
use crate::{Estimate, Filter, FilterError, RunSummary};
use magyq_state::{PartState, StateError};

/// Spec of `kind = "gyint"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GyIntSpec {
    /// Static-period initialisation: TRIAD attitude and (optionally) the nominal bias.
    pub init: InitSpec,
    /// Nominal gyroscope bias b_ω subtracted from every rate, body frame, rad/s (Eq 14).
    /// Used when `bias_from_static_window` is false. Default zero.
    pub gyro_bias_rad_s: [f64; 3],
    /// Take the nominal bias as the mean rate of the static window. Default true.
    pub bias_from_static_window: bool,
}

impl Default for GyIntSpec {
    fn default() -> Self {
        Self { init: InitSpec::default(), gyro_bias_rad_s: [0.0; 3], bias_from_static_window: true }
    }
}

impl magyq_spec::Kind for GyIntSpec {
    const KIND: &'static str = "gyint";
}

magyq_spec::inventory::submit!(crate::filter_part::<GyIntSpec>(
    "gyroscope integration with a nominal bias, TRIAD start (paper §8.2.1)"
));

#[typetag::serde(name = "gyint")]
impl FilterSpec for GyIntSpec {
    fn build(&self, ctx: &BuildContext, path: &KeyPath) -> Result<Box<dyn Filter>, SpecError> {
        finite_each(path, "gyro_bias_rad_s", &self.gyro_bias_rad_s)?;
        let mut b = DiagnosticsBuilder::new();
        let initialised_slot = b.slot("initialised", 0.0);
        Ok(Box::new(GyInt {
            name: ctx.name.clone(),
            frame: ctx.frame,
            init: self.init.build(&path.key("init"))?,
            bias_from_window: self.bias_from_static_window,
            bias_b: Vector3::from(self.gyro_bias_rad_s),
            clock: SampleClock::default(),
            bad: SanitizeCounts::default(),
            q: None,
            initialised_at: None,
            last_gyro_b: None,
            gyro_held: 0,
            initialised_slot,
            diag: b.build(),
            config: config_fingerprint("gyint", ctx.frame, self),
        }))
    }
}

/// The GyInt filter: q ← q ⊗ q_yg(y_g − b_ω) (Eqs 19, 29) from the TRIAD attitude.
#[derive(Debug, Clone)]
pub struct GyInt {
    name: String,
    frame: Frame,
    init: StaticInitializer,
    bias_from_window: bool,
    bias_b: Vector3<f64>,
    clock: SampleClock,
    bad: SanitizeCounts,
    q: Option<Quat>,
    initialised_at: Option<u64>,
    last_gyro_b: Option<Vector3<f64>>,
    gyro_held: u64,
    initialised_slot: Slot,
    diag: Diagnostics,
    /// Fingerprint of the config, checked when a state is restored.
    config: String,
}

/// The memory of a [`GyInt`] besides its static window.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GyIntMemory {
    bias_b: Vector3<f64>,
    clock: SampleClock,
    bad: SanitizeCounts,
    q: Option<Quat>,
    initialised_at: Option<u64>,
    last_gyro_b: Option<Vector3<f64>>,
    gyro_held: u64,
    #[serde(with = "magyq_state::float::vec")]
    diag: Vec<f64>,
}

impl GyInt {
    fn save_state(&self) -> Result<FilterState, StateError> {
        let mut s = FilterState::new("gyint", &self.config);
        s.put("init", Some(self.init.part_state()?));
        let m = GyIntMemory {
            bias_b: self.bias_b,
            clock: self.clock.clone(),
            bad: self.bad,
            q: self.q,
            initialised_at: self.initialised_at,
            last_gyro_b: self.last_gyro_b,
            gyro_held: self.gyro_held,
            diag: self.diag.values().to_vec(),
        };
        s.put("filter", Some(PartState::new("gyint", 1, &m)?));
        Ok(s)
    }

    fn restore_parts(&mut self, s: &FilterState) -> Result<(), StateError> {
        let mut parts = s.reader();
        let m: GyIntMemory = magyq_state::load("filter", parts.take("filter"), "gyint", 1)?;
        self.diag.restore("filter", &m.diag)?;
        self.init.restore_part_state("init", parts.take("init"))?;
        parts.finish()?;
        self.bias_b = m.bias_b;
        self.clock = m.clock;
        self.bad = m.bad;
        self.q = m.q;
        self.initialised_at = m.initialised_at;
        self.last_gyro_b = m.last_gyro_b;
        self.gyro_held = m.gyro_held;
        Ok(())
    }

    /// The nominal bias in use, rad/s.
    pub fn gyro_bias_b(&self) -> &Vector3<f64> {
        &self.bias_b
    }
}

impl Filter for GyInt {
    fn name(&self) -> &str {
        &self.name
    }

    fn frame(&self) -> Frame {
        self.frame
    }

    fn step(&mut self, raw: &ImuSample) -> Result<Estimate, FilterError> {
        let sample = self.bad.sanitize(raw);
        let (index, dt_s, previous) = self.clock.advance(&sample)?;
        match self.q {
            None => {
                let window =
                    self.init.push(index, &sample).map_err(|e| FilterError::Init(e.to_string()))?;
                if let Some(w) = window {
                    self.q = Some(initial_attitude(&w, self.frame, index)?);
                    if self.bias_from_window && w.from_rest {
                        self.bias_b = w.gyro_mean_b;
                    }
                    self.initialised_at = Some(index);
                }
            }
            Some(q) => {
                // zero-order hold of the previous rate over [t_{k−1}, t_k]
                let gyro = match previous.and_then(|p| p.gyro_b) {
                    Some(g) => {
                        self.last_gyro_b = Some(g);
                        g
                    }
                    None => {
                        self.gyro_held += 1;
                        self.last_gyro_b.unwrap_or_else(Vector3::zeros)
                    }
                };
                let q_w = gyro_quaternion(&(gyro - self.bias_b), dt_s);
                let next = normalize(&quat_mul(&q, &q_w))
                    .map_err(|e| FilterError::Numerical { index, reason: e.to_string() })?;
                self.q = Some(next);
            }
        }
        self.diag.set_flag(self.initialised_slot, self.q.is_some());
        Ok(Estimate { t_ns: sample.t_ns, q_nav_from_body: self.q })
    }

    fn named_diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    fn required_sensors(&self) -> Vec<SensorNeed> {
        static_triad_needs("to integrate the attitude (paper §8.2.1)")
    }

    fn why_not_initialised(&self) -> Option<String> {
        self.q.is_none().then(|| self.init.not_found_reason())
    }

    fn summary(&self) -> RunSummary {
        let mut counters: Vec<(String, u64)> = self.bad.counters().into();
        counters.extend(self.init.counters());
        counters.push(("gyro_held".to_owned(), self.gyro_held));
        RunSummary { samples: self.clock.count(), initialised_at: self.initialised_at, counters }
    }

    fn state(&self) -> Result<FilterState, StateError> {
        self.save_state()
    }

    fn restore(&mut self, state: &FilterState) -> Result<(), StateError> {
        state.check("gyint", &self.config)?;
        let before = self.save_state()?;
        restore_or_roll_back(self, state, before, Self::restore_parts)
    }
}
