//! How readings of sensors at different times become samples (`[input] sync`):
//! [`ImuSynced`] (`"imu"`), [`NearestSynced`] (`"nearest"`), and the read-ahead that picks a
//! policy for `"auto"` and checks `"exact"` on MCAP input.

mod auto;
mod imu;
mod nearest;

pub(crate) use auto::apply_sync;
pub use imu::ImuSynced;
pub use nearest::NearestSynced;

#[cfg(test)]
pub(crate) mod test_source {
    use magyq_sensors::{ImuSample, SensorSet};
    use nalgebra::Vector3;

    use crate::error::IoError;
    use crate::input::RecordSource;
    use crate::record::Record;
    use crate::stats::ReaderStats;

    /// Gyroscope + accelerometer samples and magnetometer-only samples in time order; a
    /// magnetometer reading's x is its time in ns.
    pub(crate) struct VecSource {
        records: std::vec::IntoIter<Record>,
    }

    impl VecSource {
        /// Times are `gyro` and `mag` times `unit_ns`.
        pub(crate) fn new(gyro: &[i64], mag: &[i64], unit_ns: i64) -> Self {
            let v = |x: f64| Some(Vector3::new(x, 0.0, 0.0));
            let mut all: Vec<ImuSample> = gyro
                .iter()
                .map(|&t| ImuSample {
                    t_ns: t * unit_ns,
                    gyro_b: v(0.0),
                    acc_b: v(9.8),
                    mag_b_ut: None,
                })
                .collect();
            for &t in mag {
                let t = t * unit_ns;
                match all.iter_mut().find(|s| s.t_ns == t) {
                    Some(s) => s.mag_b_ut = v(t as f64),
                    None => all.push(ImuSample {
                        t_ns: t,
                        gyro_b: None,
                        acc_b: None,
                        mag_b_ut: v(t as f64),
                    }),
                }
            }
            all.sort_by_key(|s| s.t_ns);
            let records = all
                .into_iter()
                .enumerate()
                .map(|(i, sample)| Record { index: i as u64, sample, truth: None })
                .collect::<Vec<_>>()
                .into_iter();
            Self { records }
        }

        /// Adds a sample at `t_ns` with an accelerometer reading only (a CSV row whose gyro
        /// cells are empty).
        pub(crate) fn with_acc_only_at(self, t_ns: i64) -> Self {
            let mut v: Vec<Record> = self.records.collect();
            let sample = ImuSample {
                t_ns,
                gyro_b: None,
                acc_b: Some(Vector3::new(0.0, 0.0, 9.8)),
                mag_b_ut: None,
            };
            v.push(Record { index: 0, sample, truth: None });
            v.sort_by_key(|r| r.sample.t_ns);
            Self { records: v.into_iter() }
        }

        /// The gyroscope sample at `t_ns` gets its own reading, x = −1.
        pub(crate) fn with_own_mag_at(self, t_ns: i64) -> Self {
            let mut v: Vec<Record> = self.records.collect();
            for r in v.iter_mut().filter(|r| r.sample.t_ns == t_ns) {
                r.sample.mag_b_ut = Some(Vector3::new(-1.0, 0.0, 0.0));
            }
            Self { records: v.into_iter() }
        }
    }

    impl Iterator for VecSource {
        type Item = Result<Record, IoError>;

        fn next(&mut self) -> Option<Self::Item> {
            self.records.next().map(Ok)
        }
    }

    impl RecordSource for VecSource {
        fn describe(&self) -> String {
            "test samples".to_owned()
        }

        fn stats(&self) -> ReaderStats {
            ReaderStats::default()
        }

        fn sensors(&self) -> Option<SensorSet> {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::test_source::VecSource;
    use super::{ImuSynced, NearestSynced};
    use crate::input::RecordSource;

    /// A row with an accelerometer reading but no gyroscope one is not delivered under the
    /// gyro-driven policies; the dropped reading is counted, not lost silently.
    #[test]
    fn accelerometer_readings_without_a_gyroscope_are_counted_when_dropped() {
        let source =
            || VecSource::new(&[0, 10, 20, 30], &[], 1_000_000).with_acc_only_at(15_000_000);
        let mut imu = ImuSynced::new(source());
        assert_eq!(imu.by_ref().count(), 4);
        assert_eq!(imu.stats().acc_dropped_without_gyro, 1);
        let mut nearest = NearestSynced::new(source());
        assert_eq!(nearest.by_ref().count(), 4);
        assert_eq!(nearest.stats().acc_dropped_without_gyro, 1);
        let counters = nearest.stats().policy_counters();
        assert!(counters.contains(&("acc_dropped_without_gyro", 1)), "{counters:?}");
    }
}
