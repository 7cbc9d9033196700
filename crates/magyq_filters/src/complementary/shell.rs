//! [`Complementary`]: the shell a complementary filter runs in — clock, input policy, start,
//! diagnostics, saved state — around its [`Correction`], the one part that differs between
//! Madgwick (a gradient step) and Mahony (PI feedback).

use magyq_geometry::{Frame, Quat, normalize, quat_mul};
use magyq_sensors::{ImuSample, InitSpec, SensorNeed};
use magyq_spec::{KeyPath, SpecError};
use magyq_state::StateError;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::{InitMode, InputPolicy, Starter, UpdateInputs, q_nav_from_e};
use crate::clock::SampleClock;
use crate::config::BuildContext;
use crate::diagnostics::{Diagnostics, DiagnosticsBuilder, Slot};
use crate::state::{
    FilterState, config_fingerprint, merged_part, restore_or_roll_back, split_part,
};
use crate::{Estimate, Filter, FilterError, RunSummary};

/// The correction of a complementary filter: from the attitude q_e_from_body, the sample's
/// inputs and Δt, the next (not yet normalised) attitude q + q̇ Δt.
pub trait Correction: Clone + Send + std::fmt::Debug + 'static {
    /// The filter kind (`"madgwick"`): the state's kind and the prefix of numerical errors.
    const KIND: &'static str;
    /// What the correction keeps from one sample to the next (saved in the state's `filter`
    /// entry beside the shell's fields; an empty struct for none).
    type Memory: Serialize + DeserializeOwned;

    /// One step (the diagnostics it declared are written through its own slots).
    fn step(&mut self, q: &Quat, u: &UpdateInputs, dt_s: f64, diag: &mut Diagnostics) -> Quat;
    /// Its memory, to save.
    fn memory(&self) -> Self::Memory;
    /// Takes back saved memory.
    fn restore(&mut self, memory: Self::Memory);
}

/// The memory of a correction that keeps none.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoMemory {}

/// What the shell takes from a filter's spec.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShellSpec<'a> {
    pub init: InitMode,
    pub static_window: &'a InitSpec,
    pub use_magnetometer: bool,
}

/// A complementary filter: the shell around correction `C`, in the earth frame E of
/// [`crate::complementary`].
#[derive(Debug, Clone)]
pub struct Complementary<C: Correction> {
    name: String,
    frame: Frame,
    q_nav_from_e: Quat,
    correction: C,
    starter: Starter,
    policy: InputPolicy,
    clock: SampleClock,
    q_e: Option<Quat>,
    initialised_at: Option<u64>,
    diag: Diagnostics,
    initialised_slot: Slot,
    magnetometer_used: Slot,
    /// Fingerprint of the config, checked when a state is restored.
    config: String,
}

/// The shell's own memory (the start and the input policy save theirs).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShellMemory {
    clock: SampleClock,
    q_e: Option<Quat>,
    initialised_at: Option<u64>,
    #[serde(with = "magyq_state::float::vec")]
    diag: Vec<f64>,
}

/// The field names of [`ShellMemory`], to split a saved `filter` entry from the correction's.
const SHELL_FIELDS: [&str; 4] = ["clock", "q_e", "initialised_at", "diag"];

impl<C: Correction> Complementary<C> {
    /// Builds the shell: `correction` declares its diagnostics after the shell's `initialised`
    /// and `magnetometer_used`; `spec` is fingerprinted for restores.
    pub(crate) fn build<S: Serialize>(
        ctx: &BuildContext,
        path: &KeyPath,
        shell: ShellSpec<'_>,
        spec: &S,
        correction: impl FnOnce(&mut DiagnosticsBuilder) -> C,
    ) -> Result<Self, SpecError> {
        let starter =
            Starter::build(shell.init, shell.static_window, shell.use_magnetometer, path)?;
        let mut b = DiagnosticsBuilder::new();
        let initialised_slot = b.slot("initialised", 0.0);
        let magnetometer_used = b.slot("magnetometer_used", 0.0);
        let correction = correction(&mut b);
        Ok(Self {
            name: ctx.name.clone(),
            frame: ctx.frame,
            q_nav_from_e: q_nav_from_e(ctx.frame),
            correction,
            starter,
            policy: InputPolicy::new(shell.use_magnetometer),
            clock: SampleClock::default(),
            q_e: None,
            initialised_at: None,
            diag: b.build(),
            initialised_slot,
            magnetometer_used,
            config: config_fingerprint(C::KIND, ctx.frame, spec),
        })
    }

    /// The state q_e_from_body (E = north-west-up), once started.
    pub fn q_e_from_body(&self) -> Option<Quat> {
        self.q_e
    }

    /// The correction.
    pub fn correction(&self) -> &C {
        &self.correction
    }

    fn save_state(&self) -> Result<FilterState, StateError> {
        let mut s = FilterState::new(C::KIND, &self.config);
        self.starter.save_into(&mut s)?;
        self.policy.save_into(&mut s)?;
        let shell = ShellMemory {
            clock: self.clock.clone(),
            q_e: self.q_e,
            initialised_at: self.initialised_at,
            diag: self.diag.values().to_vec(),
        };
        let own = self.correction.memory();
        s.put("filter", Some(merged_part(C::KIND, &shell, &own)?));
        Ok(s)
    }

    fn restore_parts(&mut self, s: &FilterState) -> Result<(), StateError> {
        let mut parts = s.reader();
        let (m, own): (ShellMemory, C::Memory) =
            split_part("filter", parts.take("filter"), C::KIND, &SHELL_FIELDS)?;
        self.diag.restore("filter", &m.diag)?;
        self.starter.restore_from(&mut parts)?;
        self.policy.restore_from(&mut parts)?;
        parts.finish()?;
        self.correction.restore(own);
        self.clock = m.clock;
        self.q_e = m.q_e;
        self.initialised_at = m.initialised_at;
        Ok(())
    }
}

impl<C: Correction> Filter for Complementary<C> {
    fn name(&self) -> &str {
        &self.name
    }

    fn frame(&self) -> Frame {
        self.frame
    }

    fn step(&mut self, raw: &ImuSample) -> Result<Estimate, FilterError> {
        let sample = self.policy.sanitize(raw);
        let (index, dt_s, _) = self.clock.advance(&sample)?;
        let next = match self.q_e {
            None => {
                self.policy.remember_gyro(&sample);
                let started = self.starter.push(index, &sample)?;
                if started.is_some() {
                    self.initialised_at = Some(index);
                }
                started
            }
            Some(q) => {
                let inputs = self.policy.inputs(&sample);
                // the policy reads the magnetometer only with an accelerometer
                self.diag.set_flag(self.magnetometer_used, inputs.mag_unit_b.is_some());
                let q_new = self.correction.step(&q, &inputs, dt_s, &mut self.diag);
                Some(normalize(&q_new).map_err(|e| FilterError::Numerical {
                    index,
                    reason: format!("{}: {e}", C::KIND),
                })?)
            }
        };
        self.q_e = next;
        self.diag.set_flag(self.initialised_slot, next.is_some());
        Ok(Estimate {
            t_ns: sample.t_ns,
            q_nav_from_body: next.map(|q| quat_mul(&self.q_nav_from_e, &q)),
        })
    }

    fn named_diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    fn required_sensors(&self) -> Vec<SensorNeed> {
        self.starter.needs()
    }

    fn why_not_initialised(&self) -> Option<String> {
        self.initialised_at.is_none().then(|| self.starter.not_started_reason())
    }

    fn summary(&self) -> RunSummary {
        RunSummary {
            samples: self.clock.count(),
            initialised_at: self.initialised_at,
            counters: self
                .starter
                .counters(self.policy.counters(self.starter.without_magnetometer)),
        }
    }

    fn state(&self) -> Result<FilterState, StateError> {
        self.save_state()
    }

    fn restore(&mut self, state: &FilterState) -> Result<(), StateError> {
        state.check(C::KIND, &self.config)?;
        let before = self.save_state()?;
        restore_or_roll_back(self, state, before, Self::restore_parts)
    }
}

#[cfg(test)]
mod tests {
    use magyq_geometry::Frame;
    use nalgebra::Vector3;

    use crate::complementary::testing::{attitude, ctx, path, sample};
    use crate::{Filter, FilterState, Madgwick, MadgwickSpec, Mahony, MahonySpec};

    /// The `filter` entry's data of a saved state, as JSON.
    fn filter_entry(s: &FilterState) -> serde_json::Value {
        let v: serde_json::Value = serde_json::from_str(&s.to_json().unwrap()).unwrap();
        v["parts"]["filter"].clone()
    }

    fn keys(v: &serde_json::Value) -> Vec<String> {
        v["data"].as_object().unwrap().keys().cloned().collect()
    }

    fn run(f: &mut dyn Filter) {
        for i in 0..20 {
            f.step(&sample(i, &attitude(), Vector3::new(0.01, 0.0, -0.02))).unwrap();
        }
    }

    #[test]
    fn the_saved_filter_entry_keeps_its_format() {
        // the entries the filters wrote before the shell: the same kind, version and fields
        let mut f = Mahony::new(&MahonySpec::default(), &ctx(Frame::Ned), &path()).unwrap();
        run(&mut f);
        let e = filter_entry(&f.state().unwrap());
        assert_eq!((e["kind"].as_str(), e["version"].as_u64()), (Some("mahony"), Some(1)));
        assert_eq!(keys(&e), ["bias_b", "clock", "diag", "initialised_at", "q_e"]);
        let mut f = Madgwick::new(&MadgwickSpec::default(), &ctx(Frame::Ned), &path()).unwrap();
        run(&mut f);
        let e = filter_entry(&f.state().unwrap());
        assert_eq!((e["kind"].as_str(), e["version"].as_u64()), (Some("madgwick"), Some(1)));
        assert_eq!(keys(&e), ["clock", "diag", "initialised_at", "q_e"]);
    }

    #[test]
    fn a_field_of_neither_the_shell_nor_the_correction_is_refused() {
        let spec = MadgwickSpec::default();
        let mut f = Madgwick::new(&spec, &ctx(Frame::Ned), &path()).unwrap();
        run(&mut f);
        let saved = f.state().unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&saved.to_json().unwrap()).unwrap();
        // a Mahony bias in a Madgwick state, and a missing shell field
        v["parts"]["filter"]["data"]["bias_b"] = serde_json::json!([0.0, 0.0, 0.0]);
        let bad = FilterState::from_json(&v.to_string()).unwrap();
        let e = f.restore(&bad).unwrap_err().to_string();
        assert!(e.contains("bias_b"), "{e}");
        let mut v: serde_json::Value = serde_json::from_str(&saved.to_json().unwrap()).unwrap();
        v["parts"]["filter"]["data"].as_object_mut().unwrap().remove("clock");
        let bad = FilterState::from_json(&v.to_string()).unwrap();
        let e = f.restore(&bad).unwrap_err().to_string();
        assert!(e.contains("clock"), "{e}");
        // the filter is left as it was, and its own state restores
        assert_eq!(f.state().unwrap(), saved);
        let mut fresh = Madgwick::new(&spec, &ctx(Frame::Ned), &path()).unwrap();
        fresh.restore(&saved).unwrap();
        assert_eq!(fresh.state().unwrap(), saved);
    }
}
