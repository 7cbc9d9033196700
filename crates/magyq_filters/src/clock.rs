//! Sample bookkeeping shared by the filters: indices, Δt and strict time order.

use magyq_sensors::ImuSample;

use crate::FilterError;

/// Tracks the previous sample and yields Δt, refusing time that does not increase.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampleClock {
    index: u64,
    previous: Option<ImuSample>,
}

impl SampleClock {
    /// Accepts the next sample; returns (index, Δt in s, previous sample).
    pub fn advance(
        &mut self,
        sample: &ImuSample,
    ) -> Result<(u64, f64, Option<ImuSample>), FilterError> {
        let index = self.index;
        let previous = self.previous;
        let dt_s = match previous {
            Some(p) if sample.t_ns <= p.t_ns => {
                return Err(FilterError::TimeNotIncreasing {
                    index,
                    t_prev_ns: p.t_ns,
                    t_ns: sample.t_ns,
                });
            }
            Some(p) => (sample.t_ns - p.t_ns) as f64 * 1e-9,
            None => 0.0,
        };
        self.index += 1;
        self.previous = Some(*sample);
        Ok((index, dt_s, previous))
    }

    /// Samples accepted so far.
    pub fn count(&self) -> u64 {
        self.index
    }
}

/// Replaces non-finite readings by `None` and counts them (the recorded policy for bad values).
///
/// A magnetometer triad bit-identical to the previous sample's is a held value (a logger that
/// resamples a slower magnetometer by repetition, as BROAD's does), not a new measurement: it is
/// also delivered as `None` and counted, so updates that difference consecutive readings (MARU)
/// never see a field that seems frozen while the gyroscope turns.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SanitizeCounts {
    /// Samples whose magnetometer triad repeated the previous one exactly.
    pub repeated_mag: u64,
    last_mag: Option<nalgebra::Vector3<f64>>,
    /// Samples whose gyroscope reading was non-finite.
    pub gyro: u64,
    /// Samples whose accelerometer reading was non-finite.
    pub acc: u64,
    /// Samples whose magnetometer reading was non-finite.
    pub mag: u64,
}

impl SanitizeCounts {
    /// The sample with non-finite readings removed.
    pub fn sanitize(&mut self, s: &ImuSample) -> ImuSample {
        let mut out = *s;
        let bad = |v: &Option<nalgebra::Vector3<f64>>| {
            v.is_some_and(|v| !v.iter().all(|c| c.is_finite()))
        };
        if bad(&s.gyro_b) {
            out.gyro_b = None;
            self.gyro += 1;
        }
        if bad(&s.acc_b) {
            out.acc_b = None;
            self.acc += 1;
        }
        if bad(&s.mag_b_ut) {
            out.mag_b_ut = None;
            self.mag += 1;
        } else if let Some(m) = s.mag_b_ut {
            if self.last_mag == Some(m) {
                out.mag_b_ut = None;
                self.repeated_mag += 1;
            }
            self.last_mag = Some(m);
        }
        out
    }

    /// Counters in summary form.
    pub fn counters(&self) -> [(String, u64); 4] {
        [
            ("non_finite_gyro".to_owned(), self.gyro),
            ("non_finite_acc".to_owned(), self.acc),
            ("non_finite_mag".to_owned(), self.mag),
            ("repeated_mag".to_owned(), self.repeated_mag),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dt_and_order() {
        let mut c = SampleClock::default();
        let s = |t_ns| ImuSample { t_ns, ..ImuSample::default() };
        assert_eq!(c.advance(&s(0)).unwrap().1, 0.0);
        let (i, dt, prev) = c.advance(&s(10_000_000)).unwrap();
        assert_eq!((i, prev.map(|p| p.t_ns)), (1, Some(0)));
        assert!((dt - 0.01).abs() < 1e-15);
        let e = c.advance(&s(10_000_000)).unwrap_err();
        assert_eq!(
            e,
            FilterError::TimeNotIncreasing { index: 2, t_prev_ns: 10_000_000, t_ns: 10_000_000 }
        );
        assert_eq!(c.count(), 2);
    }

    #[test]
    fn non_finite_readings_become_missing_and_are_counted() {
        let mut k = SanitizeCounts::default();
        let s = ImuSample {
            t_ns: 0,
            gyro_b: Some(nalgebra::Vector3::new(f64::NAN, 0.0, 0.0)),
            acc_b: Some(nalgebra::Vector3::zeros()),
            mag_b_ut: None,
        };
        let out = k.sanitize(&s);
        assert!(out.gyro_b.is_none() && out.acc_b.is_some());
        assert_eq!((k.gyro, k.acc, k.mag), (1, 0, 0));
    }

    #[test]
    fn a_held_magnetometer_triad_is_not_a_new_reading() {
        let mut k = SanitizeCounts::default();
        let m = |x: f64| ImuSample {
            mag_b_ut: Some(nalgebra::Vector3::new(x, 1.0, 2.0)),
            ..ImuSample::default()
        };
        assert!(k.sanitize(&m(1.0)).mag_b_ut.is_some());
        assert!(k.sanitize(&m(1.0)).mag_b_ut.is_none());
        assert!(k.sanitize(&m(1.0)).mag_b_ut.is_none());
        assert!(k.sanitize(&m(1.5)).mag_b_ut.is_some());
        assert_eq!(k.repeated_mag, 2);
    }
}
