//! [`SensorErrors`]: the time series of one sensor's errors, sample by sample, seeded.

use nalgebra::Vector3;

use super::spec::{ErrorModel, FLICKER_BANK_TAUS};
use crate::rng::{Normal, Stream};

/// One discretised first-order Gauss–Markov process per axis:
/// x_{k+1} = φ x_k + σ √(1 − φ²) w_k with φ = e^{−Ts/T} (exact; stationary start).
#[derive(Debug, Clone)]
struct GaussMarkov {
    phi: [f64; 3],
    drive: [f64; 3],
    x: [f64; 3],
}

impl GaussMarkov {
    fn new(std: [f64; 3], tau_s: [f64; 3], dt_s: f64, rng: &mut Normal) -> Self {
        let phi = tau_s.map(|t| (-dt_s / t).exp());
        let drive = std::array::from_fn(|i| std[i] * (1.0 - phi[i] * phi[i]).sqrt());
        let x = std.map(|s| s * rng.normal());
        Self { phi, drive, x }
    }

    fn advance(&mut self, rng: &mut Normal) {
        for i in 0..3 {
            self.x[i] = self.phi[i] * self.x[i] + self.drive[i] * rng.normal();
        }
    }
}

/// Error generator of one three-axis sensor: constant + random walk + bias instability (a bank
/// of four Gauss–Markov processes) + a Gauss–Markov bias + white noise, drawn from its own
/// random stream (the bank's last three processes from a stream of their own).
///
/// Every sample draws the same number of deviates whatever the parameters, so switching one
/// term off leaves the realisation of the others unchanged.
#[derive(Debug, Clone)]
pub struct SensorErrors {
    rng: Normal,
    constant: [f64; 3],
    white_sd: [f64; 3],
    walk_sd: [f64; 3],
    walk: [f64; 3],
    instability: [GaussMarkov; 4],
    flicker_rng: Normal,
    markov: GaussMarkov,
}

impl SensorErrors {
    /// A generator for `model` at `rate_hz` on `stream` of `seed`.
    pub fn new(model: &ErrorModel, rate_hz: f64, seed: u64, stream: Stream) -> Self {
        let dt = 1.0 / rate_hz;
        let mut rng = Normal::new(seed, stream);
        let constant =
            std::array::from_fn(|i| model.bias[i] + model.turn_on_bias_std[i] * rng.normal());
        let mut flicker_rng = Normal::secondary(seed, stream);
        let instability = std::array::from_fn(|j| {
            let tau = model.bias_instability_tau_s.map(|t| t * FLICKER_BANK_TAUS[j]);
            let r = if j == 0 { &mut rng } else { &mut flicker_rng };
            GaussMarkov::new(model.bias_instability_std, tau, dt, r)
        });
        let markov =
            GaussMarkov::new(model.gauss_markov_std, model.gauss_markov_tau_s, dt, &mut rng);
        Self {
            rng,
            constant,
            white_sd: model.white_noise_density.map(|n| n * rate_hz.sqrt()),
            walk_sd: model.random_walk_density.map(|k| k * dt.sqrt()),
            walk: [0.0; 3],
            instability,
            flicker_rng,
            markov,
        }
    }

    /// The slowly varying bias at the current sample (everything but the white noise).
    pub fn bias(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            let flicker: f64 = self.instability.iter().map(|g| g.x[i]).sum();
            self.constant[i] + self.walk[i] + flicker + self.markov.x[i]
        })
    }

    /// The total error of the current sample; then advances to the next sample.
    pub fn next_error(&mut self) -> Vector3<f64> {
        let bias = self.bias();
        let white = Vector3::from_fn(|i, _| self.white_sd[i] * self.rng.normal());
        for i in 0..3 {
            self.walk[i] += self.walk_sd[i] * self.rng.normal();
        }
        let (first, rest) = self.instability.split_at_mut(1);
        first[0].advance(&mut self.rng);
        for g in rest {
            g.advance(&mut self.flicker_rng);
        }
        self.markov.advance(&mut self.rng);
        bias + white
    }
}
