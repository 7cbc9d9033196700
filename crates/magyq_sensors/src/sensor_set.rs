//! [`SensorSet`]: which sensor triads an input delivers or a filter needs.

use std::fmt;

/// One sensor triad of an [`crate::ImuSample`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Sensor {
    /// Angular rate, `gyro_b`.
    Gyroscope,
    /// Specific force, `acc_b`.
    Accelerometer,
    /// Magnetic field, `mag_b_ut`.
    Magnetometer,
}

impl Sensor {
    /// Every sensor, in sample order.
    pub const ALL: [Sensor; 3] = [Sensor::Gyroscope, Sensor::Accelerometer, Sensor::Magnetometer];

    fn bit(self) -> u8 {
        match self {
            Sensor::Gyroscope => 1,
            Sensor::Accelerometer => 2,
            Sensor::Magnetometer => 4,
        }
    }
}

impl fmt::Display for Sensor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Sensor::Gyroscope => "gyroscope",
            Sensor::Accelerometer => "accelerometer",
            Sensor::Magnetometer => "magnetometer",
        })
    }
}

/// A set of sensors (what an input mapping provides).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct SensorSet(u8);

impl SensorSet {
    /// No sensor.
    pub const NONE: SensorSet = SensorSet(0);
    /// Gyroscope, accelerometer and magnetometer.
    pub const ALL: SensorSet = SensorSet(7);

    /// The set of `sensors`.
    pub fn of(sensors: &[Sensor]) -> Self {
        Self(sensors.iter().fold(0, |b, s| b | s.bit()))
    }

    /// This set with `sensor` added when `present`.
    #[must_use]
    pub fn with(self, sensor: Sensor, present: bool) -> Self {
        if present { Self(self.0 | sensor.bit()) } else { self }
    }

    /// True when `sensor` is in the set.
    pub fn contains(self, sensor: Sensor) -> bool {
        self.0 & sensor.bit() != 0
    }
}

impl fmt::Display for SensorSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<String> =
            Sensor::ALL.iter().filter(|s| self.contains(**s)).map(ToString::to_string).collect();
        if names.is_empty() { f.write_str("no sensor") } else { f.write_str(&names.join(", ")) }
    }
}

/// A sensor a filter needs, and what for (one clause: "for the TRIAD initial heading").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SensorNeed {
    /// The sensor.
    pub sensor: Sensor,
    /// What the filter uses it for.
    pub reason: &'static str,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_and_names() {
        let s = SensorSet::NONE.with(Sensor::Gyroscope, true).with(Sensor::Magnetometer, false);
        assert!(s.contains(Sensor::Gyroscope) && !s.contains(Sensor::Magnetometer));
        assert_eq!(s.to_string(), "gyroscope");
        assert_eq!(SensorSet::ALL, SensorSet::of(&Sensor::ALL));
        assert_eq!(SensorSet::NONE.to_string(), "no sensor");
    }
}
