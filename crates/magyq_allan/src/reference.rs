//! The direct overlapping Allan deviation of a whole series: the oracle of
//! [`crate::StreamingAllan`] (same formula, no streaming).

/// σ(m τ₀) for each cluster size in `ms` from the rate samples `y` (None where the series is
/// shorter than 2m + 1 values of θ, i.e. N < 2m).
pub fn overlapping_adev(y: &[f64], tau0_s: f64, ms: &[usize]) -> Vec<Option<f64>> {
    let n = y.len();
    let mut theta = Vec::with_capacity(n + 1);
    theta.push(0.0);
    let y0 = y.first().copied().unwrap_or(0.0);
    for v in y {
        let last = theta.last().copied().unwrap_or(0.0);
        theta.push(last + (v - y0) * tau0_s);
    }
    ms.iter()
        .map(|&m| {
            if m == 0 || n < 2 * m {
                return None;
            }
            let terms = n - 2 * m + 1;
            let sum: f64 = (0..terms)
                .map(|j| {
                    let d = theta[j + 2 * m] - 2.0 * theta[j + m] + theta[j];
                    d * d
                })
                .sum();
            let tau = m as f64 * tau0_s;
            Some((sum / (2.0 * tau * tau * terms as f64)).sqrt())
        })
        .collect()
}
