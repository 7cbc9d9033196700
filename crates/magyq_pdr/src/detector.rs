//! Streaming step detection from the accelerometer alone.
//!
//! Windowed peak detection on the low-pass filtered acceleration norm with an adaptive
//! threshold and an adaptive minimum step interval, after the peak-detection family compared by
//! Brajdic & Harle (UbiComp 2013) and the windowed peak scoring of Salvi et al. (EMBC 2018);
//! the formulation here is our own (docs/pdr.md):
//!
//! 1. `n = |a|` (specific force norm, m/s²), low-passed by two cascaded one-pole sections at
//!    `lowpass_hz` (coefficient `1 − exp(−2π f_c Δt)` from each sample's own Δt, so irregular
//!    sampling is handled), minus a slow baseline (one pole, `baseline_tau_s`): `x`.
//! 2. The spread `σ = sqrt(EMA(x²))` (time constant `spread_tau_s`). A local maximum of `x` is
//!    a peak when `x > threshold_sd · σ` and `σ > min_spread_m_s2` (walk/no-walk gate).
//! 3. Peaks closer than the minimum interval `max(min_interval_s, min(interval_fraction · T̄,
//!    max_min_interval_s))` to the pending peak compete; the larger one wins (the window). `T̄`
//!    is the running step period (EMA of accepted intervals).
//! 4. A walking bout starts after `confirm_steps` peaks without a gap over `max_gap_s`; the
//!    buffered peaks of the bout are then emitted with their own times, so no step is lost to
//!    the confirmation, and isolated peaks (a phone put down, a bump) are never counted.
//! 5. An interval of a bout longer than `max_step_interval_s` (walking cadence is above
//!    1.1 steps/s) holds a step its peaks missed — one leg's weak peak, or a swinging arm
//!    whose norm peaks once per stride — emitted at the interval's midpoint.
//!
//! No heap allocation: the confirmation buffer is a fixed array.

use serde::{Deserialize, Serialize};

use crate::PdrError;

/// Largest `confirm_steps` (size of the fixed confirmation buffer).
pub const MAX_CONFIRM_STEPS: usize = 16;
/// Most steps one `push` or `finish` can return (a bout's buffer with its filled steps).
pub const MAX_STEPS_PER_PUSH: usize = 2 * MAX_CONFIRM_STEPS + 2;

/// Step-detector parameters (`[detector]` of a PDR config). Defaults: chosen on the Oxford
/// step-counter walks with the leave-one-user-out protocol of `magyq eval --dataset oxford`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorParams {
    /// Cut-off of the two cascaded one-pole low-pass sections on |a|, Hz. Default 3.0.
    pub lowpass_hz: f64,
    /// Time constant of the baseline (gravity + offset) removed from the filtered norm, s. Default 1.0.
    pub baseline_tau_s: f64,
    /// Time constant of the spread σ = sqrt(EMA(x²)), s. Default 2.0.
    pub spread_tau_s: f64,
    /// Adaptive threshold: a peak must exceed this many σ. Default 0.75.
    pub threshold_sd: f64,
    /// Walk/no-walk gate: no peak while σ is below this, m/s². Default 0.3.
    pub min_spread_m_s2: f64,
    /// Absolute minimum step interval, s. Default 0.35.
    pub min_interval_s: f64,
    /// Adaptive minimum interval as a fraction of the running step period. Default 0.5.
    pub interval_fraction: f64,
    /// Cap of the adaptive minimum interval (keeps it from locking onto the stride), s. Default 0.45.
    pub max_min_interval_s: f64,
    /// A gap longer than this between peaks ends a walking bout, s. Default 1.5.
    pub max_gap_s: f64,
    /// Peaks needed to start a bout (1 … 16). Default 4.
    pub confirm_steps: usize,
    /// An interval between peaks of a bout longer than this (walking cadence stays above
    /// 1 / this) holds one step the peaks missed — the other leg's weak peak, or a swinging arm
    /// that dominates the norm once per stride: it is emitted at the interval's midpoint. At or
    /// above `max_gap_s`: off. Default 0.9 s.
    pub max_step_interval_s: f64,
}

impl Default for DetectorParams {
    fn default() -> Self {
        Self {
            lowpass_hz: 3.0,
            baseline_tau_s: 1.0,
            spread_tau_s: 2.0,
            threshold_sd: 0.75,
            min_spread_m_s2: 0.3,
            min_interval_s: 0.35,
            interval_fraction: 0.5,
            max_min_interval_s: 0.45,
            max_gap_s: 1.5,
            confirm_steps: 4,
            max_step_interval_s: 0.9,
        }
    }
}

impl DetectorParams {
    /// Checks every value; the error names the key under `prefix` (e.g. `detector`).
    pub fn validate(&self, prefix: &str) -> Result<(), PdrError> {
        let bad = |key: &str, reason: &str| PdrError::Value {
            key: format!("{prefix}.{key}"),
            reason: reason.to_string(),
        };
        let positive = [
            ("lowpass_hz", self.lowpass_hz),
            ("baseline_tau_s", self.baseline_tau_s),
            ("spread_tau_s", self.spread_tau_s),
            ("max_gap_s", self.max_gap_s),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(k, &format!("must be finite and > 0, got {v}")));
            }
        }
        let non_negative = [
            ("threshold_sd", self.threshold_sd),
            ("min_spread_m_s2", self.min_spread_m_s2),
            ("min_interval_s", self.min_interval_s),
            ("interval_fraction", self.interval_fraction),
            ("max_min_interval_s", self.max_min_interval_s),
            ("max_step_interval_s", self.max_step_interval_s),
        ];
        for (k, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(k, &format!("must be finite and ≥ 0, got {v}")));
            }
        }
        if self.min_interval_s >= self.max_gap_s {
            return Err(bad("min_interval_s", "must be below max_gap_s"));
        }
        if self.max_step_interval_s <= self.min_interval_s {
            return Err(bad("max_step_interval_s", "must be above min_interval_s"));
        }
        if !(1..=MAX_CONFIRM_STEPS).contains(&self.confirm_steps) {
            return Err(bad(
                "confirm_steps",
                &format!("must be 1 … {MAX_CONFIRM_STEPS}, got {}", self.confirm_steps),
            ));
        }
        Ok(())
    }
}

/// One detected step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Time of the step (the peak of the filtered norm), s on the input's clock.
    pub t_s: f64,
    /// Step frequency, Hz: 1 / interval to the previous step of the bout (the first step of a
    /// bout: to the next one).
    pub freq_hz: f64,
}

/// Counters of samples the detector could not use (reported by run summaries).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DetectorCounts {
    /// Samples taken.
    pub samples: u64,
    /// Samples skipped for a non-finite reading or time.
    pub non_finite: u64,
    /// Samples skipped because their time did not increase.
    pub out_of_order: u64,
}

/// The streaming step detector. `push` one accelerometer sample at a time.
#[derive(Debug, Clone)]
pub struct StepDetector {
    p: DetectorParams,
    started: bool,
    t_prev: f64,
    /// Δt of the cached one-pole coefficients (recomputed only when Δt changes).
    coef_dt: f64,
    /// Coefficients of the low-pass, baseline and spread sections at `coef_dt`.
    coef: [f64; 3],
    lp1: f64,
    lp2: f64,
    baseline: f64,
    var: f64,
    x_m2: f64,
    x_m1: f64,
    t_m1: f64,
    pending: Option<(f64, f64)>,
    period_s: f64,
    last_peak: Option<f64>,
    confirmed: bool,
    /// Unconfirmed peaks of the current bout.
    buf: [f64; 2 * MAX_CONFIRM_STEPS],
    buf_len: usize,
    /// Steps emitted by the latest `push`.
    out: [Step; MAX_STEPS_PER_PUSH],
    out_len: usize,
    /// Time of the last emitted step, for the frequency of the next.
    last_emitted: Option<f64>,
    counts: DetectorCounts,
}

/// Largest Δt a filter section integrates at once, s (a gap does not blow up the filter).
const MAX_DT_S: f64 = 0.1;
/// Relative change of Δt below which the cached one-pole coefficients are kept (their own
/// change is of the same relative order: far below the filters' meaning).
pub(crate) const COEF_RTOL: f64 = 1e-6;
/// Initial running step period, s.
const INITIAL_PERIOD_S: f64 = 0.55;
/// EMA weight of a new interval in the running step period.
const PERIOD_GAIN: f64 = 0.3;

impl StepDetector {
    /// A detector with checked parameters.
    pub fn new(p: DetectorParams) -> Result<Self, PdrError> {
        p.validate("detector")?;
        Ok(Self {
            p,
            started: false,
            t_prev: 0.0,
            coef_dt: f64::NAN,
            coef: [0.0; 3],
            lp1: 0.0,
            lp2: 0.0,
            baseline: 0.0,
            var: 0.0,
            x_m2: 0.0,
            x_m1: 0.0,
            t_m1: 0.0,
            pending: None,
            period_s: INITIAL_PERIOD_S,
            last_peak: None,
            confirmed: false,
            buf: [0.0; 2 * MAX_CONFIRM_STEPS],
            buf_len: 0,
            out: [Step { t_s: 0.0, freq_hz: 0.0 }; MAX_STEPS_PER_PUSH],
            out_len: 0,
            last_emitted: None,
            counts: DetectorCounts::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &DetectorParams {
        &self.p
    }

    /// Sample counters.
    pub fn counts(&self) -> DetectorCounts {
        self.counts
    }

    /// Whether a walking bout is confirmed (walk / no-walk).
    pub fn walking(&self) -> bool {
        self.confirmed
    }

    /// Running step period T̄, s.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// One accelerometer sample (specific force, m/s², any frame) at `t_s` seconds. Returns the
    /// steps this sample completed (usually none; a whole confirmation buffer when a bout
    /// starts), in time order.
    pub fn push(&mut self, t_s: f64, acc: [f64; 3]) -> &[Step] {
        self.out_len = 0;
        self.counts.samples += 1;
        let n = (acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]).sqrt();
        if !(n.is_finite() && t_s.is_finite()) {
            self.counts.non_finite += 1;
            return &self.out[..0];
        }
        if !self.started {
            self.started = true;
            self.t_prev = t_s;
            self.lp1 = n;
            self.lp2 = n;
            self.baseline = n;
            self.t_m1 = t_s;
            return &self.out[..0];
        }
        if t_s <= self.t_prev {
            self.counts.out_of_order += 1;
            return &self.out[..0];
        }
        let dt = (t_s - self.t_prev).min(MAX_DT_S);
        self.t_prev = t_s;
        let p = self.p;
        if (dt - self.coef_dt).abs() > COEF_RTOL * dt || self.coef_dt.is_nan() {
            // a constant rate (to float rounding of the time stamps) computes them once
            self.coef_dt = dt;
            self.coef = [
                one_minus_exp_neg(2.0 * std::f64::consts::PI * p.lowpass_hz * dt),
                one_minus_exp_neg(dt / p.baseline_tau_s),
                one_minus_exp_neg(dt / p.spread_tau_s),
            ];
        }
        let [a_lp, a_b, a_v] = self.coef;
        self.lp1 += a_lp * (n - self.lp1);
        self.lp2 += a_lp * (self.lp1 - self.lp2);
        self.baseline += a_b * (self.lp2 - self.baseline);
        let x = self.lp2 - self.baseline;
        self.var += a_v * (x * x - self.var);
        // the threshold and the walk gate only at a local maximum (a few per second): no
        // square root per sample
        if self.x_m1 > self.x_m2 && self.x_m1 >= x && self.above_threshold(self.x_m1) {
            let min_interval = self.min_interval();
            match self.pending {
                Some((tp, xp)) if self.t_m1 - tp < min_interval => {
                    if self.x_m1 > xp {
                        self.pending = Some((self.t_m1, self.x_m1));
                    }
                }
                Some((tp, _)) => {
                    self.commit(tp);
                    self.pending = Some((self.t_m1, self.x_m1));
                }
                None => self.pending = Some((self.t_m1, self.x_m1)),
            }
        }
        if let Some((tp, _)) = self.pending
            && t_s - tp > self.min_interval()
        {
            self.commit(tp);
            self.pending = None;
        }
        self.x_m2 = self.x_m1;
        self.x_m1 = x;
        self.t_m1 = t_s;
        &self.out[..self.out_len]
    }

    /// Ends the stream: commits a pending peak. Returns the steps it completed.
    pub fn finish(&mut self) -> &[Step] {
        self.out_len = 0;
        if let Some((tp, _)) = self.pending.take() {
            self.commit(tp);
        }
        &self.out[..self.out_len]
    }

    /// `x > threshold_sd · σ` while walking (`σ > min_spread_m_s2`), σ = sqrt(EMA(x²)).
    fn above_threshold(&self, x: f64) -> bool {
        let sd = self.var.sqrt();
        x > self.p.threshold_sd * sd && sd > self.p.min_spread_m_s2
    }

    fn min_interval(&self) -> f64 {
        let p = &self.p;
        p.min_interval_s.max((p.interval_fraction * self.period_s).min(p.max_min_interval_s))
    }

    /// A peak that survived its window: a step candidate. An interval over
    /// `max_step_interval_s` within the bout gets one step at its midpoint first.
    fn commit(&mut self, tp: f64) {
        if let Some(last) = self.last_peak {
            let d = tp - last;
            if d > self.p.max_gap_s {
                self.confirmed = false;
                self.buf_len = 0;
                self.last_emitted = None;
            } else if d > self.p.max_step_interval_s {
                self.period_s += PERIOD_GAIN * (0.5 * d - self.period_s);
                self.candidate(last + 0.5 * d);
            } else {
                self.period_s += PERIOD_GAIN * (d - self.period_s);
            }
        }
        self.last_peak = Some(tp);
        self.candidate(tp);
    }

    /// A step of the bout: emitted when the bout is confirmed, buffered until it is.
    fn candidate(&mut self, t: f64) {
        if self.confirmed {
            self.emit(t, None);
            return;
        }
        if self.buf_len < self.buf.len() {
            self.buf[self.buf_len] = t;
            self.buf_len += 1;
        }
        if self.buf_len >= self.p.confirm_steps {
            for i in 0..self.buf_len {
                let next = if i + 1 < self.buf_len { Some(self.buf[i + 1]) } else { None };
                self.emit(self.buf[i], next);
            }
            self.buf_len = 0;
            self.confirmed = true;
        }
    }

    fn emit(&mut self, t: f64, next: Option<f64>) {
        let interval = match (self.last_emitted, next) {
            (Some(prev), _) => t - prev,
            (None, Some(n)) => n - t,
            (None, None) => self.period_s,
        };
        let freq_hz = if interval > 0.0 { 1.0 / interval } else { 1.0 / self.period_s };
        if self.out_len < self.out.len() {
            self.out[self.out_len] = Step { t_s: t, freq_hz };
            self.out_len += 1;
        }
        self.last_emitted = Some(t);
    }
}

/// `1 − exp(−x)` for x ≥ 0: a fifth-order Taylor polynomial below 0.3 (error < x⁶/720, under
/// 1.1e-6 relative), the exact value above. The one-pole coefficients of every sample, without
/// three `exp` calls per sample.
pub(crate) fn one_minus_exp_neg(x: f64) -> f64 {
    if x < 0.3 {
        const R3: f64 = 1.0 / 3.0;
        const R5: f64 = 1.0 / 5.0;
        x * (1.0 - x * 0.5 * (1.0 - x * R3 * (1.0 - x * 0.25 * (1.0 - x * R5))))
    } else {
        1.0 - (-x).exp()
    }
}

/// Runs the detector over a whole trace (`(t_s, acc)` samples) and returns its steps.
pub fn detect_steps(
    p: DetectorParams,
    samples: impl IntoIterator<Item = (f64, [f64; 3])>,
) -> Result<Vec<Step>, PdrError> {
    let mut d = StepDetector::new(p)?;
    let mut steps = Vec::new();
    for (t, a) in samples {
        steps.extend_from_slice(d.push(t, a));
    }
    steps.extend_from_slice(d.finish());
    Ok(steps)
}
