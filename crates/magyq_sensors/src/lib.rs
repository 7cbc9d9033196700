//! Sensor samples, epochs and static-field detectors (paper §3.2 and §5).
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod allan;
pub mod blocks;
pub mod detector;
pub mod earth_detector;
pub mod epoch;
pub mod field_detector;
pub mod init;
mod init_window;
pub mod norm_period;
mod part;
pub mod propagation;
pub mod rest;
pub mod sample;
pub mod sensor_set;
pub mod since_reading;

pub use detector::{Detector, DetectorInput, DetectorSpec};
pub use earth_detector::{EarthDetector, EarthGravitySpec, EarthMagneticSpec};
pub use epoch::{Epoch, FieldState};
pub use field_detector::{
    AccelerationFieldSpec, EarthReference, FieldDetector, FieldKind, MagneticFieldSpec,
};
pub use init::{InitError, InitSpec, StaticInitializer, StaticWindow, TimeoutPolicy};
pub use norm_period::{NormPeriod, PeriodEvent};
pub use part::{DetectorSlot, detector_part};
pub use propagation::{GyroQuatBiasUsed, Propagation};
pub use rest::{RestDetector, RestSpec};
pub use sample::ImuSample;
pub use sensor_set::{Sensor, SensorNeed, SensorSet};
pub use since_reading::{AccumulatedRotation, SinceReading};
