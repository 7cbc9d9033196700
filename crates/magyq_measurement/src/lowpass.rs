//! Second-order Butterworth low-pass filter on N-vectors, for varying sample intervals.
//!
//! Cut-off f_c = √2 / (2π τ) (Laidig & Seel 2023, VQF §III: the filter's step response then
//! settles over about τ), i.e. ω_c = √2/τ and damping ζ = 1/√2:
//!
//! ```text
//! p̈ = ω_c² (u − p) − √2 ω_c ṗ,    output p
//! ```
//!
//! Each step is the exact transition of this continuous system over the step's Δt with the
//! mean u of the step's two readings held over it: with e = (p − u, ṗ), e ← Φ(Δt) e, where for ζ = 1/√2 the decay rate and
//! the damped frequency are both 1/τ:
//!
//! ```text
//! Φ(Δt) = exp(−Δt/τ) [[c + s, τ s], [−2s/τ, c − s]],   (s, c) = (sin, cos)(Δt/τ)
//! ```
//!
//! Unlike a biquad whose coefficients change with Δt (the bilinear form of the previous
//! version), this is stable for any sequence of steps: alternating 1 ns and 10 ms steps drove
//! the biquad's output to 10⁶ (found by the EKF invariant property test). During the first τ
//! after a (re)start the output is the running mean of the inputs, and the filter then starts
//! at steady state on that mean (as VQF initialises its filters), so one unrepresentative first
//! reading does not linger for several τ.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// The transition Φ(Δt) of the filter's error state (p − u, ṗ).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Transition {
    dt_s: f64,
    phi: [[f64; 2]; 2],
}

impl Transition {
    fn new(tau_s: f64, dt_s: f64) -> Self {
        let x = dt_s / tau_s;
        let e = (-x).exp();
        let (s, c) = if x.is_finite() { x.sin_cos() } else { (0.0, 0.0) };
        Self { dt_s, phi: [[e * (c + s), e * tau_s * s], [-e * 2.0 * s / tau_s, e * (c - s)]] }
    }
}

/// The filter on 3-vectors.
pub type Lowpass3 = Lowpass<3>;

/// Butterworth low-pass of time constant τ on an N-vector signal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lowpass<const N: usize> {
    tau_s: f64,
    transition: Option<Transition>,
    /// Output p and its rate ṗ (per second).
    p: SVector<f64, N>,
    v: SVector<f64, N>,
    /// The previous input.
    x_prev: SVector<f64, N>,
    out: Option<SVector<f64, N>>,
    /// Running sum, count and time of the warm-up mean; None once the filter runs.
    warmup: Option<(SVector<f64, N>, u32, f64)>,
}

impl<const N: usize> Lowpass<N> {
    /// A filter of time constant `tau_s` (> 0), empty until the first input.
    pub fn new(tau_s: f64) -> Self {
        Self {
            tau_s,
            transition: None,
            p: SVector::<f64, N>::zeros(),
            v: SVector::<f64, N>::zeros(),
            x_prev: SVector::<f64, N>::zeros(),
            out: None,
            warmup: None,
        }
    }

    /// Takes the memory of `saved` (a saved copy: same τ, else the reason).
    pub fn restore_from(&mut self, saved: &Self) -> Result<(), String> {
        if saved.tau_s != self.tau_s {
            return Err(format!(
                "low-pass τ {} s does not match the filter's {} s",
                saved.tau_s, self.tau_s
            ));
        }
        self.clone_from(saved);
        Ok(())
    }

    /// Time constant τ, s.
    pub fn tau_s(&self) -> f64 {
        self.tau_s
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.out = None;
    }

    /// The last output, if any input was given.
    pub fn value(&self) -> Option<SVector<f64, N>> {
        self.out
    }

    /// Filters one input `x` that follows the previous one after `dt_s` (> 0); the first input
    /// (or any after a non-positive `dt_s`) restarts the warm-up mean at `x`.
    pub fn push(&mut self, x: &SVector<f64, N>, dt_s: f64) -> SVector<f64, N> {
        if self.out.is_none() || !(dt_s > 0.0 && dt_s.is_finite()) {
            self.warmup = Some((*x, 1, 0.0));
            self.out = Some(*x);
            self.x_prev = *x;
            return *x;
        }
        if let Some((sum, n, t)) = self.warmup.as_mut() {
            *sum += x;
            *n += 1;
            *t += dt_s;
            let mean = *sum / f64::from(*n);
            if *t >= self.tau_s {
                // the filter starts at steady state on the mean
                (self.p, self.v, self.x_prev) = (mean, SVector::<f64, N>::zeros(), mean);
                self.warmup = None;
            }
            self.out = Some(mean);
            return mean;
        }
        let t = match self.transition {
            Some(t) if t.dt_s == dt_s => t,
            _ => {
                let t = Transition::new(self.tau_s, dt_s);
                self.transition = Some(t);
                t
            }
        };
        let [[a, b], [c, d]] = t.phi;
        // the input over the step: the mean of its two readings (trapezoidal hold)
        let u = (x + self.x_prev) * 0.5;
        self.x_prev = *x;
        let e = self.p - u;
        let v = self.v;
        self.p = u + e * a + v * b;
        self.v = e * c + v * d;
        self.out = Some(self.p);
        self.p
    }

    /// Adds `c` to every past input: the output moves by `c` (unit DC gain) and the filter
    /// continues as if the whole history had been offset.
    pub fn shift_history(&mut self, c: &SVector<f64, N>) {
        if let Some(out) = self.out.as_mut() {
            *out += c;
            self.p += c;
            self.x_prev += c;
            if let Some((sum, n, _)) = self.warmup.as_mut() {
                *sum += c * f64::from(*n);
            }
        }
    }

    /// Replaces every past input x by f(x) for a *linear* map f: the filter is linear, so
    /// its state (output, rate, previous input, warm-up sum) maps the same way.
    pub fn map_history(&mut self, f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>) {
        if let Some(out) = self.out.as_mut() {
            *out = f(out);
            self.p = f(&self.p);
            self.v = f(&self.v);
            self.x_prev = f(&self.x_prev);
            if let Some((sum, _, _)) = self.warmup.as_mut() {
                *sum = f(sum);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Vector3};

    use super::*;

    /// A history changed after the fact (shift or linear map) continues exactly as the
    /// filter fed the changed history from the start, in the warm-up and after it.
    #[test]
    fn shifted_and_mapped_histories_continue_as_if_fed_from_the_start() {
        let m = Matrix3::new(0.9, -0.2, 0.1, 0.3, 1.1, 0.0, -0.4, 0.05, 0.8);
        let c = Vector3::new(0.3, -1.0, 2.0);
        let input = |k: usize| {
            let t = k as f64 * 0.01;
            Vector3::new(t.sin(), (2.0 * t).cos(), 9.8 + 0.1 * (5.0 * t).sin())
        };
        for change_at in [10_usize, 400] {
            let (mut fed_shift, mut fed_map) = (Lowpass3::new(1.0), Lowpass3::new(1.0));
            let (mut late_shift, mut late_map) = (Lowpass3::new(1.0), Lowpass3::new(1.0));
            for k in 0..change_at {
                let dt = if k % 3 == 0 { 0.004 } else { 0.01 };
                fed_shift.push(&(input(k) + c), dt);
                fed_map.push(&(m * input(k)), dt);
                late_shift.push(&input(k), dt);
                late_map.push(&input(k), dt);
            }
            late_shift.shift_history(&c);
            late_map.map_history(|x| m * x);
            for k in change_at..change_at + 500 {
                let a = fed_shift.push(&input(k), 0.01);
                let b = late_shift.push(&input(k), 0.01);
                assert!((a - b).norm() < 1e-12, "shift at {change_at}, step {k}: {a} vs {b}");
                let a = fed_map.push(&input(k), 0.01);
                let b = late_map.push(&input(k), 0.01);
                assert!((a - b).norm() < 1e-12, "map at {change_at}, step {k}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn dc_gain_is_one_and_first_input_is_steady() {
        let mut f = Lowpass3::new(1.0);
        let x = Vector3::new(1.0, -2.0, 9.81);
        assert_eq!(f.push(&x, 0.01), x);
        for _ in 0..1000 {
            let y = f.push(&x, 0.01);
            assert!((y - x).norm() < 1e-9, "{y}");
        }
    }

    #[test]
    fn warm_up_is_the_running_mean_for_tau_then_the_filter_continues_from_it() {
        let mut f = Lowpass3::new(0.1);
        let a = Vector3::new(10.0, 0.0, 0.0);
        let b = Vector3::new(0.0, 0.0, 0.0);
        f.push(&a, 0.01);
        let y = f.push(&b, 0.01);
        assert!((y - Vector3::new(5.0, 0.0, 0.0)).norm() < 1e-12, "mean of two: {y}");
        // 11 inputs in all (t = 0.1 s): mean 10/11 in x, then the filter holds it at steady state
        for _ in 0..9 {
            f.push(&b, 0.01);
        }
        let m = 10.0 / 11.0;
        assert!((f.value().unwrap()[0] - m).abs() < 1e-12);
        let y = f.push(&Vector3::new(m, 0.0, 0.0), 0.01);
        assert!((y[0] - m).abs() < 1e-12, "steady on the mean: {y}");
    }

    #[test]
    fn step_settles_over_about_tau_and_rejects_fast_oscillation() {
        let dt = 1.0 / 285.0;
        let mut f = Lowpass3::new(3.0);
        f.push(&Vector3::zeros(), dt);
        let one = Vector3::new(1.0, 0.0, 0.0);
        let mut t = 0.0;
        let mut at_tau = 0.0;
        while t < 12.0 {
            let y = f.push(&one, dt);
            t += dt;
            if (t - 3.0).abs() < dt / 2.0 {
                at_tau = y[0];
            }
        }
        assert!(at_tau > 0.5 && at_tau < 1.0, "step response at τ: {at_tau}");
        assert!((f.value().unwrap()[0] - 1.0).abs() < 1e-3);
        // a 2 Hz oscillation of amplitude 1 (a gait) is attenuated below 1 %
        let mut g = Lowpass3::new(3.0);
        let mut peak: f64 = 0.0;
        for k in 0..(20.0 / dt) as usize {
            let s = (2.0 * std::f64::consts::PI * 2.0 * k as f64 * dt).sin();
            let y = g.push(&Vector3::new(s, 0.0, 0.0), dt);
            if k as f64 * dt > 10.0 {
                peak = peak.max(y[0].abs());
            }
        }
        assert!(peak < 0.01, "2 Hz residual {peak}");
    }

    /// Steps of 1 ns, 3 ms, 10 ms and 0.8 s in random order (jitter and gaps) with random inputs
    /// up to ±200 keep the output within the inputs' range (the impulse response's L1 norm is
    /// ≈ 1.04). The biquad with Δt-dependent coefficients carried the jump of a long step into
    /// the next short ones as a rate and left the range by orders of magnitude (10⁶ in the EKF
    /// invariant property test).
    #[test]
    fn random_steps_and_inputs_stay_bounded() {
        let mut f = Lowpass3::new(3.0);
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst: f64 = 0.0;
        for _ in 0..200_000 {
            let r = next();
            let dt = match r {
                r if r < 0.3 => 1e-9,
                r if r < 0.6 => 3e-3,
                r if r < 0.98 => 0.01,
                _ => 0.8,
            };
            let x = Vector3::new(400.0 * next() - 200.0, 400.0 * next() - 200.0, 9.81);
            let y = f.push(&x, dt);
            worst = worst.max(y[0].abs()).max(y[1].abs());
        }
        assert!(worst < 1.1 * 200.0, "{worst}");
    }

    #[test]
    fn varying_step_and_bad_dt_do_not_break_it() {
        let mut f = Lowpass3::new(0.5);
        let x = Vector3::new(0.0, 0.0, 1.0);
        f.push(&x, 0.01);
        for k in 0..500 {
            let dt = if k % 3 == 0 { 0.004 } else { 0.011 };
            let y = f.push(&x, dt);
            assert!((y - x).norm() < 1e-9);
        }
        let y = f.push(&Vector3::new(5.0, 0.0, 0.0), 0.0);
        assert_eq!(y, Vector3::new(5.0, 0.0, 0.0), "dt ≤ 0 restarts");
        let y = f.push(&x, 100.0);
        assert!(y.iter().all(|v| v.is_finite()), "dt far above τ stays finite");
    }
}
