//! The simulator's bias instability against the Allan fit (issue 19: B recovered within 15 %):
//! white noise N, bias instability B and a small rate random walk K (which ends the floor, as
//! on a real sensor) of a gyro simulated by `magyq_sim` (B: the bank of four Gauss–Markov
//! processes), read back by `magyq_allan`'s streaming deviation and `NoiseFit`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_allan::{NoiseFit, StreamingAllan};
use magyq_sim::rng::Stream;
use magyq_sim::sensor::{ErrorModelSpec, Quantity, SensorErrors};
use magyq_spec::KeyPath;

/// √(2 ln 2 / π): the flicker floor in units of B.
const FLOOR: f64 = 0.664_282;

#[test]
fn bias_instability_gives_a_flat_floor_at_0_664_b_and_b_back() {
    let (n_density, b, centre_s, rate_hz) = (1e-3, 1e-3, 5.0, 10.0);
    let spec = ErrorModelSpec {
        white_noise_density: [n_density; 3],
        random_walk_density: [4e-5; 3],
        bias_instability: [b; 3],
        bias_instability_tau_s: [centre_s; 3],
        ..ErrorModelSpec::default()
    };
    let model = spec.resolve(Quantity::AngularRate, &KeyPath::new("gyro")).unwrap();
    for seed in [1, 2] {
        let mut errors = SensorErrors::new(&model, rate_hz, seed, Stream::Gyro);
        let mut allan: Vec<StreamingAllan> =
            (0..3).map(|_| StreamingAllan::new(1.0 / rate_hz, 40_000, 10)).collect();
        for _ in 0..400_000 {
            let e = errors.next_error();
            for (k, a) in allan.iter_mut().enumerate() {
                a.push(e[k]);
            }
        }
        for (k, a) in allan.iter().enumerate() {
            let curve = a.curve();
            // the floor: flat at 0.664 B from 3 T to 20 T (white noise adds ≤ 7 % at 3 T, the
            // random walk ≤ 6 % at 20 T)
            for p in
                curve.iter().filter(|p| p.tau_s >= 3.0 * centre_s && p.tau_s <= 20.0 * centre_s)
            {
                let rel = p.adev / (FLOOR * b) - 1.0;
                assert!(
                    rel.abs() < 0.15,
                    "seed {seed} axis {k}: σ({}) = {:e}, {rel:+.3}",
                    p.tau_s,
                    p.adev
                );
            }
            let fit = NoiseFit::from_curve(&curve);
            let (b_fit, at) = fit.bias_instability.expect("a floor");
            assert!((b_fit / b - 1.0).abs() < 0.15, "seed {seed} axis {k}: B {b_fit:e} at {at} s");
            let (n_fit, _) = fit.white_noise.expect("white noise");
            // N's 5 % is checked on white noise alone (crates/magyq_allan/tests/allan.rs); here
            // the floor adds in quadrature near τ = 1 s (+5 % measured)
            assert!((n_fit / n_density - 1.0).abs() < 0.1, "seed {seed} axis {k}: N {n_fit:e}");
            eprintln!(
                "seed {seed} axis {k}: B {:+.3} at {at:.0} s, N {:+.3}",
                b_fit / b - 1.0,
                n_fit / n_density - 1.0
            );
        }
    }
}
