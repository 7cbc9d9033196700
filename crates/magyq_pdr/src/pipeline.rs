//! Detection + step length + heading + track, sample by sample, without allocation.

use crate::track::{Misalignment, Track, rotate, wrap_pi};
use crate::{PdrConfig, PdrError, StepDetector, StepLengthParams};

/// One step of the track (a row of `steps.csv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdrStep {
    /// Step time, s.
    pub t_s: f64,
    /// Step frequency, Hz.
    pub freq_hz: f64,
    /// Step length (Eq 47), m.
    pub length_m: f64,
    /// Walking heading at the step (device yaw + misalignment + offset), rad; NaN without attitude.
    pub heading_rad: f64,
    /// Position after the step, north, m (NaN without attitude).
    pub north_m: f64,
    /// Position after the step, east, m (NaN without attitude).
    pub east_m: f64,
}

/// Heading history: the steps are emitted up to a few seconds after their peak (window and
/// bout confirmation), so the heading at the step epoch is looked up here.
const HISTORY: usize = 2048;

/// The streaming PDR: push accelerometer samples with the attitude at that sample (if any).
#[derive(Debug, Clone)]
pub struct Pdr {
    detector: StepDetector,
    length: StepLengthParams,
    misalignment: Option<Misalignment>,
    offset_rad: f64,
    track: Track,
    hist_t: Box<[f64]>,
    hist_yaw_sin: Box<[f64]>,
    hist_yaw_cos: Box<[f64]>,
    hist_len: usize,
    hist_head: usize,
    out: [PdrStep; crate::detector::MAX_STEPS_PER_PUSH],
    out_len: usize,
    any_attitude: bool,
}

impl Pdr {
    /// A PDR pipeline from a checked config.
    pub fn new(cfg: &PdrConfig) -> Result<Self, PdrError> {
        cfg.validate()?;
        Ok(Self {
            detector: StepDetector::new(cfg.detector)?,
            length: cfg.step_length,
            misalignment: cfg
                .heading
                .misalignment
                .then(|| Misalignment::new(cfg.heading.misalignment_tau_s)),
            offset_rad: cfg.heading.offset_rad,
            track: Track::new(cfg.track.north_m, cfg.track.east_m),
            hist_t: vec![f64::NAN; HISTORY].into_boxed_slice(),
            hist_yaw_sin: vec![f64::NAN; HISTORY].into_boxed_slice(),
            hist_yaw_cos: vec![f64::NAN; HISTORY].into_boxed_slice(),
            hist_len: 0,
            hist_head: 0,
            out: [PdrStep {
                t_s: 0.0,
                freq_hz: 0.0,
                length_m: 0.0,
                heading_rad: f64::NAN,
                north_m: f64::NAN,
                east_m: f64::NAN,
            }; crate::detector::MAX_STEPS_PER_PUSH],
            out_len: 0,
            any_attitude: false,
        })
    }

    /// The track so far.
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The detector (counters, walking state).
    pub fn detector(&self) -> &StepDetector {
        &self.detector
    }

    /// One sample: specific force in body axes (m/s²) and, if known, `q_nav_from_body`
    /// (`[w, x, y, z]`, NED navigation frame). Returns the steps completed by this sample.
    pub fn push(&mut self, t_s: f64, acc_body: [f64; 3], q: Option<[f64; 4]>) -> &[PdrStep] {
        if let Some(q) = q.filter(|q| q.iter().all(|v| v.is_finite())) {
            self.any_attitude = true;
            // yaw as (sin, cos) direction: atan2 only when a step asks for it
            let [w, x, y, z] = q;
            let (num, den) = (2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
            if let Some(m) = &mut self.misalignment {
                // |num|, |den| ≤ 2 for a unit quaternion: no overflow guard (hypot) needed
                let r2 = num * num + den * den;
                if r2 > 0.0 {
                    let k = 1.0 / r2.sqrt();
                    let a = rotate(q, acc_body);
                    m.push_sin_cos(t_s, [a[0], a[1]], num * k, den * k);
                }
            }
            self.remember(t_s, num, den);
        }
        let steps = self.detector.push(t_s, acc_body);
        if steps.is_empty() {
            // the usual sample: nothing to copy
            self.out_len = 0;
            return &self.out[..0];
        }
        let (buf, n) = copy_steps(steps);
        self.take_steps(&buf[..n])
    }

    /// Ends the stream (a pending peak becomes a step).
    pub fn finish(&mut self) -> &[PdrStep] {
        let (buf, n) = copy_steps(self.detector.finish());
        self.take_steps(&buf[..n])
    }

    fn take_steps(&mut self, steps: &[crate::Step]) -> &[PdrStep] {
        self.out_len = 0;
        for s in steps {
            let length_m = self.length.length_m(s.freq_hz);
            let heading = if self.any_attitude { self.heading_at(s.t_s) } else { f64::NAN };
            self.track.step(length_m, heading);
            let (north_m, east_m) = if heading.is_finite() {
                (self.track.north_m, self.track.east_m)
            } else {
                (f64::NAN, f64::NAN)
            };
            if self.out_len < self.out.len() {
                self.out[self.out_len] = PdrStep {
                    t_s: s.t_s,
                    freq_hz: s.freq_hz,
                    length_m,
                    heading_rad: heading,
                    north_m,
                    east_m,
                };
                self.out_len += 1;
            }
        }
        &self.out[..self.out_len]
    }

    fn remember(&mut self, t: f64, yaw_sin: f64, yaw_cos: f64) {
        self.hist_t[self.hist_head] = t;
        self.hist_yaw_sin[self.hist_head] = yaw_sin;
        self.hist_yaw_cos[self.hist_head] = yaw_cos;
        self.hist_head = (self.hist_head + 1) % HISTORY;
        self.hist_len = (self.hist_len + 1).min(HISTORY);
    }

    /// The walking heading at the latest sample with time ≤ t (the oldest one if t is older
    /// than the history): device yaw then, plus the current misalignment and the offset.
    fn heading_at(&self, t: f64) -> f64 {
        let mut best = None;
        for k in 1..=self.hist_len {
            let i = (self.hist_head + HISTORY - k) % HISTORY;
            best = Some(i);
            if self.hist_t[i] <= t {
                break;
            }
        }
        let Some(i) = best else { return f64::NAN };
        let yaw = self.hist_yaw_sin[i].atan2(self.hist_yaw_cos[i]);
        let alpha = self.misalignment.as_ref().map_or(0.0, Misalignment::alpha);
        wrap_pi(yaw + alpha + self.offset_rad)
    }
}

fn copy_steps(
    steps: &[crate::Step],
) -> ([crate::Step; crate::detector::MAX_STEPS_PER_PUSH], usize) {
    let mut buf = [crate::Step { t_s: 0.0, freq_hz: 0.0 }; crate::detector::MAX_STEPS_PER_PUSH];
    let n = steps.len().min(buf.len());
    buf[..n].copy_from_slice(&steps[..n]);
    (buf, n)
}
