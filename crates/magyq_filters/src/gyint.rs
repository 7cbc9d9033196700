//! GyInt: gyroscope integration corrected by a nominal bias (paper §8.2.1).

use magyq_geometry::Frame;
use magyq_sensors::{ImuSample, InitSpec, SensorNeed};
use magyq_spec::{KeyPath, SpecError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::config::{BuildContext, FilterSpec};
use crate::diagnostics::{Diagnostics, DiagnosticsBuilder, Slot};
use crate::gyro_integration::GyroIntegration;
use crate::init::static_triad_needs;
use crate::state::{FilterState, config_fingerprint, restore_or_roll_back};
use crate::{Estimate, Filter, FilterError, RunSummary};
use magyq_state::StateError;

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
        let gyro = GyroIntegration::build(
            &self.init,
            self.bias_from_static_window,
            &self.gyro_bias_rad_s,
            path,
        )?;
        let mut b = DiagnosticsBuilder::new();
        let initialised_slot = b.slot("initialised", 0.0);
        Ok(Box::new(GyInt {
            name: ctx.name.clone(),
            frame: ctx.frame,
            gyro,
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
    gyro: GyroIntegration,
    gyro_held: u64,
    initialised_slot: Slot,
    diag: Diagnostics,
    /// Fingerprint of the config, checked when a state is restored.
    config: String,
}

/// The memory of a [`GyInt`] besides its integration's.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GyIntMemory {
    gyro_held: u64,
    #[serde(with = "magyq_state::float::vec")]
    diag: Vec<f64>,
}

impl GyInt {
    fn save_state(&self) -> Result<FilterState, StateError> {
        let mut s = FilterState::new("gyint", &self.config);
        let own = GyIntMemory { gyro_held: self.gyro_held, diag: self.diag.values().to_vec() };
        self.gyro.save_into(&mut s, "gyint", &own)?;
        Ok(s)
    }

    fn restore_parts(&mut self, s: &FilterState) -> Result<(), StateError> {
        let mut parts = s.reader();
        let own: GyIntMemory = self.gyro.restore_from(&mut parts, "gyint")?;
        parts.finish()?;
        self.diag.restore("filter", &own.diag)?;
        self.gyro_held = own.gyro_held;
        Ok(())
    }

    /// The nominal bias in use, rad/s.
    pub fn gyro_bias_b(&self) -> &Vector3<f64> {
        &self.gyro.bias_b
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
        let (sample, index, dt_s, previous) = self.gyro.clock(raw)?;
        match self.gyro.q {
            None => {
                self.gyro.start(index, &sample, self.frame)?;
            }
            // zero-order hold of the previous rate over [t_{k−1}, t_k]
            Some(q) => {
                let reading = previous.and_then(|p| p.gyro_b);
                self.gyro.q =
                    Some(self.gyro.propagate(&q, reading, dt_s, index, &mut self.gyro_held)?);
            }
        }
        self.diag.set_flag(self.initialised_slot, self.gyro.q.is_some());
        Ok(Estimate { t_ns: sample.t_ns, q_nav_from_body: self.gyro.q })
    }

    fn named_diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    fn required_sensors(&self) -> Vec<SensorNeed> {
        static_triad_needs("to integrate the attitude (paper §8.2.1)")
    }

    fn why_not_initialised(&self) -> Option<String> {
        self.gyro.q.is_none().then(|| self.gyro.not_started_reason())
    }

    fn summary(&self) -> RunSummary {
        RunSummary {
            samples: self.gyro.samples(),
            initialised_at: self.gyro.initialised_at,
            counters: self.gyro.counters(self.gyro_held),
        }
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
