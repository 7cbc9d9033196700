//! Synthetic accelerometer walks with a known number of steps.
#![allow(dead_code)]

/// A small seeded generator (SplitMix64) for noise.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Approximately normal (sum of 12 uniforms).
    pub fn normal(&mut self) -> f64 {
        (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
    }
}

/// How the synthetic walk looks.
#[derive(Clone, Copy)]
pub struct Walk {
    /// Standing still before and after, s.
    pub rest_s: f64,
    /// Number of steps.
    pub steps: usize,
    /// Step frequency at the start and at the end (linear change), Hz.
    pub freq_hz: (f64, f64),
    /// Peak vertical acceleration of a step, m/s².
    pub amplitude: f64,
    /// Every second step's amplitude factor (a pocket sees one leg more than the other).
    pub alternate: f64,
    /// A secondary peak (toe-off) this fraction of the step after each heel strike, with this
    /// relative amplitude (0 = none).
    pub secondary: (f64, f64),
    /// Noise standard deviation per axis, m/s².
    pub noise: f64,
    /// Nominal sampling rate, Hz, and relative jitter of the sampling interval.
    pub rate_hz: f64,
    pub jitter: f64,
    pub seed: u64,
}

impl Default for Walk {
    fn default() -> Self {
        Self {
            rest_s: 3.0,
            steps: 100,
            freq_hz: (1.8, 1.8),
            amplitude: 3.0,
            alternate: 1.0,
            secondary: (0.0, 0.0),
            noise: 0.3,
            rate_hz: 100.0,
            jitter: 0.0,
            seed: 1,
        }
    }
}

/// Step times of a walk (the heel strikes).
pub fn step_times(w: &Walk) -> Vec<f64> {
    let mut t = w.rest_s;
    let mut out = Vec::with_capacity(w.steps);
    for k in 0..w.steps {
        out.push(t);
        let u = if w.steps > 1 { k as f64 / (w.steps - 1) as f64 } else { 0.0 };
        t += 1.0 / (w.freq_hz.0 + u * (w.freq_hz.1 - w.freq_hz.0));
    }
    out
}

/// Samples `(t, acc)` of the walk: gravity on a tilted body z axis plus a smooth pulse per step
/// (a raised-cosine of 40 % of the step period) and noise.
pub fn samples(w: &Walk) -> Vec<(f64, [f64; 3])> {
    let times = step_times(w);
    let end = times.last().copied().unwrap_or(w.rest_s) + 1.0 + w.rest_s;
    let mut rng = Rng::new(w.seed);
    let mut out = Vec::new();
    let mut t = 0.0;
    let g: [f64; 3] = [0.0, 3.0, 9.33]; // |g| ≈ 9.80, tilted
    let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    while t < end {
        let mut v = 0.0;
        for (k, &ts) in times.iter().enumerate() {
            let period = if k + 1 < times.len() { times[k + 1] - ts } else { 1.0 / w.freq_hz.1 };
            let width = 0.4 * period;
            let amp = w.amplitude * if k % 2 == 1 { w.alternate } else { 1.0 };
            v += amp * pulse(t - ts, width);
            if w.secondary.1 > 0.0 {
                v += amp * w.secondary.1 * pulse(t - ts - w.secondary.0 * period, width * 0.6);
            }
            if ts > t + 2.0 {
                break;
            }
        }
        let a = [
            g[0] + rng.normal() * w.noise,
            g[1] / gn * v + g[1] + rng.normal() * w.noise,
            g[2] / gn * v + g[2] + rng.normal() * w.noise,
        ];
        out.push((t, a));
        let dt = 1.0 / w.rate_hz * (1.0 + w.jitter * (2.0 * rng.uniform() - 1.0));
        t += dt;
    }
    out
}

fn pulse(x: f64, width: f64) -> f64 {
    if x.abs() >= width { 0.0 } else { 0.5 * (1.0 + (std::f64::consts::PI * x / width).cos()) }
}
