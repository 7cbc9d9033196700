//! The streaming Allan deviation against the direct formula, and the noise parameters
//! recovered from signals of known white noise N and random walk K (seeded, deterministic).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_allan::{NoiseFit, StreamingAllan, reference::overlapping_adev};

/// Seeded standard normal samples (Box–Muller on a 64-bit LCG).
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn curve_of(y: &[f64], tau0: f64, m_max: usize) -> Vec<magyq_allan::AllanPoint> {
    let mut a = StreamingAllan::new(tau0, m_max, 10);
    for &v in y {
        a.push(v);
    }
    a.curve()
}

#[test]
fn the_streamed_curve_equals_the_direct_formula() {
    let mut g = Normal(11);
    let mut bias = 0.3;
    let y: Vec<f64> = (0..3000)
        .map(|_| {
            bias += 1e-3 * g.next();
            bias + 0.05 * g.next()
        })
        .collect();
    let mut a = StreamingAllan::new(0.01, 1400, 8);
    for &v in &y {
        a.push(v);
    }
    let direct = overlapping_adev(&y, 0.01, a.cluster_sizes());
    let curve = a.curve();
    assert!(curve.len() >= 20);
    for p in &curve {
        let i = a.cluster_sizes().iter().position(|&m| m == p.m).unwrap();
        let want = direct[i].expect("direct value");
        assert!((p.adev - want).abs() <= 1e-9 * want, "m {}: {} vs {want}", p.m, p.adev);
        assert_eq!(p.terms, (y.len() - 2 * p.m + 1) as u64);
    }
    // cluster sizes past N/2 have no value in either
    let beyond = overlapping_adev(&y, 0.01, &[1501]);
    assert_eq!(beyond, vec![None]);
}

#[test]
fn white_noise_density_is_recovered_within_five_percent() {
    let (tau0, n_density): (f64, f64) = (0.01, 4.0e-3); // 100 Hz, rad/s/√Hz
    let mut g = Normal(5);
    let y: Vec<f64> = (0..400_000).map(|_| n_density / tau0.sqrt() * g.next()).collect();
    let fit = NoiseFit::from_curve(&curve_of(&y, tau0, 40_000));
    let (n, tau) = fit.white_noise.expect("white noise found");
    assert!((n / n_density - 1.0).abs() < 0.05, "N = {n} against {n_density} (τ {tau:?} s)");
    assert!(fit.random_walk.is_none(), "{fit:?}");
}

/// A rate random walk K on white noise N, 5.6 h at 100 Hz (the paper's static records are
/// hours long), streamed; three seeds.
#[test]
fn random_walk_density_is_recovered_within_fifteen_percent() {
    let (tau0, n_density, k_density): (f64, f64, f64) = (0.01, 1.0e-3, 1.0e-3);
    for seed in [9, 10, 11] {
        let mut g = Normal(seed);
        let mut a = StreamingAllan::new(tau0, 200_000, 10);
        let mut b = 0.0;
        for _ in 0..2_000_000 {
            b += k_density * tau0.sqrt() * g.next();
            a.push(b + n_density / tau0.sqrt() * g.next());
        }
        let fit = NoiseFit::from_curve(&a.curve());
        let (n, _) = fit.white_noise.expect("white noise found");
        let (k, tau) = fit.random_walk.expect("random walk found");
        assert!((n / n_density - 1.0).abs() < 0.05, "seed {seed}: N = {n} against {n_density}");
        assert!(
            (k / k_density - 1.0).abs() < 0.15,
            "seed {seed}: K = {k} against {k_density} (τ {tau:?} s)"
        );
        // the minimum between the two lines is reported as the flat bottom
        let (b_inst, tau_b) = fit.bias_instability.expect("a minimum");
        assert!(b_inst > 0.0 && tau_b > 0.3 && tau_b < 10.0, "seed {seed}: {fit:?}");
    }
}

#[test]
fn memory_is_bounded_by_the_largest_cluster_not_the_record() {
    let mut a = StreamingAllan::new(0.01, 100, 10);
    let mut g = Normal(3);
    for _ in 0..200_000 {
        a.push(g.next());
    }
    assert_eq!(a.samples(), 200_000);
    let c = a.curve();
    assert_eq!(c.last().map(|p| p.m), Some(100));
    // white noise at unit per-sample variance: σ(τ) = √(τ₀/τ)·1
    for p in &c {
        let want = (0.01 / p.tau_s).sqrt();
        assert!((p.adev / want - 1.0).abs() < 0.1, "τ {}: {} vs {want}", p.tau_s, p.adev);
    }
}
