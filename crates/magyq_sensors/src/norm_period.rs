//! The period state machine of the quasi-static field test on a norm (paper §5, Eqs 33–34).

use magyq_spec::{KeyPath, SpecError, compact};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Largest window a spec may size (`window_s · max_rate_hz`), samples (≈ 40 MB per ring).
pub const MAX_WINDOW_SAMPLES: f64 = 1_000_000.0;

/// The ring size for `window_s` at up to `max_rate_hz` (both already checked positive); too
/// large a product is an error at `path.max_rate_hz` naming both keys, not an allocation.
pub fn window_capacity(
    path: &KeyPath,
    window_s: f64,
    max_rate_hz: f64,
) -> Result<usize, SpecError> {
    let ring = (window_s * max_rate_hz).ceil() + 2.0;
    if ring.is_finite() && ring <= MAX_WINDOW_SAMPLES {
        return Ok(ring as usize);
    }
    Err(SpecError::new(
        path.key("max_rate_hz"),
        format!(
            "window_s · max_rate_hz = {} s · {} Hz needs a buffer of {ring:e} samples, more \
             than the limit {MAX_WINDOW_SAMPLES:e}; lower max_rate_hz or window_s",
            compact(window_s),
            compact(max_rate_hz)
        ),
    ))
}

/// What happened to the period at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeriodEvent {
    /// No period is open.
    Outside,
    /// The samples of the last `window_s` passed both tests: a period opened at this sample.
    Opened,
    /// The sample passed both tests and extends the open period.
    Inside,
    /// The sample failed a test: the period closed (this sample is outside).
    Closed,
}

impl PeriodEvent {
    /// True for `Opened` and `Inside`.
    pub fn in_period(self) -> bool {
        matches!(self, Self::Opened | Self::Inside)
    }
}

#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct Entry {
    t_s: f64,
    norm: f64,
    payload: Vector3<f64>,
}

/// Quasi-static test on the norm ‖field‖ with the period logic of math §7.
///
/// Outside a period the samples of the last `window_s` seconds (N_first) are kept in a ring
/// buffer, each with a 3-vector payload (the caller's nav-frame field vector). When they all
/// pass Eq 33 (RMS deviation about their mean < γ1) and Eq 34 (each deviation < γ2), a period
/// opens with ξ_ref = their mean norm and the mean payload as reference vector. Inside, each new
/// norm is added to the running sum of Eq 33 and tested with Eq 34; a failure closes the period.
/// Time-based, so it works at any and at varying sample rates. No allocation after construction.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NormPeriod {
    window_s: f64,
    gamma1: f64,
    gamma2: f64,
    ring: Vec<Entry>,
    head: usize,
    len: usize,
    open: bool,
    #[serde(with = "magyq_state::float")]
    xi_ref: f64,
    reference: Vector3<f64>,
    sum_sq_dev: f64,
    n_in_period: usize,
}

impl NormPeriod {
    /// A detector with window N_first = `window_s` seconds, thresholds γ1 (Eq 33) and γ2
    /// (Eq 34) in the unit of the norm, and room for `max_window_samples` samples in the window
    /// (if the rate is higher, the window is judged on the newest `max_window_samples`).
    pub fn new(window_s: f64, max_window_samples: usize, gamma1: f64, gamma2: f64) -> Self {
        Self {
            window_s,
            gamma1,
            gamma2,
            ring: vec![Entry::default(); max_window_samples.max(2)],
            head: 0,
            len: 0,
            open: false,
            xi_ref: f64::NAN,
            reference: Vector3::zeros(),
            sum_sq_dev: 0.0,
            n_in_period: 0,
        }
    }

    /// Reference norm ξ_ref of the open period.
    pub fn reference_norm(&self) -> Option<f64> {
        self.open.then_some(self.xi_ref)
    }

    /// Mean payload of the window that opened the current period (the reference vector).
    pub fn reference_vector(&self) -> Option<Vector3<f64>> {
        self.open.then_some(self.reference)
    }

    /// Samples in the open period (0 when none is open).
    pub fn period_len(&self) -> usize {
        if self.open { self.n_in_period } else { 0 }
    }

    /// True while a period is open.
    pub fn is_open(&self) -> bool {
        self.open
    }

    /// Takes the memory of `saved` (a saved copy of this detector: same window, thresholds
    /// and ring size, else the reason it does not fit).
    pub fn restore_from(&mut self, saved: &NormPeriod) -> Result<(), String> {
        let config = |p: &NormPeriod| (p.window_s, p.gamma1, p.gamma2, p.ring.len());
        if config(saved) != config(self) {
            return Err(format!(
                "norm period (window_s, γ1, γ2, ring) {:?} does not match the filter's {:?}",
                config(saved),
                config(self)
            ));
        }
        if saved.len > saved.ring.len() || saved.head >= saved.ring.len() {
            return Err("norm period ring indices out of range".into());
        }
        self.clone_from(saved);
        Ok(())
    }

    /// Forgets everything.
    pub fn reset(&mut self) {
        self.len = 0;
        self.head = 0;
        self.open = false;
        self.xi_ref = f64::NAN;
        self.sum_sq_dev = 0.0;
        self.n_in_period = 0;
    }

    /// Tests the next sample (time `t_s`, field norm, payload vector). A non-finite norm closes
    /// any period and empties the window.
    pub fn push(&mut self, t_s: f64, norm: f64, payload: &Vector3<f64>) -> PeriodEvent {
        if !norm.is_finite() || !t_s.is_finite() {
            let was_open = self.open;
            self.reset();
            return if was_open { PeriodEvent::Closed } else { PeriodEvent::Outside };
        }
        let entry = Entry { t_s, norm, payload: *payload };
        if self.open {
            if self.try_extend(t_s, norm) {
                return PeriodEvent::Inside;
            }
            self.reset();
            self.push_ring(entry);
            return PeriodEvent::Closed;
        }
        self.push_ring(entry);
        if !self.window_full(t_s) {
            return PeriodEvent::Outside;
        }
        let mut mean = 0.0;
        let mut mean_payload = Vector3::zeros();
        for e in self.entries() {
            mean += e.norm;
            mean_payload += e.payload;
        }
        mean /= self.len as f64;
        mean_payload /= self.len as f64;
        let mut sum_sq = 0.0;
        for e in self.entries() {
            let dev = e.norm - mean;
            if dev.abs() >= self.gamma2 {
                return PeriodEvent::Outside;
            }
            sum_sq += dev * dev;
        }
        if (sum_sq / self.len as f64).sqrt() >= self.gamma1 {
            return PeriodEvent::Outside;
        }
        self.open = true;
        self.xi_ref = mean;
        self.reference = mean_payload;
        self.sum_sq_dev = sum_sq;
        self.n_in_period = self.len;
        PeriodEvent::Opened
    }

    /// The `Inside` case of [`NormPeriod::push`], which needs no payload: a sample that extends
    /// the open period (Eq 34 on its deviation from ξ_ref, Eq 33 on the running sum) is added
    /// and true returned; for any other sample (no open period, non-finite, or one that closes
    /// the period) nothing changes and false is returned: `push` decides it.
    pub fn try_extend(&mut self, t_s: f64, norm: f64) -> bool {
        if !(self.open && norm.is_finite() && t_s.is_finite()) {
            return false;
        }
        let dev = norm - self.xi_ref;
        let sum = self.sum_sq_dev + dev * dev;
        let n = self.n_in_period + 1;
        if (sum / n as f64).sqrt() < self.gamma1 && dev.abs() < self.gamma2 {
            self.sum_sq_dev = sum;
            self.n_in_period = n;
            return true;
        }
        false
    }

    fn entries(&self) -> impl Iterator<Item = &Entry> {
        let cap = self.ring.len();
        (0..self.len).map(move |k| &self.ring[(self.head + cap - self.len + k) % cap])
    }

    fn oldest(&self, k: usize) -> Option<&Entry> {
        let cap = self.ring.len();
        (k < self.len).then(|| &self.ring[(self.head + cap - self.len + k) % cap])
    }

    fn push_ring(&mut self, e: Entry) {
        let cap = self.ring.len();
        self.ring[self.head] = e;
        self.head = (self.head + 1) % cap;
        self.len = (self.len + 1).min(cap);
        // keep the smallest set of newest samples that still spans window_s
        while self.len >= 2 {
            match self.oldest(1) {
                Some(second) if e.t_s - second.t_s >= self.window_s => self.len -= 1,
                _ => break,
            }
        }
    }

    fn window_full(&self, t_now: f64) -> bool {
        if self.len == self.ring.len() {
            return true;
        }
        self.len >= 2 && self.oldest(0).is_some_and(|o| t_now - o.t_s >= self.window_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn z() -> Vector3<f64> {
        Vector3::zeros()
    }

    #[test]
    fn opens_after_the_window_and_closes_on_a_jump() {
        // 10 Hz, 0.4 s window: samples at 0.0..0.4 → opens at the 5th sample
        let mut d = NormPeriod::new(0.4, 100, 0.1, 0.3);
        for i in 0..4 {
            assert_eq!(d.push(i as f64 * 0.1, 9.8 + 0.01 * i as f64, &z()), PeriodEvent::Outside);
        }
        assert_eq!(d.push(0.4, 9.8, &Vector3::new(0.0, 0.0, 5.0)), PeriodEvent::Opened);
        let xi = d.reference_norm().unwrap_or(f64::NAN);
        assert!((xi - 9.812).abs() < 1e-12, "{xi}");
        assert_eq!(d.reference_vector(), Some(Vector3::new(0.0, 0.0, 1.0)));
        assert_eq!(d.push(0.5, 9.83, &z()), PeriodEvent::Inside);
        assert_eq!(d.period_len(), 6);
        assert_eq!(d.push(0.6, 10.5, &z()), PeriodEvent::Closed);
        assert_eq!(d.reference_norm(), None);
        for i in 7..10 {
            assert_eq!(d.push(i as f64 * 0.1, 10.5, &z()), PeriodEvent::Outside);
        }
        assert_eq!(d.push(1.0, 10.5, &z()), PeriodEvent::Opened);
    }

    #[test]
    fn global_test_eq33_closes_a_drift_that_eq34_alone_allows() {
        let mut d = NormPeriod::new(0.2, 10, 0.05, 0.2);
        for i in 0..3 {
            d.push(i as f64 * 0.1, 1.0, &z());
        }
        assert!(d.is_open());
        let mut closed_at = None;
        for i in 3..100 {
            if d.push(i as f64 * 0.1, 1.1, &z()) == PeriodEvent::Closed {
                closed_at = Some(i);
                break;
            }
        }
        // each deviation is 0.1 < γ2 = 0.2; the RMS of Eq 33 crosses γ1 = 0.05 at once
        assert_eq!(closed_at, Some(3));
    }

    #[test]
    fn works_when_the_rate_exceeds_the_ring() {
        let mut d = NormPeriod::new(1.0, 4, 0.1, 0.1);
        let ev: Vec<_> = (0..4).map(|i| d.push(i as f64 * 0.01, 1.0, &z())).collect();
        assert_eq!(ev[3], PeriodEvent::Opened);
    }

    #[test]
    fn non_finite_norm_resets() {
        let mut d = NormPeriod::new(0.1, 10, 1.0, 1.0);
        d.push(0.0, 1.0, &z());
        assert_eq!(d.push(0.1, 1.0, &z()), PeriodEvent::Opened);
        assert_eq!(d.push(0.2, f64::NAN, &z()), PeriodEvent::Closed);
        assert_eq!(d.push(0.3, 1.0, &z()), PeriodEvent::Outside);
    }
}
