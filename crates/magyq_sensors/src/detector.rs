//! The detector trait and its TOML spec (paper §5).

use std::fmt::Debug;

use magyq_geometry::{Frame, Quat};
use magyq_spec::{KeyPath, SpecError};
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;

use crate::{FieldState, ImuSample, StaticWindow};

/// What a detector sees at one epoch.
#[derive(Debug, Clone, Copy)]
pub struct DetectorInput<'a> {
    /// The sample of this epoch.
    pub sample: &'a ImuSample,
    /// The current attitude estimate q_nav_from_body, once the filter is initialised.
    pub q_nav_from_body: Option<&'a Quat>,
    /// Current accelerometer bias estimate b̂_a, body frame, m/s² (zero if not estimated).
    pub acc_bias_b: &'a Vector3<f64>,
}

/// A static-field or rest detector: decides per sample whether its condition holds.
///
/// Object safe and `Send`, so filters hold `Box<dyn Detector>` built from TOML.
pub trait Detector: Send {
    /// The detector's kind, for logs.
    fn name(&self) -> &str;
    /// Pushes one sample and returns the state at it.
    fn push(&mut self, input: &DetectorInput<'_>) -> FieldState;
    /// Forgets all history.
    fn reset(&mut self);
    /// Called once when the filter initialises, with the initial attitude, the static window it
    /// came from and the nav frame (a detector may learn Earth references here). No-op default.
    fn on_initialised(&mut self, q_nav_from_body: &Quat, window: &StaticWindow, frame: Frame) {
        let _ = (q_nav_from_body, window, frame);
    }
    /// The detector's memory (windows, periods, learned references), to resume a run exactly;
    /// `None` (the default) for a detector without memory.
    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        Ok(None)
    }
    /// Takes the memory [`Self::part_state`] saved; `slot` names the detector in errors. The
    /// default accepts only `None`.
    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        magyq_state::no_memory(slot, state)
    }
}

/// TOML form of a detector (`kind = "..."`).
#[typetag::serde(tag = "kind")]
pub trait DetectorSpec: Debug + Send + Sync {
    /// Validates the spec and builds the detector; errors name the key under `path`.
    fn build(&self, path: &KeyPath) -> Result<Box<dyn Detector>, SpecError>;
}
