//! `magyq eval --dataset tyrex-pdr --path DIR --configs PDR.toml`: per tyrex trial and carrying
//! mode, detected steps against the steps visible in the Qualisys positions
//! (`magyq_pdr::reference`), and the PDR track against the Qualisys track.
//!
//! Step lengths: Eq 47 with `a` (and `b`) fitted by least squares on the same user's *other*
//! trials of the same gait (walking or running; leave one trial out; each trial's known length =
//! its smoothed reference path while walking), so no trial's own length enters its track. The track starts at the reference
//! position of its first step; its heading is the filter's (magnetic north) plus the room's
//! declination (+1.47°, dataset README).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use magyq_eval::Recording;
use magyq_eval::groups::{tyrex_gyro_biases, tyrex_trials};
use magyq_io::read_columns;
use magyq_pdr::{
    CalibrationWalk, FreeParams, Known, PdrStep, ReferenceStepParams, StepLengthParams, calibrate,
    reference_steps,
};
use serde_json::json;

use super::run::{load, run_records};
use crate::CliError;
use crate::eval::EvalArgs;

/// Declination in the tyrex room (WMM2015, dataset README), rad.
const DECLINATION_RAD: f64 = 1.47 * std::f64::consts::PI / 180.0;

/// One trial's result.
struct Trial {
    name: String,
    user: String,
    motion: String,
    ref_steps: f64,
    ref_path_m: f64,
    walking_s: f64,
    steps: Vec<PdrStep>,
    /// Reference (north, east) at the steps' times (NaN where the reference is invalid).
    ref_at_steps: Vec<(f64, f64)>,
    /// Filled after the leave-one-out fit.
    score: Option<Score>,
    /// How the step length was obtained.
    fit: String,
}

#[derive(Clone, Copy)]
struct Score {
    distance_m: f64,
    mean_err_m: f64,
    final_err_m: f64,
    params: StepLengthParams,
}

/// Reference positions (east, north, up) with invalid rows linearly interpolated, and the
/// raw (NaN where invalid) north/east for scoring.
struct Reference {
    t: Vec<f64>,
    filled: Vec<[f64; 3]>,
    raw: Vec<(f64, f64)>,
}

fn read_reference(path: &Path) -> Result<Reference, CliError> {
    let c = read_columns(path, &["t_s", "ref_px", "ref_py", "ref_pz", "ref_valid"])
        .map_err(CliError::run)?;
    let n = c[0].len();
    let valid: Vec<bool> = (0..n)
        .map(|i| {
            c[4][i] == 1.0 && c[1][i].is_finite() && c[2][i].is_finite() && c[3][i].is_finite()
        })
        .collect();
    let good: Vec<usize> = (0..n).filter(|&i| valid[i]).collect();
    if good.len() < 2 {
        return Err(CliError::run(anyhow!(
            "{}: fewer than two valid reference rows",
            path.display()
        )));
    }
    let mut filled = Vec::with_capacity(n);
    let mut j = 0;
    for i in 0..n {
        while j + 1 < good.len() && good[j + 1] <= i {
            j += 1;
        }
        let (a, b) = (good[j], good[(j + 1).min(good.len() - 1)]);
        let w = if b > a && i > a { ((i - a) as f64 / (b - a) as f64).min(1.0) } else { 0.0 };
        filled.push([1, 2, 3].map(|k| c[k][a] + w * (c[k][b] - c[k][a])));
    }
    let raw =
        (0..n).map(|i| if valid[i] { (c[2][i], c[1][i]) } else { (f64::NAN, f64::NAN) }).collect();
    Ok(Reference { t: c[0].clone(), filled, raw })
}

/// The reference (north, east) at time `t` (nearest row; NaN outside or where invalid).
fn ref_at(r: &Reference, t: f64) -> (f64, f64) {
    let i = r.t.partition_point(|&x| x < t);
    if i >= r.t.len() || (i > 0 && (t - r.t[i - 1]) < (r.t[i] - t)) {
        return r.raw[i.saturating_sub(1).min(r.raw.len() - 1)];
    }
    r.raw[i]
}

fn trial_files(args: &EvalArgs) -> Result<Vec<PathBuf>, CliError> {
    let folder =
        crate::eval::dataset::recordings_folder(&args.path, crate::eval::Dataset::TyrexPdr);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
        .with_context(|| format!("--path {}: cannot list", folder.display()))
        .map_err(CliError::config)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.to_string_lossy().ends_with(".csv.gz") || p.extension().is_some_and(|e| e == "csv")
        })
        .filter(|p| {
            let n = magyq_eval::recording::recording_name(p);
            args.trials.is_empty() || args.trials.iter().any(|s| n.contains(s.as_str()))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(CliError::config(anyhow!(
            "--path {}: no tyrex trial (merged_100hz/*.csv.gz) found{}",
            args.path.display(),
            if args.trials.is_empty() {
                String::new()
            } else {
                format!(" matching {:?}", args.trials)
            }
        )));
    }
    Ok(files)
}

/// The track of `steps` with lengths from `p`, from (0, 0); heading + declination.
fn track(steps: &[PdrStep], p: &StepLengthParams) -> Vec<(f64, f64)> {
    let (mut n, mut e) = (0.0, 0.0);
    steps
        .iter()
        .map(|s| {
            let l = p.length_m(s.freq_hz);
            let h = s.heading_rad + DECLINATION_RAD;
            if h.is_finite() {
                n += l * h.cos();
                e += l * h.sin();
            }
            (n, e)
        })
        .collect()
}

fn score(t: &Trial, p: StepLengthParams) -> Score {
    let tr = track(&t.steps, &p);
    let distance_m = t.steps.iter().map(|s| p.length_m(s.freq_hz)).sum();
    // origin: the reference at the first step with a valid reference
    let origin = t.ref_at_steps.iter().zip(&tr).find(|(r, _)| r.0.is_finite());
    let (mut sum, mut k, mut last) = (0.0, 0usize, f64::NAN);
    if let Some((r0, p0)) = origin {
        for (r, q) in t.ref_at_steps.iter().zip(&tr) {
            if !r.0.is_finite() {
                continue;
            }
            let dn = (q.0 - p0.0 + r0.0) - r.0;
            let de = (q.1 - p0.1 + r0.1) - r.1;
            let err = dn.hypot(de);
            sum += err;
            k += 1;
            last = err;
        }
    }
    let mean = if k > 0 { sum / k as f64 } else { f64::NAN };
    Score { distance_m, mean_err_m: mean, final_err_m: last, params: p }
}

pub(crate) fn run(args: &EvalArgs) -> Result<(), CliError> {
    if !args.path.is_dir() {
        return Err(CliError::config(anyhow!(
            "--path {}: not a folder (give the tyrex folder, with merged_100hz/ and trials.json)",
            args.path.display()
        )));
    }
    let config = match args.configs.as_slice() {
        [one] if one.is_file() => one.clone(),
        _ => {
            return Err(CliError::config(anyhow!(
                "--dataset tyrex-pdr takes one --configs FILE, a PDR config with a heading filter (e.g. configs/pdr/mekf_robust.toml)"
            )));
        }
    };
    let meta_path = args.path.join("trials.json");
    let meta = tyrex_trials(&meta_path).map_err(CliError::run)?;
    let cal = args.path.join("calibration_gyro_bias.json");
    let biases = if !args.raw_gyro && cal.is_file() {
        tyrex_gyro_biases(&meta, &cal).map_err(CliError::run)?
    } else {
        BTreeMap::new()
    };
    let files = trial_files(args)?;
    let ref_params = ReferenceStepParams::default();
    let mut trials = Vec::with_capacity(files.len());
    let mut config_name = String::new();
    let mut base_length = StepLengthParams::default();
    for (i, f) in files.iter().enumerate() {
        let name = magyq_eval::recording::recording_name(f);
        let m = meta.get(&name).ok_or_else(|| {
            CliError::run(anyhow!(
                "{}: trial {name} is not in {}",
                f.display(),
                meta_path.display()
            ))
        })?;
        let mut loaded = load(&config, &args.input_map)?;
        if loaded.filter.is_none() {
            return Err(CliError::config(anyhow!(
                "{}: [heading] filter is not set: the track needs a heading",
                config.display()
            )));
        }
        config_name.clone_from(&loaded.cfg.name);
        base_length = loaded.cfg.step_length;
        let rec = Recording { gyro_bias_rad_s: biases.get(&name).copied(), ..Recording::file(f) };
        let data = rec.load(&loaded.spec).map_err(CliError::run)?;
        let run =
            run_records(&mut loaded, f, data.records.iter().cloned().map(Ok), &data.description)?;
        let reference = read_reference(f)?;
        let dt = (reference.t.last().copied().unwrap_or(0.0) - reference.t[0])
            / (reference.t.len().max(2) - 1) as f64;
        let rs = reference_steps(dt, &reference.filled, &ref_params);
        let ref_at_steps = run.steps.iter().map(|s| ref_at(&reference, s.t_s)).collect();
        if !args.quiet {
            eprintln!(
                "[{}/{}] {name}: {} steps, reference {:.0}",
                i + 1,
                files.len(),
                run.steps.len(),
                rs.steps
            );
        }
        trials.push(Trial {
            name,
            user: m.user.clone(),
            motion: m.motion.clone(),
            ref_steps: rs.steps,
            ref_path_m: rs.path_m,
            walking_s: rs.walking_s,
            steps: run.steps,
            ref_at_steps,
            score: None,
            fit: String::new(),
        });
    }
    // leave one trial out within each user and gait: fit a and b (c fixed) on the user's other
    // walking (running) trials with steps, a alone when there is only one
    for i in 0..trials.len() {
        let walks: Vec<CalibrationWalk> = trials
            .iter()
            .enumerate()
            .filter(|(j, o)| {
                *j != i
                    && o.user == trials[i].user
                    && running(&o.motion) == running(&trials[i].motion)
                    && o.ref_path_m > 5.0
                    && !o.steps.is_empty()
            })
            .map(|(_, o)| CalibrationWalk {
                height_m: base_length.height_m,
                freqs_hz: o.steps.iter().map(|s| s.freq_hz).collect(),
                known: Known::Distance(o.ref_path_m),
            })
            .collect();
        let free = FreeParams { a: true, b: walks.len() >= 2, c: false };
        let (params, fit) = if walks.is_empty() {
            (base_length, "none (no other trial of the user): the config's".to_owned())
        } else {
            let c = calibrate(&walks, base_length, free).map_err(|e| {
                CliError::run(anyhow!("{}: Eq 47 fit on the other trials: {e}", trials[i].name))
            })?;
            let what = if free.b { "a, b" } else { "a" };
            (c.params, format!("{what} on {} other trials of the user", walks.len()))
        };
        let s = score(&trials[i], params);
        trials[i].score = Some(s);
        trials[i].fit = fit;
    }
    let md = markdown(&config_name, &trials);
    let report = report_json(&config_name, &trials);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("--out {}: cannot create", args.out.display()))
        .map_err(CliError::run)?;
    let md_path = args.out.join("tyrex_pdr.md");
    let json_path = args.out.join("tyrex_pdr.json");
    let json_text = serde_json::to_string_pretty(&report).map_err(CliError::run)?;
    for (p, b) in [(&md_path, md.as_bytes()), (&json_path, json_text.as_bytes())] {
        magyq_eval::write_atomic(p, b).map_err(CliError::run)?;
    }
    if !args.quiet {
        print!("{md}");
        eprintln!("wrote {} and {}", md_path.display(), json_path.display());
    }
    Ok(())
}

/// tyrex's running motions (`runningpocket`, `runninghand`): their own gait for Eq 47.
fn running(motion: &str) -> bool {
    motion.starts_with("running")
}

fn err_pct(detected: usize, reference: f64) -> f64 {
    if reference > 0.0 { (detected as f64 - reference) / reference * 100.0 } else { f64::NAN }
}

fn markdown(name: &str, trials: &[Trial]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# tyrex PDR: steps and track per carrying mode\n");
    let _ = writeln!(
        s,
        "PDR config `{name}`. Reference steps: counted from the Qualisys positions (stride periodicity of the device's vertical and horizontal-speed oscillation, docs/pdr.md). Step lengths: Eq 47 with a, b fitted on the same user's other trials of the same gait, walking or running (leave one trial out, known length = smoothed reference path). Track error: horizontal distance to the reference at each step (track started at the reference), mean over the steps and at the last one.\n"
    );
    let _ = writeln!(
        s,
        "| mode | trials | ref. steps | detected | step error % | mean abs. step error % | ref. path m | PDR m | mean track error m | final error m |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut modes: BTreeMap<&str, Vec<&Trial>> = BTreeMap::new();
    for t in trials {
        modes.entry(t.motion.as_str()).or_default().push(t);
    }
    let mut all: Vec<&Trial> = Vec::new();
    for (mode, ts) in &modes {
        row(&mut s, mode, ts);
        all.extend(ts.iter().copied());
    }
    row(&mut s, "**all**", &all);
    let _ = writeln!(s, "\nPer trial:\n");
    let _ = writeln!(
        s,
        "| trial | mode | ref. steps | detected | error % | walking s | ref. path m | PDR m | mean track error m | final error m |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for t in trials {
        let sc = t.score;
        let _ = writeln!(
            s,
            "| {} | {} | {:.0} | {} | {:+.1} | {:.0} | {:.1} | {:.1} | {:.2} | {:.2} |",
            t.name,
            t.motion,
            t.ref_steps,
            t.steps.len(),
            err_pct(t.steps.len(), t.ref_steps),
            t.walking_s,
            t.ref_path_m,
            sc.map_or(f64::NAN, |c| c.distance_m),
            sc.map_or(f64::NAN, |c| c.mean_err_m),
            sc.map_or(f64::NAN, |c| c.final_err_m),
        );
    }
    s
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v.filter(|x| x.is_finite()) {
        s += x;
        n += 1;
    }
    if n > 0 { s / n as f64 } else { f64::NAN }
}

fn row(s: &mut String, mode: &str, ts: &[&Trial]) {
    let r: f64 = ts.iter().map(|t| t.ref_steps).sum();
    let d: usize = ts.iter().map(|t| t.steps.len()).sum();
    let _ = writeln!(
        s,
        "| {mode} | {} | {r:.0} | {d} | {:+.1} | {:.1} | {:.1} | {:.1} | {:.2} | {:.2} |",
        ts.len(),
        err_pct(d, r),
        mean(ts.iter().map(|t| err_pct(t.steps.len(), t.ref_steps).abs())),
        mean(ts.iter().map(|t| t.ref_path_m)),
        mean(ts.iter().map(|t| t.score.map_or(f64::NAN, |c| c.distance_m))),
        mean(ts.iter().map(|t| t.score.map_or(f64::NAN, |c| c.mean_err_m))),
        mean(ts.iter().map(|t| t.score.map_or(f64::NAN, |c| c.final_err_m))),
    );
}

fn report_json(name: &str, trials: &[Trial]) -> serde_json::Value {
    let rows: Vec<_> = trials
        .iter()
        .map(|t| {
            let sc = t.score;
            json!({
                "trial": t.name,
                "user": t.user,
                "motion": t.motion,
                "reference_steps": t.ref_steps,
                "detected": t.steps.len(),
                "step_error_pct": err_pct(t.steps.len(), t.ref_steps),
                "walking_s": t.walking_s,
                "reference_path_m": t.ref_path_m,
                "pdr_distance_m": sc.map(|c| c.distance_m),
                "mean_track_error_m": sc.map(|c| c.mean_err_m),
                "final_track_error_m": sc.map(|c| c.final_err_m),
                "step_length": sc.map(|c| c.params),
                "step_length_fit": t.fit,
            })
        })
        .collect();
    json!({ "dataset": "tyrex-pdr", "config": name, "trials": rows })
}
