//! [`BroadMetric`]: accumulates squared BROAD errors sample by sample.

use magyq_geometry::{Frame, Quat};
use magyq_io::Truth;

use super::angles::error_angles;
use super::score::BroadScore;
use crate::scored::ScoredPairs;

/// Running sums of the BROAD metric of one trial (no allocation per sample).
#[derive(Debug, Clone, Default)]
pub struct BroadMetric {
    sum_sq_total: f64,
    sum_sq_heading: f64,
    sum_sq_inclination: f64,
    counts: ScoredPairs,
}

impl BroadMetric {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one sample.
    ///
    /// Unscored samples (`truth.scored == false`) are ignored. A scored sample without a usable
    /// reference counts as missing truth; one with a reference but a missing, non-finite or zero
    /// estimate counts as missing estimate. Otherwise the estimate is converted from `est_frame`
    /// into the truth frame, both are normalised and the squared error angles are summed.
    pub fn push(&mut self, q_est_nav_from_body: Option<&Quat>, est_frame: Frame, truth: &Truth) {
        let Some((q_est, q_ref)) = self.counts.pair(q_est_nav_from_body, est_frame, truth) else {
            return;
        };
        let e = error_angles(&q_est, &q_ref);
        self.sum_sq_total += e.total_rad * e.total_rad;
        self.sum_sq_heading += e.heading_rad * e.heading_rad;
        self.sum_sq_inclination += e.inclination_rad * e.inclination_rad;
    }

    /// RMSEs in degrees and the sample counts so far.
    pub fn finish(&self) -> BroadScore {
        let rmse_deg = |sum_sq: f64| self.counts.mean(sum_sq).sqrt().to_degrees();
        BroadScore {
            total_rmse_deg: rmse_deg(self.sum_sq_total),
            heading_rmse_deg: rmse_deg(self.sum_sq_heading),
            inclination_rmse_deg: rmse_deg(self.sum_sq_inclination),
            n_scored: self.counts.scored,
            n_missing_truth: self.counts.missing_truth,
            n_missing_estimate: self.counts.missing_estimate,
        }
    }
}
