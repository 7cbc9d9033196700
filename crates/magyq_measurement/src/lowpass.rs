//! Second-order Butterworth low-pass filter on 3-vectors, for varying sample intervals.
//!
//! Cut-off f_c = √2 / (2π τ) (Laidig & Seel 2023, VQF §III: the filter's step response then
//! settles over about τ). Discretised by the bilinear transform with pre-warping,
//! K = tan(π f_c Δt); the coefficients are recomputed when Δt changes. Direct form I (the
//! state is the last two inputs and outputs, so a change of coefficients keeps a constant
//! signal constant, which the transposed form II does not). During the first τ after a (re)start the output is the running mean of the
//! inputs, and the filter then starts at steady state on that mean (as VQF initialises its
//! filters), so one unrepresentative first reading does not linger for several τ.

use nalgebra::Vector3;

/// Biquad coefficients (b0, b1 = 2 b0, b2 = b0, a1, a2; a0 = 1).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coefficients {
    dt_s: f64,
    b0: f64,
    a1: f64,
    a2: f64,
}

impl Coefficients {
    fn new(tau_s: f64, dt_s: f64) -> Self {
        let fc_hz = std::f64::consts::SQRT_2 / (2.0 * std::f64::consts::PI * tau_s);
        // above Nyquist the pre-warped tangent diverges: clamp just below it
        let arg = (std::f64::consts::PI * fc_hz * dt_s).min(0.49 * std::f64::consts::PI);
        let k = arg.tan();
        let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
        Self {
            dt_s,
            b0: k * k * norm,
            a1: 2.0 * (k * k - 1.0) * norm,
            a2: (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm,
        }
    }
}

/// Butterworth low-pass of time constant τ on a 3-vector signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Lowpass3 {
    tau_s: f64,
    coeff: Option<Coefficients>,
    /// Previous inputs x_{k−1}, x_{k−2} and outputs y_{k−1}, y_{k−2}.
    x1: Vector3<f64>,
    x2: Vector3<f64>,
    y1: Vector3<f64>,
    y2: Vector3<f64>,
    out: Option<Vector3<f64>>,
    /// Running sum, count and time of the warm-up mean; None once the filter runs.
    warmup: Option<(Vector3<f64>, u32, f64)>,
}

impl Lowpass3 {
    /// A filter of time constant `tau_s` (> 0), empty until the first input.
    pub fn new(tau_s: f64) -> Self {
        Self {
            tau_s,
            coeff: None,
            x1: Vector3::zeros(),
            x2: Vector3::zeros(),
            y1: Vector3::zeros(),
            y2: Vector3::zeros(),
            out: None,
            warmup: None,
        }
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
    pub fn value(&self) -> Option<Vector3<f64>> {
        self.out
    }

    /// Filters one input `x` that follows the previous one after `dt_s` (> 0); the first input
    /// (or any after a non-positive `dt_s`) restarts the warm-up mean at `x`.
    pub fn push(&mut self, x: &Vector3<f64>, dt_s: f64) -> Vector3<f64> {
        if self.out.is_none() || !(dt_s > 0.0 && dt_s.is_finite()) {
            self.warmup = Some((*x, 1, 0.0));
            self.out = Some(*x);
            return *x;
        }
        if let Some((sum, n, t)) = self.warmup.as_mut() {
            *sum += x;
            *n += 1;
            *t += dt_s;
            let mean = *sum / f64::from(*n);
            if *t >= self.tau_s {
                // the filter starts at steady state on the mean
                (self.x1, self.x2, self.y1, self.y2) = (mean, mean, mean, mean);
                self.coeff = Some(Coefficients::new(self.tau_s, dt_s));
                self.warmup = None;
            }
            self.out = Some(mean);
            return mean;
        }
        let c = match self.coeff {
            Some(c) if c.dt_s == dt_s => c,
            _ => {
                let c = Coefficients::new(self.tau_s, dt_s);
                self.coeff = Some(c);
                c
            }
        };
        // y = b0 x + b1 x₁ + b2 x₂ − a1 y₁ − a2 y₂ with b1 = 2 b0, b2 = b0
        let y = (x + self.x1 * 2.0 + self.x2) * c.b0 - self.y1 * c.a1 - self.y2 * c.a2;
        (self.x2, self.x1) = (self.x1, *x);
        (self.y2, self.y1) = (self.y1, y);
        self.out = Some(y);
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
