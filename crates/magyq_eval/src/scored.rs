//! [`ScoredPairs`]: which samples a metric scores, and the counts of those it cannot.

use magyq_geometry::{Frame, Quat, convert_q_nav_from_body, normalize};
use magyq_io::Truth;

/// Sample counts of a metric: scored, and scored samples without a usable reference or
/// estimate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct ScoredPairs {
    pub scored: u64,
    pub missing_truth: u64,
    pub missing_estimate: u64,
}

impl ScoredPairs {
    /// The (estimate, reference) pair of one sample, both normalised, the estimate converted
    /// from `est_frame` into the truth frame; counted as scored. Unscored samples
    /// (`truth.scored == false`) give `None` and are not counted; a scored sample without a
    /// usable reference counts as missing truth, one with a reference but a missing,
    /// non-finite or zero estimate as missing estimate.
    pub(crate) fn pair(
        &mut self,
        q_est_nav_from_body: Option<&Quat>,
        est_frame: Frame,
        truth: &Truth,
    ) -> Option<(Quat, Quat)> {
        if !truth.scored {
            return None;
        }
        let Some(q_ref) = truth.q_nav_from_body.and_then(|q| normalize(&q).ok()) else {
            self.missing_truth += 1;
            return None;
        };
        let q_est = q_est_nav_from_body
            .and_then(|q| normalize(q).ok())
            .map(|q| convert_q_nav_from_body(&q, est_frame, truth.frame));
        let Some(q_est) = q_est else {
            self.missing_estimate += 1;
            return None;
        };
        self.scored += 1;
        Some((q_est, q_ref))
    }

    /// `sum / scored` (NaN before any scored sample).
    pub(crate) fn mean(&self, sum: f64) -> f64 {
        if self.scored == 0 { f64::NAN } else { sum / self.scored as f64 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_geometry::{quat, quat_from_euler_zyx};

    #[test]
    fn counts_each_kind_of_sample_once() {
        let r = quat(1.0, 0.0, 0.0, 0.0);
        let t = |q: Option<Quat>, scored| Truth { q_nav_from_body: q, frame: Frame::Enu, scored };
        let mut c = ScoredPairs::default();
        assert!(c.pair(Some(&r), Frame::Enu, &t(Some(r), false)).is_none());
        assert!(c.pair(Some(&r), Frame::Enu, &t(None, true)).is_none());
        assert!(c.pair(None, Frame::Enu, &t(Some(r), true)).is_none());
        assert!(c.pair(Some(&(r * 0.0)), Frame::Enu, &t(Some(r), true)).is_none());
        assert!(c.mean(1.0).is_nan());
        // an NED estimate of the ENU reference's attitude, not normalised
        let q_enu = quat_from_euler_zyx(&magyq_geometry::EulerZyx {
            roll_rad: 0.1,
            pitch_rad: -0.2,
            yaw_rad: 0.7,
        });
        let q_ned = convert_q_nav_from_body(&q_enu, Frame::Enu, Frame::Ned) * 2.0;
        let (e, q) = c.pair(Some(&q_ned), Frame::Ned, &t(Some(q_enu * 3.0), true)).unwrap();
        assert!((e - q).norm() < 1e-12 || (e + q).norm() < 1e-12);
        assert!((q.norm() - 1.0).abs() < 1e-15);
        assert_eq!(c, ScoredPairs { scored: 1, missing_truth: 1, missing_estimate: 2 });
        assert_eq!(c.mean(3.0), 3.0);
    }
}
