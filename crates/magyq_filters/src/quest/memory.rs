//! The saved state of a [`QuestFilter`].

use magyq_state::StateError;
use serde::{Deserialize, Serialize};

use super::{Counts, QuestFilter};
use crate::state::FilterState;

/// The filter's own memory beside its integration's (the static window and the detectors
/// save theirs).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct QuestMemory {
    counts: Counts,
    #[serde(with = "magyq_state::float::vec")]
    diag: Vec<f64>,
}

impl QuestFilter {
    pub(super) fn save_state(&self) -> Result<FilterState, StateError> {
        let mut s = FilterState::new("quest", &self.config);
        s.put("detectors.mag", self.mag_detector.part_state()?);
        s.put("detectors.acc", self.acc_detector.part_state()?);
        let own = QuestMemory { counts: self.counts, diag: self.diag.values().to_vec() };
        self.gyro.save_into(&mut s, "quest", &own)?;
        Ok(s)
    }

    pub(super) fn restore_parts(&mut self, s: &FilterState) -> Result<(), StateError> {
        let mut parts = s.reader();
        let own: QuestMemory = self.gyro.restore_from(&mut parts, "quest")?;
        self.mag_detector.restore_part_state("detectors.mag", parts.take("detectors.mag"))?;
        self.acc_detector.restore_part_state("detectors.acc", parts.take("detectors.acc"))?;
        parts.finish()?;
        self.diag.restore("filter", &own.diag)?;
        self.counts = own.counts;
        Ok(())
    }
}
