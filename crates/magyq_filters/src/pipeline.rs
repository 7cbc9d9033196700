//! The EKF pipeline: one process model, optional field detectors and a list of measurement
//! updates, run per epoch in the order of math §10.2.

use magyq_ekf::{Ekf, EkfError, Refusal, UpdateOutcome, UpdateReport};
use magyq_geometry::{Frame, Quat};
use magyq_measurement::{BoxedMeasurement, MeasurementModelSpec};
use magyq_process::{AttitudeProcess, InitialConditions, ProcessModelSpec};
use magyq_sensors::{
    Detector, DetectorInput, DetectorSpec, Epoch, FieldState, ImuSample, InitSpec, Propagation,
    SensorNeed, SinceReading, StaticInitializer, blocks,
};
use magyq_spec::{KeyPath, SpecError, positive};
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};

use self::diagnostics::EkfSlots;
use crate::clock::{SampleClock, SanitizeCounts};
use crate::config::{BuildContext, FilterSpec};
use crate::diagnostics::Diagnostics;
use crate::init::{initial_attitude, static_triad_needs};
use crate::state::FilterState;
use crate::{Estimate, Filter, FilterError, RunSummary};

mod diagnostics;
mod memory;

/// The two field detectors of paper §5, both optional, and how far their periods bridge
/// epochs without the sensor's reading.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectorsSpec {
    /// Magnetic field detector (Eqs 33–34 on ‖y_m‖).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mag: Option<Box<dyn DetectorSpec>>,
    /// Acceleration field detector (Eqs 33–34 on ‖y_a − b̂_a‖).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc: Option<Box<dyn DetectorSpec>>,
    /// Oldest previous reading MARU/AGU (Eqs 39–46) may compare a reading with, s (> 0). A
    /// slower magnetometer, held or dropped samples leave epochs without the reading; the
    /// previous one is then passed with the gyroscope quaternions chained since
    /// ([`SinceReading`]). Between two readings the detector has no evidence that the field
    /// stayed quasi-static and gyro errors grow with the gap, so an older reading is not used:
    /// the epoch is skipped and counted (`multirate.mag.too_long`, `multirate.acc.too_long`).
    /// Default 0.2 (field sensors at ≥ 5 Hz).
    #[serde(default = "default_max_gap_s")]
    pub max_gap_s: f64,
}

/// Default of [`DetectorsSpec::max_gap_s`], s.
const DEFAULT_MAX_GAP_S: f64 = 0.2;

fn default_max_gap_s() -> f64 {
    DEFAULT_MAX_GAP_S
}

impl Default for DetectorsSpec {
    fn default() -> Self {
        Self { mag: None, acc: None, max_gap_s: DEFAULT_MAX_GAP_S }
    }
}

/// Spec of `kind = "ekf"`: an EKF assembled from parts.
///
/// ```toml
/// [filter]
/// kind = "ekf"
/// [filter.process]
/// kind = "gyro_quaternion"
/// [[filter.updates]]
/// kind = "..."
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EkfSpec {
    /// Static-period initialisation (paper §4.2).
    #[serde(default)]
    pub init: InitSpec,
    /// The process model; it declares the state blocks.
    pub process: Box<dyn ProcessModelSpec>,
    /// Field detectors whose states the updates read.
    #[serde(default)]
    pub detectors: DetectorsSpec,
    /// Measurement updates, applied in this order at every epoch.
    #[serde(default)]
    pub updates: Vec<Box<dyn MeasurementModelSpec>>,
    /// Apply all applicable updates of an epoch as one stacked update (math §10.2); faster,
    /// equal to sequential up to relinearisation. Default false (sequential, in list order).
    #[serde(default)]
    pub stack_updates: bool,
    /// Propagate the covariance only when an update applies, with the transition and noise
    /// the process model accumulated since (`Ekf::predict_deferred`); the mean still at every
    /// sample. Needs a process model that accumulates (`rotation_error_kinematics`). The
    /// `P.*` diagnostics then show P as of the last update. Default false (every sample).
    #[serde(default)]
    pub defer_covariance: bool,
}

/// Largest measurement dimension the pipeline sizes its engine for.
const MAX_MEAS_DIM: usize = 6;

impl magyq_spec::Kind for EkfSpec {
    const KIND: &'static str = "ekf";
}

magyq_spec::inventory::submit!(crate::filter_part_with::<EkfSpec>(
    "EKF assembled from a process model, detectors and measurement updates (shown: gyro_quaternion process, no updates)",
    ekf_default_toml
));

/// The default `print-default ekf` shows: a `gyro_quaternion` process and nothing else.
fn ekf_default_toml() -> magyq_spec::part::TomlResult {
    crate::filter_toml(Box::new(EkfSpec {
        init: InitSpec::default(),
        process: Box::new(magyq_process::GyroQuaternionSpec::default()),
        detectors: DetectorsSpec::default(),
        updates: Vec::new(),
        stack_updates: false,
        defer_covariance: false,
    }))
}

#[typetag::serde(name = "ekf")]
impl FilterSpec for EkfSpec {
    fn build(&self, ctx: &BuildContext, path: &KeyPath) -> Result<Box<dyn Filter>, SpecError> {
        Ok(Box::new(EkfFilter::from_spec(self, ctx, path)?))
    }
}

/// Outcome codes in the `upd.*.status` diagnostics.
pub mod status {
    /// The update did not apply at this epoch.
    pub const NOT_APPLICABLE: f64 = 0.0;
    /// Applied.
    pub const APPLIED: f64 = 1.0;
    /// Rejected by its chi-square gate.
    pub const GATED: f64 = 2.0;
    /// Refused by the engine (non-finite input or S not positive definite); counted.
    pub const REFUSED: f64 = 3.0;
}

/// Per-update counters of a run.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct UpdateCounts {
    applied: u64,
    gated: u64,
    refused: u64,
}

impl UpdateCounts {
    /// Counts `outcome` and returns its diagnostics code.
    fn record(&mut self, outcome: UpdateOutcome) -> f64 {
        match outcome {
            UpdateOutcome::Applied => {
                self.applied += 1;
                status::APPLIED
            }
            UpdateOutcome::Gated => {
                self.gated += 1;
                status::GATED
            }
            UpdateOutcome::NotApplicable => status::NOT_APPLICABLE,
            UpdateOutcome::Refused(_) => {
                self.refused += 1;
                status::REFUSED
            }
        }
    }
}

/// The counters of one field sensor's previous reading, chained forward for MARU/AGU.
///
/// The chain itself lives in the pipeline's epoch record (`Epoch::mag_since` / `acc_since`,
/// the `chain` argument below) and is advanced there in place; only a chain too old for the
/// updates is parked here.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct GapTracker {
    /// A chain older than `max_gap_s`, moved out of the epoch record so that the updates do
    /// not see it; it still counts `too_long` until the next reading restarts the chain (its
    /// age only grows).
    stale: Option<SinceReading>,
    /// Epochs whose previous reading (same period) was more than one step back and was used.
    bridged: u64,
    /// Epochs whose previous reading (same period) was older than `max_gap_s`.
    too_long: u64,
}

impl GapTracker {
    /// Chains the epoch's propagation; an epoch without one breaks the chain.
    fn step(&mut self, chain: &mut Option<SinceReading>, step: Option<&Propagation>) {
        for c in [chain, &mut self.stale] {
            match (c.as_mut(), step) {
                (Some(since), Some(step)) => since.push(step),
                (Some(_), None) => *c = None,
                (None, _) => {}
            }
        }
    }

    /// Applies the max-gap policy (counted) to what the epoch's updates may use: a chain
    /// older than `max_gap_s` leaves the epoch record.
    fn offer(
        &mut self,
        chain: &mut Option<SinceReading>,
        has_reading: bool,
        now: &FieldState,
        max_gap_s: f64,
    ) {
        if let Some(stale) = &self.stale {
            self.too_long += u64::from(has_reading && stale.same_period(now));
            return;
        }
        let Some(since) = chain.as_ref() else { return };
        let relevant = has_reading && since.same_period(now);
        if since.rotation.elapsed_s() > max_gap_s {
            self.too_long += u64::from(relevant);
            self.stale = chain.take();
            return;
        }
        self.bridged += u64::from(relevant && since.rotation.steps() > 1);
    }

    /// Restarts at this epoch's reading, if it has one (after the epoch's updates).
    fn restart(
        &mut self,
        chain: &mut Option<SinceReading>,
        reading: Option<Vector3<f64>>,
        t_ns: i64,
        state: &FieldState,
        b_a: Vector3<f64>,
    ) {
        if let Some(r) = reading {
            *chain = Some(SinceReading::new(r, t_ns, state, b_a));
            self.stale = None;
        }
    }

    /// Forgets the chain (at initialisation).
    fn forget(&mut self, chain: &mut Option<SinceReading>) {
        *chain = None;
        self.stale = None;
    }
}

/// A running EKF pipeline built from an [`EkfSpec`].
pub struct EkfFilter {
    name: String,
    frame: Frame,
    init: StaticInitializer,
    process: Box<dyn AttitudeProcess>,
    mag_detector: Option<Box<dyn Detector>>,
    acc_detector: Option<Box<dyn Detector>>,
    /// The measurement models, in spec order, with their counters and last reports.
    models: Vec<BoxedMeasurement>,
    counts: Vec<UpdateCounts>,
    reports: Vec<UpdateReport>,
    /// Apply the updates of an epoch as one stacked update.
    stack_updates: bool,
    ekf: Ekf,
    clock: SampleClock,
    bad: SanitizeCounts,
    initialised_at: Option<u64>,
    mag_state: FieldState,
    acc_state: FieldState,
    mag_gap: GapTracker,
    acc_gap: GapTracker,
    /// The epoch record, reused from one sample to the next ([`Epoch::start_next`]): the
    /// chains since the last field readings are advanced in it in place.
    epoch: Epoch,
    max_gap_s: f64,
    accel_bias_offset: Option<usize>,
    diag: Diagnostics,
    diag_slots: EkfSlots,
    /// `EkfSpec::defer_covariance`.
    defer_covariance: bool,
    /// Fingerprint of the config (`config_fingerprint`), checked when a state is restored.
    config: String,
}

impl std::fmt::Debug for EkfFilter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EkfFilter").field("name", &self.name).field("frame", &self.frame).finish()
    }
}

impl EkfFilter {
    /// Builds the pipeline; every part is validated against the process model's layout.
    pub fn from_spec(
        spec: &EkfSpec,
        ctx: &BuildContext,
        path: &KeyPath,
    ) -> Result<Self, SpecError> {
        let init = spec.init.build(&path.key("init"))?;
        positive(&path.key("detectors"), "max_gap_s", spec.detectors.max_gap_s)?;
        let process = spec.process.build(&path.key("process"))?;
        let layout = process.layout().clone();
        let det_path = path.key("detectors");
        let mag_detector =
            spec.detectors.mag.as_ref().map(|d| d.build(&det_path.key("mag"))).transpose()?;
        let acc_detector =
            spec.detectors.acc.as_ref().map(|d| d.build(&det_path.key("acc"))).transpose()?;
        let mut models = Vec::with_capacity(spec.updates.len());
        for (i, u) in spec.updates.iter().enumerate() {
            let p = path.key("updates").index(i);
            let model = u.build(&p, &layout)?;
            if model.dim() == 0 || model.dim() > MAX_MEAS_DIM {
                return Err(SpecError::new(
                    p,
                    format!("measurement dimension {} is outside 1..={MAX_MEAS_DIM}", model.dim()),
                ));
            }
            if spec.stack_updates && (model.consider_mask() != 0 || model.has_consider_direction())
            {
                return Err(SpecError::new(
                    p.key("consider"),
                    "consider states need sequential updates (`stack_updates = false`)",
                ));
            }
            models.push(model);
        }
        let counts = vec![UpdateCounts::default(); models.len()];
        let reports: Vec<UpdateReport> =
            models.iter().map(|m| UpdateReport::not_applicable(m.dim())).collect();
        let stacked_rows = models.iter().map(|m| m.dim()).sum::<usize>();
        let (diag_slots, diag) = EkfSlots::declare(
            [mag_detector.is_some(), acc_detector.is_some()],
            models.iter().map(|m| m.name()),
            &layout,
        );
        let accel_bias_offset = layout.block(blocks::ACCEL_BIAS).map(|b| b.x_offset);
        if spec.defer_covariance && !process.accumulates() {
            let reason = "the process model cannot defer its covariance propagation (only \
                          rotation_error_kinematics accumulates its transition)";
            return Err(SpecError::new(path.key("defer_covariance"), reason));
        }
        let mut ekf = Ekf::with_capacity(layout, MAX_MEAS_DIM, stacked_rows);
        if let Some(c) = process.variance_ceiling()
            && !ekf.set_variance_ceiling(c.dx_offset, c.max_variance)
        {
            let reason = format!("variance ceiling {c:?} does not fit the state");
            return Err(SpecError::new(path.key("process"), reason));
        }
        Ok(Self {
            name: ctx.name.clone(),
            frame: ctx.frame,
            init,
            process,
            mag_detector,
            acc_detector,
            models,
            counts,
            reports,
            stack_updates: spec.stack_updates,
            defer_covariance: spec.defer_covariance,
            ekf,
            clock: SampleClock::default(),
            bad: SanitizeCounts::default(),
            initialised_at: None,
            mag_state: FieldState::default(),
            acc_state: FieldState::default(),
            mag_gap: GapTracker::default(),
            acc_gap: GapTracker::default(),
            epoch: Epoch::default(),
            max_gap_s: spec.detectors.max_gap_s,
            accel_bias_offset,
            diag,
            diag_slots,
            config: crate::state::config_fingerprint("ekf", ctx.frame, spec),
        })
    }

    fn q(&self) -> Quat {
        self.process.q_nav_from_body(self.ekf.x())
    }

    fn initialise(&mut self, index: u64, dt_s: f64, sample: &ImuSample) -> Result<(), FilterError> {
        let window = self.init.push(index, sample).map_err(|e| FilterError::Init(e.to_string()))?;
        let Some(w) = window else { return Ok(()) };
        let q0 = initial_attitude(&w, self.frame, index)?;
        let n = self.ekf.layout().dx_dim();
        let mut p0 = DMatrix::zeros(n, n);
        let cond = InitialConditions { q_nav_from_body: &q0, window: &w, dt_s: dt_s.max(1e-6) };
        self.process.initialise(&cond, self.ekf.x_mut(), &mut p0);
        for d in [self.mag_detector.as_mut(), self.acc_detector.as_mut()].into_iter().flatten() {
            d.on_initialised(&q0, &w, self.frame);
        }
        self.ekf.set_p_zero();
        self.ekf.discard_pending();
        for i in 0..n {
            for j in 0..=i {
                let v = 0.5 * (p0[(i, j)] + p0[(j, i)]);
                if v != 0.0 {
                    self.ekf.set_p_entry(i, j, v);
                }
            }
        }
        self.initialised_at = Some(index);
        self.mag_gap.forget(&mut self.epoch.mag_since);
        self.acc_gap.forget(&mut self.epoch.acc_since);
        Ok(())
    }

    /// One epoch on the record `self.epoch` (already started for this sample).
    fn run_epoch(&mut self) -> Result<(), FilterError> {
        let epoch = &mut self.epoch;
        let index = epoch.index;
        let predicted = if self.defer_covariance {
            self.ekf.predict_deferred(self.process.as_mut(), &*epoch)
        } else {
            self.ekf.predict(self.process.as_mut(), &*epoch)
        };
        predicted
            .map_err(|e| FilterError::Numerical { index, reason: format!("propagation: {e}") })?;
        epoch.propagation = self.process.propagation();
        self.mag_gap.step(&mut epoch.mag_since, epoch.propagation.as_ref());
        self.acc_gap.step(&mut epoch.acc_since, epoch.propagation.as_ref());
        let q = self.process.q_nav_from_body(self.ekf.x());
        let b_a = accel_bias(self.ekf.x(), self.accel_bias_offset);
        let input =
            DetectorInput { sample: &epoch.sample, q_nav_from_body: Some(&q), acc_bias_b: &b_a };
        if let Some(d) = self.mag_detector.as_mut() {
            self.mag_state = d.push(&input);
        }
        if let Some(d) = self.acc_detector.as_mut() {
            self.acc_state = d.push(&input);
        }
        epoch.mag = self.mag_state;
        epoch.acc = self.acc_state;
        let (mag, acc, t_ns) = (epoch.sample.mag_b_ut, epoch.sample.acc_b, epoch.sample.t_ns);
        let max_gap_s = self.max_gap_s;
        self.mag_gap.offer(&mut epoch.mag_since, mag.is_some(), &epoch.mag, max_gap_s);
        self.acc_gap.offer(&mut epoch.acc_since, acc.is_some(), &epoch.acc, max_gap_s);
        if self.stack_updates {
            self.ekf.flush(self.process.as_mut()).map_err(|e| FilterError::Numerical {
                index,
                reason: format!("propagation: {e}"),
            })?;
            stacked_updates(&mut self.ekf, &mut self.models, epoch, &mut self.reports)?;
        } else {
            let process = self.process.as_mut();
            sequential_updates(&mut self.ekf, process, &mut self.models, epoch, &mut self.reports)?;
        }
        let b_a = accel_bias(self.ekf.x(), self.accel_bias_offset);
        self.mag_gap.restart(&mut epoch.mag_since, mag, t_ns, &self.mag_state, b_a);
        self.acc_gap.restart(&mut epoch.acc_since, acc, t_ns, &self.acc_state, b_a);
        self.diag_slots.write_updates(&mut self.diag, &mut self.counts, &self.reports);
        Ok(())
    }

    fn write_diagnostics(&mut self) {
        let fields = [&self.mag_state, &self.acc_state];
        let init = self.initialised_at.is_some();
        self.diag_slots.write_state(&mut self.diag, init, fields, &self.ekf);
    }
}

impl Filter for EkfFilter {
    fn name(&self) -> &str {
        &self.name
    }

    fn frame(&self) -> Frame {
        self.frame
    }

    fn step(&mut self, raw: &ImuSample) -> Result<Estimate, FilterError> {
        let sample = self.bad.sanitize(raw);
        let (index, dt_s, previous) = self.clock.advance(&sample)?;
        if self.initialised_at.is_none() {
            self.initialise(index, dt_s, &sample)?;
        } else {
            self.epoch.start_next(index, dt_s, sample, previous);
            self.run_epoch()?;
        }
        self.write_diagnostics();
        let q = self.initialised_at.map(|_| self.q());
        Ok(Estimate { t_ns: sample.t_ns, q_nav_from_body: q })
    }

    fn named_diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    fn required_sensors(&self) -> Vec<SensorNeed> {
        static_triad_needs("to drive the process model (attitude propagation)")
    }

    fn why_not_initialised(&self) -> Option<String> {
        self.initialised_at.is_none().then(|| self.init.not_found_reason())
    }

    fn ekf(&self) -> Option<&Ekf> {
        Some(&self.ekf)
    }

    fn state(&self) -> Result<FilterState, magyq_state::StateError> {
        self.save_state()
    }

    fn restore(&mut self, state: &FilterState) -> Result<(), magyq_state::StateError> {
        state.check("ekf", &self.config)?;
        let before = self.save_state()?;
        crate::state::restore_or_roll_back(self, state, before, Self::restore_parts)
    }

    fn summary(&self) -> RunSummary {
        let mut counters: Vec<(String, u64)> = self.bad.counters().into();
        counters.extend(self.init.counters());
        if self.process.variance_ceiling().is_some() {
            counters.push(("process.variance_capped".into(), self.ekf.variance_capped()));
        }
        for (field, g) in [("mag", &self.mag_gap), ("acc", &self.acc_gap)] {
            counters.push((format!("multirate.{field}.bridged"), g.bridged));
            counters.push((format!("multirate.{field}.too_long"), g.too_long));
        }
        for (i, (m, c)) in self.models.iter().zip(&self.counts).enumerate() {
            let n = m.name();
            counters.push((format!("update.{i}.{n}.applied"), c.applied));
            counters.push((format!("update.{i}.{n}.gated"), c.gated));
            counters.push((format!("update.{i}.{n}.refused"), c.refused));
            for (what, v) in m.counters() {
                counters.push((format!("update.{i}.{n}.{what}"), v));
            }
        }
        RunSummary { samples: self.clock.count(), initialised_at: self.initialised_at, counters }
    }
}

/// b̂_a read from x at `offset` (zero when the layout has no accelerometer bias).
fn accel_bias(x: &[f64], offset: Option<usize>) -> Vector3<f64> {
    match offset {
        Some(o) => Vector3::from_column_slice(&x[o..o + 3]),
        None => Vector3::zeros(),
    }
}

/// The updates one after the other, each at the state left by the previous one.
/// The updates one after the other; a deferred covariance is flushed by `process` before the
/// first that applies.
fn sequential_updates(
    ekf: &mut Ekf,
    process: &mut dyn AttitudeProcess,
    models: &mut [BoxedMeasurement],
    epoch: &Epoch,
    reports: &mut [UpdateReport],
) -> Result<(), FilterError> {
    for (model, report) in models.iter_mut().zip(reports.iter_mut()) {
        let dim = model.dim();
        *report = match ekf.update_deferred(process, model.as_mut(), epoch) {
            Ok(r) => r,
            Err(e) => match refusal(e) {
                Ok(outcome) => UpdateReport { outcome, nis: f64::NAN, dim },
                Err(e) => return Err(fatal(epoch.index, model.name(), &e)),
            },
        };
    }
    Ok(())
}

/// All applicable updates as one stacked update at the predicted state (math §10.2).
fn stacked_updates(
    ekf: &mut Ekf,
    models: &mut [BoxedMeasurement],
    epoch: &Epoch,
    reports: &mut [UpdateReport],
) -> Result<(), FilterError> {
    match ekf.update_stacked(models, epoch, reports) {
        // A failed joint step has already reported its blocks as refused.
        Ok(()) => Ok(()),
        Err(e) => match refusal(e) {
            Ok(_) => Ok(()),
            Err(e) => Err(fatal(epoch.index, "stacked", &e)),
        },
    }
}

/// An engine error that refuses one update (counted, the run goes on), or the error itself.
fn refusal(e: EkfError) -> Result<UpdateOutcome, EkfError> {
    match e {
        EkfError::NotPositiveDefinite { .. } => {
            Ok(UpdateOutcome::Refused(Refusal::NotPositiveDefinite))
        }
        EkfError::NonFiniteInput { what, .. } => {
            Ok(UpdateOutcome::Refused(Refusal::NonFiniteInput(what)))
        }
        EkfError::NonFiniteState { .. } => Ok(UpdateOutcome::Refused(Refusal::NonFiniteState)),
        e => Err(e),
    }
}

/// A run-stopping engine error of an update.
fn fatal(index: u64, update: &str, e: &EkfError) -> FilterError {
    FilterError::Numerical { index, reason: format!("update {update}: {e}") }
}
