//! ns per sample of the full MAGYQ pipeline (`Filter::step`), stacked and sequential updates.
//!
//! (a) simulated static data where MARU, AGU, QSF-mag and QSF-acc all apply at every epoch;
//! (b) the BROAD fixture 01_undisturbed_slow_rotation_A (records pre-loaded into memory), with
//! GyInt on the same data for reference. Each criterion iteration is one sample: the filter is
//! rebuilt and run through initialisation and warm-up outside the timed region, then a fixed
//! slice of `SLICE` steady-state samples is timed (chained as often as criterion asks for).
#![allow(clippy::expect_used)] // bench harness: a failed step should abort loudly

#[path = "../tests/common/sim.rs"]
#[allow(dead_code)]
mod sim;

#[path = "common/steady.rs"]
mod steady;

use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use magyq::eval::FilterConfig;
use magyq::filters::Filter;
use magyq::sensors::ImuSample;

/// Timed samples per rebuilt filter.
const SLICE: usize = 5000;

fn root(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// configs/<name> with `stack_updates` set in `[filter]` (None: the file as shipped).
fn config_text(name: &str, stack: Option<bool>) -> String {
    let text = std::fs::read_to_string(root(&format!("configs/{name}"))).expect("config");
    let Some(stack) = stack else { return text };
    let without: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("stack_updates"))
        .map(|l| format!("{l}\n"))
        .collect();
    let with = without.replacen(
        "kind = \"ekf\"\n",
        &format!("kind = \"ekf\"\nstack_updates = {stack}\n"),
        1,
    );
    assert_ne!(with, without, "configs/{name}: no `kind = \"ekf\"` line");
    with
}

fn build(text: &str) -> Box<dyn Filter> {
    magyq::link_all_parts();
    FilterConfig::from_toml_str(text, "bench").expect("parse").build().expect("build")
}

/// A rebuildable run: config text, samples, and where the timed slice starts.
struct Case {
    text: String,
    samples: Vec<ImuSample>,
    start: usize,
}

impl Case {
    /// `warmup` samples after initialisation are run before the timed slice.
    fn new(text: String, samples: Vec<ImuSample>, warmup: usize) -> Self {
        let mut f = build(&text);
        let mut init = None;
        for (k, s) in samples.iter().enumerate() {
            f.step(s).expect("step");
            if f.summary().initialised_at.is_some() {
                init = Some(k);
                break;
            }
        }
        let start = init.expect("filter initialises") + 1 + warmup;
        assert!(start + SLICE <= samples.len(), "not enough samples");
        Self { text, samples, start }
    }

    /// A filter run up to the start of the timed slice.
    fn warmed(&self) -> Box<dyn Filter> {
        let mut f = build(&self.text);
        for s in &self.samples[..self.start] {
            f.step(s).expect("step");
        }
        f
    }

    /// Time of `iters` steady-state steps, rebuilding the filter every `SLICE` steps.
    fn time(&self, iters: u64) -> Duration {
        steady::time_steady(iters, &self.samples[self.start..self.start + SLICE], || self.warmed())
    }

    /// How often each update counter grew over the timed slice.
    fn counted_in_slice(&self) -> Vec<(String, u64)> {
        let mut f = self.warmed();
        let before = f.summary().counters;
        for s in &self.samples[self.start..self.start + SLICE] {
            f.step(s).expect("step");
        }
        let after = f.summary().counters;
        after.into_iter().zip(before).map(|((k, a), (_, b))| (k, a - b)).collect()
    }
}

fn static_samples() -> Vec<ImuSample> {
    let mut s = sim::Sim::new();
    s.duration_s = 90.0;
    s.run().into_iter().map(|(x, _)| x).collect()
}

fn broad_samples() -> Vec<ImuSample> {
    let path = root("tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz");
    let src = magyq::io::open_input(&path).expect("open fixture");
    src.map(|r| r.expect("record").sample).collect()
}

/// Epochs of the timed slice at which `update` was applied.
fn applied_in_slice(counts: &[(String, u64)], update: &str) -> u64 {
    counts.iter().find(|(k, _)| k.ends_with(&format!(".{update}.applied"))).map_or(0, |(_, v)| *v)
}

fn bench_magyq(c: &mut Criterion) {
    let stat = static_samples();
    let broad = broad_samples();
    let mut g = c.benchmark_group("magyq_step");
    g.sample_size(30).measurement_time(Duration::from_secs(6)).warm_up_time(Duration::from_secs(1));
    for (label, stack) in [("stacked", true), ("sequential", false)] {
        let case = Case::new(config_text("magyq.toml", Some(stack)), stat.clone(), 2000);
        let counts = case.counted_in_slice();
        for u in ["maru", "agu", "qsf_magnetic", "qsf_acceleration"] {
            let n = applied_in_slice(&counts, u);
            assert_eq!(n, SLICE as u64, "{label}: {u} applied at {n} of {SLICE} epochs");
        }
        g.bench_function(format!("static_all_four/{label}"), |b| b.iter_custom(|n| case.time(n)));
    }
    for (label, stack) in [("stacked", true), ("sequential", false)] {
        let case = Case::new(config_text("magyq.toml", Some(stack)), broad.clone(), 1000);
        g.bench_function(format!("broad01/{label}"), |b| b.iter_custom(|n| case.time(n)));
    }
    let case = Case::new(config_text("gyint.toml", None), broad.clone(), 1000);
    g.bench_function("broad01/gyint", |b| b.iter_custom(|n| case.time(n)));
    g.finish();
}

criterion_group!(benches, bench_magyq);
criterion_main!(benches);
