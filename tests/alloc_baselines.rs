//! The baselines (marg_ekf, mekf, euler_dcm, quest) and mekf_robust make no heap allocation per
//! `Filter::step` once initialised, on a rotating simulated run where their corrections apply.
#![allow(unsafe_code)] // the counting global allocator (tests/support/counting_alloc.rs)
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::sim::{Motion, Sim};
use magyq::eval::FilterConfig;
use magyq::sensors::ImuSample;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[test]
fn baseline_steps_do_not_allocate() {
    magyq::link_all_parts();
    let sim = Sim {
        duration_s: 40.0,
        motion: Motion::Wobble { rest_s: 3.0, amplitude_rad_s: 0.4 },
        ..Sim::new()
    };
    let samples: Vec<ImuSample> = sim.run().into_iter().map(|(s, _)| s).collect();
    let (warmup, counted) = (1000, 2000);
    for name in ["marg_ekf.toml", "mekf.toml", "euler_dcm.toml", "quest.toml", "mekf_robust.toml"] {
        let text = std::fs::read_to_string(common::config(name)).unwrap();
        let mut f = FilterConfig::from_toml_str(&text, name).unwrap().build().unwrap();
        for s in &samples[..warmup] {
            f.step(s).unwrap();
        }
        assert!(f.summary().initialised_at.is_some(), "{name}: initialised in the warm-up");
        let window = &samples[warmup..warmup + counted];
        let n = allocations(|| {
            for s in window {
                assert!(f.step(s).unwrap().q_nav_from_body.is_some());
            }
        });
        assert_eq!(n, 0, "{name}: heap allocations in {counted} steps");
        // corrections did run in the counted window
        let c = f.summary().counters;
        let applied: u64 = c
            .iter()
            .filter(|(k, _)| {
                k.ends_with(".applied") || k.starts_with("quest.") && k.ends_with("updates")
            })
            .map(|(_, v)| *v)
            .sum();
        // mekf_robust updates at 10 Hz (and defers its covariance): fewer, but some
        let least = if name == "mekf_robust.toml" { 100 } else { 1000 };
        assert!(applied > least, "{name}: {c:?}");
        // the counter does see allocations (summary() builds strings)
        assert!(allocations(|| drop(f.summary())) > 0);
    }
}
