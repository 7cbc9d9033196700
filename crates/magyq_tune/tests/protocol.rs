//! The protocol on a synthetic objective whose optimum is known.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::atomic::{AtomicUsize, Ordering};

use magyq_tune::optimise::Settings;
use magyq_tune::space::Range;
use magyq_tune::spec::SensitivitySettings;
use magyq_tune::{
    DatasetWeight, NoProgress, Objective, ProtocolShard, RecordingInfo, RunScore, Search, Store,
    TuneError, TuneReport, run_protocol, run_protocol_shard,
};

/// Recording r scores 1 + Σᵢ (ln xᵢ − ln tᵣᵢ)²: the mean over a set of recordings is smallest
/// at ln xᵢ = mean of ln tᵣᵢ over the set.
struct Bowls {
    info: Vec<RecordingInfo>,
    targets: Vec<[f64; 2]>,
    calls: AtomicUsize,
    /// Stop with an error after this many evaluations (an interrupted run).
    stop_after: Option<usize>,
    /// Recording 0 fails when x₀ exceeds this.
    fail_above: Option<f64>,
}

impl Bowls {
    fn new() -> Self {
        let targets = vec![[0.04, 2.0], [0.05, 3.0], [0.08, 1.5], [0.03, 2.5], [0.06, 2.2]];
        let info = (0..targets.len())
            .map(|i| RecordingInfo { name: format!("r{i}"), dataset: "synthetic".into() })
            .collect();
        Self { info, targets, calls: AtomicUsize::new(0), stop_after: None, fail_above: None }
    }

    fn optimum(&self, subset: &[usize]) -> [f64; 2] {
        let m = |k: usize| {
            (subset.iter().map(|&r| self.targets[r][k].ln()).sum::<f64>() / subset.len() as f64)
                .exp()
        };
        [m(0), m(1)]
    }
}

impl Objective for Bowls {
    fn recordings(&self) -> &[RecordingInfo] {
        &self.info
    }

    fn evaluate(&self, x: &[f64], subset: &[usize]) -> Result<Vec<RunScore>, TuneError> {
        let n = self.calls.fetch_add(1, Ordering::SeqCst);
        if self.stop_after.is_some_and(|m| n >= m) {
            return Err(TuneError::Stopped("interrupted".into()));
        }
        Ok(subset
            .iter()
            .map(|&r| {
                if r == 0 && self.fail_above.is_some_and(|f| x[0] > f) {
                    return RunScore { score: 180.0, error: Some("diverged".into()) };
                }
                let t = self.targets[r];
                let s = 1.0 + (x[0].ln() - t[0].ln()).powi(2) + (x[1].ln() - t[1].ln()).powi(2);
                RunScore { score: s, error: None }
            })
            .collect())
    }
}

fn search(max_evaluations: usize) -> Search {
    Search {
        keys: vec!["a".into(), "b".into()],
        ranges: vec![
            Range { lo: 1e-3, hi: 1.0, log: true },
            Range { lo: 0.1, hi: 10.0, log: true },
        ],
        base: vec![0.5, 0.5],
        optimiser: Settings {
            max_evaluations,
            max_iterations: 500,
            initial_step: 0.1,
            tolerance: 1e-9,
        },
        sensitivity: SensitivitySettings { draws: 6, spread: 0.2 },
    }
}

fn weights() -> Vec<DatasetWeight> {
    vec![DatasetWeight { name: "synthetic".into(), weight: 1.0 }]
}

fn run(obj: &Bowls, max_evaluations: usize, store: &mut Store) -> Result<TuneReport, TuneError> {
    run_protocol(&search(max_evaluations), &weights(), Some(3), 11, obj, store, &NoProgress)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn finds_the_known_optimum_in_sample_and_per_fold() {
    let obj = Bowls::new();
    let r = run(&obj, 150, &mut Store::in_memory()).unwrap();
    let all: Vec<usize> = (0..5).collect();
    let opt = obj.optimum(&all);
    let v = &r.in_sample.values;
    assert!(close(v[0], opt[0], 0.01) && close(v[1], opt[1], 0.01), "{v:?} vs {opt:?}");
    assert!(r.in_sample.score.objective < r.base.objective);
    let cv = r.cv.as_ref().unwrap();
    assert_eq!(cv.folds.len(), 3);
    let mut seen = Vec::new();
    for f in &cv.folds {
        let train: Vec<usize> =
            (0..5).filter(|i| !f.recordings.contains(&format!("r{i}"))).collect();
        let o = obj.optimum(&train);
        let v = &f.tuning.values;
        assert!(close(v[0], o[0], 0.01) && close(v[1], o[1], 0.01), "fold {}: {v:?}", f.fold);
        seen.extend(f.recordings.clone());
    }
    seen.sort();
    assert_eq!(seen, ["r0", "r1", "r2", "r3", "r4"], "every recording held out once");
    // the CV score is the mean of the held-out scores, and does not beat the in-sample one
    let held: Vec<f64> = r.recordings.iter().map(|x| x.held_out.unwrap()).collect();
    assert!(close(cv.score.objective, held.iter().sum::<f64>() / 5.0, 1e-12));
    assert!(cv.score.objective >= r.in_sample.score.objective);
    let s = r.sensitivity.as_ref().unwrap();
    assert_eq!(s.objectives.len(), 6);
    assert!(s.min >= r.in_sample.score.objective - 1e-9 && s.min <= s.mean && s.mean <= s.max);
    assert!(s.factors.iter().flatten().all(|f| (0.8..=1.2).contains(f)));
    assert_eq!(r.failed_runs, 0);
}

#[test]
fn a_resumed_run_gives_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    let full = Bowls::new();
    let mut a = run(&full, 40, &mut Store::open(dir.path().join("a.json"), "d").unwrap()).unwrap();
    let total = full.calls.load(Ordering::SeqCst);
    assert_eq!(a.timing.evaluated, total);

    let path = dir.path().join("b.json");
    let mut cut = Bowls::new();
    cut.stop_after = Some(total / 2);
    let e = run(&cut, 40, &mut Store::open(path.clone(), "d").unwrap()).unwrap_err();
    assert!(e.to_string().contains("interrupted"));

    let rest = Bowls::new();
    let mut c = run(&rest, 40, &mut Store::open(path.clone(), "d").unwrap()).unwrap();
    assert_eq!(rest.calls.load(Ordering::SeqCst), total - total / 2, "only the rest is computed");
    assert_eq!(c.timing.replayed, total / 2);
    // a third run replays everything
    let again = Bowls::new();
    let mut d = run(&again, 40, &mut Store::open(path, "d").unwrap()).unwrap();
    assert_eq!(again.calls.load(Ordering::SeqCst), 0);
    for r in [&mut a, &mut c, &mut d] {
        r.timing = magyq_tune::protocol::Timing {
            evaluated: 0,
            replayed: 0,
            seconds: 0.0,
            seconds_per_evaluation: 0.0,
        };
    }
    assert_eq!(a, c, "resumed = uninterrupted, bit for bit");
    assert_eq!(a, d);
}

#[test]
fn failed_runs_are_penalised_and_counted() {
    let mut obj = Bowls::new();
    obj.fail_above = Some(0.52);
    let r = run(&obj, 60, &mut Store::in_memory()).unwrap();
    assert!(r.failed_runs > 0, "the simplex steps above 0.52 at first");
    assert_eq!(r.failures, ["diverged"]);
    assert!(r.in_sample.values[0] < 0.52);
    assert_eq!(r.in_sample.score.failed_runs, 0);
}

#[test]
fn more_folds_than_recordings_is_a_clear_error() {
    let obj = Bowls::new();
    let e = run_protocol(
        &search(20),
        &weights(),
        Some(6),
        1,
        &obj,
        &mut Store::in_memory(),
        &NoProgress,
    )
    .unwrap_err();
    assert!(e.to_string().contains("only 5 recordings"), "{e}");
    assert_eq!(obj.calls.load(Ordering::SeqCst), 0, "checked before any evaluation");
}

#[test]
fn three_shards_merged_give_the_unsharded_report() {
    let dir = tempfile::tempdir().unwrap();
    let obj = Bowls::new();
    let whole = run(&obj, 40, &mut Store::in_memory()).unwrap();
    let mut parts = Vec::new();
    let mut units = Vec::new();
    for i in 0..3 {
        let path = dir.path().join(format!("shard{i}.json"));
        let mut store = Store::open(path.clone(), "d").unwrap();
        let shard = ProtocolShard::new(i, 3).unwrap();
        let s = &search(40);
        let summary =
            run_protocol_shard(s, &weights(), Some(3), 11, &obj, &mut store, &NoProgress, shard)
                .unwrap();
        assert!(summary.evaluated > 0, "shard {i}: {summary:?}");
        units.extend(summary.units);
        parts.push(path);
    }
    units.sort();
    assert_eq!(units, ["fold 1", "fold 2", "fold 3", "in-sample"], "every unit once");
    // the merge replays every evaluation and computes none
    let calls = obj.calls.load(Ordering::SeqCst);
    let mut merged = Store::merge(&parts, "d").unwrap();
    let mut again = run(&obj, 40, &mut merged).unwrap();
    assert_eq!(obj.calls.load(Ordering::SeqCst), calls, "nothing evaluated by the merge");
    assert_eq!(again.timing.evaluated, 0);
    again.timing = whole.timing.clone();
    assert_eq!(again, whole);
    // a missing part is named, not silently evaluated
    let mut partial = Store::merge(&parts[..2], "d").unwrap();
    let e = run(&obj, 40, &mut partial).unwrap_err().to_string();
    assert!(e.contains("merged shard states") && e.contains("missing"), "{e}");
    assert_eq!(obj.calls.load(Ordering::SeqCst), calls);
    // parts of another run are refused
    assert!(Store::merge(&parts, "other").is_err());
    assert!(ProtocolShard::new(3, 3).is_err() && ProtocolShard::new(0, 0).is_err());
}
