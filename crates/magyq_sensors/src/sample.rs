//! One time-stamped set of body-frame sensor readings.

use nalgebra::Vector3;

/// Readings of the co-aligned sensor triads at one instant (paper §3.2: one common body frame).
///
/// A sensor that did not deliver at this instant is `None`; the pipeline never invents values.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ImuSample {
    /// Time stamp, nanoseconds on the recording's clock.
    pub t_ns: i64,
    /// Angular rate ω^b_ib measured by the gyroscope, body frame, rad/s (Eq 14).
    pub gyro_b: Option<Vector3<f64>>,
    /// Specific force f^b_ib measured by the accelerometer, body frame, m/s² (Eq 12).
    pub acc_b: Option<Vector3<f64>>,
    /// Magnetic field measured by the calibrated magnetometer, body frame, µT (Eq 11).
    pub mag_b_ut: Option<Vector3<f64>>,
}

impl ImuSample {
    /// Time stamp in seconds.
    pub fn t_s(&self) -> f64 {
        self.t_ns as f64 * 1e-9
    }

    /// True when every present reading is finite.
    pub fn is_finite(&self) -> bool {
        let ok = |v: &Option<Vector3<f64>>| v.is_none_or(|v| v.iter().all(|c| c.is_finite()));
        ok(&self.gyro_b) && ok(&self.acc_b) && ok(&self.mag_b_ut)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finiteness_covers_every_sensor() {
        let mut s = ImuSample {
            t_ns: 1_500_000_000,
            gyro_b: Some(Vector3::zeros()),
            acc_b: Some(Vector3::new(0.0, 0.0, -9.81)),
            mag_b_ut: None,
        };
        assert!(s.is_finite());
        assert!((s.t_s() - 1.5).abs() < 1e-12);
        s.mag_b_ut = Some(Vector3::new(f64::NAN, 0.0, 0.0));
        assert!(!s.is_finite());
    }
}
