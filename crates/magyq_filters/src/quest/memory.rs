//! The saved state of a [`QuestFilter`].

use magyq_geometry::Quat;
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{Counts, QuestFilter};
use crate::clock::{SampleClock, SanitizeCounts};
use crate::state::FilterState;

/// The filter's own memory (the static window and the detectors save theirs).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct QuestMemory {
    bias_b: Vector3<f64>,
    clock: SampleClock,
    bad: SanitizeCounts,
    q: Option<Quat>,
    initialised_at: Option<u64>,
    last_gyro_b: Option<Vector3<f64>>,
    counts: Counts,
    #[serde(with = "magyq_state::float::vec")]
    diag: Vec<f64>,
}

impl QuestFilter {
    pub(super) fn save_state(&self) -> Result<FilterState, StateError> {
        let mut s = FilterState::new("quest", &self.config);
        s.put("init", Some(self.init.part_state()?));
        s.put("detectors.mag", self.mag_detector.part_state()?);
        s.put("detectors.acc", self.acc_detector.part_state()?);
        let m = QuestMemory {
            bias_b: self.bias_b,
            clock: self.clock.clone(),
            bad: self.bad,
            q: self.q,
            initialised_at: self.initialised_at,
            last_gyro_b: self.last_gyro_b,
            counts: self.counts,
            diag: self.diag.values().to_vec(),
        };
        s.put("filter", Some(PartState::new("quest", 1, &m)?));
        Ok(s)
    }

    pub(super) fn restore_parts(&mut self, s: &FilterState) -> Result<(), StateError> {
        let mut parts = s.reader();
        let m: QuestMemory = magyq_state::load("filter", parts.take("filter"), "quest", 1)?;
        self.diag.restore("filter", &m.diag)?;
        self.init.restore_part_state("init", parts.take("init"))?;
        self.mag_detector.restore_part_state("detectors.mag", parts.take("detectors.mag"))?;
        self.acc_detector.restore_part_state("detectors.acc", parts.take("detectors.acc"))?;
        parts.finish()?;
        self.bias_b = m.bias_b;
        self.clock = m.clock;
        self.bad = m.bad;
        self.q = m.q;
        self.initialised_at = m.initialised_at;
        self.last_gyro_b = m.last_gyro_b;
        self.counts = m.counts;
        Ok(())
    }
}
