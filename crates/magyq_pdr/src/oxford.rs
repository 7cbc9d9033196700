//! The Oxford step-counter validation walks (Salvi et al. 2018; layout of
//! `shared/data/oxford-step-counter`): reader, step-count scoring, and the leave-one-user-out
//! protocol for the detector parameters.

use std::path::{Path, PathBuf};

use crate::{DetectorParams, PdrError, detect_steps};

/// One walk: accelerometer samples and the three reference counts.
#[derive(Debug, Clone, PartialEq)]
pub struct OxfordTrace {
    /// `user1_hand` (the file name without its trailing `_<timestamp>`).
    pub name: String,
    /// `user1`.
    pub user: String,
    /// The file.
    pub path: PathBuf,
    /// `(t_s, [ax, ay, az])`, t from the first kept row.
    pub samples: Vec<(f64, [f64; 3])>,
    /// Ground-truth steps: max − min of `steps_gt`.
    pub gt_steps: u64,
    /// The app algorithm's steps (max − min of `steps_algo`).
    pub app_steps: u64,
    /// The hardware counter's steps; None when the column is always 0 (user1).
    pub hw_steps: Option<u64>,
}

/// Reads one trace CSV (no header: `timestamp_ns, ax, ay, az, steps_algo, steps_gt, steps_hw`).
/// The first row (all zeros, sensor warm-up) and any row whose accelerations are all zero are
/// skipped; a malformed row is an error naming its line.
pub fn read_trace(path: &Path) -> Result<OxfordTrace, PdrError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| PdrError::Io { path: path.to_path_buf(), source })?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("trace").to_string();
    let name = match stem.rsplit_once('_') {
        Some((head, tail)) if tail.chars().all(|c| c.is_ascii_digit()) => head.to_string(),
        _ => stem.clone(),
    };
    let user = name.split('_').next().unwrap_or(&name).to_string();
    let mut samples = Vec::new();
    let mut t0: Option<i64> = None;
    let mut counts = [[u64::MAX, 0u64]; 3]; // min, max of algo, gt, hw
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let bad = |reason: String| PdrError::Data { path: path.to_path_buf(), line: i + 1, reason };
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 7 {
            return Err(bad(format!("{} fields, expected 7", f.len())));
        }
        let ts: i64 = f[0].parse().map_err(|_| bad(format!("timestamp {:?}", f[0])))?;
        let mut a = [0.0; 3];
        for k in 0..3 {
            a[k] = f[1 + k].parse().map_err(|_| bad(format!("acceleration {:?}", f[1 + k])))?;
        }
        if a == [0.0; 3] {
            continue;
        }
        for k in 0..3 {
            let c: u64 = f[4 + k].parse().map_err(|_| bad(format!("step count {:?}", f[4 + k])))?;
            counts[k][0] = counts[k][0].min(c);
            counts[k][1] = counts[k][1].max(c);
        }
        let t0 = *t0.get_or_insert(ts);
        samples.push(((ts - t0) as f64 * 1e-9, a));
    }
    if samples.is_empty() {
        return Err(PdrError::Dataset { path: path.to_path_buf(), reason: "no samples".into() });
    }
    let span = |k: usize| counts[k][1].saturating_sub(counts[k][0]);
    Ok(OxfordTrace {
        name,
        user,
        path: path.to_path_buf(),
        samples,
        gt_steps: span(1),
        app_steps: span(0),
        hw_steps: (counts[2][1] > 0).then(|| span(2)),
    })
}

/// Every `*.csv` of `dir/validation` (or of `dir` itself), sorted by name.
pub fn read_dataset(dir: &Path) -> Result<Vec<OxfordTrace>, PdrError> {
    let sub = dir.join("validation");
    let folder = if sub.is_dir() { sub } else { dir.to_path_buf() };
    let rd = std::fs::read_dir(&folder)
        .map_err(|source| PdrError::Io { path: folder.clone(), source })?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(PdrError::Dataset { path: folder, reason: "no .csv traces".into() });
    }
    files.iter().map(|f| read_trace(f)).collect()
}

/// Signed error in percent of the ground truth.
pub fn error_pct(count: u64, gt: u64) -> f64 {
    if gt == 0 { f64::NAN } else { (count as f64 - gt as f64) / gt as f64 * 100.0 }
}

/// Steps the detector finds on a trace.
pub fn count_steps(p: DetectorParams, trace: &OxfordTrace) -> Result<u64, PdrError> {
    Ok(detect_steps(p, trace.samples.iter().copied())?.len() as u64)
}

/// Mean and max of |error %| of `p` over `traces`.
pub fn score(p: DetectorParams, traces: &[&OxfordTrace]) -> Result<(f64, f64), PdrError> {
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    for t in traces {
        let e = error_pct(count_steps(p, t)?, t.gt_steps).abs();
        sum += e;
        max = max.max(e);
    }
    Ok((sum / traces.len().max(1) as f64, max))
}

/// The parameter grid of the leave-one-user-out protocol: the five detector parameters that
/// matter most, around the defaults (4 · 4 · 3 · 3 · 2 = 288 sets).
pub fn grid(base: DetectorParams) -> Vec<DetectorParams> {
    let mut out = Vec::new();
    for threshold_sd in [0.25, 0.5, 0.75, 1.0] {
        for interval_fraction in [0.0, 0.4, 0.5, 0.6] {
            for min_interval_s in [0.25, 0.3, 0.35] {
                for lowpass_hz in [2.0, 3.0, 4.0] {
                    for max_min_interval_s in [0.45, 9.0] {
                        out.push(DetectorParams {
                            threshold_sd,
                            interval_fraction,
                            min_interval_s,
                            lowpass_hz,
                            max_min_interval_s,
                            ..base
                        });
                    }
                }
            }
        }
    }
    out
}

/// One held-out fold: the parameters chosen on the other users, and the held-out counts.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOutFold {
    /// The held-out user.
    pub user: String,
    /// Parameters with the lowest mean |error| on the other users.
    pub chosen: DetectorParams,
    /// Their training mean |error| %.
    pub train_mean_abs_pct: f64,
    /// `(trace name, detected steps)` of the held-out user's traces.
    pub counts: Vec<(String, u64)>,
}

/// Leave-one-user-out: for each user, choose the grid point with the lowest mean |error| on
/// the others (first one on ties, grid order), then count the held-out user's steps with it.
pub fn leave_one_user_out(
    traces: &[OxfordTrace],
    grid: &[DetectorParams],
) -> Result<Vec<HeldOutFold>, PdrError> {
    let mut users: Vec<String> = traces.iter().map(|t| t.user.clone()).collect();
    users.sort();
    users.dedup();
    if users.len() < 2 {
        return Err(PdrError::Dataset {
            path: traces.first().map(|t| t.path.clone()).unwrap_or_default(),
            reason: "leave-one-user-out needs traces of at least two users".into(),
        });
    }
    // Score each grid point on each trace once.
    let mut table = vec![vec![0.0_f64; traces.len()]; grid.len()];
    for (g, p) in grid.iter().enumerate() {
        for (k, t) in traces.iter().enumerate() {
            table[g][k] = error_pct(count_steps(*p, t)?, t.gt_steps).abs();
        }
    }
    let mut folds = Vec::new();
    for user in &users {
        let train: Vec<usize> = (0..traces.len()).filter(|&k| &traces[k].user != user).collect();
        let mut best = (f64::INFINITY, 0usize);
        for (g, row) in table.iter().enumerate() {
            let m = train.iter().map(|&k| row[k]).sum::<f64>() / train.len() as f64;
            if m < best.0 {
                best = (m, g);
            }
        }
        let chosen = grid[best.1];
        let mut counts = Vec::new();
        for t in traces.iter().filter(|t| &t.user == user) {
            counts.push((t.name.clone(), count_steps(chosen, t)?));
        }
        folds.push(HeldOutFold { user: user.clone(), chosen, train_mean_abs_pct: best.0, counts });
    }
    Ok(folds)
}
