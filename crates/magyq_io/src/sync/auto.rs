//! [`apply_sync`]: `[input] sync` on an opened source — `"auto"` picks a policy from the first
//! samples ([`ReadAhead`]), `"exact"` on MCAP refuses magnetometer stamps of their own.

use std::collections::VecDeque;
use std::path::Path;

use super::{ImuSynced, NearestSynced};
use crate::error::IoError;
use crate::input::RecordSource;
use crate::input_spec::SyncPolicy;
use crate::record::Record;
use crate::stats::ReaderStats;

/// Samples read ahead at most to look at the stamps.
pub(crate) const LOOKAHEAD_SAMPLES: usize = 2000;
/// Magnetometer readings enough to decide.
const LOOKAHEAD_MAG: u64 = 50;

/// What the first samples show about the magnetometer's stamps.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Stamps {
    /// Samples looked at.
    samples: u64,
    /// Of them, with a magnetometer reading.
    mag: u64,
    /// Of them, with a magnetometer reading and no gyroscope reading.
    mag_alone: u64,
    /// The first of those `(sample index, t_ns)`.
    first_alone: Option<(u64, i64)>,
}

impl Stamps {
    /// Some magnetometer reading has no gyroscope reading at its stamp.
    fn differ(&self) -> bool {
        self.mag_alone > 0
    }

    fn describe(&self) -> String {
        let (index, t_ns) = self.first_alone.unwrap_or_default();
        format!(
            "{} of the {} magnetometer readings in the first {} samples have no gyroscope \
             reading at their stamp (first: sample {index}, t = {} s)",
            self.mag_alone,
            self.mag,
            self.samples,
            seconds(t_ns)
        )
    }
}

/// `t_ns` in seconds, exact (`1.003`, not `1.0030000000000001`).
fn seconds(t_ns: i64) -> String {
    let sign = if t_ns < 0 { "-" } else { "" };
    let abs = t_ns.unsigned_abs();
    let frac = format!("{:09}", abs % 1_000_000_000);
    let frac = frac.trim_end_matches('0');
    let dot = if frac.is_empty() { "" } else { "." };
    format!("{sign}{}{dot}{frac}", abs / 1_000_000_000)
}

/// A source with its first samples read ahead (delivered first, in order).
pub(crate) struct ReadAhead<S> {
    inner: S,
    ahead: VecDeque<Result<Record, IoError>>,
    /// Row counters of the samples still in `ahead`.
    ahead_stats: ReaderStats,
}

impl<S: RecordSource> ReadAhead<S> {
    /// Reads up to [`LOOKAHEAD_SAMPLES`] samples (fewer once [`LOOKAHEAD_MAG`] magnetometer
    /// readings or an error came) and looks at their stamps.
    pub(crate) fn new(mut inner: S) -> (Self, Stamps) {
        let mut ahead = VecDeque::new();
        let mut ahead_stats = ReaderStats::default();
        let mut stamps = Stamps::default();
        while ahead.len() < LOOKAHEAD_SAMPLES && stamps.mag < LOOKAHEAD_MAG {
            let Some(item) = inner.next() else { break };
            let failed = item.is_err();
            if let Ok(r) = &item {
                ahead_stats.count(r);
                stamps.samples += 1;
                if r.sample.mag_b_ut.is_some() {
                    stamps.mag += 1;
                    if r.sample.gyro_b.is_none() {
                        stamps.mag_alone += 1;
                        stamps.first_alone.get_or_insert((r.index, r.sample.t_ns));
                    }
                }
            }
            ahead.push_back(item);
            if failed {
                break;
            }
        }
        (Self { inner, ahead, ahead_stats }, stamps)
    }
}

impl<S: RecordSource> Iterator for ReadAhead<S> {
    type Item = Result<Record, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self.ahead.pop_front() {
            Some(item) => {
                if let Ok(r) = &item {
                    self.ahead_stats.uncount(r);
                }
                Some(item)
            }
            None => self.inner.next(),
        }
    }
}

impl<S: RecordSource> RecordSource for ReadAhead<S> {
    fn describe(&self) -> String {
        self.inner.describe()
    }

    fn stats(&self) -> ReaderStats {
        self.inner.stats().without_rows(&self.ahead_stats)
    }

    fn sensors(&self) -> Option<magyq_sensors::SensorSet> {
        self.inner.sensors()
    }

    fn nominal_rate_hz(&self) -> Option<f64> {
        self.inner.nominal_rate_hz()
    }

    fn score_mask(&self) -> crate::ScoreMask {
        self.inner.score_mask()
    }
}

/// Applies `policy` to a source opened from `path` (`mcap`: an MCAP file or bag folder).
///
/// - `"auto"`: on MCAP, `"imu"` when a magnetometer reading among the first samples has no
///   gyroscope reading at its stamp (said in the description), else `"exact"`; CSV rows are
///   read as written (`"exact"`: a row's empty cells are the file's statement).
/// - `"exact"`: as it is; on MCAP, such magnetometer stamps are an error suggesting `"imu"` or
///   `"nearest"`.
pub(crate) fn apply_sync(
    source: Box<dyn RecordSource>,
    policy: SyncPolicy,
    mcap: bool,
    path: &Path,
) -> Result<Box<dyn RecordSource>, IoError> {
    Ok(match policy {
        SyncPolicy::Exact | SyncPolicy::Auto if !mcap => source,
        SyncPolicy::Imu => Box::new(ImuSynced::new(source)),
        SyncPolicy::Nearest => Box::new(NearestSynced::new(source)),
        SyncPolicy::Exact => {
            let (ahead, stamps) = ReadAhead::new(source);
            if stamps.differ() {
                return Err(IoError::Sync {
                    path: path.to_path_buf(),
                    reason: format!(
                        "[input] sync = \"exact\", but {}: exact sync would make each a sample \
                         of its own (more rows than IMU messages, rows with no common sensor); \
                         set [input] sync = \"imu\" (each reading at the next gyroscope sample), \
                         \"nearest\" (at the nearest one within half a gyroscope period) or \
                         \"auto\"",
                        stamps.describe()
                    ),
                });
            }
            Box::new(ahead)
        }
        SyncPolicy::Auto => {
            let (ahead, stamps) = ReadAhead::new(source);
            if stamps.differ() {
                let label = format!(" [sync = \"auto\" chose \"imu\": {}]", stamps.describe());
                Box::new(ImuSynced::labelled(ahead, label))
            } else {
                Box::new(ahead)
            }
        }
    })
}
