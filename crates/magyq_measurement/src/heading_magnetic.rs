//! Heading-only magnetometer update with magnetic disturbance rejection
//! (`kind = "heading_magnetic"`).
//!
//! The field is rotated into the navigation frame with the estimate, m_n = h2(q̂) y_m, and only
//! its horizontal direction is used (both NED and ENU have a vertical z axis):
//!
//! ```text
//! ψ_m = atan2(m_n,y, m_n,x),   ψ_ref = atan2(m_ref,y, m_ref,x),   y = wrap(ψ_ref − ψ_m)
//! H_attitude = dᵀ / (dᵀ d),    d = ∂(attitude error)/∂δψ of q = q_z(δψ) ⊗ q̂
//! R = σ_d² / Δt_u
//! ```
//!
//! H is the derivative of ψ_m along the heading direction alone (ψ_m grows by δψ when the
//! estimate turns by δψ about z), so the magnetometer never pulls the tilt through the
//! measurement model; tilt changes only through the correlations in P (decoupling as in
//! Laidig & Seel 2023, VQF §III-C).
//!
//! Disturbances (VQF §III-D's criteria, relative tolerances): the field is accepted while
//! |‖y_m‖/n_ref − 1| ≤ `norm_tolerance` and |δ − δ_ref| ≤ `dip_tolerance_rad`, with the dip
//! δ = asin(m_n,z/‖m_n‖) and the references from the Earth vector of the magnetic detector.
//! A new homogeneous field is accepted as reference (norm and dip) after it stayed consistent
//! for `new_field_s` while the gyro turned at ≥ `new_field_min_rate_rad_s` (a field that
//! keeps its norm and dip through rotations is homogeneous); after `max_rejection_s` of
//! continuous rejection the current field becomes the reference (recovery trigger, x-io
//! Fusion's idea), or, with `disturbed_r_factor` > 0, disturbed readings are used with R ×
//! factor while a leaky rejection count (full after learning) is full (VQF's policy). All
//! counted; every timer runs on the time between readings.

use magyq_ekf::{MatWriter, MeasurementModel, ModelError, StateLayout};
use magyq_geometry::h2;
use magyq_sensors::Epoch;
use magyq_spec::{KeyPath, SpecError, non_negative, positive};
use magyq_state::{PartState, StateError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::common::{
    AttitudeSlot, EpochSequence, check_common, check_consider_gain, consider_mask, require_attitude,
};
use crate::spec::{BoxedMeasurement, MeasurementModelSpec};

/// Spec of `kind = "heading_magnetic"`.
///
/// Needs a magnetic detector that gives the Earth's field as reference (`kind =
/// "earth_magnetic"` with `max_norm_deviation = 0`: this update does its own tests).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeadingMagneticSpec {
    /// Heading noise density σ_d, rad·√s: R = σ_d²/Δt_u. Default 0.05.
    pub sigma_density_rad_sqrt_s: f64,
    /// Time between two updates, s (0: every epoch with a reading). Default 0.
    pub update_interval_s: f64,
    /// Largest accepted relative norm deviation |‖y_m‖/n_ref − 1|. Default 0.1.
    pub norm_tolerance: f64,
    /// Largest accepted dip deviation, rad. Default 10°.
    pub dip_tolerance_rad: f64,
    /// Learning time at the start, s: for this long every reading is used and the reference
    /// norm and dip are the mean of the readings' (with the tilt then estimated), instead of
    /// the detector's Earth vector, which a start from one moving sample gets wrong. 0: the
    /// Earth vector's norm and dip from the start. Default 5.
    pub learn_s: f64,
    /// Undisturbed time needed before updates resume after a disturbance, s. Default 0.5.
    pub min_undisturbed_s: f64,
    /// A consistent new field becomes the reference after this long, s (0: never). Default 20.
    pub new_field_s: f64,
    /// Gyro rate that counts towards `new_field_s`, rad/s. Default 20°/s.
    pub new_field_min_rate_rad_s: f64,
    /// A candidate new field must also keep its heading innovation ψ_ref − ψ_m within this of
    /// the mean over the candidate's readings, rad (0: no test). A homogeneous field read with a good gyro keeps
    /// the innovation constant while the sensor turns and moves; a field that varies in space
    /// does not. Default 0.
    pub new_field_heading_tolerance_rad: f64,
    /// A candidate is accepted only while its mean innovation is within this, rad (0: no
    /// limit): a homogeneous field rotated against the Earth's would turn the heading by its
    /// offset. Default 0.
    pub new_field_max_innovation_rad: f64,
    /// After this long rejected, the current field becomes the reference, s (0: never).
    /// Default 60.
    pub max_rejection_s: f64,
    /// R factor for disturbed readings once the rejection has lasted `max_rejection_s`
    /// (0: never use them; then the current field becomes the reference instead). With a
    /// factor, the rejection time is a leaky count (+Δt per rejected reading, capped at
    /// `max_rejection_s`, −2Δt per accepted one) that starts full after the learning time, so
    /// that a reference learned in a disturbed place never locks the heading out (the policy of
    /// Laidig & Seel 2023's magnetic rejection, their factor 2 on the gain ≈ 4 on R). Default 0.
    pub disturbed_r_factor: f64,
    /// Time constant of a first-order low-pass on the readings' norm and dip before the
    /// disturbance tests, s (0: none). Smooths the flicker of a noisy or lagging reading
    /// across a tolerance (VQF filters them with 0.05 s). Default 0.
    pub shape_tau_s: f64,
    /// Time constant with which an accepted field's norm and dip pull the reference, s (0:
    /// fixed reference). Tracks the slow changes of a building's field. Default 20.
    pub reference_tau_s: f64,
    /// Smallest horizontal share ‖m_n,xy‖/‖m_n‖ for a heading, else no update. Default 0.05.
    pub min_horizontal: f64,
    /// Rate ω_ref of the R inflation 1 + (‖y_g‖/ω_ref)², rad/s (0: none): a reading a few
    /// milliseconds off the gyro's time stamps gives a heading error that grows with the
    /// rate. Default 0.
    pub rate_inflation_rad_s: f64,
    /// Largest accepted |y|, rad (0: no limit). A larger innovation from a field that passed
    /// the norm and dip tests is skipped, unless such innovations persisted for
    /// `innovation_recovery_s` (then the heading itself is wrong, not the field). Unlike a χ²
    /// gate this does not depend on P, which a heading update makes small. Default 0.
    pub max_innovation_rad: f64,
    /// Time of persistent large innovations after which they are accepted, s. Default 5.
    pub innovation_recovery_s: f64,
    /// Chi-square gate on the NIS (1 dof). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2_gate: Option<f64>,
    /// Factor on R. Default 1.0.
    pub r_inflation: f64,
    /// State blocks this update must not correct (Schmidt–Kalman consider states), e.g.
    /// `["gyro_bias"]`. Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub consider: Vec<String>,
    /// Fraction of their optimal correction the `consider` blocks receive (a partial update,
    /// Brink 2017; 0: none). Default 0.
    pub consider_gain: f64,
}

impl Default for HeadingMagneticSpec {
    fn default() -> Self {
        Self {
            sigma_density_rad_sqrt_s: 0.05,
            update_interval_s: 0.0,
            norm_tolerance: 0.1,
            dip_tolerance_rad: 10f64.to_radians(),
            learn_s: 5.0,
            min_undisturbed_s: 0.5,
            new_field_s: 20.0,
            new_field_min_rate_rad_s: 20f64.to_radians(),
            new_field_heading_tolerance_rad: 0.0,
            new_field_max_innovation_rad: 0.0,
            max_rejection_s: 60.0,
            disturbed_r_factor: 0.0,
            shape_tau_s: 0.0,
            reference_tau_s: 20.0,
            min_horizontal: 0.05,
            rate_inflation_rad_s: 0.0,
            max_innovation_rad: 0.0,
            innovation_recovery_s: 5.0,
            chi2_gate: None,
            r_inflation: 1.0,
            consider: Vec::new(),
            consider_gain: 0.0,
        }
    }
}

impl HeadingMagneticSpec {
    /// Validates the spec against `layout` and builds the model.
    pub fn build_model(
        &self,
        path: &KeyPath,
        layout: &StateLayout,
    ) -> Result<HeadingMagnetic, SpecError> {
        positive(path, "sigma_density_rad_sqrt_s", self.sigma_density_rad_sqrt_s)?;
        non_negative(path, "update_interval_s", self.update_interval_s)?;
        positive(path, "norm_tolerance", self.norm_tolerance)?;
        positive(path, "dip_tolerance_rad", self.dip_tolerance_rad)?;
        non_negative(path, "learn_s", self.learn_s)?;
        non_negative(path, "min_undisturbed_s", self.min_undisturbed_s)?;
        non_negative(path, "new_field_s", self.new_field_s)?;
        non_negative(path, "new_field_min_rate_rad_s", self.new_field_min_rate_rad_s)?;
        non_negative(
            path,
            "new_field_heading_tolerance_rad",
            self.new_field_heading_tolerance_rad,
        )?;
        non_negative(path, "new_field_max_innovation_rad", self.new_field_max_innovation_rad)?;
        non_negative(path, "max_rejection_s", self.max_rejection_s)?;
        non_negative(path, "disturbed_r_factor", self.disturbed_r_factor)?;
        non_negative(path, "shape_tau_s", self.shape_tau_s)?;
        non_negative(path, "rate_inflation_rad_s", self.rate_inflation_rad_s)?;
        non_negative(path, "reference_tau_s", self.reference_tau_s)?;
        non_negative(path, "max_innovation_rad", self.max_innovation_rad)?;
        non_negative(path, "innovation_recovery_s", self.innovation_recovery_s)?;
        if !(self.min_horizontal > 0.0 && self.min_horizontal < 1.0) {
            return Err(SpecError::new(path.key("min_horizontal"), "must be in (0, 1)"));
        }
        check_common(path, self.chi2_gate, self.r_inflation)?;
        check_consider_gain(path, self.consider_gain)?;
        Ok(HeadingMagnetic {
            consider: consider_mask(layout, path, &self.consider)?,
            attitude: require_attitude(layout, path)?,
            spec: self.clone(),
            earth: None,
            reference: None,
            candidate: None,
            candidate_innovation: None,
            candidate_s: 0.0,
            undisturbed_s: 0.0,
            rejected_s: 0.0,
            since_update_s: 0.0,
            since_reading_s: 0.0,
            shape: None,
            sequence: EpochSequence::default(),
            large_innovation_s: 0.0,
            learning: None,
            counts: DisturbanceCounts::default(),
        })
    }
}

impl magyq_spec::Kind for HeadingMagneticSpec {
    const KIND: &'static str = "heading_magnetic";
}

magyq_spec::inventory::submit!(crate::measurement_part::<HeadingMagneticSpec>(
    "heading-only magnetometer update with norm/dip disturbance rejection"
));

#[typetag::serde(name = "heading_magnetic")]
impl MeasurementModelSpec for HeadingMagneticSpec {
    fn build(&self, path: &KeyPath, layout: &StateLayout) -> Result<BoxedMeasurement, SpecError> {
        Ok(Box::new(self.build_model(path, layout)?))
    }
}

/// Norm and dip of a field, the quantities the disturbance test compares.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FieldShape {
    /// ‖m‖, µT.
    pub norm_ut: f64,
    /// Dip δ = asin(m_z/‖m‖) in the navigation frame, rad.
    pub dip_rad: f64,
}

impl FieldShape {
    /// Shape of a nav-frame vector; None when it is zero or not finite.
    pub fn of(m_n: &Vector3<f64>) -> Option<Self> {
        let n = m_n.norm();
        (n > 0.0 && n.is_finite())
            .then(|| Self { norm_ut: n, dip_rad: (m_n[2] / n).clamp(-1.0, 1.0).asin() })
    }

    /// Within the relative norm and the dip tolerances of `reference`.
    pub fn matches(&self, reference: &FieldShape, norm_tol: f64, dip_tol_rad: f64) -> bool {
        (self.norm_ut / reference.norm_ut - 1.0).abs() <= norm_tol
            && (self.dip_rad - reference.dip_rad).abs() <= dip_tol_rad
    }
}

/// What the disturbance logic decides for one reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    /// An accepted field.
    Use,
    /// A disturbed field after a long rejection, used with R × `disturbed_r_factor`.
    Reduced,
    /// Not used.
    Reject,
}

/// What the disturbance logic did during a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DisturbanceCounts {
    /// Readings rejected as disturbed.
    pub rejected: u64,
    /// New homogeneous fields accepted as reference.
    pub new_fields: u64,
    /// Recoveries after `max_rejection_s`.
    pub recoveries: u64,
    /// Readings skipped for an innovation above `max_innovation_rad`.
    pub large_innovations: u64,
    /// Disturbed readings used with R × `disturbed_r_factor` (also counted in `rejected`).
    pub reduced: u64,
}

/// The update built from a [`HeadingMagneticSpec`].
#[derive(Debug, Clone)]
pub struct HeadingMagnetic {
    consider: u64,
    attitude: AttitudeSlot,
    spec: HeadingMagneticSpec,
    /// The Earth vector of the detector (heading reference), nav frame.
    earth: Option<Vector3<f64>>,
    /// Norm and dip the readings are compared with.
    reference: Option<FieldShape>,
    candidate: Option<FieldShape>,
    /// The mean heading innovation ψ_ref − ψ_m of the candidate's readings, rad, and their
    /// number (None until a reading with a horizontal component).
    candidate_innovation: Option<(f64, u32)>,
    candidate_s: f64,
    undisturbed_s: f64,
    rejected_s: f64,
    since_update_s: f64,
    /// Time since the previous magnetometer reading: the step of the disturbance logic's
    /// timers (readings may be slower than the epochs).
    since_reading_s: f64,
    /// The low-passed norm and dip of the readings (`shape_tau_s`).
    shape: Option<FieldShape>,
    sequence: EpochSequence,
    /// How long the innovations of accepted fields have stayed above `max_innovation_rad`.
    large_innovation_s: f64,
    /// Sums of norm and dip, count and elapsed time while learning the reference.
    learning: Option<(f64, f64, u32, f64)>,
    counts: DisturbanceCounts,
}

/// Angle wrapped into (−π, π].
fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = a - t * (a / t).round();
    if w <= -std::f64::consts::PI { w + t } else { w }
}

impl HeadingMagnetic {
    /// The counters of the disturbance logic.
    pub fn counts(&self) -> DisturbanceCounts {
        self.counts
    }

    /// The current reference norm and dip, once known.
    pub fn reference(&self) -> Option<FieldShape> {
        self.reference
    }

    /// The reading's shape low-passed with `shape_tau_s` (restarted after a skipped epoch).
    fn smoothed(&mut self, raw: FieldShape, dt_s: f64) -> FieldShape {
        let tau = self.spec.shape_tau_s;
        let out = match self.shape {
            Some(prev) if tau > 0.0 && dt_s > 0.0 => {
                let a = 1.0 - (-dt_s / tau).exp();
                FieldShape {
                    norm_ut: prev.norm_ut + a * (raw.norm_ut - prev.norm_ut),
                    dip_rad: prev.dip_rad + a * (raw.dip_rad - prev.dip_rad),
                }
            }
            _ => raw,
        };
        self.shape = Some(out);
        out
    }

    /// While learning the reference: adds `now` to the means and returns true; at the end of
    /// the learning time the means become the reference.
    fn learn(&mut self, now: FieldShape, dt_s: f64) -> bool {
        let Some((norm_sum, dip_sum, n, t)) = self.learning.as_mut() else { return false };
        *norm_sum += now.norm_ut;
        *dip_sum += now.dip_rad;
        *n += 1;
        *t += dt_s;
        if *t >= self.spec.learn_s {
            let k = f64::from(*n);
            self.reference = Some(FieldShape { norm_ut: *norm_sum / k, dip_rad: *dip_sum / k });
            self.learning = None;
            self.undisturbed_s = self.spec.min_undisturbed_s;
            if self.spec.disturbed_r_factor > 0.0 {
                self.rejected_s = self.spec.max_rejection_s;
            }
        }
        true
    }

    /// Runs the disturbance logic on one reading of shape `now` and heading innovation
    /// `innovation` (None: no horizontal component), `dt_s` after the previous reading;
    /// returns what to do with it.
    fn accept(
        &mut self,
        now: FieldShape,
        innovation: Option<f64>,
        dt_s: f64,
        rate_rad_s: f64,
    ) -> Verdict {
        let s = &self.spec;
        let Some(reference) = self.reference else { return Verdict::Reject };
        let reduced = s.disturbed_r_factor > 0.0;
        let (n_tol, d_tol) = (s.norm_tolerance, s.dip_tolerance_rad);
        // a candidate new field: a rejected field of consistent shape (and heading innovation)
        // while the sensor turns
        if now.matches(&reference, n_tol, d_tol) {
            self.candidate = None;
            self.candidate_s = 0.0;
        }
        let h_tol = s.new_field_heading_tolerance_rad;
        let heading_consistent = match (self.candidate_innovation, innovation) {
            (Some((c, _)), Some(y)) if h_tol > 0.0 => wrap(y - c).abs() <= h_tol,
            _ => true,
        };
        match self.candidate {
            Some(c) if now.matches(&c, n_tol, d_tol) && heading_consistent => {
                let a = (dt_s / 0.5).min(1.0);
                self.candidate = Some(FieldShape {
                    norm_ut: c.norm_ut + a * (now.norm_ut - c.norm_ut),
                    dip_rad: c.dip_rad + a * (now.dip_rad - c.dip_rad),
                });
                self.candidate_innovation = match (self.candidate_innovation, innovation) {
                    (Some((c, n)), Some(y)) => {
                        let n = n.saturating_add(1);
                        Some((wrap(c + wrap(y - c) / f64::from(n)), n))
                    }
                    (c, y) => c.or(y.map(|y| (y, 1))),
                };
                if rate_rad_s >= s.new_field_min_rate_rad_s {
                    self.candidate_s += dt_s;
                }
            }
            _ if !now.matches(&reference, n_tol, d_tol) => {
                self.candidate = Some(now);
                self.candidate_innovation = innovation.map(|y| (y, 1));
                self.candidate_s = 0.0;
            }
            _ => {}
        }
        let y_max = s.new_field_max_innovation_rad;
        let offset_ok =
            y_max == 0.0 || self.candidate_innovation.is_some_and(|(c, _)| c.abs() <= y_max);
        let mut ok = now.matches(&reference, n_tol, d_tol);
        if !ok
            && s.new_field_s > 0.0
            && self.candidate_s >= s.new_field_s
            && offset_ok
            && let Some(c) = self.candidate
        {
            self.reference = Some(c);
            self.counts.new_fields += 1;
            ok = now.matches(&c, n_tol, d_tol);
            self.undisturbed_s = s.min_undisturbed_s;
        }
        if !ok && !reduced && s.max_rejection_s > 0.0 && self.rejected_s + dt_s >= s.max_rejection_s
        {
            self.reference = Some(now);
            self.counts.recoveries += 1;
            ok = true;
            self.undisturbed_s = s.min_undisturbed_s;
        }
        if ok {
            self.undisturbed_s += dt_s;
            self.rejected_s = if reduced { (self.rejected_s - 2.0 * dt_s).max(0.0) } else { 0.0 };
            if s.reference_tau_s > 0.0
                && let Some(r) = self.reference.as_mut()
            {
                let a = (dt_s / s.reference_tau_s).min(1.0);
                r.norm_ut += a * (now.norm_ut - r.norm_ut);
                r.dip_rad += a * (now.dip_rad - r.dip_rad);
            }
        } else {
            self.counts.rejected += 1;
            self.undisturbed_s = 0.0;
            if reduced && self.rejected_s >= s.max_rejection_s {
                self.counts.reduced += 1;
                return Verdict::Reduced;
            }
            self.rejected_s += dt_s;
        }
        if ok && self.undisturbed_s >= s.min_undisturbed_s { Verdict::Use } else { Verdict::Reject }
    }
}

/// The memory of a [`HeadingMagnetic`]: learned and candidate fields, its clocks and counts.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeadingMemory {
    earth: Option<Vector3<f64>>,
    reference: Option<FieldShape>,
    candidate: Option<FieldShape>,
    candidate_innovation: Option<(f64, u32)>,
    #[serde(with = "magyq_state::float")]
    candidate_s: f64,
    #[serde(with = "magyq_state::float")]
    undisturbed_s: f64,
    #[serde(with = "magyq_state::float")]
    rejected_s: f64,
    #[serde(with = "magyq_state::float")]
    since_update_s: f64,
    #[serde(with = "magyq_state::float")]
    since_reading_s: f64,
    shape: Option<FieldShape>,
    sequence: EpochSequence,
    #[serde(with = "magyq_state::float")]
    large_innovation_s: f64,
    learning: Option<(f64, f64, u32, f64)>,
    counts: DisturbanceCounts,
}

impl MeasurementModel<Epoch> for HeadingMagnetic {
    fn name(&self) -> &str {
        "heading_magnetic"
    }

    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        let m = HeadingMemory {
            earth: self.earth,
            reference: self.reference,
            candidate: self.candidate,
            candidate_innovation: self.candidate_innovation,
            candidate_s: self.candidate_s,
            undisturbed_s: self.undisturbed_s,
            rejected_s: self.rejected_s,
            since_update_s: self.since_update_s,
            since_reading_s: self.since_reading_s,
            shape: self.shape,
            sequence: self.sequence,
            large_innovation_s: self.large_innovation_s,
            learning: self.learning,
            counts: self.counts,
        };
        PartState::new(self.name(), 1, &m).map(Some)
    }

    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        let m: HeadingMemory = magyq_state::load(slot, state, self.name(), 1)?;
        self.earth = m.earth;
        self.reference = m.reference;
        self.candidate = m.candidate;
        self.candidate_innovation = m.candidate_innovation;
        self.candidate_s = m.candidate_s;
        self.undisturbed_s = m.undisturbed_s;
        self.rejected_s = m.rejected_s;
        self.since_update_s = m.since_update_s;
        self.since_reading_s = m.since_reading_s;
        self.shape = m.shape;
        self.sequence = m.sequence;
        self.large_innovation_s = m.large_innovation_s;
        self.learning = m.learning;
        self.counts = m.counts;
        Ok(())
    }

    fn consider_mask(&self) -> u64 {
        self.consider
    }

    fn consider_gain(&self) -> f64 {
        self.spec.consider_gain
    }

    fn dim(&self) -> usize {
        1
    }

    fn counters(&self) -> Vec<(&'static str, u64)> {
        let c = self.counts;
        vec![
            ("rejected", c.rejected),
            ("new_fields", c.new_fields),
            ("recoveries", c.recoveries),
            ("large_innovations", c.large_innovations),
            ("reduced", c.reduced),
        ]
    }

    fn chi2_gate(&self) -> Option<f64> {
        self.spec.chi2_gate
    }

    fn measure(
        &mut self,
        ctx: &Epoch,
        x: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        let consecutive = self.sequence.follows(ctx.index);
        let dt_epoch_s = if consecutive { ctx.dt_s } else { 0.0 };
        self.since_update_s += dt_epoch_s;
        self.since_reading_s += dt_epoch_s;
        if ctx.mag.earth_reference
            && let Some(m) = ctx.mag.reference_nav
            && self.earth.is_none()
        {
            self.earth = Some(m);
            if self.spec.learn_s > 0.0 {
                self.learning = Some((0.0, 0.0, 0, 0.0));
            } else {
                self.reference = FieldShape::of(&m);
            }
        }
        let (Some(earth), Some(y_m)) = (self.earth, ctx.sample.mag_b_ut) else {
            return Ok(false);
        };
        let dt_s = std::mem::replace(&mut self.since_reading_s, 0.0);
        let q = self.attitude.quat(x);
        let m_n = h2(&q) * y_m;
        let Some(raw) = FieldShape::of(&m_n) else { return Ok(false) };
        let now = self.smoothed(raw, dt_s);
        let rate = ctx.sample.gyro_b.map_or(0.0, |g| g.norm());
        let horizontal = m_n.xy().norm();
        let has_heading =
            horizontal >= self.spec.min_horizontal * now.norm_ut && earth.xy().norm() > 0.0;
        let psi_ref = earth[1].atan2(earth[0]);
        let innovation = has_heading.then(|| wrap(psi_ref - m_n[1].atan2(m_n[0])));
        let learning = self.learn(now, dt_s);
        let verdict =
            if learning { Verdict::Use } else { self.accept(now, innovation, dt_s, rate) };
        if verdict == Verdict::Reject {
            // R = σ²/Δt_u credits only time in which readings could have been used
            self.since_update_s = 0.0;
            return Ok(false);
        }
        if self.since_update_s < self.spec.update_interval_s {
            return Ok(false);
        }
        let Some(innovation) = innovation else {
            self.since_update_s = 0.0;
            return Ok(false);
        };
        let limit = self.spec.max_innovation_rad;
        if !learning && limit > 0.0 && innovation.abs() > limit {
            self.large_innovation_s += dt_s;
            if self.large_innovation_s < self.spec.innovation_recovery_s {
                self.counts.large_innovations += 1;
                self.since_update_s = 0.0;
                return Ok(false);
            }
        } else {
            self.large_innovation_s = 0.0;
        }
        let dt_u = std::mem::replace(&mut self.since_update_s, 0.0);
        if dt_u <= 0.0 {
            return Ok(false);
        }
        y[0] = innovation;
        let d = self.attitude.yaw_direction(&q);
        self.attitude.write_row(h, 0, &(d / d.norm_squared()));
        let sd = self.spec.sigma_density_rad_sqrt_s;
        let w_ref = self.spec.rate_inflation_rad_s;
        let rate_factor = if w_ref > 0.0 { 1.0 + (rate / w_ref).powi(2) } else { 1.0 };
        let disturbed =
            if verdict == Verdict::Reduced { self.spec.disturbed_r_factor } else { 1.0 };
        r.set(0, 0, sd * sd / dt_u * self.spec.r_inflation * rate_factor * disturbed);
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_is_into_minus_pi_pi() {
        use std::f64::consts::PI;
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert!((wrap(PI) - PI).abs() < 1e-12);
        assert!((wrap(-PI) - PI).abs() < 1e-12);
        assert!((wrap(0.1) - 0.1).abs() < 1e-15);
    }

    #[test]
    fn field_shape_tolerances_are_relative_norm_and_absolute_dip() {
        let r = FieldShape { norm_ut: 50.0, dip_rad: 1.0 };
        assert!(FieldShape { norm_ut: 54.0, dip_rad: 1.1 }.matches(&r, 0.1, 0.15));
        assert!(!FieldShape { norm_ut: 56.0, dip_rad: 1.0 }.matches(&r, 0.1, 0.15));
        assert!(!FieldShape { norm_ut: 50.0, dip_rad: 1.2 }.matches(&r, 0.1, 0.15));
        let s = FieldShape::of(&Vector3::new(20.0, 0.0, 20.0)).unwrap();
        assert!((s.dip_rad - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!(FieldShape::of(&Vector3::zeros()).is_none());
    }
}
