//! [`ImuSynced`]: the `sync = "imu"` policy — magnetometer readings ride on the next gyro sample.

use nalgebra::Vector3;

use crate::error::IoError;
use crate::input::RecordSource;
use crate::record::Record;
use crate::stats::ReaderStats;

/// Wraps a source so that every delivered sample has a gyroscope reading.
///
/// A sample without gyroscope is not delivered: its magnetometer reading is held and attached
/// to the next sample with a gyroscope reading that has none of its own (counted in
/// [`ReaderStats::mag_attached_to_imu`]); a held reading replaced by a newer one, or met by a
/// sample with its own, is dropped and counted in [`ReaderStats::mag_superseded`]. An
/// accelerometer reading without a gyroscope reading is dropped with its sample and counted in
/// [`ReaderStats::acc_dropped_without_gyro`].
pub struct ImuSynced<S> {
    inner: S,
    held_mag: Option<Vector3<f64>>,
    stats: ReaderStats,
    label: String,
}

impl<S: RecordSource> ImuSynced<S> {
    /// Wraps `inner`.
    pub fn new(inner: S) -> Self {
        let label = " [sync = \"imu\"]".to_owned();
        Self { inner, held_mag: None, stats: ReaderStats::default(), label }
    }

    /// Wraps `inner`, described with `label` (how the policy was chosen).
    pub(crate) fn labelled(inner: S, label: String) -> Self {
        Self { label, ..Self::new(inner) }
    }

    fn sync(&mut self, mut r: Record) -> Option<Record> {
        if r.sample.gyro_b.is_none() {
            self.stats.acc_dropped_without_gyro += u64::from(r.sample.acc_b.is_some());
            if let Some(m) = r.sample.mag_b_ut {
                self.stats.mag_superseded += u64::from(self.held_mag.is_some());
                self.held_mag = Some(m);
            }
            return None;
        }
        if let Some(m) = self.held_mag.take() {
            if r.sample.mag_b_ut.is_none() {
                r.sample.mag_b_ut = Some(m);
                self.stats.mag_attached_to_imu += 1;
            } else {
                self.stats.mag_superseded += 1;
            }
        }
        r.index = self.stats.rows;
        self.stats.count(&r);
        Some(r)
    }
}

impl<S: RecordSource> Iterator for ImuSynced<S> {
    type Item = Result<Record, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            match self.inner.next()? {
                Ok(r) => {
                    if let Some(r) = self.sync(r) {
                        return Some(Ok(r));
                    }
                }
                Err(e) => return Some(Err(e)),
            }
        }
    }
}

impl<S: RecordSource> RecordSource for ImuSynced<S> {
    fn describe(&self) -> String {
        format!("{}{}", self.inner.describe(), self.label)
    }

    fn sensors(&self) -> Option<magyq_sensors::SensorSet> {
        self.inner.sensors()
    }

    fn stats(&self) -> ReaderStats {
        self.stats.over(&self.inner.stats())
    }

    fn nominal_rate_hz(&self) -> Option<f64> {
        self.inner.nominal_rate_hz()
    }

    fn score_mask(&self) -> crate::ScoreMask {
        self.inner.score_mask()
    }
}
