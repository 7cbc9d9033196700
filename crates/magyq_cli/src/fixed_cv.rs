//! `--cv K` on `compare` and `eval`: seeded folds by recording and per-fold means. A fixed
//! config fits nothing, so its held-out mean equals its in-sample mean; the table says so.

use std::fmt::Write as _;

use magyq_eval::compare::CompareReport;
use magyq_eval::report::Metric;
use serde::Serialize;

use crate::CliError;

/// The note every fixed-config CV table carries.
pub(crate) const NOTE: &str = "no parameters fitted: CV = in-sample";

/// Mean of one config over a set of recordings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct Mean {
    config: String,
    /// Degrees (BROAD total RMSE or tyrex mean error angle); NaN when no run completed.
    mean: f64,
    /// Runs averaged (failed runs are left out).
    n: usize,
}

/// One fold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct Fold {
    fold: usize,
    recordings: Vec<String>,
    means: Vec<Mean>,
}

/// Folds and means of a comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(crate) struct FixedCv {
    k: usize,
    seed: u64,
    metric: &'static str,
    note: &'static str,
    folds: Vec<Fold>,
    held_out: Vec<Mean>,
    in_sample: Vec<Mean>,
}

fn value(report: &CompareReport, rec: usize, config: &str, metric: Metric) -> Option<f64> {
    let stats = report.recordings[rec].runs.iter().find(|o| o.config == config)?.ok()?;
    let v = match metric {
        Metric::Broad => stats.broad?.total_rmse_deg,
        Metric::Tyrex => stats.tyrex?.mean_angle_deg,
    };
    v.is_finite().then_some(v)
}

fn means(report: &CompareReport, recs: &[usize], metric: Metric) -> Vec<Mean> {
    report
        .configs
        .iter()
        .map(|c| {
            let v: Vec<f64> =
                recs.iter().filter_map(|&r| value(report, r, &c.name, metric)).collect();
            let mean = if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
            Mean { config: c.name.clone(), mean, n: v.len() }
        })
        .collect()
}

/// Fails early (exit 2) when `--cv K` cannot split `n` recordings.
pub(crate) fn check(cv: Option<usize>, n: usize) -> Result<(), CliError> {
    match cv {
        Some(k) => {
            magyq_tune::folds::assign_folds(&vec![0; n], k, 0).map(|_| ()).map_err(CliError::config)
        }
        None => Ok(()),
    }
}

/// Assigns the report's recordings to `k` seeded folds and averages per fold.
pub(crate) fn fixed_cv(
    report: &CompareReport,
    k: usize,
    seed: u64,
    metric: Metric,
) -> Result<FixedCv, CliError> {
    let n = report.recordings.len();
    let fold_of =
        magyq_tune::folds::assign_folds(&vec![0; n], k, seed).map_err(CliError::config)?;
    let folds: Vec<Vec<usize>> =
        (0..k).map(|f| (0..n).filter(|&i| fold_of[i] == f).collect()).collect();
    let held: Vec<usize> = folds.iter().flatten().copied().collect();
    Ok(FixedCv {
        k,
        seed,
        metric: match metric {
            Metric::Broad => "BROAD total RMSE (deg)",
            Metric::Tyrex => "tyrex mean error angle (deg)",
        },
        note: NOTE,
        folds: folds
            .iter()
            .enumerate()
            .map(|(f, recs)| Fold {
                fold: f + 1,
                recordings: recs.iter().map(|&i| report.recordings[i].name.clone()).collect(),
                means: means(report, recs, metric),
            })
            .collect(),
        held_out: means(report, &held, metric),
        in_sample: means(report, &(0..n).collect::<Vec<_>>(), metric),
    })
}

fn cell(m: &Mean) -> String {
    if m.mean.is_finite() { format!("{:.3}", m.mean) } else { "–".to_owned() }
}

/// The fold table.
pub(crate) fn markdown(cv: &FixedCv) -> String {
    let mut md = format!(
        "{}-fold CV by recording (seed {}), {}: {}.\n\n| fold | recordings |",
        cv.k, cv.seed, cv.metric, cv.note
    );
    for m in &cv.in_sample {
        let _ = write!(md, " {} |", m.config);
    }
    let _ = writeln!(md, "\n|---:|---|{}", "---:|".repeat(cv.in_sample.len()));
    for f in &cv.folds {
        let _ = write!(md, "| {} | {} |", f.fold, f.recordings.join(", "));
        for m in &f.means {
            let _ = write!(md, " {} |", cell(m));
        }
        let _ = writeln!(md);
    }
    for (label, row) in [("held-out mean (CV)", &cv.held_out), ("in-sample mean", &cv.in_sample)] {
        let _ = write!(md, "| {label} | |");
        for m in row {
            let _ = write!(md, " {} |", cell(m));
        }
        let _ = writeln!(md);
    }
    md
}

/// `eval --cv K`: prints the fold table and writes cv.md and cv.json into `--out`.
pub(crate) fn write_eval(
    args: &crate::eval::EvalArgs,
    k: usize,
    report: &CompareReport,
) -> Result<(), CliError> {
    let cv = fixed_cv(report, k, args.seed, args.dataset.metric())?;
    let md = markdown(&cv);
    let md_path = args.out.join("cv.md");
    magyq_eval::write_atomic(&md_path, md.as_bytes()).map_err(CliError::run)?;
    crate::json_out::write_json(&args.out.join("cv.json"), &cv)?;
    if !args.quiet && !crate::json_out::is_stdout(args.json.as_deref()) {
        println!("\n{md}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_eval::BroadScore;
    use magyq_eval::compare::{ConfigInfo, RecordingReport, RunOutcome, RunStats};

    fn report(values: &[f64]) -> CompareReport {
        let run = |v: f64| RunOutcome {
            config: "c".into(),
            stats: Some(RunStats {
                rows: 1,
                ns_per_sample: 1.0,
                broad: Some(BroadScore {
                    total_rmse_deg: v,
                    heading_rmse_deg: v,
                    inclination_rmse_deg: v,
                    n_scored: 1,
                    n_missing_truth: 0,
                    n_missing_estimate: 0,
                }),
                tyrex: None,
                initialised_at: None,
                counters: Vec::new(),
                trace: None,
            }),
            error: None,
        };
        CompareReport {
            configs: vec![ConfigInfo { name: "c".into(), source: "x".into(), reference: false }],
            recordings: values
                .iter()
                .enumerate()
                .map(|(i, &v)| RecordingReport {
                    name: format!("r{i}"),
                    description: String::new(),
                    samples: 1,
                    scored_samples: String::new(),
                    score_mask: None,
                    runs: vec![run(v)],
                })
                .collect(),
        }
    }

    #[test]
    fn folds_cover_every_recording_and_cv_equals_in_sample() {
        let r = report(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let cv = fixed_cv(&r, 2, 3, Metric::Broad).unwrap();
        let mut all: Vec<String> = cv.folds.iter().flat_map(|f| f.recordings.clone()).collect();
        all.sort();
        assert_eq!(all, ["r0", "r1", "r2", "r3", "r4"]);
        assert!((cv.held_out[0].mean - 3.0).abs() < 1e-12);
        assert!((cv.in_sample[0].mean - 3.0).abs() < 1e-12);
        assert_eq!(cv, fixed_cv(&r, 2, 3, Metric::Broad).unwrap(), "seeded");
        let md = markdown(&cv);
        assert!(md.contains(NOTE) && md.contains("| held-out mean (CV) | | 3.000 |"), "{md}");
        assert!(fixed_cv(&r, 6, 0, Metric::Broad).is_err());
    }
}
