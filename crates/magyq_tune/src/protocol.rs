//! The tuning protocol: the base score, in-sample tuning, K-fold cross-validation by recording
//! (re-tuned per fold from the base values) and the sensitivity of the tuned values.

use std::collections::HashSet;
use std::time::Instant;

use serde::Serialize;

use crate::TuneError;
use crate::folds::assign_folds;
use crate::objective::{Objective, RunScore};
use crate::optimise::{OptimiseError, Settings, Stop, minimise};
use crate::rng::{Stream, Uniform};
use crate::space::Range;
use crate::spec::{SearchSpec, SensitivitySettings};
use crate::state::{Store, StoredEval, StoredScore, hex};

/// What is searched (from a [`SearchSpec`], or built directly for a synthetic objective).
#[derive(Debug, Clone, PartialEq)]
pub struct Search {
    /// Key of each parameter (labels).
    pub keys: Vec<String>,
    /// Bounds and scale of each.
    pub ranges: Vec<Range>,
    /// The start: the base config's values.
    pub base: Vec<f64>,
    /// Optimiser settings.
    pub optimiser: Settings,
    /// Sensitivity settings.
    pub sensitivity: SensitivitySettings,
}

impl SearchSpec {
    /// The search of this spec.
    pub fn search(&self) -> Search {
        Search {
            keys: self.parameters.iter().map(|p| p.key.to_string()).collect(),
            ranges: self.ranges(),
            base: self.base_values(),
            optimiser: self.optimiser,
            sensitivity: self.sensitivity,
        }
    }
}

/// A dataset of the objective and its weight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetWeight {
    /// Its name (as in [`crate::RecordingInfo::dataset`]).
    pub name: String,
    /// Its weight in the objective.
    pub weight: f64,
}

/// Told about progress (phases and evaluations).
pub trait TuneProgress {
    /// A phase starts, with at most `evaluations` evaluations.
    fn phase(&self, name: &str, evaluations: usize) {
        let _ = (name, evaluations);
    }
    /// One evaluation ended (`replayed` from the state file).
    fn evaluated(&self, objective: f64, replayed: bool) {
        let _ = (objective, replayed);
    }
}

/// No progress reports.
pub struct NoProgress;
impl TuneProgress for NoProgress {}

/// An objective value with its per-dataset parts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// Σ weight · dataset mean.
    pub objective: f64,
    /// Mean score per dataset (over the recordings scored), in dataset order.
    pub datasets: Vec<DatasetMean>,
    /// Failed runs among them (scored with the penalty).
    pub failed_runs: usize,
}

/// The mean score of one dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetMean {
    /// Dataset name.
    pub dataset: String,
    /// Mean over its recordings, degrees.
    pub mean: f64,
    /// Recordings averaged.
    pub n: usize,
}

/// One tuning (in-sample, or on a fold's training recordings).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tuning {
    /// The tuned values, in parameter order.
    pub values: Vec<f64>,
    /// The objective at them, on the recordings tuned on.
    pub score: Score,
    /// Distinct points evaluated.
    pub evaluations: usize,
    /// Why the optimiser stopped.
    pub stop: Stop,
}

/// One fold of the cross-validation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoldReport {
    /// 1-based fold number.
    pub fold: usize,
    /// Its (held-out) recordings.
    pub recordings: Vec<String>,
    /// Tuned on the other folds.
    pub tuning: Tuning,
    /// The fold's score with the values tuned without it.
    pub held_out: Score,
    /// The fold's score with the base values.
    pub base: Score,
}

/// K-fold cross-validation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CvReport {
    /// K.
    pub k: usize,
    /// The folds.
    pub folds: Vec<FoldReport>,
    /// Per dataset: mean over its recordings of their held-out score; objective: weighted sum.
    pub score: Score,
}

/// Scores with every tuned value multiplied by a random factor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    /// Number of draws.
    pub draws: usize,
    /// Factors are U(1 − spread, 1 + spread).
    pub spread: f64,
    /// Smallest objective over the draws.
    pub min: f64,
    /// Mean.
    pub mean: f64,
    /// Largest.
    pub max: f64,
    /// Objective of each draw.
    pub objectives: Vec<f64>,
    /// Factors of each draw, in parameter order.
    pub factors: Vec<Vec<f64>>,
}

/// One recording's scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingRow {
    /// Name.
    pub name: String,
    /// Dataset.
    pub dataset: String,
    /// 1-based fold, with `--cv`.
    pub fold: Option<usize>,
    /// Score with the base values.
    pub base: f64,
    /// Score with the in-sample tuned values.
    pub in_sample: f64,
    /// Score with the values tuned without its fold.
    pub held_out: Option<f64>,
}

/// Timing of the evaluations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// Evaluations computed in this run.
    pub evaluated: usize,
    /// Evaluations replayed from the state file.
    pub replayed: usize,
    /// Wall time of the computed evaluations, s.
    pub seconds: f64,
    /// Mean wall time per computed evaluation, s.
    pub seconds_per_evaluation: f64,
}

/// A parameter's bounds and values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterReport {
    /// Key path.
    pub key: String,
    /// Bounds and scale.
    pub range: Range,
    /// Base value.
    pub base: f64,
    /// In-sample tuned value.
    pub tuned: f64,
}

/// Everything a tuning run reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneReport {
    /// Seed of folds and sensitivity draws.
    pub seed: u64,
    /// The datasets and weights.
    pub datasets: Vec<DatasetWeight>,
    /// The parameters.
    pub parameters: Vec<ParameterReport>,
    /// The base config on all recordings.
    pub base: Score,
    /// Tuned on all recordings, scored on them.
    pub in_sample: Tuning,
    /// K-fold cross-validation, with `--cv K`.
    pub cv: Option<CvReport>,
    /// Spread of the in-sample score under perturbed values.
    pub sensitivity: Option<Sensitivity>,
    /// Per recording.
    pub recordings: Vec<RecordingRow>,
    /// Failed runs over all evaluations of this report (replayed ones included).
    pub failed_runs: usize,
    /// The first distinct failure messages.
    pub failures: Vec<String>,
    /// Timing.
    pub timing: Timing,
}

/// One task of a sharded protocol: shard `index` of `count` runs unit u when
/// u mod count = index, unit 0 being the in-sample tuning with its sensitivity draws and unit f
/// (1..=K) the tuning on fold f's training set with its held-out score. The base score, which
/// every unit needs, is computed by every shard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProtocolShard {
    /// 0-based index.
    pub index: usize,
    /// Number of shards (≥ 1).
    pub count: usize,
}

impl ProtocolShard {
    /// Shard `index` of `count`.
    pub fn new(index: usize, count: usize) -> Result<Self, TuneError> {
        if count == 0 || index >= count {
            return Err(TuneError::Data(format!(
                "shard {index}/{count}: the index must be below the count (0-based)"
            )));
        }
        Ok(Self { index, count })
    }

    fn runs(&self, unit: usize) -> bool {
        unit % self.count == self.index
    }
}

/// What one shard ran (its evaluations are in its state file).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShardSummary {
    /// The units run: `in-sample` (with the sensitivity draws), `fold F`.
    pub units: Vec<String>,
    /// New evaluations.
    pub evaluated: usize,
    /// Evaluations replayed from the state.
    pub replayed: usize,
}

/// The recordings' dataset indices and the fold of each (with `cv`), checked.
fn prepare(
    search: &Search,
    datasets: &[DatasetWeight],
    cv: Option<usize>,
    seed: u64,
    objective: &dyn Objective,
) -> Result<(Vec<usize>, Option<Vec<usize>>), TuneError> {
    let recs = objective.recordings();
    let group: Vec<usize> = recs
        .iter()
        .map(|r| {
            datasets.iter().position(|d| d.name == r.dataset).ok_or_else(|| {
                TuneError::Data(format!(
                    "recording {}: dataset {} has no weight",
                    r.name, r.dataset
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    if recs.is_empty() {
        return Err(TuneError::Data("no recordings to tune on".into()));
    }
    let n = search.base.len();
    if n == 0 || search.ranges.len() != n || search.keys.len() != n {
        return Err(TuneError::Optimiser(
            "the search needs one range and key per parameter".into(),
        ));
    }
    let folds = cv.map(|k| assign_folds(&group, k, seed)).transpose()?;
    Ok((group, folds))
}

/// Runs the whole protocol.
pub fn run_protocol(
    search: &Search,
    datasets: &[DatasetWeight],
    cv: Option<usize>,
    seed: u64,
    objective: &dyn Objective,
    store: &mut Store,
    progress: &dyn TuneProgress,
) -> Result<TuneReport, TuneError> {
    let (group, folds) = prepare(search, datasets, cv, seed, objective)?;
    let recs = objective.recordings();
    let mut ev = Evaluator::new(objective, store, progress, datasets, &group);
    let all: Vec<usize> = (0..recs.len()).collect();
    let k = cv.unwrap_or(0);
    let n = search.base.len();

    progress.phase("base", 1);
    let base_scores = ev.scores("all", &all, &search.base)?;
    let base = ev.score(&all, &base_scores);

    let (in_sample, in_scores, sensitivity) = ev.in_sample_unit(search, seed, &all)?;

    let mut held = vec![None; recs.len()];
    let cv_report = match &folds {
        None => None,
        Some(fold_of) => {
            let mut reports = Vec::new();
            for f in 0..k {
                let (report, test, scores) = ev.fold_unit(search, f, k, fold_of, &base_scores)?;
                for (&i, s) in test.iter().zip(&scores) {
                    held[i] = Some(s.score);
                }
                reports.push(report);
            }
            let held_scores: Vec<RunScore> = held
                .iter()
                .map(|h| RunScore { score: h.unwrap_or(f64::NAN), error: None })
                .collect();
            let mut score = ev.score(&all, &held_scores);
            score.failed_runs = reports.iter().map(|r| r.held_out.failed_runs).sum();
            Some(CvReport { k, folds: reports, score })
        }
    };

    let recordings = recs
        .iter()
        .enumerate()
        .map(|(i, r)| RecordingRow {
            name: r.name.clone(),
            dataset: r.dataset.clone(),
            fold: folds.as_ref().map(|f| f[i] + 1),
            base: base_scores[i].score,
            in_sample: in_scores[i].score,
            held_out: held[i],
        })
        .collect();
    let parameters = (0..n)
        .map(|i| ParameterReport {
            key: search.keys[i].clone(),
            range: search.ranges[i],
            base: search.base[i],
            tuned: in_sample.values[i],
        })
        .collect();
    let timing = Timing {
        evaluated: ev.evaluated,
        replayed: ev.replayed,
        seconds: ev.seconds,
        seconds_per_evaluation: if ev.evaluated == 0 {
            f64::NAN
        } else {
            ev.seconds / ev.evaluated as f64
        },
    };
    Ok(TuneReport {
        seed,
        datasets: datasets.to_vec(),
        parameters,
        base,
        in_sample,
        cv: cv_report,
        sensitivity,
        recordings,
        failed_runs: ev.failed_runs,
        failures: ev.failures,
        timing,
    })
}

/// Runs the units of one shard of the protocol ([`ProtocolShard`]), storing their evaluations.
/// The report is then built by [`run_protocol`] on a store merged from every shard's state
/// ([`Store::merge`]), which replays them all.
#[allow(clippy::too_many_arguments)] // the arguments of run_protocol and the shard
pub fn run_protocol_shard(
    search: &Search,
    datasets: &[DatasetWeight],
    cv: Option<usize>,
    seed: u64,
    objective: &dyn Objective,
    store: &mut Store,
    progress: &dyn TuneProgress,
    shard: ProtocolShard,
) -> Result<ShardSummary, TuneError> {
    let (group, folds) = prepare(search, datasets, cv, seed, objective)?;
    let mut ev = Evaluator::new(objective, store, progress, datasets, &group);
    let all: Vec<usize> = (0..objective.recordings().len()).collect();
    let k = cv.unwrap_or(0);
    progress.phase("base", 1);
    let base_scores = ev.scores("all", &all, &search.base)?;
    let mut units = Vec::new();
    if shard.runs(0) {
        ev.in_sample_unit(search, seed, &all)?;
        units.push("in-sample".to_owned());
    }
    if let Some(fold_of) = &folds {
        for f in (0..k).filter(|f| shard.runs(f + 1)) {
            ev.fold_unit(search, f, k, fold_of, &base_scores)?;
            units.push(format!("fold {}", f + 1));
        }
    }
    Ok(ShardSummary { units, evaluated: ev.evaluated, replayed: ev.replayed })
}

struct Evaluator<'a> {
    objective: &'a dyn Objective,
    store: &'a mut Store,
    progress: &'a dyn TuneProgress,
    datasets: &'a [DatasetWeight],
    group: &'a [usize],
    seen: HashSet<(String, Vec<u64>)>,
    evaluated: usize,
    replayed: usize,
    seconds: f64,
    failed_runs: usize,
    failures: Vec<String>,
}

impl<'a> Evaluator<'a> {
    fn new(
        objective: &'a dyn Objective,
        store: &'a mut Store,
        progress: &'a dyn TuneProgress,
        datasets: &'a [DatasetWeight],
        group: &'a [usize],
    ) -> Self {
        Self {
            objective,
            store,
            progress,
            datasets,
            group,
            seen: HashSet::new(),
            evaluated: 0,
            replayed: 0,
            seconds: 0.0,
            failed_runs: 0,
            failures: Vec::new(),
        }
    }

    /// Unit 0: tuned on all recordings, their scores there, and the sensitivity draws.
    fn in_sample_unit(
        &mut self,
        search: &Search,
        seed: u64,
        all: &[usize],
    ) -> Result<(Tuning, Vec<RunScore>, Option<Sensitivity>), TuneError> {
        self.progress.phase("in-sample", search.optimiser.max_evaluations);
        let in_sample = self.tune(search, "all", all)?;
        let in_scores = self.scores("all", all, &in_sample.values)?;
        let draws = search.sensitivity.draws;
        if draws == 0 {
            return Ok((in_sample, in_scores, None));
        }
        self.progress.phase("sensitivity", draws);
        let s = search.sensitivity.spread;
        let mut rng = Uniform::new(seed, Stream::Sensitivity);
        let mut objectives = Vec::new();
        let mut factors = Vec::new();
        for _ in 0..draws {
            let f: Vec<f64> =
                (0..search.base.len()).map(|_| 1.0 - s + 2.0 * s * rng.unit()).collect();
            let values: Vec<f64> = in_sample.values.iter().zip(&f).map(|(v, f)| v * f).collect();
            let scores = self.scores("all", all, &values)?;
            objectives.push(self.score(all, &scores).objective);
            factors.push(f);
        }
        let min = objectives.iter().copied().fold(f64::INFINITY, f64::min);
        let max = objectives.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mean = objectives.iter().sum::<f64>() / draws as f64;
        let sensitivity = Sensitivity { draws, spread: s, min, mean, max, objectives, factors };
        Ok((in_sample, in_scores, Some(sensitivity)))
    }

    /// Unit f + 1: tuned on fold f's training set, scored on the fold; returns the fold's
    /// report, its recordings and their held-out scores.
    fn fold_unit(
        &mut self,
        search: &Search,
        f: usize,
        k: usize,
        fold_of: &[usize],
        base_scores: &[RunScore],
    ) -> Result<(FoldReport, Vec<usize>, Vec<RunScore>), TuneError> {
        let all = 0..fold_of.len();
        let train: Vec<usize> = all.clone().filter(|&i| fold_of[i] != f).collect();
        let test: Vec<usize> = all.filter(|&i| fold_of[i] == f).collect();
        self.progress.phase(&format!("fold {}/{k}", f + 1), search.optimiser.max_evaluations + 1);
        let tuning = self.tune(search, &format!("train {}", f + 1), &train)?;
        let scores = self.scores(&format!("held-out {}", f + 1), &test, &tuning.values)?;
        let base_test: Vec<RunScore> = test.iter().map(|&i| base_scores[i].clone()).collect();
        let recs = self.objective.recordings();
        let report = FoldReport {
            fold: f + 1,
            recordings: test.iter().map(|&i| recs[i].name.clone()).collect(),
            held_out: self.score(&test, &scores),
            base: self.score(&test, &base_test),
            tuning,
        };
        Ok((report, test, scores))
    }

    /// Per-recording scores of `values` on `subset` (named `name` in the state file).
    fn scores(
        &mut self,
        name: &str,
        subset: &[usize],
        values: &[f64],
    ) -> Result<Vec<RunScore>, TuneError> {
        let first =
            self.seen.insert((name.to_owned(), values.iter().map(|v| v.to_bits()).collect()));
        let (scores, replayed) = match self.store.lookup(name, values) {
            Some(e) if e.scores.len() == subset.len() => {
                let s = e.scores.into_iter().map(|s| RunScore { score: s.score, error: s.error });
                (s.collect::<Vec<_>>(), true)
            }
            _ if self.store.is_sealed() => {
                return Err(TuneError::State {
                    file: "the merged shard states".into(),
                    reason: format!(
                        "no evaluation of `{name}` at {values:?}: a shard's state is missing, or a shard ran with other arguments or was interrupted"
                    ),
                });
            }
            _ => {
                let t0 = Instant::now();
                let scores = self.objective.evaluate(values, subset)?;
                if scores.len() != subset.len() {
                    return Err(TuneError::Data(format!(
                        "the objective returned {} scores for {} recordings",
                        scores.len(),
                        subset.len()
                    )));
                }
                let seconds = t0.elapsed().as_secs_f64();
                self.evaluated += 1;
                self.seconds += seconds;
                self.store.insert(StoredEval {
                    subset: name.to_owned(),
                    values: values.to_vec(),
                    bits: values.iter().map(|&v| hex(v)).collect(),
                    scores: scores
                        .iter()
                        .map(|s| StoredScore {
                            score: s.score,
                            bits: hex(s.score),
                            error: s.error.clone(),
                        })
                        .collect(),
                    seconds,
                })?;
                (scores, false)
            }
        };
        if !first {
            return Ok(scores); // met before in this run: counted then
        }
        self.replayed += usize::from(replayed);
        for s in &scores {
            if let Some(e) = &s.error {
                self.failed_runs += 1;
                if self.failures.len() < 10 && !self.failures.contains(e) {
                    self.failures.push(e.clone());
                }
            }
        }
        let objective = self.score(subset, &scores).objective;
        self.progress.evaluated(objective, replayed);
        Ok(scores)
    }

    /// The weighted objective of `scores` (one per recording of `subset`).
    fn score(&self, subset: &[usize], scores: &[RunScore]) -> Score {
        let mut datasets = Vec::new();
        let mut objective = 0.0;
        for (d, w) in self.datasets.iter().enumerate() {
            let mine: Vec<f64> = subset
                .iter()
                .zip(scores)
                .filter(|(i, _)| self.group[**i] == d)
                .map(|(_, s)| s.score)
                .collect();
            if mine.is_empty() {
                continue;
            }
            let mean = mine.iter().sum::<f64>() / mine.len() as f64;
            objective += w.weight * mean;
            datasets.push(DatasetMean { dataset: w.name.clone(), mean, n: mine.len() });
        }
        let failed_runs = scores.iter().filter(|s| s.error.is_some()).count();
        Score { objective, datasets, failed_runs }
    }

    /// Tunes from the base values on `subset`.
    fn tune(&mut self, search: &Search, name: &str, subset: &[usize]) -> Result<Tuning, TuneError> {
        let u0: Vec<f64> =
            search.ranges.iter().zip(&search.base).map(|(r, &x)| r.to_unit(x)).collect();
        // the start maps back to the base values exactly (one evaluation shared with `base`)
        let to_x = |u: &[f64]| -> Vec<f64> {
            search
                .ranges
                .iter()
                .zip(u)
                .zip(u0.iter().zip(&search.base))
                .map(
                    |((r, &u), (&u0, &b))| {
                        if u.to_bits() == u0.to_bits() { b } else { r.from_unit(u) }
                    },
                )
                .collect()
        };
        let mut f = |u: &[f64]| -> Result<f64, TuneError> {
            let scores = self.scores(name, subset, &to_x(u))?;
            Ok(self.score(subset, &scores).objective)
        };
        let out = minimise(&u0, &search.optimiser, &mut f).map_err(|e| match e {
            OptimiseError::Objective(e) => e,
            OptimiseError::Solver(s) => TuneError::Optimiser(s),
        })?;
        let values = to_x(&out.best_u);
        let scores = self.scores(name, subset, &values)?;
        Ok(Tuning {
            score: self.score(subset, &scores),
            values,
            evaluations: out.evaluations,
            stop: out.stop,
        })
    }
}
