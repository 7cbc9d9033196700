//! [`NearestSynced`]: the `sync = "nearest"` policy — each magnetometer reading goes to the
//! gyroscope sample nearest in time.

use std::collections::VecDeque;

use nalgebra::Vector3;

use crate::error::IoError;
use crate::input::RecordSource;
use crate::record::Record;
use crate::stats::ReaderStats;

/// Gyroscope intervals whose median is the gyroscope period.
const PERIOD_INTERVALS: usize = 8;
/// Readings held at most while waiting for the next gyroscope sample.
const HELD_LIMIT: usize = 4096;

/// Wraps a source so that every delivered sample has a gyroscope reading, with each
/// magnetometer reading at the gyroscope sample nearest in time (a tie goes to the earlier).
///
/// A reading farther than half a gyroscope period (the median of the last 8 gyroscope
/// intervals) from that sample is dropped ([`ReaderStats::mag_dropped_far`]); when several go to
/// one sample, the nearest is kept (a sample's own reading first) and the others are dropped
/// ([`ReaderStats::mag_superseded`]); moved readings are counted in
/// [`ReaderStats::mag_attached_nearest`]. Before the first gyroscope sample only the latest
/// reading is kept. Samples without gyroscope are not delivered (like `sync = "imu"`).
/// Memory: the readings within half a period of the newest one.
pub struct NearestSynced<S> {
    inner: S,
    /// The newest gyroscope sample, not delivered yet.
    cur: Option<Pending>,
    /// Magnetometer readings `(t_ns, µT)` after `cur`, in time order.
    held: VecDeque<(i64, Vector3<f64>)>,
    /// The last gyroscope intervals (ring), ns.
    intervals_ns: [i64; PERIOD_INTERVALS],
    n_intervals: usize,
    stats: ReaderStats,
    ended: bool,
}

/// A gyroscope sample and where its magnetometer reading came from.
struct Pending {
    record: Record,
    /// Distance of the attached reading from the sample, ns (`Some(0)` for its own).
    mag_dist_ns: Option<i64>,
    own: bool,
}

impl Pending {
    fn new(record: Record) -> Self {
        let own = record.sample.mag_b_ut.is_some();
        Self { record, mag_dist_ns: own.then_some(0), own }
    }
}

impl<S: RecordSource> NearestSynced<S> {
    /// Wraps `inner`.
    pub fn new(inner: S) -> Self {
        Self {
            inner,
            cur: None,
            held: VecDeque::with_capacity(8),
            intervals_ns: [0; PERIOD_INTERVALS],
            n_intervals: 0,
            stats: ReaderStats::default(),
            ended: false,
        }
    }

    /// The gyroscope period: median of the last intervals, ns.
    fn period_ns(&self) -> Option<i64> {
        let n = self.n_intervals.min(PERIOD_INTERVALS);
        if n == 0 {
            return None;
        }
        let mut v = self.intervals_ns;
        let v = &mut v[..n];
        v.sort_unstable();
        Some(v[n / 2])
    }

    /// `dist_ns` is within half a gyroscope period.
    fn within_half(&self, dist_ns: i64) -> bool {
        self.period_ns().is_some_and(|p| dist_ns.saturating_mul(2) <= p)
    }

    /// Offers a reading at `dist_ns` to `p`: the nearer one stays.
    fn offer(stats: &mut ReaderStats, p: &mut Pending, m: Vector3<f64>, dist_ns: i64) {
        match p.mag_dist_ns {
            Some(d) if p.own || d <= dist_ns => stats.mag_superseded += 1,
            had => {
                stats.mag_superseded += u64::from(had.is_some());
                p.record.sample.mag_b_ut = Some(m);
                p.mag_dist_ns = Some(dist_ns);
            }
        }
    }

    /// A reading that cannot be nearer to a later gyroscope sample: to `cur` or dropped.
    fn settle_on_cur(&mut self, t_ns: i64, m: Vector3<f64>) {
        let d = self.cur.as_ref().map(|c| t_ns.saturating_sub(c.record.sample.t_ns));
        match (d, self.cur.is_some()) {
            (Some(d), true) if self.within_half(d) => {
                if let Some(c) = self.cur.as_mut() {
                    Self::offer(&mut self.stats, c, m, d);
                }
            }
            _ => self.stats.mag_dropped_far += 1,
        }
    }

    fn hold(&mut self, t_ns: i64, m: Vector3<f64>) {
        if self.cur.is_none() {
            // before the first gyroscope sample only the latest can be nearest to it
            self.stats.mag_superseded += self.held.len() as u64;
            self.held.clear();
            self.held.push_back((t_ns, m));
            return;
        }
        self.held.push_back((t_ns, m));
        let half = self.period_ns().map(|p| p / 2);
        while let Some(&(t, old)) = self.held.front() {
            let far_from_next = half.is_some_and(|h| t < t_ns.saturating_sub(h));
            if !far_from_next && self.held.len() <= HELD_LIMIT {
                break;
            }
            self.held.pop_front();
            self.settle_on_cur(t, old);
        }
    }

    /// A gyroscope sample arrived: the held readings go to it or to `cur`; returns `cur`.
    fn gyro(&mut self, r: Record) -> Option<Record> {
        let t_g = r.sample.t_ns;
        if let Some(c) = &self.cur {
            self.intervals_ns[self.n_intervals % PERIOD_INTERVALS] =
                t_g.saturating_sub(c.record.sample.t_ns);
            self.n_intervals += 1;
        }
        let mut next = Pending::new(r);
        while let Some((t, m)) = self.held.pop_front() {
            let d_next = t_g.saturating_sub(t);
            let d_cur = self.cur.as_ref().map(|c| t.saturating_sub(c.record.sample.t_ns));
            match d_cur {
                Some(d) if d <= d_next => self.settle_on_cur(t, m),
                // before the first gyroscope sample the period is not known yet: checked at
                // delivery
                _ if self.cur.is_none() || self.within_half(d_next) => {
                    Self::offer(&mut self.stats, &mut next, m, d_next);
                }
                _ => self.stats.mag_dropped_far += 1,
            }
        }
        self.cur.replace(next).map(|c| self.deliver(c))
    }

    fn deliver(&mut self, mut p: Pending) -> Record {
        if let (Some(d), false) = (p.mag_dist_ns, p.own) {
            if self.within_half(d) {
                self.stats.mag_attached_nearest += 1;
            } else {
                p.record.sample.mag_b_ut = None;
                self.stats.mag_dropped_far += 1;
            }
        }
        let mut r = p.record;
        r.index = self.stats.rows;
        self.stats.count(&r);
        r
    }

    /// End of input: the held readings go to the last sample or are dropped.
    fn finish(&mut self) -> Option<Record> {
        while let Some((t, m)) = self.held.pop_front() {
            self.settle_on_cur(t, m);
        }
        let last = self.cur.take()?;
        Some(self.deliver(last))
    }
}

impl<S: RecordSource> Iterator for NearestSynced<S> {
    type Item = Result<Record, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.ended {
            match self.inner.next() {
                Some(Ok(r)) if r.sample.gyro_b.is_some() => {
                    if let Some(out) = self.gyro(r) {
                        return Some(Ok(out));
                    }
                }
                Some(Ok(r)) => {
                    self.stats.acc_dropped_without_gyro += u64::from(r.sample.acc_b.is_some());
                    if let Some(m) = r.sample.mag_b_ut {
                        self.hold(r.sample.t_ns, m);
                    }
                }
                Some(Err(e)) => {
                    self.ended = true;
                    return Some(Err(e));
                }
                None => {
                    self.ended = true;
                    return self.finish().map(Ok);
                }
            }
        }
        None
    }
}

impl<S: RecordSource> RecordSource for NearestSynced<S> {
    fn describe(&self) -> String {
        format!("{} [sync = \"nearest\"]", self.inner.describe())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sync::test_source::VecSource;

    const MS: i64 = 1_000_000;

    /// Gyroscope samples at `gyro_ms`, magnetometer-only samples at `mag_ms` (value = its time).
    fn source(gyro_ms: &[i64], mag_ms: &[i64]) -> VecSource {
        VecSource::new(gyro_ms, mag_ms, MS)
    }

    fn run(gyro_ms: &[i64], mag_ms: &[i64]) -> (Vec<(i64, Option<f64>)>, ReaderStats) {
        let mut s = NearestSynced::new(source(gyro_ms, mag_ms));
        let out: Vec<(i64, Option<f64>)> = s
            .by_ref()
            .map(|r| r.map(|r| (r.sample.t_ns / MS, r.sample.mag_b_ut.map(|m| m.x))))
            .collect::<Result<_, _>>()
            .unwrap_or_default();
        (out, s.stats())
    }

    #[test]
    fn a_reading_just_after_a_gyro_sample_goes_to_it_and_far_ones_are_dropped() {
        // gyro at 100 Hz with a gap 30..70 ms; mag 1 ms after 10, 4 ms before 30, and at 50
        let (out, stats) = run(&[0, 10, 20, 30, 70, 80], &[11, 26, 50]);
        let at = |t: i64| out.iter().find(|(ti, _)| *ti == t).and_then(|(_, m)| *m);
        assert_eq!(out.len(), 6, "one sample per gyroscope reading: {out:?}");
        assert_eq!(at(10), Some(11.0 * MS as f64), "not moved to 20: {out:?}");
        assert_eq!(at(20), None);
        assert_eq!(at(30), Some(26.0 * MS as f64));
        assert!(at(70).is_none() && at(80).is_none());
        assert_eq!((stats.mag_attached_nearest, stats.mag_dropped_far), (2, 1));
        assert_eq!(stats.rows, 6);
        assert_eq!(stats.missing_mag, 4);
    }

    #[test]
    fn the_nearest_of_several_stays_and_own_readings_win() {
        // 12 and 14 both nearest to 10 (12 wins); 18 goes to 20, which has its own at 20
        let mut s = NearestSynced::new(
            VecSource::new(&[0, 10, 20, 30], &[12, 14, 18], MS).with_own_mag_at(20 * MS),
        );
        let out: Vec<Record> = s.by_ref().filter_map(Result::ok).collect();
        let stats = s.stats();
        let mag = |k: usize| out[k].sample.mag_b_ut.map(|m| m.x);
        assert_eq!(mag(1), Some(12.0 * MS as f64));
        assert_eq!(mag(2), Some(-1.0), "its own reading");
        assert_eq!((stats.mag_attached_nearest, stats.mag_superseded), (1, 2));
    }

    #[test]
    fn readings_before_the_first_and_after_the_last_gyro_sample() {
        // 3 ms before the first (within 5 ms: kept), 30 ms after the last (dropped)
        let (out, stats) = run(&[10, 20, 30], &[7, 60]);
        assert_eq!(out[0].1, Some(7.0 * MS as f64));
        assert_eq!(out[2].1, None);
        assert_eq!((stats.mag_attached_nearest, stats.mag_dropped_far), (1, 1));
    }
}
