//! Noise parameters from an Allan deviation curve (IEEE Std 952 Annex C; MAGYQ paper §3.2).
//!
//! On a log-log plot, white rate noise of density N is the line σ = N/√τ (slope −½, N read at
//! τ = 1 s), a rate random walk of density K the line σ = K√(τ/3) (slope +½, K read at
//! τ = 3 s), and bias instability B the flat bottom σ_min = B·√(2 ln 2 / π) ≈ 0.664 B. N and K
//! are the weighted means, in log, of the values each point of their regime gives (σ√τ and
//! σ√(3/τ)), over the points whose local slope is within 0.2 of the line's and whose relative
//! uncertainty is at most [`MAX_REL_ERROR`], with weights 1/uncertainty².

use serde::Serialize;

use crate::streaming::AllanPoint;

/// Points with a larger relative uncertainty are not used by the fits.
pub const MAX_REL_ERROR: f64 = 0.25;

/// √(2 ln 2 / π): the flat bottom of the Allan deviation of bias instability, in units of B.
pub const FLICKER_FLOOR: f64 = 0.664_282_089_025_647_6;

/// The noise parameters read from one curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoiseFit {
    /// White-noise density N (unit·√s, e.g. rad/s/√Hz for a gyro), and the τ range of the
    /// points it was read from, s.
    pub white_noise: Option<(f64, [f64; 2])>,
    /// Random-walk density K (unit/√s, e.g. rad/s/√s), and the τ range of its points, s.
    pub random_walk: Option<(f64, [f64; 2])>,
    /// Bias instability B (unit), and the τ of the minimum, s.
    pub bias_instability: Option<(f64, f64)>,
}

/// Local log-log slope at each point (central differences, one-sided at the ends).
fn slopes(c: &[AllanPoint]) -> Vec<f64> {
    let n = c.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if a == b {
                return f64::NAN;
            }
            (c[b].adev / c[a].adev).ln() / (c[b].tau_s / c[a].tau_s).ln()
        })
        .collect()
}

/// The weighted log-mean of `value(point)` over the usable points of `range` whose slope is
/// within 0.2 of `target`, and their τ range.
fn regime(
    c: &[AllanPoint],
    s: &[f64],
    range: std::ops::Range<usize>,
    target: f64,
    value: impl Fn(&AllanPoint) -> f64,
) -> Option<(f64, [f64; 2])> {
    let (mut sw, mut swl, mut lo, mut hi) = (0.0, 0.0, f64::INFINITY, 0.0f64);
    for i in range {
        let p = &c[i];
        if p.rel_error > MAX_REL_ERROR || !s[i].is_finite() || (s[i] - target).abs() > 0.2 {
            continue;
        }
        let w = 1.0 / (p.rel_error * p.rel_error).max(1e-12);
        sw += w;
        swl += w * value(p).ln();
        lo = lo.min(p.tau_s);
        hi = hi.max(p.tau_s);
    }
    (sw > 0.0).then(|| ((swl / sw).exp(), [lo, hi]))
}

impl NoiseFit {
    /// Reads N, K and B from `curve` (ascending τ). A parameter whose regime the curve does
    /// not show (no usable point with a slope within 0.2 of its line's) is None.
    pub fn from_curve(curve: &[AllanPoint]) -> Self {
        let c: Vec<AllanPoint> = curve.iter().copied().filter(|p| p.adev.is_finite()).collect();
        if c.len() < 2 {
            return Self { white_noise: None, random_walk: None, bias_instability: None };
        }
        let s = slopes(&c);
        let usable: Vec<usize> =
            (0..c.len()).filter(|&i| c[i].rel_error <= MAX_REL_ERROR && c[i].adev > 0.0).collect();
        let min = usable.iter().copied().min_by(|&a, &b| c[a].adev.total_cmp(&c[b].adev));
        let left = 0..min.map_or(c.len(), |m| m + 1);
        let white_noise = regime(&c, &s, left, -0.5, |p| p.adev * p.tau_s.sqrt());
        let random_walk =
            min.and_then(|m| regime(&c, &s, m..c.len(), 0.5, |p| p.adev * (3.0 / p.tau_s).sqrt()));
        // a minimum at the curve's last usable point is no flat bottom
        let bias_instability = min
            .filter(|&m| Some(&m) != usable.last() && Some(&m) != usable.first())
            .map(|m| (c[m].adev / FLICKER_FLOOR, c[m].tau_s));
        Self { white_noise, random_walk, bias_instability }
    }
}
