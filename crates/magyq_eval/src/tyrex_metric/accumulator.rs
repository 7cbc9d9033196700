//! [`TyrexMetric`]: running sums of the tyrex errors of one trial.

use magyq_geometry::{Frame, Quat, euler_zyx_from_quat};
use magyq_io::Truth;

use super::score::TyrexScore;
use crate::error_angles;
use crate::scored::ScoredPairs;

/// Running sums of the tyrex metric (no allocation per sample).
#[derive(Debug, Clone, Default)]
pub struct TyrexMetric {
    sum_angle: f64,
    sum_yaw: f64,
    sum_pitch: f64,
    sum_roll: f64,
    counts: ScoredPairs,
}

/// |a − b| wrapped into [0, π].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

impl TyrexMetric {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one sample; counting rules as [`crate::BroadMetric::push`].
    pub fn push(&mut self, q_est_nav_from_body: Option<&Quat>, est_frame: Frame, truth: &Truth) {
        let Some((q_est, q_ref)) = self.counts.pair(q_est_nav_from_body, est_frame, truth) else {
            return;
        };
        // acos(2c² − 1) = 2·acos(|c|) with c = ⟨q_est, q_ref⟩ = e_w: the total error angle.
        self.sum_angle += error_angles(&q_est, &q_ref).total_rad;
        let (e, r) = (euler_zyx_from_quat(&q_est), euler_zyx_from_quat(&q_ref));
        self.sum_yaw += angle_diff(e.yaw_rad, r.yaw_rad);
        self.sum_pitch += (e.pitch_rad - r.pitch_rad).abs();
        self.sum_roll += angle_diff(e.roll_rad, r.roll_rad);
    }

    /// Mean errors in degrees and the sample counts so far.
    pub fn finish(&self) -> TyrexScore {
        let mean_deg = |sum: f64| self.counts.mean(sum).to_degrees();
        TyrexScore {
            mean_angle_deg: mean_deg(self.sum_angle),
            mean_yaw_deg: mean_deg(self.sum_yaw),
            mean_pitch_deg: mean_deg(self.sum_pitch),
            mean_roll_deg: mean_deg(self.sum_roll),
            n_scored: self.counts.scored,
            n_missing_truth: self.counts.missing_truth,
            n_missing_estimate: self.counts.missing_estimate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use magyq_geometry::{EulerZyx, convert_q_nav_from_body, quat, quat_from_euler_zyx};

    fn truth(q: Option<Quat>, scored: bool) -> Truth {
        Truth { q_nav_from_body: q, frame: Frame::Enu, scored }
    }

    fn euler(yaw: f64, pitch: f64, roll: f64) -> Quat {
        quat_from_euler_zyx(&EulerZyx {
            roll_rad: roll.to_radians(),
            pitch_rad: pitch.to_radians(),
            yaw_rad: yaw.to_radians(),
        })
    }

    /// Upstream's angle formula, verbatim.
    fn upstream_angle_deg(a: &Quat, b: &Quat) -> f64 {
        let c = a.normalize().dot(&b.normalize());
        (2.0 * c * c - 1.0).clamp(-1.0, 1.0).acos().to_degrees()
    }

    #[test]
    fn mean_not_rmse_of_the_error_angle() {
        let r = euler(30.0, 10.0, -5.0);
        let mut m = TyrexMetric::new();
        // errors of 2° and 4° about the vertical: mean 3° (RMSE would be 3.16°)
        m.push(Some(&(euler(32.0, 10.0, -5.0))), Frame::Enu, &truth(Some(r), true));
        m.push(Some(&(euler(34.0, 10.0, -5.0))), Frame::Enu, &truth(Some(r), true));
        let s = m.finish();
        assert_relative_eq!(s.mean_angle_deg, 3.0, epsilon = 1e-9);
        assert_relative_eq!(s.mean_yaw_deg, 3.0, epsilon = 1e-9);
        assert_relative_eq!(s.mean_pitch_deg, 0.0, epsilon = 1e-9);
        assert_relative_eq!(s.mean_roll_deg, 0.0, epsilon = 1e-9);
        assert_eq!(s.n_scored, 2);
    }

    #[test]
    fn angle_equals_upstream_formula() {
        let a = euler(10.0, 20.0, 30.0);
        let b = euler(-50.0, 5.0, 170.0);
        let mut m = TyrexMetric::new();
        m.push(Some(&a), Frame::Enu, &truth(Some(b), true));
        assert_relative_eq!(m.finish().mean_angle_deg, upstream_angle_deg(&a, &b), epsilon = 1e-6);
    }

    #[test]
    fn yaw_wraps_and_frames_are_converted() {
        let r = euler(179.0, 0.0, 0.0);
        let e_enu = euler(-179.0, 0.0, 0.0);
        let e_ned = convert_q_nav_from_body(&e_enu, Frame::Enu, Frame::Ned);
        let mut m = TyrexMetric::new();
        m.push(Some(&e_ned), Frame::Ned, &truth(Some(r), true));
        let s = m.finish();
        assert_relative_eq!(s.mean_yaw_deg, 2.0, epsilon = 1e-9);
        assert_relative_eq!(s.mean_angle_deg, 2.0, epsilon = 1e-9);
    }

    #[test]
    fn unscored_missing_truth_and_missing_estimate_are_counted_not_scored() {
        let r = quat(1.0, 0.0, 0.0, 0.0);
        let mut m = TyrexMetric::new();
        m.push(Some(&r), Frame::Enu, &truth(Some(r), false));
        m.push(Some(&r), Frame::Enu, &truth(None, true));
        m.push(None, Frame::Enu, &truth(Some(r), true));
        m.push(Some(&quat(f64::NAN, 0.0, 0.0, 0.0)), Frame::Enu, &truth(Some(r), true));
        let s = m.finish();
        assert_eq!((s.n_scored, s.n_missing_truth, s.n_missing_estimate), (0, 1, 2));
        assert!(s.mean_angle_deg.is_nan());
    }
}
