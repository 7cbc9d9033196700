//! The MAGYQ pipeline (configs/magyq.toml) makes no heap allocation per `Filter::step` once
//! initialised, with all four updates (MARU, AGU, QSF-mag, QSF-acc) applied at every epoch,
//! for stacked and for sequential updates.
#![allow(unsafe_code)] // the counting global allocator (tests/support/counting_alloc.rs)
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

mod common;

use std::sync::atomic::Ordering;

use common::sim::Sim;
use magyq::eval::FilterConfig;
use magyq::filters::Filter;
use magyq::sensors::ImuSample;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCS, TRACKED};

const UPDATES: [&str; 4] = ["maru", "agu", "qsf_magnetic", "qsf_acceleration"];
/// Samples run before counting (initialisation, detector windows, warm-up).
const WARMUP: usize = 1500;
/// Counted steps.
const COUNTED: usize = 2000;

/// configs/magyq.toml with `stack_updates` set as given in `[filter]`.
fn magyq_with(stack: bool) -> Box<dyn Filter> {
    magyq::link_all_parts();
    let text = std::fs::read_to_string(common::config("magyq.toml")).unwrap();
    let others: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("stack_updates"))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = others.replacen(
        "kind = \"ekf\"\n",
        &format!("kind = \"ekf\"\nstack_updates = {stack}\n"),
        1,
    );
    assert!(text.contains(&format!("stack_updates = {stack}")));
    FilterConfig::from_toml_str(&text, "magyq.toml").unwrap().build().unwrap()
}

/// `update.<i>.<name>.<what>` counter of the summary.
fn counter(f: &dyn Filter, name: &str, what: &str) -> u64 {
    let suffix = format!(".{name}.{what}");
    let c = f.summary().counters;
    c.iter().find(|(k, _)| k.ends_with(&suffix)).map(|(_, v)| *v).unwrap_or_else(|| {
        panic!("no counter *{suffix} in {c:?}");
    })
}

fn check(stack: bool, samples: &[ImuSample]) {
    let mut f = magyq_with(stack);
    for s in &samples[..WARMUP] {
        f.step(s).unwrap();
    }
    let init = f.summary().initialised_at.expect("initialised during warm-up");
    assert!(init < 200, "initialised late, at {init}");
    let before: Vec<u64> = UPDATES.iter().map(|u| counter(f.as_ref(), u, "applied")).collect();

    let window = &samples[WARMUP..WARMUP + COUNTED];
    TRACKED.with(|t| t.set(true));
    let a0 = ALLOCS.load(Ordering::SeqCst);
    for s in window {
        let est = f.step(s).unwrap();
        assert!(est.q_nav_from_body.is_some());
    }
    let allocs = ALLOCS.load(Ordering::SeqCst) - a0;
    TRACKED.with(|t| t.set(false));
    assert_eq!(allocs, 0, "stack_updates = {stack}: heap allocations in {COUNTED} steps");

    for (u, b) in UPDATES.iter().zip(before) {
        let applied = counter(f.as_ref(), u, "applied") - b;
        assert_eq!(applied, COUNTED as u64, "stack_updates = {stack}: {u} applied {applied} times");
        assert_eq!(counter(f.as_ref(), u, "refused"), 0, "{u}");
    }
    // The counter sees allocations at all: summary() builds strings.
    TRACKED.with(|t| t.set(true));
    let a0 = ALLOCS.load(Ordering::SeqCst);
    drop(f.summary());
    assert!(ALLOCS.load(Ordering::SeqCst) > a0);
    TRACKED.with(|t| t.set(false));
}

#[test]
fn magyq_steps_do_not_allocate_stacked_or_sequential() {
    let mut sim = Sim::new();
    sim.duration_s = 40.0;
    let samples: Vec<ImuSample> = sim.run().into_iter().map(|(s, _)| s).collect();
    assert!(samples.len() >= WARMUP + COUNTED);
    check(true, &samples);
    check(false, &samples);
}
