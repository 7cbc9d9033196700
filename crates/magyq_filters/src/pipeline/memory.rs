//! The saved state of an [`EkfFilter`]: the engine's `EkfState`, the pipeline's own memory
//! (clock, initialisation, detector states, multi-rate chains, counters) and each part's.

use magyq_sensors::{Epoch, FieldState};
use magyq_state::{PartState, StateError};
use serde::{Deserialize, Serialize};

use super::{EkfFilter, GapTracker, UpdateCounts};
use crate::clock::{SampleClock, SanitizeCounts};
use crate::state::FilterState;

/// Kind of the pipeline's own memory.
const PIPELINE: &str = "ekf_pipeline";
/// Version of [`PipelineMemory`] (2: the epoch record holds a `Propagation`).
const VERSION: u32 = 2;

/// The pipeline's own memory.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PipelineMemory {
    clock: SampleClock,
    bad: SanitizeCounts,
    initialised_at: Option<u64>,
    counts: Vec<UpdateCounts>,
    mag_state: FieldState,
    acc_state: FieldState,
    mag_gap: GapTracker,
    acc_gap: GapTracker,
    epoch: Epoch,
    #[serde(with = "magyq_state::float::vec")]
    diag: Vec<f64>,
}

/// Slot of update `i`.
fn update_slot(i: usize, name: &str) -> String {
    format!("updates.{i}.{name}")
}

impl EkfFilter {
    pub(super) fn save_state(&self) -> Result<FilterState, StateError> {
        let mut s = FilterState::new("ekf", &self.config);
        s.ekf = Some(self.ekf.state().clone());
        let m = PipelineMemory {
            clock: self.clock.clone(),
            bad: self.bad,
            initialised_at: self.initialised_at,
            counts: self.counts.clone(),
            mag_state: self.mag_state,
            acc_state: self.acc_state,
            mag_gap: self.mag_gap,
            acc_gap: self.acc_gap,
            epoch: self.epoch,
            diag: self.diag.values().to_vec(),
        };
        s.put("pipeline", Some(PartState::new(PIPELINE, VERSION, &m)?));
        s.put("init", Some(self.init.part_state()?));
        s.put("process", self.process.part_state()?);
        for (slot, d) in
            [("detectors.mag", &self.mag_detector), ("detectors.acc", &self.acc_detector)]
        {
            if let Some(d) = d {
                s.put(slot, d.part_state()?);
            }
        }
        for (i, model) in self.models.iter().enumerate() {
            s.put(&update_slot(i, model.name()), model.part_state()?);
        }
        Ok(s)
    }

    /// Takes every entry of `s` (already checked for kind and config).
    pub(super) fn restore_parts(&mut self, s: &FilterState) -> Result<(), StateError> {
        let ekf = s.ekf.as_ref().ok_or_else(|| StateError::MissingPart { slot: "ekf".into() })?;
        let mut parts = s.reader();
        let m: PipelineMemory =
            magyq_state::load("pipeline", parts.take("pipeline"), PIPELINE, VERSION)?;
        if m.counts.len() != self.counts.len() || m.diag.len() != self.diag.values().len() {
            let reason = format!(
                "{} updates and {} diagnostics for the filter's {} and {}",
                m.counts.len(),
                m.diag.len(),
                self.counts.len(),
                self.diag.values().len()
            );
            return Err(StateError::invalid("pipeline", reason));
        }
        self.ekf.restore(ekf)?;
        self.init.restore_part_state("init", parts.take("init"))?;
        self.process.restore_part_state("process", parts.take("process"))?;
        for (slot, d) in
            [("detectors.mag", &mut self.mag_detector), ("detectors.acc", &mut self.acc_detector)]
        {
            if let Some(d) = d {
                d.restore_part_state(slot, parts.take(slot))?;
            }
        }
        for (i, model) in self.models.iter_mut().enumerate() {
            let slot = update_slot(i, model.name());
            model.restore_part_state(&slot, parts.take(&slot))?;
        }
        parts.finish()?;
        self.clock = m.clock;
        self.bad = m.bad;
        self.initialised_at = m.initialised_at;
        self.counts.copy_from_slice(&m.counts);
        self.mag_state = m.mag_state;
        self.acc_state = m.acc_state;
        self.mag_gap = m.mag_gap;
        self.acc_gap = m.acc_gap;
        self.epoch = m.epoch;
        self.diag.restore("pipeline", &m.diag)?;
        Ok(())
    }
}
