//! `magyq compare --shard I/N` and `magyq merge PARTS…`: a comparison split over array jobs.
//!
//! The (recording, column) pairs of a comparison are numbered recording-major, `k = r·C + c`
//! over the R recordings and C configs in their command-line order; shard `I` of `N` runs the
//! pairs with `k mod N = I` (0 ≤ I < N, a Slurm `--array=0-(N-1)` or a Kubernetes Indexed Job
//! index) and writes them as a JSON part. `merge` checks that the parts are the N shards of one
//! comparison, each once, and builds the report the unsharded run builds: the same table and
//! the same JSON (floats are written in shortest round-trip form and read back exactly; a NaN
//! is the string `"NaN"` in a part).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use magyq_eval::compare::{CompareReport, ConfigInfo, RecordingReport, RunOutcome, RunStats};
use magyq_eval::{BroadScore, TyrexScore};
use magyq_io::ScoreMask;
use serde::{Deserialize, Serialize};

use crate::CliError;

/// Format tag and version of a part file.
const PART_FORMAT: &str = "magyq-compare-part/1";

/// `I/N`: shard I (0-based) of N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0 ≤ index < count.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("{s:?}: expected I/N with 0 ≤ I < N (e.g. 0/4)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The columns (config indices) of recording `r` that this shard runs, of `columns`.
    pub fn columns_of(&self, r: usize, columns: usize) -> Vec<usize> {
        (0..columns).filter(|c| (r * columns + c) % self.count == self.index).collect()
    }
}

/// An f64 written exactly: a JSON number when finite, else `"NaN"`, `"inf"`, `"-inf"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
enum Num {
    Finite(f64),
    Special(String),
}

impl From<f64> for Num {
    fn from(v: f64) -> Self {
        if v.is_finite() {
            Self::Finite(v)
        } else if v.is_nan() {
            Self::Special("NaN".to_owned())
        } else if v > 0.0 {
            Self::Special("inf".to_owned())
        } else {
            Self::Special("-inf".to_owned())
        }
    }
}

impl Num {
    fn value(&self) -> Result<f64, String> {
        match self {
            Self::Finite(v) => Ok(*v),
            Self::Special(s) => match s.as_str() {
                "NaN" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                other => Err(format!("{other:?} is not a number")),
            },
        }
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct PartBroad {
    total_rmse_deg: Num,
    heading_rmse_deg: Num,
    inclination_rmse_deg: Num,
    n_scored: u64,
    n_missing_truth: u64,
    n_missing_estimate: u64,
}

#[derive(Debug, Serialize, Deserialize)]
struct PartTyrex {
    mean_angle_deg: Num,
    mean_yaw_deg: Num,
    mean_pitch_deg: Num,
    mean_roll_deg: Num,
    n_scored: u64,
    n_missing_truth: u64,
    n_missing_estimate: u64,
}

#[derive(Debug, Serialize, Deserialize)]
struct PartStats {
    rows: u64,
    ns_per_sample: Num,
    broad: Option<PartBroad>,
    tyrex: Option<PartTyrex>,
    initialised_at: Option<u64>,
    counters: Vec<(String, u64)>,
}

#[derive(Debug, Serialize, Deserialize)]
struct PartRun {
    /// Column index (position among the configs).
    column: usize,
    config: String,
    stats: Option<PartStats>,
    error: Option<String>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum PartMask {
    BroadMovement,
    AllWithTruth,
    Mapped(String),
}

#[derive(Debug, Serialize, Deserialize)]
struct PartRecording {
    /// Position among the recordings.
    index: usize,
    name: String,
    description: String,
    samples: u64,
    scored_samples: String,
    score_mask: Option<PartMask>,
    runs: Vec<PartRun>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct PartColumn {
    name: String,
    source: String,
    reference: bool,
}

/// One shard's results (the file `compare --shard` writes).
#[derive(Debug, Serialize, Deserialize)]
struct Part {
    format: String,
    shard: String,
    tyrex_metric: bool,
    /// Every column of the comparison, in order.
    configs: Vec<PartColumn>,
    /// Every recording of the comparison, in order.
    recording_names: Vec<String>,
    /// The recordings this shard ran pairs of, with those runs.
    recordings: Vec<PartRecording>,
}

fn broad_to(s: &BroadScore) -> PartBroad {
    PartBroad {
        total_rmse_deg: s.total_rmse_deg.into(),
        heading_rmse_deg: s.heading_rmse_deg.into(),
        inclination_rmse_deg: s.inclination_rmse_deg.into(),
        n_scored: s.n_scored,
        n_missing_truth: s.n_missing_truth,
        n_missing_estimate: s.n_missing_estimate,
    }
}

fn broad_from(s: &PartBroad) -> Result<BroadScore, String> {
    Ok(BroadScore {
        total_rmse_deg: s.total_rmse_deg.value()?,
        heading_rmse_deg: s.heading_rmse_deg.value()?,
        inclination_rmse_deg: s.inclination_rmse_deg.value()?,
        n_scored: s.n_scored,
        n_missing_truth: s.n_missing_truth,
        n_missing_estimate: s.n_missing_estimate,
    })
}

fn tyrex_to(s: &TyrexScore) -> PartTyrex {
    PartTyrex {
        mean_angle_deg: s.mean_angle_deg.into(),
        mean_yaw_deg: s.mean_yaw_deg.into(),
        mean_pitch_deg: s.mean_pitch_deg.into(),
        mean_roll_deg: s.mean_roll_deg.into(),
        n_scored: s.n_scored,
        n_missing_truth: s.n_missing_truth,
        n_missing_estimate: s.n_missing_estimate,
    }
}

fn tyrex_from(s: &PartTyrex) -> Result<TyrexScore, String> {
    Ok(TyrexScore {
        mean_angle_deg: s.mean_angle_deg.value()?,
        mean_yaw_deg: s.mean_yaw_deg.value()?,
        mean_pitch_deg: s.mean_pitch_deg.value()?,
        mean_roll_deg: s.mean_roll_deg.value()?,
        n_scored: s.n_scored,
        n_missing_truth: s.n_missing_truth,
        n_missing_estimate: s.n_missing_estimate,
    })
}

fn stats_to(s: &RunStats) -> PartStats {
    PartStats {
        rows: s.rows,
        ns_per_sample: s.ns_per_sample.into(),
        broad: s.broad.as_ref().map(broad_to),
        tyrex: s.tyrex.as_ref().map(tyrex_to),
        initialised_at: s.initialised_at,
        counters: s.counters.clone(),
    }
}

fn stats_from(s: &PartStats) -> Result<RunStats, String> {
    Ok(RunStats {
        rows: s.rows,
        ns_per_sample: s.ns_per_sample.value()?,
        broad: s.broad.as_ref().map(broad_from).transpose()?,
        tyrex: s.tyrex.as_ref().map(tyrex_from).transpose()?,
        initialised_at: s.initialised_at,
        counters: s.counters.clone(),
        trace: None,
    })
}

fn mask_to(m: &ScoreMask) -> PartMask {
    match m {
        ScoreMask::BroadMovement => PartMask::BroadMovement,
        ScoreMask::AllWithTruth => PartMask::AllWithTruth,
        ScoreMask::Mapped(how) => PartMask::Mapped(how.clone()),
    }
}

fn mask_from(m: &PartMask) -> ScoreMask {
    match m {
        PartMask::BroadMovement => ScoreMask::BroadMovement,
        PartMask::AllWithTruth => ScoreMask::AllWithTruth,
        PartMask::Mapped(how) => ScoreMask::Mapped(how.clone()),
    }
}

/// The JSON text of shard `shard`'s part: `reports` are its recordings' reports (index among
/// `recording_names`, report with only this shard's runs), `configs` every column.
pub(crate) fn part_json(
    shard: Shard,
    tyrex_metric: bool,
    configs: &[ConfigInfo],
    recording_names: Vec<String>,
    reports: Vec<(usize, RecordingReport)>,
) -> Result<String, CliError> {
    let column = |name: &str| configs.iter().position(|c| c.name == name).unwrap_or(usize::MAX);
    let recordings = reports
        .into_iter()
        .map(|(index, r)| PartRecording {
            index,
            name: r.name,
            description: r.description,
            samples: r.samples,
            scored_samples: r.scored_samples,
            score_mask: r.score_mask.as_ref().map(mask_to),
            runs: r
                .runs
                .iter()
                .map(|o| PartRun {
                    column: column(&o.config),
                    config: o.config.clone(),
                    stats: o.stats.as_ref().map(stats_to),
                    error: o.error.clone(),
                })
                .collect(),
        })
        .collect();
    let part = Part {
        format: PART_FORMAT.to_owned(),
        shard: shard.to_string(),
        tyrex_metric,
        configs: configs
            .iter()
            .map(|c| PartColumn {
                name: c.name.clone(),
                source: c.source.clone(),
                reference: c.reference,
            })
            .collect(),
        recording_names,
        recordings,
    };
    crate::json_out::to_text(&part)
}

/// Arguments of `magyq merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The JSON parts written by `magyq compare --shard I/N --json PART` (all N of them, any
    /// order).
    #[arg(required = true, num_args = 1..)]
    pub parts: Vec<PathBuf>,
    /// Also write the merged results as JSON to this file (`-` = stdout, then no table is
    /// printed): the JSON the unsharded `magyq compare` writes.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Print nothing but errors (and the JSON if `--json -`).
    #[arg(long)]
    pub quiet: bool,
}

fn read_part(path: &Path) -> Result<(Part, Shard), CliError> {
    let err = |m: String| CliError::run(anyhow::anyhow!("{}: {m}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
    let part: Part = serde_json::from_str(&text)
        .map_err(|e| err(format!("not a part of magyq compare --shard: {e}")))?;
    if part.format != PART_FORMAT {
        return Err(err(format!("format {:?}, expected {PART_FORMAT:?}", part.format)));
    }
    let shard = part.shard.parse::<Shard>().map_err(err)?;
    Ok((part, shard))
}

/// Merges the parts into the report of the unsharded comparison, and its `tyrex_metric`.
pub(crate) fn merge_parts(paths: &[PathBuf]) -> Result<(CompareReport, bool), CliError> {
    let mut parts: Vec<(PathBuf, Part, Shard)> = Vec::new();
    for p in paths {
        let (part, shard) = read_part(p)?;
        parts.push((p.clone(), part, shard));
    }
    let Some((first_path, first, first_shard)) = parts.first() else {
        return Err(CliError::config(anyhow::anyhow!("no parts given")));
    };
    let n = first_shard.count;
    let mut seen: BTreeMap<usize, &Path> = BTreeMap::new();
    for (path, part, shard) in &parts {
        let mismatch = |what: &str| {
            CliError::run(anyhow::anyhow!(
                "{}: {what} differ from {}'s: the parts are not of one comparison",
                path.display(),
                first_path.display()
            ))
        };
        if shard.count != n {
            return Err(mismatch("shard counts"));
        }
        if part.configs != first.configs {
            return Err(mismatch("configs"));
        }
        if part.recording_names != first.recording_names {
            return Err(mismatch("recordings"));
        }
        if part.tyrex_metric != first.tyrex_metric {
            return Err(mismatch("metrics (--tyrex-metric)"));
        }
        if let Some(other) = seen.insert(shard.index, path) {
            return Err(CliError::run(anyhow::anyhow!(
                "shard {shard} is given twice: {} and {}",
                other.display(),
                path.display()
            )));
        }
    }
    let missing: Vec<String> =
        (0..n).filter(|i| !seen.contains_key(i)).map(|i| format!("{i}/{n}")).collect();
    if !missing.is_empty() {
        return Err(CliError::run(anyhow::anyhow!(
            "missing shard{} {} of {n}",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", ")
        )));
    }
    let columns = first.configs.len();
    let names = first.recording_names.clone();
    let tyrex = first.tyrex_metric;
    let configs: Vec<ConfigInfo> = first
        .configs
        .iter()
        .map(|c| ConfigInfo {
            name: c.name.clone(),
            source: c.source.clone(),
            reference: c.reference,
        })
        .collect();
    let mut recordings: Vec<Option<RecordingReport>> = vec![None; names.len()];
    let mut runs: Vec<Vec<Option<RunOutcome>>> = vec![vec![None; columns]; names.len()];
    for (path, part, shard) in &parts {
        let bad = |m: String| CliError::run(anyhow::anyhow!("{}: {m}", path.display()));
        for r in &part.recordings {
            if r.index >= names.len() || names[r.index] != r.name {
                return Err(bad(format!("recording {:?} at position {}", r.name, r.index)));
            }
            for o in &r.runs {
                let expected = shard.columns_of(r.index, columns);
                if !expected.contains(&o.column) || first.configs[o.column].name != o.config {
                    return Err(bad(format!(
                        "run {} on {} does not belong to shard {shard}",
                        o.config, r.name
                    )));
                }
                let stats = o.stats.as_ref().map(stats_from).transpose().map_err(bad)?;
                runs[r.index][o.column] =
                    Some(RunOutcome { config: o.config.clone(), stats, error: o.error.clone() });
            }
            // the unsharded run describes a recording as its first config's `[input]` reads
            // it: the part that ran column 0 says the same
            let report = || RecordingReport {
                name: r.name.clone(),
                description: r.description.clone(),
                samples: r.samples,
                scored_samples: r.scored_samples.clone(),
                score_mask: r.score_mask.as_ref().map(mask_from),
                runs: Vec::new(),
            };
            if r.runs.iter().any(|o| o.column == 0) {
                recordings[r.index] = Some(report());
            } else {
                recordings[r.index].get_or_insert_with(report);
            }
        }
    }
    let mut out = Vec::with_capacity(names.len());
    for (i, (rec, runs)) in recordings.into_iter().zip(runs).enumerate() {
        let mut rec = rec.ok_or_else(|| {
            CliError::run(anyhow::anyhow!("no part holds recording {}", names[i]))
        })?;
        for (c, o) in runs.into_iter().enumerate() {
            let o = o.ok_or_else(|| {
                CliError::run(anyhow::anyhow!(
                    "no part holds the run of {} on {}",
                    configs[c].name,
                    names[i]
                ))
            })?;
            rec.runs.push(o);
        }
        out.push(rec);
    }
    Ok((CompareReport { configs, recordings: out }, tyrex))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_cover_every_pair_once() {
        assert_eq!("1/3".parse::<Shard>(), Ok(Shard { index: 1, count: 3 }));
        for bad in ["3/3", "1", "a/3", "0/0", "-1/2"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        let shards: Vec<Shard> = (0..3).map(|i| Shard { index: i, count: 3 }).collect();
        for r in 0..4 {
            let mut all: Vec<usize> = shards.iter().flat_map(|s| s.columns_of(r, 5)).collect();
            all.sort();
            assert_eq!(all, (0..5).collect::<Vec<_>>());
        }
    }

    #[test]
    fn numbers_round_trip_exactly_with_nan() {
        for v in [0.1, 1.0 / 3.0, f64::MIN_POSITIVE, 1e300, -0.0, f64::NAN, f64::INFINITY] {
            let text = serde_json::to_string(&Num::from(v)).unwrap();
            let back = serde_json::from_str::<Num>(&text).unwrap().value().unwrap();
            assert!(back.to_bits() == v.to_bits() || (v.is_nan() && back.is_nan()), "{v}");
        }
    }
}
