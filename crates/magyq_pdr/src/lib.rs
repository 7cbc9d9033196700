//! Pedestrian dead reckoning on top of the attitude filters (paper §7, §8.3): step detection
//! from the accelerometer alone, step frequency, step length (Eq 47) and its least-squares
//! calibration, heading with the device-to-walking misalignment, and the track.
//!
//! See `docs/pdr.md`. Nothing here allocates per sample: [`StepDetector::push`] and
//! [`Pdr::push`] return slices of fixed internal buffers.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

mod config;
pub mod detector;
mod error;
pub mod length;
pub mod oxford;
mod pipeline;
pub mod reference;
pub mod track;

pub use config::{HeadingSpec, PdrConfig, TrackSpec};
pub use detector::{DetectorCounts, DetectorParams, Step, StepDetector, detect_steps};
pub use error::PdrError;
pub use length::{Calibration, CalibrationWalk, FreeParams, Known, StepLengthParams, calibrate};
pub use pipeline::{Pdr, PdrStep};
pub use reference::{ReferenceStepParams, ReferenceSteps, reference_steps};
pub use track::{Misalignment, Track};
