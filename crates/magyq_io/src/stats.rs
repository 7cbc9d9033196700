//! Counters a reader keeps about what it delivered.

use serde::Serialize;

use crate::record::Record;

/// Counts of rows read and of readings that were absent, for the run summary.
///
/// Policy (every reader): a sensor triad with any non-finite component (`NaN`, `±inf`) becomes
/// `None` for that sample and is counted here; a truth quaternion with a non-finite component
/// or zero norm becomes `None` and is counted in `missing_truth`. Multi-rate inputs count the
/// sensors a sample does not carry as missing too.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ReaderStats {
    /// Data rows (samples) delivered so far.
    pub rows: u64,
    /// Samples without a gyroscope reading.
    pub missing_gyro: u64,
    /// Samples without an accelerometer reading.
    pub missing_acc: u64,
    /// Samples without a magnetometer reading.
    pub missing_mag: u64,
    /// Samples whose truth quaternion was absent, non-finite or of zero norm.
    pub missing_truth: u64,
    /// MCAP: messages read on the mapped topics.
    pub messages: u64,
    /// MCAP: messages on other topics, skipped.
    pub skipped_messages: u64,
    /// Readings dropped because the same sensor already had a reading with the same time stamp.
    pub duplicate_readings: u64,
    /// ROS messages that flag a field as unavailable (covariance[0] = −1): that sensor is `None`.
    pub flagged_unavailable: u64,
    /// `sync = "imu"`: magnetometer readings moved to the next gyroscope sample.
    pub mag_attached_to_imu: u64,
    /// `sync = "imu"`: magnetometer readings dropped because a newer one arrived first;
    /// `sync = "nearest"`: because a nearer one went to the same gyroscope sample.
    pub mag_superseded: u64,
    /// `sync = "nearest"`: magnetometer readings moved to the nearest gyroscope sample.
    pub mag_attached_nearest: u64,
    /// `sync = "nearest"`: magnetometer readings farther than half a gyroscope period from
    /// every gyroscope sample, dropped.
    pub mag_dropped_far: u64,
    /// `sync = "imu"` / `"nearest"`: accelerometer readings of samples without a gyroscope
    /// reading, dropped with their sample (the filters need the gyroscope to advance).
    pub acc_dropped_without_gyro: u64,
}

impl ReaderStats {
    /// Counts a delivered record.
    pub(crate) fn count(&mut self, r: &Record) {
        self.rows += 1;
        self.missing_gyro += u64::from(r.sample.gyro_b.is_none());
        self.missing_acc += u64::from(r.sample.acc_b.is_none());
        self.missing_mag += u64::from(r.sample.mag_b_ut.is_none());
        self.missing_truth += u64::from(r.truth.is_none_or(|t| t.q_nav_from_body.is_none()));
    }

    /// Takes a counted record out again (read ahead, delivered later).
    pub(crate) fn uncount(&mut self, r: &Record) {
        let mut one = ReaderStats::default();
        one.count(r);
        *self = self.without_rows(&one);
    }

    /// Adds the counters of another part of the same recording (a bag's next file).
    #[cfg(feature = "mcap")]
    pub(crate) fn add(&mut self, o: &ReaderStats) {
        self.rows += o.rows;
        self.missing_gyro += o.missing_gyro;
        self.missing_acc += o.missing_acc;
        self.missing_mag += o.missing_mag;
        self.missing_truth += o.missing_truth;
        self.messages += o.messages;
        self.skipped_messages += o.skipped_messages;
        self.duplicate_readings += o.duplicate_readings;
        self.flagged_unavailable += o.flagged_unavailable;
        self.mag_attached_to_imu += o.mag_attached_to_imu;
        self.mag_superseded += o.mag_superseded;
        self.mag_attached_nearest += o.mag_attached_nearest;
        self.mag_dropped_far += o.mag_dropped_far;
        self.acc_dropped_without_gyro += o.acc_dropped_without_gyro;
    }

    /// Takes out the rows of `ahead` (read but not yet delivered).
    pub(crate) fn without_rows(mut self, ahead: &ReaderStats) -> Self {
        self.rows -= ahead.rows.min(self.rows);
        self.missing_gyro -= ahead.missing_gyro.min(self.missing_gyro);
        self.missing_acc -= ahead.missing_acc.min(self.missing_acc);
        self.missing_mag -= ahead.missing_mag.min(self.missing_mag);
        self.missing_truth -= ahead.missing_truth.min(self.missing_truth);
        self
    }

    /// Row counters of a wrapper (`rows`, `missing_*`, its own policies) with the message
    /// counters of the source it wraps.
    pub(crate) fn over(self, inner: &ReaderStats) -> Self {
        ReaderStats {
            messages: inner.messages,
            skipped_messages: inner.skipped_messages,
            duplicate_readings: inner.duplicate_readings,
            flagged_unavailable: inner.flagged_unavailable,
            ..self
        }
    }

    /// Named non-zero counters beyond the row counts, for a run summary.
    pub fn policy_counters(&self) -> Vec<(&'static str, u64)> {
        [
            ("messages", self.messages),
            ("skipped_messages", self.skipped_messages),
            ("duplicate_readings", self.duplicate_readings),
            ("flagged_unavailable", self.flagged_unavailable),
            ("mag_attached_to_imu", self.mag_attached_to_imu),
            ("mag_superseded", self.mag_superseded),
            ("mag_attached_nearest", self.mag_attached_nearest),
            ("mag_dropped_far", self.mag_dropped_far),
            ("acc_dropped_without_gyro", self.acc_dropped_without_gyro),
        ]
        .into_iter()
        .filter(|(_, n)| *n > 0)
        .collect()
    }
}
