//! QUEST filter, `kind = "quest"` (paper §8.2.1 baseline): gyroscope integration (as GyInt)
//! reset to the QUEST attitude (Shuster & Oh 1981, [`crate::quest_solver`]) of gravity and the
//! geomagnetic field whenever both detectors say the field is the Earth's ("first case" of
//! paper §6.1). With only gravity detected, the paper's QUEST corrects roll and pitch alone
//! ("only the earth gravity measurement hypothesis is verified. Consequently, only roll and
//! pitch angles are corrected"): optional here (`gravity_only_tilt`).

use magyq_geometry::{
    Frame, Quat, conj, h2, normalize, quat_from_rotation_vector, quat_mul,
    rotation_vector_from_quat,
};
use magyq_process::GyroSample;
use magyq_sensors::{
    AccelerationFieldSpec, Detector, DetectorInput, DetectorSpec, FieldState, ImuSample, InitSpec,
    MagneticFieldSpec, SensorNeed,
};
use magyq_spec::{KeyPath, SpecError, finite_each, non_negative, positive};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::config::{BuildContext, FilterSpec};
use crate::diagnostics::{DetectorSlots, Diagnostics, DiagnosticsBuilder, Slot};
use crate::gyro_integration::GyroIntegration;
use crate::init::static_triad_needs;
use crate::quest_solver::{Observation, QuestError, quest};
use crate::state::{FilterState, config_fingerprint, restore_or_roll_back};
use crate::{Estimate, Filter, FilterError, RunSummary};
use magyq_state::StateError;

mod memory;

/// The two field detectors QUEST waits for; only periods with an Earth reference are used.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuestDetectorsSpec {
    /// Magnetic detector. Default `magnetic_field` with its defaults (Eqs 33–34 on ‖y_m‖,
    /// Earth reference when the period's norm is within 1 µT of the learned one).
    pub mag: Box<dyn DetectorSpec>,
    /// Acceleration detector. Default `acceleration_field` with its defaults (0.1 m/s²).
    pub acc: Box<dyn DetectorSpec>,
}

impl Default for QuestDetectorsSpec {
    fn default() -> Self {
        Self {
            mag: Box::new(MagneticFieldSpec::default()),
            acc: Box::new(AccelerationFieldSpec::default()),
        }
    }
}

/// Spec of `kind = "quest"`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuestSpec {
    /// Static-period initialisation: TRIAD attitude and (optionally) the nominal bias.
    pub init: InitSpec,
    /// Nominal gyroscope bias b_ω subtracted from every rate, body frame, rad/s (Eq 14).
    /// Used when `bias_from_static_window` is false. Default zero.
    pub gyro_bias_rad_s: [f64; 3],
    /// Take the nominal bias as the mean rate of the static window. Default true.
    pub bias_from_static_window: bool,
    /// Which gyroscope reading is held over [t_{k−1}, t_k]: `"previous"` (default, as GyInt)
    /// or `"current"` (for recordings whose sample k is the rate over the interval ending at k).
    pub gyro_sample: GyroSample,
    /// QUEST weight a of the gravity direction (relative, > 0). Default 0.5.
    pub acc_weight: f64,
    /// QUEST weight a of the geomagnetic direction (relative, > 0). Default 0.5.
    pub mag_weight: f64,
    /// Share of the QUEST correction applied per epoch, (0, 1]: q ← exp(k·log(q_Q ⊗ q̄)) ⊗ q.
    /// 1 (default) resets the attitude to the QUEST solution, as the paper's estimator.
    pub correction_gain: f64,
    /// With gravity the Earth's but not the magnetic field, rotate the attitude (by the same
    /// gain) so that the measured gravity matches the reference: roll and pitch only
    /// (paper §8.2.1). Default true.
    pub gravity_only_tilt: bool,
    /// Reject a QUEST epoch whose angle between measured gravity and field differs from the
    /// reference angle (the dip test) by more than this, degrees; 0 disables. Default 0.
    pub max_dip_error_deg: f64,
    /// The field detectors.
    pub detectors: QuestDetectorsSpec,
}

impl Default for QuestSpec {
    fn default() -> Self {
        Self {
            init: InitSpec::default(),
            gyro_bias_rad_s: [0.0; 3],
            bias_from_static_window: true,
            gyro_sample: GyroSample::Previous,
            acc_weight: 0.5,
            mag_weight: 0.5,
            correction_gain: 1.0,
            gravity_only_tilt: true,
            max_dip_error_deg: 0.0,
            detectors: QuestDetectorsSpec::default(),
        }
    }
}

/// Per-epoch correction codes in the `quest.correction` diagnostic.
pub mod correction {
    /// Gyroscope propagation only.
    pub const NONE: f64 = 0.0;
    /// QUEST attitude from gravity and the geomagnetic field.
    pub const QUEST: f64 = 1.0;
    /// Roll/pitch from gravity alone.
    pub const TILT: f64 = 2.0;
}

/// Handles of the QUEST filter's diagnostics.
#[derive(Debug, Clone, Copy)]
struct QuestSlots {
    initialised: Slot,
    mag: DetectorSlots,
    acc: DetectorSlots,
    correction: Slot,
    loss: Slot,
}

impl QuestSlots {
    /// `initialised`, `det.{mag,acc}.{in_period,earth_reference}`, `quest.correction`,
    /// `quest.loss`; NaN until the first step.
    fn declare() -> (Self, Diagnostics) {
        let mut b = DiagnosticsBuilder::new();
        let slots = Self {
            initialised: b.slot("initialised", f64::NAN),
            mag: DetectorSlots::declare(&mut b, "mag", false),
            acc: DetectorSlots::declare(&mut b, "acc", false),
            correction: b.slot("quest.correction", f64::NAN),
            loss: b.slot("quest.loss", f64::NAN),
        };
        (slots, b.build())
    }
}

impl magyq_spec::Kind for QuestSpec {
    const KIND: &'static str = "quest";
}

magyq_spec::inventory::submit!(crate::filter_part::<QuestSpec>(
    "gyro integration reset to the QUEST attitude in Earth-field periods (paper §8.2.1)"
));

#[typetag::serde(name = "quest")]
impl FilterSpec for QuestSpec {
    fn build(&self, ctx: &BuildContext, path: &KeyPath) -> Result<Box<dyn Filter>, SpecError> {
        finite_each(path, "gyro_bias_rad_s", &self.gyro_bias_rad_s)?;
        positive(path, "acc_weight", self.acc_weight)?;
        positive(path, "mag_weight", self.mag_weight)?;
        positive(path, "correction_gain", self.correction_gain)?;
        if self.correction_gain > 1.0 {
            return Err(SpecError::new(
                path.key("correction_gain"),
                format!("must be in (0, 1], got {}", self.correction_gain),
            ));
        }
        non_negative(path, "max_dip_error_deg", self.max_dip_error_deg)?;
        let det = path.key("detectors");
        let (slots, diag) = QuestSlots::declare();
        let (bias, from_window) = (&self.gyro_bias_rad_s, self.bias_from_static_window);
        Ok(Box::new(QuestFilter {
            name: ctx.name.clone(),
            frame: ctx.frame,
            gyro: GyroIntegration::build(&self.init, from_window, bias, path)?,
            mag_detector: self.detectors.mag.build(&det.key("mag"))?,
            acc_detector: self.detectors.acc.build(&det.key("acc"))?,
            gyro_sample: self.gyro_sample,
            weights: (self.acc_weight, self.mag_weight),
            gain: self.correction_gain,
            tilt: self.gravity_only_tilt,
            max_dip_error_rad: self.max_dip_error_deg.to_radians(),
            counts: Counts::default(),
            slots,
            diag,
            config: config_fingerprint("quest", ctx.frame, self),
        }))
    }
}

#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct Counts {
    gyro_held: u64,
    quest: u64,
    tilt: u64,
    degenerate: u64,
    dip_rejected: u64,
}

/// The QUEST filter built from a [`QuestSpec`].
pub struct QuestFilter {
    name: String,
    frame: Frame,
    gyro: GyroIntegration,
    mag_detector: Box<dyn Detector>,
    acc_detector: Box<dyn Detector>,
    gyro_sample: GyroSample,
    weights: (f64, f64),
    gain: f64,
    tilt: bool,
    max_dip_error_rad: f64,
    counts: Counts,
    slots: QuestSlots,
    diag: Diagnostics,
    /// Fingerprint of the config, checked when a state is restored.
    config: String,
}

impl std::fmt::Debug for QuestFilter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QuestFilter").field("name", &self.name).field("q", &self.gyro.q).finish()
    }
}

/// The Earth reference of a detector state and the sample's body vector, when both exist.
fn earth_pair(st: &FieldState, body: Option<Vector3<f64>>) -> Option<(Vector3<f64>, Vector3<f64>)> {
    if !(st.in_period && st.earth_reference) {
        return None;
    }
    Some((body?, st.reference_nav?))
}

/// q ← exp(k·log(target ⊗ q̄)) ⊗ q: a share k of the nav-frame rotation from q to `target`.
fn blend(q: &Quat, target: &Quat, k: f64) -> Quat {
    if k >= 1.0 {
        return *target;
    }
    let err = rotation_vector_from_quat(&quat_mul(target, &conj(q)));
    quat_mul(&quat_from_rotation_vector(&(err * k)), q)
}

/// Angle between two vectors, rad (0 for a zero vector).
fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

impl QuestFilter {
    fn propagate(
        &mut self,
        q: &Quat,
        sample: &ImuSample,
        previous: Option<ImuSample>,
        dt_s: f64,
        index: u64,
    ) -> Result<Quat, FilterError> {
        let reading = match self.gyro_sample {
            GyroSample::Previous => previous.and_then(|p| p.gyro_b),
            GyroSample::Current => sample.gyro_b,
        };
        self.gyro.propagate(q, reading, dt_s, index, &mut self.counts.gyro_held)
    }

    /// The corrected attitude and the correction code / QUEST loss of this epoch.
    fn correct(
        &mut self,
        q: Quat,
        sample: &ImuSample,
        mag: &FieldState,
        acc: &FieldState,
    ) -> (Quat, f64, f64) {
        let Some((f_b, f_n)) = earth_pair(acc, sample.acc_b) else {
            return (q, correction::NONE, f64::NAN);
        };
        if let Some((m_b, m_n)) = earth_pair(mag, sample.mag_b_ut) {
            let dip_ok = self.max_dip_error_rad <= 0.0
                || (angle(&f_b, &m_b) - angle(&f_n, &m_n)).abs() <= self.max_dip_error_rad;
            if !dip_ok {
                self.counts.dip_rejected += 1;
            } else {
                let obs = [
                    Observation { body: f_b, reference: f_n, weight: self.weights.0 },
                    Observation { body: m_b, reference: m_n, weight: self.weights.1 },
                ];
                match quest(&obs) {
                    Ok(s) => {
                        self.counts.quest += 1;
                        return (
                            blend(&q, &s.q_nav_from_body, self.gain),
                            correction::QUEST,
                            s.loss,
                        );
                    }
                    Err(QuestError::Degenerate | QuestError::BadInput | QuestError::Count) => {
                        self.counts.degenerate += 1;
                    }
                }
            }
        }
        if !self.tilt {
            return (q, correction::NONE, f64::NAN);
        }
        // shortest nav-frame rotation taking the measured gravity onto the reference
        let v = h2(&q) * f_b;
        let axis = v.cross(&f_n);
        let (s, c) = (axis.norm(), v.dot(&f_n));
        if !(s.is_finite() && c.is_finite()) || s == 0.0 {
            return (q, correction::NONE, f64::NAN);
        }
        let rot = quat_from_rotation_vector(&(axis * (s.atan2(c) * self.gain / s)));
        self.counts.tilt += 1;
        (quat_mul(&rot, &q), correction::TILT, f64::NAN)
    }
}

impl Filter for QuestFilter {
    fn name(&self) -> &str {
        &self.name
    }

    fn frame(&self) -> Frame {
        self.frame
    }

    fn step(&mut self, raw: &ImuSample) -> Result<Estimate, FilterError> {
        let (sample, index, dt_s, previous) = self.gyro.clock(raw)?;
        let zero = Vector3::zeros();
        match self.gyro.q {
            None => {
                if let Some((q0, w)) = self.gyro.start(index, &sample, self.frame)? {
                    self.mag_detector.on_initialised(&q0, &w, self.frame);
                    self.acc_detector.on_initialised(&q0, &w, self.frame);
                }
                let d = &mut self.diag;
                self.slots.mag.fill(d, f64::NAN);
                self.slots.acc.fill(d, f64::NAN);
                d.set(self.slots.correction, f64::NAN);
                d.set(self.slots.loss, f64::NAN);
            }
            Some(q) => {
                let q = self.propagate(&q, &sample, previous, dt_s, index)?;
                let input =
                    DetectorInput { sample: &sample, q_nav_from_body: Some(&q), acc_bias_b: &zero };
                let mag = self.mag_detector.push(&input);
                let acc = self.acc_detector.push(&input);
                let (q, code, loss) = self.correct(q, &sample, &mag, &acc);
                let q = normalize(&q)
                    .map_err(|e| FilterError::Numerical { index, reason: e.to_string() })?;
                self.gyro.q = Some(q);
                let d = &mut self.diag;
                self.slots.mag.write(d, &mag);
                self.slots.acc.write(d, &acc);
                d.set(self.slots.correction, code);
                d.set(self.slots.loss, loss);
            }
        }
        self.diag.set_flag(self.slots.initialised, self.gyro.q.is_some());
        Ok(Estimate { t_ns: sample.t_ns, q_nav_from_body: self.gyro.q })
    }

    fn named_diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    fn required_sensors(&self) -> Vec<SensorNeed> {
        let mut needs = static_triad_needs("to propagate the attitude between QUEST epochs");
        needs[2].reason = "for the initial heading (TRIAD) and the QUEST epochs (paper §8.2.1)";
        needs
    }

    fn why_not_initialised(&self) -> Option<String> {
        self.gyro.initialised_at.is_none().then(|| self.gyro.not_started_reason())
    }

    fn summary(&self) -> RunSummary {
        let c = &self.counts;
        let mut counters = self.gyro.counters(c.gyro_held);
        for (name, v) in [
            ("quest.updates", c.quest),
            ("quest.tilt_updates", c.tilt),
            ("quest.degenerate", c.degenerate),
            ("quest.dip_rejected", c.dip_rejected),
        ] {
            counters.push((name.to_owned(), v));
        }
        let (samples, initialised_at) = (self.gyro.samples(), self.gyro.initialised_at);
        RunSummary { samples, initialised_at, counters }
    }

    fn state(&self) -> Result<FilterState, StateError> {
        self.save_state()
    }

    fn restore(&mut self, state: &FilterState) -> Result<(), StateError> {
        state.check("quest", &self.config)?;
        let before = self.save_state()?;
        restore_or_roll_back(self, state, before, Self::restore_parts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_geometry::{EulerZyx, angle_between, quat_from_euler_zyx, rotate_inv};

    fn ctx() -> BuildContext {
        BuildContext { name: "quest".to_owned(), frame: Frame::Ned }
    }

    fn build(spec: &QuestSpec) -> Box<dyn Filter> {
        spec.build(&ctx(), &KeyPath::new("filter")).unwrap()
    }

    /// 100 Hz samples of a device at `q`, with a gyro bias, for `n` samples from sample `k0`.
    fn samples(q: &Quat, k0: i64, n: i64, bias: Vector3<f64>) -> Vec<ImuSample> {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let m = Vector3::new(20.0, 0.0, 44.0);
        (k0..k0 + n)
            .map(|k| ImuSample {
                t_ns: k * 10_000_000,
                gyro_b: Some(bias),
                acc_b: Some(rotate_inv(q, &g)),
                mag_b_ut: Some(rotate_inv(q, &m) + Vector3::new(1e-6 * (k % 3) as f64, 0.0, 0.0)),
            })
            .collect()
    }

    #[test]
    fn static_device_gets_the_exact_attitude_despite_an_unknown_bias() {
        let q = quat_from_euler_zyx(&EulerZyx { roll_rad: 0.2, pitch_rad: -0.3, yaw_rad: 2.5 });
        // the bias appears only after initialisation: gyro integration alone drifts
        let mut f = build(&QuestSpec::default());
        let mut last = None;
        for s in samples(&q, 0, 100, Vector3::zeros()).iter().chain(&samples(
            &q,
            100,
            1000,
            Vector3::new(0.02, 0.0, -0.02),
        )) {
            last = f.step(s).unwrap().q_nav_from_body;
        }
        let err = angle_between(&last.unwrap(), &q);
        assert!(err < 1e-3, "{err}");
        let c = f.summary().counters;
        let get = |n: &str| c.iter().find(|(k, _)| k == n).map(|(_, v)| *v).unwrap();
        assert!(get("quest.updates") > 800, "{c:?}");
        assert_eq!(f.named_diagnostics().by_name("quest.correction"), Some(correction::QUEST));
        assert!(f.named_diagnostics().by_name("quest.loss").unwrap().abs() < 1e-9);
    }

    #[test]
    fn gravity_only_corrects_tilt_and_keeps_heading() {
        let q = quat_from_euler_zyx(&EulerZyx { roll_rad: 0.1, pitch_rad: 0.2, yaw_rad: 1.0 });
        let spec = QuestSpec {
            detectors: QuestDetectorsSpec {
                mag: Box::new(MagneticFieldSpec {
                    earth_reference: magyq_sensors::EarthReference::None,
                    ..Default::default()
                }),
                ..Default::default()
            },
            ..QuestSpec::default()
        };
        let mut f = build(&spec);
        let bias = Vector3::new(0.0, 0.0, 0.01); // 0.57°/s about body z
        let mut est = None;
        for s in samples(&q, 0, 100, Vector3::zeros()).iter().chain(&samples(&q, 100, 500, bias)) {
            est = f.step(s).unwrap().q_nav_from_body;
        }
        let e = magyq_geometry::euler_zyx_from_quat(&est.unwrap());
        // roll/pitch corrected to the truth, heading drifts with the uncorrected bias (5 s)
        let yaw_drift = (e.yaw_rad - 1.0).abs();
        assert!(yaw_drift > 0.02, "{e:?}");
        let g_err = angle(&(h2(&est.unwrap()) * rotate_inv(&q, &Vector3::z())), &Vector3::z());
        assert!(g_err < 1e-6, "{g_err}");
        assert_eq!(f.named_diagnostics().by_name("quest.correction"), Some(correction::TILT));
    }

    #[test]
    fn bad_values_fail_at_their_key() {
        for (spec, key) in [
            (QuestSpec { acc_weight: 0.0, ..Default::default() }, "filter.acc_weight"),
            (QuestSpec { mag_weight: f64::NAN, ..Default::default() }, "filter.mag_weight"),
            (QuestSpec { correction_gain: 1.5, ..Default::default() }, "filter.correction_gain"),
            (QuestSpec { correction_gain: 0.0, ..Default::default() }, "filter.correction_gain"),
            (
                QuestSpec { max_dip_error_deg: -1.0, ..Default::default() },
                "filter.max_dip_error_deg",
            ),
            (
                QuestSpec { gyro_bias_rad_s: [0.0, f64::INFINITY, 0.0], ..Default::default() },
                "filter.gyro_bias_rad_s[1]",
            ),
        ] {
            let e = spec.build(&ctx(), &KeyPath::new("filter")).err().unwrap();
            assert_eq!(e.path.as_str(), key);
        }
    }

    #[test]
    fn blend_moves_a_share_of_the_way() {
        let a = quat_from_rotation_vector(&Vector3::new(0.0, 0.0, 0.0));
        let b = quat_from_rotation_vector(&Vector3::new(0.0, 0.0, 0.4));
        let h = blend(&a, &b, 0.25);
        assert!((angle_between(&h, &a) - 0.1).abs() < 1e-12);
        assert_eq!(blend(&a, &b, 1.0), b);
    }
}
