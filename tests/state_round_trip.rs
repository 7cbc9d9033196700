//! `Filter::state` / `Filter::restore` resume a run exactly, for every shipped config: run N
//! samples, save the state, write it as JSON and read it back, restore it into a fresh filter
//! of the same config, and continue both filters: every estimate, diagnostic and the summary
//! are bit-identical to the uninterrupted run, and so is the state at the end. On the bundled
//! BROAD trial as recorded, and on a multi-rate version of it with a time gap (lagged
//! magnetometer chains, the gap guard's restart).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

mod common;

use std::collections::BTreeSet;

use magyq::eval::compare::ConfigEntry;
use magyq::filters::{Filter, FilterState, RunSummary};
use magyq::sensors::ImuSample;

/// The trial the runs use (magnetic disturbances: heading_magnetic's candidate fields).
const TRIAL: &str = "29_disturbed_stationary_magnet_B";

/// Every shipped filter config: the embedded list and the tyrex presets.
fn shipped() -> Vec<(String, ConfigEntry)> {
    magyq::link_all_parts();
    let mut all: Vec<(String, ConfigEntry)> = Vec::new();
    let lists = [magyq::cli::shipped::shipped_configs(), magyq::cli::shipped::tyrex_configs()];
    for entry in lists.into_iter().flat_map(|l| l.unwrap()) {
        if !all.iter().any(|(s, _)| *s == entry.source) {
            all.push((entry.source.clone(), entry));
        }
    }
    all
}

fn trial_samples() -> Vec<ImuSample> {
    let source = magyq::io::open_input(&common::data(&format!("broad/{TRIAL}.csv.gz"))).unwrap();
    source.map(|r| r.unwrap().sample).collect()
}

/// The trial with the magnetometer at a quarter of the rate, the accelerometer missing on
/// every seventh sample, and a 2 s gap (past `time_gaps.max_s`) at 60 % of the samples.
fn multirate_with_gap(samples: &[ImuSample]) -> Vec<ImuSample> {
    let gap_at = samples.len() * 3 / 5;
    samples
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut s = *s;
            if i % 4 != 0 {
                s.mag_b_ut = None;
            }
            if i % 7 == 3 {
                s.acc_b = None;
            }
            if i >= gap_at {
                s.t_ns += 2_000_000_000;
            }
            s
        })
        .collect()
}

/// What one step gave: the estimate's and every diagnostic's bits.
type StepBits = (i64, Option<[u64; 4]>, Vec<u64>);

fn step_bits(f: &mut dyn Filter, s: &ImuSample) -> StepBits {
    let est = f.step(s).unwrap();
    let q = est.q_nav_from_body.map(|q| [q[0], q[1], q[2], q[3]].map(f64::to_bits));
    (est.t_ns, q, f.diagnostics().iter().map(|d| d.to_bits()).collect())
}

fn run(f: &mut dyn Filter, samples: &[ImuSample]) -> Vec<StepBits> {
    samples.iter().map(|s| step_bits(f, s)).collect()
}

/// The uninterrupted run: its steps, summary and final state.
struct Reference {
    steps: Vec<StepBits>,
    summary: RunSummary,
    final_state: String,
}

fn reference(entry: &ConfigEntry, samples: &[ImuSample]) -> Reference {
    let mut f = entry.config.build().unwrap();
    let steps = run(f.as_mut(), samples);
    Reference { steps, summary: f.summary(), final_state: f.state().unwrap().to_json().unwrap() }
}

/// First step where `got` differs from `want[offset..]`.
fn first_difference(got: &[StepBits], want: &[StepBits]) -> Option<usize> {
    got.iter().zip(want).position(|(a, b)| a != b).or((got.len() != want.len()).then_some(0))
}

/// Interrupts the run at `split`, resumes a fresh filter from the JSON state and continues
/// both; panics naming the config and the first differing sample.
fn check_resume(entry: &ConfigEntry, samples: &[ImuSample], want: &Reference, split: usize) {
    let name = &entry.source;
    let mut first = entry.config.build().unwrap();
    let head = run(first.as_mut(), &samples[..split]);
    assert_eq!(first_difference(&head, &want.steps[..split]), None, "{name}: before the split");
    let json = first.state().unwrap().to_json().unwrap();
    let state = FilterState::from_json(&json).unwrap();
    assert_eq!(state, first.state().unwrap(), "{name}: JSON round trip of the state");
    let mut resumed = entry.config.build().unwrap();
    resumed.restore(&state).unwrap_or_else(|e| panic!("{name} at {split}: {e}"));
    for (who, f) in [("resumed", &mut resumed), ("interrupted", &mut first)] {
        let tail = run(f.as_mut(), &samples[split..]);
        if let Some(k) = first_difference(&tail, &want.steps[split..]) {
            panic!("{name}: {who} filter (split at {split}) differs at sample {}", split + k);
        }
        assert_eq!(f.summary(), want.summary, "{name}: {who} summary (split at {split})");
        let end = f.state().unwrap().to_json().unwrap();
        assert!(end == want.final_state, "{name}: {who} final state (split at {split})");
    }
}

/// Resumes a fresh filter from the uninterrupted run's state every `stride` samples (phases
/// vary: the stride is prime), steps it `window` samples beside the uninterrupted one and
/// compares every step and the state at the end of the window; one pass over the samples.
fn check_dense_resumes(entry: &ConfigEntry, samples: &[ImuSample], stride: usize, window: usize) {
    let name = &entry.source;
    let mut whole = entry.config.build().unwrap();
    let mut resumed: Vec<(usize, Box<dyn Filter>)> = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        if i % stride == stride / 2 {
            let json = whole.state().unwrap().to_json().unwrap();
            let mut f = entry.config.build().unwrap();
            f.restore(&FilterState::from_json(&json).unwrap())
                .unwrap_or_else(|e| panic!("{name} at {i}: {e}"));
            resumed.push((i, f));
        }
        let want = step_bits(whole.as_mut(), s);
        for (from, f) in &mut resumed {
            assert!(step_bits(f.as_mut(), s) == want, "{name}: resumed at {from}, differs at {i}");
        }
        if resumed.iter().any(|(from, _)| i + 1 - from >= window) {
            let end = whole.state().unwrap().to_json().unwrap();
            resumed.retain(|(from, f)| {
                let done = i + 1 - from >= window;
                if done {
                    let got = f.state().unwrap().to_json().unwrap();
                    assert!(got == end, "{name}: resumed at {from}, state differs after {i}");
                }
                !done
            });
        }
    }
}

#[test]
fn every_shipped_config_resumes_bit_for_bit_on_the_trial() {
    let samples = trial_samples();
    for (_, entry) in shipped() {
        let want = reference(&entry, &samples);
        assert!(want.summary.initialised_at.is_some(), "{}: never initialised", entry.source);
        for split in [40, samples.len() / 2] {
            check_resume(&entry, &samples, &want, split);
        }
        check_dense_resumes(&entry, &samples, 997, 1500);
    }
}

#[test]
fn every_shipped_config_resumes_bit_for_bit_on_multirate_input_with_a_gap() {
    let samples = multirate_with_gap(&trial_samples());
    let gap_at = samples.len() * 3 / 5;
    for (_, entry) in shipped() {
        let want = reference(&entry, &samples);
        let gaps = want.summary.counters.iter().find(|(k, _)| k == "time_gaps.reinitialised");
        assert_eq!(gaps.map(|g| g.1), Some(1), "{}: the gap restarts the filter", entry.source);
        for split in [gap_at - 300, gap_at + 5] {
            check_resume(&entry, &samples, &want, split);
        }
        check_dense_resumes(&entry, &samples, 1499, 1200);
    }
}

#[test]
fn the_list_holds_every_filter_config_file() {
    let listed: BTreeSet<String> =
        shipped().into_iter().map(|(s, _)| s.trim_start_matches("embedded:").to_owned()).collect();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in ["configs", "configs/tyrex"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let rel = format!("{dir}/{}", p.file_name().unwrap().to_string_lossy());
                assert!(listed.contains(&rel), "{rel} is not among the configs tested");
            }
        }
    }
}
