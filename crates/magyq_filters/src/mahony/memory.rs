//! The saved state of a [`Mahony`] filter.

use magyq_geometry::Quat;
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::Mahony;
use crate::clock::SampleClock;
use crate::state::FilterState;

/// The filter's own memory (the start and input policy save theirs).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MahonyMemory {
    bias_b: Vector3<f64>,
    clock: SampleClock,
    q_e: Option<Quat>,
    initialised_at: Option<u64>,
    #[serde(with = "magyq_state::float::vec")]
    diag: Vec<f64>,
}

impl Mahony {
    pub(super) fn save_state(&self) -> Result<FilterState, StateError> {
        let mut s = FilterState::new("mahony", &self.config);
        self.starter.save_into(&mut s)?;
        self.policy.save_into(&mut s)?;
        let m = MahonyMemory {
            bias_b: self.bias_b,
            clock: self.clock.clone(),
            q_e: self.q_e,
            initialised_at: self.initialised_at,
            diag: self.diag.clone(),
        };
        s.put("filter", Some(PartState::new("mahony", 1, &m)?));
        Ok(s)
    }

    pub(super) fn restore_parts(&mut self, s: &FilterState) -> Result<(), StateError> {
        let mut parts = s.reader();
        let m: MahonyMemory = magyq_state::load("filter", parts.take("filter"), "mahony", 1)?;
        if m.diag.len() != self.diag.len() {
            return Err(StateError::invalid("filter", "diagnostics of another length"));
        }
        self.starter.restore_from(&mut parts)?;
        self.policy.restore_from(&mut parts)?;
        parts.finish()?;
        self.bias_b = m.bias_b;
        self.clock = m.clock;
        self.q_e = m.q_e;
        self.initialised_at = m.initialised_at;
        self.diag = m.diag;
        Ok(())
    }
}
