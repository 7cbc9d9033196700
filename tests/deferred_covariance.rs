//! `[filter] defer_covariance`: the covariance propagated only when an update applies gives
//! the estimates of a propagation at every sample (shipped `mekf_robust`, BROAD fixtures), and
//! a process model that cannot accumulate its transition is refused at the key.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

mod common;

use magyq::eval::FilterConfig;
use magyq::eval::run_filter;
use magyq::geometry::{Quat, angle_between};

fn estimates(toml: &str, trial: &str) -> Vec<Option<Quat>> {
    magyq::link_all_parts();
    let cfg = FilterConfig::from_toml_str(toml, "test").unwrap_or_else(|e| panic!("{e}"));
    let mut filter = cfg.build().unwrap_or_else(|e| panic!("{e}"));
    let source = magyq::io::open_input(&common::data(&format!("broad/{trial}.csv.gz"))).unwrap();
    let mut out = Vec::new();
    run_filter(filter.as_mut(), source, |_, e, _| {
        out.push(e.q_nav_from_body);
        Ok(())
    })
    .unwrap();
    out
}

#[test]
fn deferred_covariance_gives_the_estimates_of_a_propagation_at_every_sample() {
    let shipped = std::fs::read_to_string(common::config("mekf_robust.toml")).unwrap();
    assert!(shipped.contains("\ndefer_covariance = true"), "the preset defers its covariance");
    let every = shipped.replace("\ndefer_covariance = true", "\ndefer_covariance = false");
    for trial in ["15_undisturbed_fast_translation_A", "29_disturbed_stationary_magnet_B"] {
        let (a, b) = (estimates(&shipped, trial), estimates(&every, trial));
        assert_eq!(a.len(), b.len());
        let mut worst = 0.0f64;
        for (qa, qb) in a.iter().zip(&b) {
            match (qa, qb) {
                (Some(qa), Some(qb)) => worst = worst.max(angle_between(qa, qb).to_degrees()),
                (None, None) => {}
                _ => panic!("{trial}: initialised at different samples"),
            }
        }
        assert!(worst < 0.01, "{trial}: estimates differ by up to {worst}°");
    }
}

#[test]
fn a_process_model_without_an_accumulator_is_refused_at_the_key() {
    magyq::link_all_parts();
    let text = std::fs::read_to_string(common::config("magyq.toml")).unwrap();
    let text = text.replacen("[filter]\n", "[filter]\ndefer_covariance = true\n", 1);
    let cfg = FilterConfig::from_toml_str(&text, "magyq.toml").unwrap();
    let err = cfg.build().err().expect("refused").to_string();
    assert!(err.contains("filter.defer_covariance"), "{err}");
    assert!(err.contains("cannot defer"), "{err}");
}
