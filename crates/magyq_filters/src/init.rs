//! The attitude at the end of the static period (paper §4.2), shared by the filters.

use magyq_geometry::{Frame, Quat, triad};
use magyq_sensors::{Sensor, SensorNeed, StaticWindow};

use crate::FilterError;

/// What a gyro-propagated filter initialised by TRIAD from a static window needs.
pub(crate) fn static_triad_needs(gyro_for: &'static str) -> Vec<SensorNeed> {
    vec![
        SensorNeed { sensor: Sensor::Gyroscope, reason: gyro_for },
        SensorNeed {
            sensor: Sensor::Accelerometer,
            reason: "for the initial tilt (TRIAD on the static window, paper §4.2)",
        },
        SensorNeed {
            sensor: Sensor::Magnetometer,
            reason: "for the initial heading (TRIAD on the static window, paper §4.2)",
        },
    ]
}

/// TRIAD from the static window's mean accelerometer and magnetometer, in `frame`.
pub fn initial_attitude(
    window: &StaticWindow,
    frame: Frame,
    index: u64,
) -> Result<Quat, FilterError> {
    let mag = window.mag_mean_b_ut.ok_or_else(|| FilterError::MissingSensor {
        index,
        reason:
            "initialisation needs magnetometer readings in the static period (TRIAD, paper §4.2)"
                .to_owned(),
    })?;
    triad(&window.acc_mean_b, &mag, frame)
        .map_err(|e| FilterError::Init(format!("TRIAD at sample {index}: {e}")))
}
