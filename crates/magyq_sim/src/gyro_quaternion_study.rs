//! Reproduction of paper §3.3.2: a simulated static gyro (white noise + random walk, Table 2)
//! turned into gyroscope quaternions q_yg (Eq 19); spectral slopes of the rate and of q_yg; the
//! Eq 20 model q̃ = I_q + b_qω + n_qω with parameters identified by Allan deviation from q_yg;
//! two-sample Kolmogorov–Smirnov tests between q_yg and q̃ (Eq 25, centred and normalised).

use magyq_geometry::gyro_quaternion;
use magyq_sensors::allan::{allan_curve, fit_white_and_random_walk};
use nalgebra::Vector3;

use crate::rng::{Normal, Stream};
use crate::sensor::{ErrorModel, SensorErrors};
use crate::stats::{
    KsResult, ks_two_sample, log_bins, slope_db_per_decade, standardise, welch_psd,
};

/// Inputs of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyParams {
    /// Number of samples (paper: 100 000).
    pub samples: usize,
    /// Sampling rate, Hz (paper: 100).
    pub rate_hz: f64,
    /// Gyro white noise density per axis, rad/s/√Hz.
    pub white_rad_s_sqrt_hz: [f64; 3],
    /// Gyro bias random-walk density per axis, rad/s/√s.
    pub random_walk_rad_s_sqrt_s: [f64; 3],
    /// Seed.
    pub seed: u64,
    /// Welch segment length (power of two).
    pub welch_segment: usize,
    /// KS risk α (paper: 5 %).
    pub alpha: f64,
}

impl StudyParams {
    /// Paper Table 2 in the degree reading (math §4), 100 000 samples at 100 Hz.
    pub fn table2_degree_reading(seed: u64) -> Self {
        let d = std::f64::consts::PI / 180.0;
        Self {
            samples: 100_000,
            rate_hz: 100.0,
            white_rad_s_sqrt_hz: [0.00413 * d, 0.00445 * d, 0.00442 * d],
            random_walk_rad_s_sqrt_s: [0.00158 * d, 0.00142 * d, 0.00157 * d],
            seed,
            welch_segment: 65_536,
            alpha: 0.05,
        }
    }
}

/// Fitted PSD slopes of one signal, dB/decade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slopes {
    /// From the third Welch bin to a third of the white/random-walk crossover frequency.
    pub low_db_per_decade: f64,
    /// Above ten times the crossover.
    pub high_db_per_decade: f64,
}

/// Results of the study. Index 0 of the quaternion arrays is the scalar q1.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyReport {
    /// Crossover frequency f_c = K/(2πN) of the rate (mean of the axes), Hz.
    pub crossover_hz: f64,
    /// Slopes of the three rate axes.
    pub rate_slopes: [Slopes; 3],
    /// Slopes of the four q_yg components.
    pub quat_slopes: [Slopes; 4],
    /// Slopes of the three rate axes' PSDs pooled (each normalised by its white floor).
    pub rate_pooled: Slopes,
    /// Slopes of q_yg components 2–4 pooled the same way.
    pub quat_pooled: Slopes,
    /// Allan-identified white density of each q_yg component (per √Hz).
    pub quat_white: [f64; 4],
    /// Allan-identified random-walk density of each q_yg component (per √s).
    pub quat_random_walk: [f64; 4],
    /// The first-order prediction (Eq 24) for components 2–4: (Ts/2)·N and (Ts/2)·K.
    pub predicted_white: [f64; 3],
    /// See `predicted_white`.
    pub predicted_random_walk: [f64; 3],
    /// KS of q_yg against q̃ on the centred, normalised values, components 1–4 (paper Eq 25).
    pub ks_values: [Option<KsResult>; 4],
    /// KS of the same on the first differences (independent increments), components 1–4.
    pub ks_increments: [Option<KsResult>; 4],
}

/// Simulates the static gyro of `p` and runs the whole study.
pub fn run_study(p: &StudyParams) -> StudyReport {
    let ts = 1.0 / p.rate_hz;
    let model = ErrorModel {
        white_noise_density: p.white_rad_s_sqrt_hz,
        random_walk_density: p.random_walk_rad_s_sqrt_s,
        bias_instability_std: [0.0; 3],
        bias_instability_tau_s: [100.0; 3],
        gauss_markov_std: [0.0; 3],
        gauss_markov_tau_s: [100.0; 3],
        turn_on_bias_std: [0.0; 3],
        bias: [0.0; 3],
    };
    let mut gyro = SensorErrors::new(&model, p.rate_hz, p.seed, crate::rng::Stream::Gyro);
    let rates: Vec<Vector3<f64>> = (0..p.samples).map(|_| gyro.next_error()).collect();
    let axis = |i: usize| rates.iter().map(|r| r[i]).collect::<Vec<f64>>();
    let quats: Vec<[f64; 4]> = rates
        .iter()
        .map(|r| {
            let q = gyro_quaternion(r, ts);
            [q[0], q[1], q[2], q[3]]
        })
        .collect();
    let comp = |i: usize| quats.iter().map(|q| q[i]).collect::<Vec<f64>>();
    let n_mean = p.white_rad_s_sqrt_hz.iter().sum::<f64>() / 3.0;
    let k_mean = p.random_walk_rad_s_sqrt_s.iter().sum::<f64>() / 3.0;
    let f_c = k_mean / (2.0 * std::f64::consts::PI * n_mean);
    let slopes = |x: &[Vec<f64>]| spectral_slopes(x, p, f_c);
    let rate_slopes = [0, 1, 2].map(|i| slopes(&[axis(i)]));
    let quat_slopes = [0, 1, 2, 3].map(|i| slopes(&[comp(i)]));
    let rate_pooled = slopes(&[axis(0), axis(1), axis(2)]);
    let quat_pooled = slopes(&[comp(1), comp(2), comp(3)]);
    let fits =
        [0, 1, 2, 3].map(|i| fit_white_and_random_walk(&allan_curve(&comp(i), p.rate_hz, 5)));
    // Eq 20 model: q̃_i = I_q,i + b_i + n_i, random walk b and white n, own stream
    let mut g = Normal::new(p.seed, Stream::Analysis);
    let mut model_q = vec![[0.0f64; 4]; p.samples];
    for (i, (white, walk)) in fits.iter().enumerate() {
        let identity = if i == 0 { 1.0 } else { 0.0 };
        let mut b = 0.0;
        for row in model_q.iter_mut() {
            row[i] = identity + b + white * p.rate_hz.sqrt() * g.normal();
            b += walk * ts.sqrt() * g.normal();
        }
    }
    let model_comp = |i: usize| model_q.iter().map(|q| q[i]).collect::<Vec<f64>>();
    let diff = |x: &[f64]| x.windows(2).map(|w| w[1] - w[0]).collect::<Vec<f64>>();
    let ks = |a: &[f64], b: &[f64]| ks_two_sample(&standardise(a), &standardise(b), p.alpha);
    StudyReport {
        crossover_hz: f_c,
        rate_slopes,
        quat_slopes,
        rate_pooled,
        quat_pooled,
        quat_white: fits.map(|f| f.0),
        quat_random_walk: fits.map(|f| f.1),
        predicted_white: p.white_rad_s_sqrt_hz.map(|n| 0.5 * ts * n),
        predicted_random_walk: p.random_walk_rad_s_sqrt_s.map(|k| 0.5 * ts * k),
        ks_values: [0, 1, 2, 3].map(|i| ks(&comp(i), &model_comp(i))),
        ks_increments: [0, 1, 2, 3].map(|i| ks(&diff(&comp(i)), &diff(&model_comp(i)))),
    }
}

/// First Welch bin of the low band: bins 1–2 carry the window's leakage of the segment mean.
const LOW_START_BINS: f64 = 3.0;

/// Low- and high-band slopes of the Welch PSD of the signals `xs` around the crossover `f_c`;
/// several signals are pooled by averaging their PSDs, each divided by its mean high-band level.
fn spectral_slopes(xs: &[Vec<f64>], p: &StudyParams, f_c: f64) -> Slopes {
    let nan = Slopes { low_db_per_decade: f64::NAN, high_db_per_decade: f64::NAN };
    let len = xs.iter().map(Vec::len).min().unwrap_or(0);
    let seg = p.welch_segment.min(len.next_power_of_two() / 2).max(2);
    let mut pooled: Option<(Vec<f64>, Vec<f64>)> = None;
    for x in xs {
        let Some(psd) = welch_psd(x, p.rate_hz, seg) else {
            return nan;
        };
        let floor: Vec<f64> = psd
            .freq_hz
            .iter()
            .zip(&psd.psd)
            .filter(|(f, _)| **f >= 10.0 * f_c)
            .map(|(_, v)| *v)
            .collect();
        let level = floor.iter().sum::<f64>() / floor.len().max(1) as f64;
        let level = if level > 0.0 { level } else { 1.0 };
        match &mut pooled {
            None => pooled = Some((psd.freq_hz, psd.psd.iter().map(|v| v / level).collect())),
            Some((_, acc)) => acc.iter_mut().zip(&psd.psd).for_each(|(a, v)| *a += v / level),
        }
    }
    let Some((freq, psd)) = pooled else {
        return nan;
    };
    let df = p.rate_hz / seg as f64;
    let low = log_bins(&freq, &psd, LOW_START_BINS * df, f_c / 3.0, 10);
    let high = log_bins(&freq, &psd, 10.0 * f_c, p.rate_hz / 2.0, 10);
    Slopes {
        low_db_per_decade: slope_db_per_decade(&low).unwrap_or(f64::NAN),
        high_db_per_decade: slope_db_per_decade(&high).unwrap_or(f64::NAN),
    }
}
