//! [`StreamingAllan`]: the overlapping Allan deviation accumulated one sample at a time.

use serde::Serialize;

use crate::grid::cluster_sizes;

/// One point of the curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AllanPoint {
    /// Averaging time τ = m τ₀, s.
    pub tau_s: f64,
    /// Cluster size m (samples).
    pub m: usize,
    /// Allan deviation σ(τ), in the signal's unit.
    pub adev: f64,
    /// Terms of the overlapping sum, N − 2m + 1.
    pub terms: u64,
    /// Relative 1-σ uncertainty of σ(τ) from the number of independent clusters K = N / m:
    /// 1 / √(2 (K − 1)) (IEEE Std 952, Eq. C.7, the non-overlapping count; conservative).
    pub rel_error: f64,
}

/// Overlapping Allan variance of a rate series at the cluster sizes of a log grid, streamed:
/// θ_j is kept in a ring of 2 m_max + 1 values, and each new θ adds one term to every m it
/// completes. Memory O(m_max), time O(grid) per sample.
///
/// The first sample's value is subtracted from every sample (σ is invariant to a constant
/// offset) so that θ stays small on long records with a bias.
#[derive(Debug, Clone)]
pub struct StreamingAllan {
    tau0_s: f64,
    ms: Vec<usize>,
    sums: Vec<f64>,
    terms: Vec<u64>,
    ring: Vec<f64>,
    /// θ values pushed so far (θ_0 = 0 included).
    count: u64,
    theta: f64,
    offset: Option<f64>,
}

impl StreamingAllan {
    /// Curve for samples τ₀ apart, cluster sizes up to `m_max`, `per_decade` points per decade.
    pub fn new(tau0_s: f64, m_max: usize, per_decade: usize) -> Self {
        let ms = cluster_sizes(m_max.max(1), per_decade.max(1));
        let len = 2 * ms.last().copied().unwrap_or(1) + 1;
        let mut ring = vec![0.0; len];
        ring[0] = 0.0;
        Self {
            tau0_s,
            sums: vec![0.0; ms.len()],
            terms: vec![0; ms.len()],
            ms,
            ring,
            count: 1,
            theta: 0.0,
            offset: None,
        }
    }

    /// The cluster sizes of the grid.
    pub fn cluster_sizes(&self) -> &[usize] {
        &self.ms
    }

    /// Samples pushed.
    pub fn samples(&self) -> u64 {
        self.count - 1
    }

    fn at(&self, j: u64) -> f64 {
        self.ring[(j % self.ring.len() as u64) as usize]
    }

    /// Adds one rate sample (a non-finite value is the caller's to count and skip: it would
    /// poison every later term).
    pub fn push(&mut self, y: f64) {
        let y0 = *self.offset.get_or_insert(y);
        self.theta += (y - y0) * self.tau0_s;
        let j = self.count;
        let len = self.ring.len() as u64;
        self.ring[(j % len) as usize] = self.theta;
        self.count += 1;
        for (k, &m) in self.ms.iter().enumerate() {
            let m = m as u64;
            if j < 2 * m {
                break;
            }
            let d = self.theta - 2.0 * self.at(j - m) + self.at(j - 2 * m);
            self.sums[k] += d * d;
            self.terms[k] += 1;
        }
    }

    /// The curve at every cluster size with at least one term.
    pub fn curve(&self) -> Vec<AllanPoint> {
        let n = self.samples() as f64;
        self.ms
            .iter()
            .zip(self.sums.iter().zip(&self.terms))
            .filter(|(_, (_, t))| **t > 0)
            .map(|(&m, (&s, &t))| {
                let tau = m as f64 * self.tau0_s;
                let clusters = n / m as f64;
                AllanPoint {
                    tau_s: tau,
                    m,
                    adev: (s / (2.0 * tau * tau * t as f64)).sqrt(),
                    terms: t,
                    rel_error: if clusters > 1.0 {
                        1.0 / (2.0 * (clusters - 1.0)).sqrt()
                    } else {
                        f64::INFINITY
                    },
                }
            })
            .collect()
    }
}
