//! Checks that `configs/madgwick_reference_code.toml` and `configs/mahony_reference_code.toml` reproduce the
//! BROAD paper's published Madgwick and Mahony results (TAGP parameters) on every trial.
//!
//! ```text
//! cargo run --release --example broad_published_check -- [BROAD_DIR]
//! ```
//!
//! `BROAD_DIR` (default `../shared/data/broad`) holds the trials (`csv/*.csv.gz`, or `*.csv.gz`
//! directly) and upstream's published results `results_{madgwick,mahony}_average_rmse.json` in
//! `reference_results/` (or `example_code/out/`, as in the upstream repository). Prints ours vs
//! published (total / heading / inclination RMSE, degrees) per trial and the largest |difference|;
//! exits with 1 when any trial differs by more than `TOLERANCE_DEG` in any metric, 2 on errors.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use magyq::eval::FilterConfig;
use magyq::eval::{BroadScore, run_filter};
use magyq::io::Record;

/// Largest accepted |ours − published| per trial and metric, degrees.
const TOLERANCE_DEG: f64 = 0.1;

/// (shipped config, upstream result file stem) of the reproductions.
const CHECKS: [(&str, &str); 2] =
    [("madgwick_reference_code", "madgwick"), ("mahony_reference_code", "mahony")];

/// (total, heading, inclination) RMSE, degrees.
type Rmse = [f64; 3];

/// Scores of every config on one trial, or why the trial failed.
type TrialScores = Result<Vec<Rmse>, String>;

fn main() -> ExitCode {
    match run() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// Runs every check; true when all trials agree within the tolerance.
fn run() -> Result<bool, String> {
    magyq::link_all_parts();
    let dir =
        PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "../shared/data/broad".into()));
    let trials = trial_files(&dir)?;
    let configs = CHECKS
        .iter()
        .map(|(config, _)| {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("configs/{config}.toml"));
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let published = CHECKS
        .iter()
        .map(|(_, stem)| published_results(&dir, stem))
        .collect::<Result<Vec<_>, _>>()?;
    let ours = score_all(&trials, &configs)?;

    let mut all_agree = true;
    for (c, (config, stem)) in CHECKS.iter().enumerate() {
        println!("\nconfigs/{config}.toml vs published {stem} (TAGP), RMSE in degrees");
        println!(
            "| {:<46} | ours total head incl | published total head incl | max abs diff |",
            "trial"
        );
        let mut worst = (0.0_f64, String::new());
        let (mut compared, mut differing) = (0, 0);
        for (t, path) in trials.iter().enumerate() {
            let name = trial_name(path);
            let o = ours[t][c];
            let Some(p) = lookup(&published[c], &name)? else {
                println!(
                    "| {name:<46} | {:6.3} {:6.3} {:6.3} | no published number |",
                    o[0], o[1], o[2]
                );
                continue;
            };
            // NaN (a run without scored samples) propagates and fails the check
            let diff = (0..3)
                .map(|i| (o[i] - p[i]).abs())
                .fold(0.0_f64, |a, b| if b > a || b.is_nan() { b } else { a });
            let differs = diff.is_nan() || diff > TOLERANCE_DEG;
            println!(
                "| {name:<46} | {:6.3} {:6.3} {:6.3} | {:6.3} {:6.3} {:6.3} | {diff:.2e}{} |",
                o[0],
                o[1],
                o[2],
                p[0],
                p[1],
                p[2],
                if differs { "  <-- differs" } else { "" }
            );
            compared += 1;
            differing += usize::from(differs);
            if diff > worst.0 {
                worst = (diff, name);
            }
        }
        if compared == 0 {
            return Err(format!("no trial of {} has a published {stem} number", dir.display()));
        }
        all_agree &= differing == 0;
        println!(
            "{config}: {compared} trials, max |ours − published| = {:.2e}° ({}); {differing} differ by more than {TOLERANCE_DEG}°",
            worst.0, worst.1
        );
    }
    println!(
        "\n{} (tolerance {TOLERANCE_DEG}° per trial and metric)",
        if all_agree { "all trials agree" } else { "some trials differ" }
    );
    Ok(all_agree)
}

/// The trial files: `dir/csv/*.csv.gz` when that folder exists, else `dir/*.csv.gz`; sorted.
fn trial_files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let csv = dir.join("csv");
    let folder = if csv.is_dir() { csv } else { dir.to_path_buf() };
    let entries = std::fs::read_dir(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| format!("{}: {e}", folder.display()))?.path();
        if path.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(".csv.gz")) {
            files.push(path);
        }
    }
    files.sort();
    if files.is_empty() {
        return Err(format!("no *.csv.gz trials in {}", folder.display()));
    }
    Ok(files)
}

fn trial_name(path: &Path) -> String {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    name.trim_end_matches(".csv.gz").to_owned()
}

/// Upstream's `results_<stem>_average_rmse.json` under `dir`, parsed.
fn published_results(dir: &Path, stem: &str) -> Result<serde_json::Value, String> {
    let file = format!("results_{stem}_average_rmse.json");
    let candidates =
        [dir.join("reference_results").join(&file), dir.join("example_code/out").join(&file)];
    let Some(path) = candidates.iter().find(|p| p.is_file()) else {
        return Err(format!(
            "{file} not found in {0}/reference_results or {0}/example_code/out",
            dir.display()
        ));
    };
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The published TAGP RMSEs of `trial`; None when the file has no entry for it.
fn lookup(results: &serde_json::Value, trial: &str) -> Result<Option<Rmse>, String> {
    let Some(entry) = results.get("trials").and_then(|t| t.get(trial)) else {
        return Ok(None);
    };
    let mut out = [0.0; 3];
    for (v, key) in
        out.iter_mut().zip(["total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"])
    {
        *v = entry
            .get("tagp_parameters")
            .and_then(|p| p.get(key))
            .and_then(serde_json::Value::as_f64)
            .ok_or_else(|| format!("published trials.{trial}.tagp_parameters.{key} missing"))?;
    }
    Ok(Some(out))
}

/// Every config on every trial, in parallel over trials: `[trial][config]`.
fn score_all(trials: &[PathBuf], configs: &[String]) -> Result<Vec<Vec<Rmse>>, String> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<TrialScores>>> =
        Mutex::new(trials.iter().map(|_| None).collect());
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get()).min(trials.len());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let t = next.fetch_add(1, Ordering::Relaxed);
                    let Some(path) = trials.get(t) else { break };
                    let r = score_trial(path, configs);
                    if let Ok(mut all) = results.lock() {
                        all[t] = Some(r);
                    }
                }
            });
        }
    });
    let results = results.into_inner().map_err(|_| "a worker panicked".to_owned())?;
    results
        .into_iter()
        .zip(trials)
        .map(|(r, path)| r.unwrap_or_else(|| Err(format!("{}: not run", path.display()))))
        .collect()
}

/// Every config on one trial (read once).
fn score_trial(path: &Path, configs: &[String]) -> TrialScores {
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let records: Vec<Record> = magyq::io::open_input(path)
        .map_err(|e| at(&e))?
        .collect::<Result<_, _>>()
        .map_err(|e| at(&e))?;
    configs
        .iter()
        .map(|text| {
            let cfg = FilterConfig::from_toml_str(text, "check").map_err(|e| at(&e))?;
            let mut filter = cfg.build().map_err(|e| at(&e))?;
            let report =
                run_filter(filter.as_mut(), records.iter().copied().map(Ok), |_, _, _| Ok(()))
                    .map_err(|e| at(&e))?;
            let s: BroadScore = report.score.ok_or_else(|| at(&"no truth to score against"))?;
            Ok([s.total_rmse_deg, s.heading_rmse_deg, s.inclination_rmse_deg])
        })
        .collect()
}
