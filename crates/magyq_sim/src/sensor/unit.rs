//! Units a sensor profile may state its values in, and their SI factors.

use serde::{Deserialize, Serialize};

/// Unit of every value of one sensor table (`unit = "deg/s"`): noise densities are in unit/√Hz,
/// random-walk densities in unit/√s, biases and Gauss–Markov std in unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Unit {
    /// rad/s (gyroscope, SI).
    #[serde(rename = "rad/s")]
    RadPerS,
    /// °/s (gyroscope). Table 2 of the paper is read in this unit (math §4).
    #[serde(rename = "deg/s")]
    DegPerS,
    /// m/s² (accelerometer, SI).
    #[serde(rename = "m/s2")]
    MPerS2,
    /// Milli-g, 1 mg = 9.80665e-3 m/s² (accelerometer; paper Table 1).
    #[serde(rename = "mg")]
    MilliG,
    /// µT (magnetometer, the unit of `ImuSample::mag_b_ut`).
    #[serde(rename = "uT")]
    MicroTesla,
    /// nT (magnetometer).
    #[serde(rename = "nT")]
    NanoTesla,
}

/// What a sensor measures, to check that its unit fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Angular rate (SI rad/s).
    AngularRate,
    /// Specific force (SI m/s²).
    SpecificForce,
    /// Magnetic field (µT).
    MagneticField,
}

impl Unit {
    /// Factor from this unit to the SI unit of its quantity (µT for the field).
    pub fn to_si(self) -> f64 {
        match self {
            Unit::RadPerS | Unit::MPerS2 | Unit::MicroTesla => 1.0,
            Unit::DegPerS => std::f64::consts::PI / 180.0,
            Unit::MilliG => 9.806_65e-3,
            Unit::NanoTesla => 1e-3,
        }
    }

    /// The quantity this unit measures.
    pub fn quantity(self) -> Quantity {
        match self {
            Unit::RadPerS | Unit::DegPerS => Quantity::AngularRate,
            Unit::MPerS2 | Unit::MilliG => Quantity::SpecificForce,
            Unit::MicroTesla | Unit::NanoTesla => Quantity::MagneticField,
        }
    }

    /// The SI unit of a quantity.
    pub fn si(q: Quantity) -> Unit {
        match q {
            Quantity::AngularRate => Unit::RadPerS,
            Quantity::SpecificForce => Unit::MPerS2,
            Quantity::MagneticField => Unit::MicroTesla,
        }
    }
}
