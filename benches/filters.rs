//! ns per sample of `Filter::step` for every shipped config (`configs/*.toml`, discovered from the
//! directory), all on the same samples of the BROAD fixture 01_undisturbed_slow_rotation_A.
//!
//! The records are pre-loaded into memory. Each criterion iteration is one sample: the filter is
//! rebuilt and run over `[0, TIMED_START)` outside the timed region (initialisation and warm-up),
//! then the fixed movement-phase slice `[TIMED_START, TIMED_START + SLICE)` is timed, chained as
//! often as criterion asks for.
#![allow(clippy::expect_used)] // bench harness: a failed build or step should abort loudly

#[path = "common/steady.rs"]
mod steady;

use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use magyq::eval::FilterConfig;
use magyq::filters::Filter;
use magyq::sensors::ImuSample;

/// First timed sample: 52.5 s into the trial, inside its movement phase (samples 9656–45662),
/// long after every shipped filter has initialised.
const TIMED_START: usize = 15_000;
/// Timed samples per rebuilt filter (70 s of slow rotations at 285.7 Hz).
const SLICE: usize = 20_000;

fn root(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Every `configs/*.toml` (not the subfolders), sorted, as (file stem, text).
fn shipped_configs() -> Vec<(String, String)> {
    let dir = root("configs");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("configs/ readable")
        .map(|e| e.expect("configs/ entry").path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no configs in {}", dir.display());
    paths
        .iter()
        .map(|p| {
            let stem = p.file_stem().and_then(|s| s.to_str()).expect("UTF-8 file name");
            (stem.to_owned(), std::fs::read_to_string(p).expect("config readable"))
        })
        .collect()
}

fn fixture_samples(path: &Path) -> Vec<ImuSample> {
    let source = magyq::io::open_input(path).expect("open fixture");
    source.map(|r| r.expect("fixture record").sample).collect()
}

/// One config on the shared samples.
struct Case<'a> {
    name: String,
    text: String,
    samples: &'a [ImuSample],
}

impl<'a> Case<'a> {
    /// Checks that the filter initialises before the timed slice and estimates throughout it.
    fn new(name: String, text: String, samples: &'a [ImuSample]) -> Self {
        assert!(TIMED_START + SLICE <= samples.len(), "fixture too short");
        let case = Self { name, text, samples };
        let mut f = case.warmed();
        assert!(
            f.summary().initialised_at.is_some(),
            "{}: not initialised by the slice",
            case.name
        );
        for s in case.timed() {
            let e = f.step(s).expect("step");
            assert!(e.q_nav_from_body.is_some(), "{}: no estimate at {}", case.name, s.t_ns);
        }
        case
    }

    fn timed(&self) -> &'a [ImuSample] {
        &self.samples[TIMED_START..TIMED_START + SLICE]
    }

    /// A fresh filter stepped up to the start of the timed slice.
    fn warmed(&self) -> Box<dyn Filter> {
        let cfg = FilterConfig::from_toml_str(&self.text, &self.name).expect("config parses");
        let mut f = cfg.build().expect("config builds");
        for s in &self.samples[..TIMED_START] {
            f.step(s).expect("step");
        }
        f
    }

    /// Time of `iters` steady-state steps, rebuilding the filter every `SLICE` steps.
    fn time(&self, iters: u64) -> Duration {
        steady::time_steady(iters, self.timed(), || self.warmed())
    }
}

fn bench_filters(c: &mut Criterion) {
    magyq::link_all_parts();
    let samples = fixture_samples(&root("tests/data/broad/01_undisturbed_slow_rotation_A.csv.gz"));
    let mut g = c.benchmark_group("filters_step");
    g.sample_size(20).measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
    for (name, text) in shipped_configs() {
        let case = Case::new(name, text, &samples);
        g.bench_function(case.name.as_str(), |b| b.iter_custom(|n| case.time(n)));
    }
    g.finish();
}

criterion_group!(benches, bench_filters);
criterion_main!(benches);
