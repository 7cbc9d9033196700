//! Step length, paper Eq 47 (math §9, the paper's §7), and its least-squares calibration.
//!
//! `s = h · (a · f_step + b) + c` with `h` the walker's height (m), `f_step` the step frequency
//! (Hz), `a` (s), `b` (1) and `c` (m) per walker (Renaudin & Combettes 2014 §7, after their
//! ref. [25]).

use serde::{Deserialize, Serialize};

use crate::PdrError;

/// The Eq 47 parameters (`[step_length]` of a PDR config).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StepLengthParams {
    /// Walker height h, m. Default 1.75.
    pub height_m: f64,
    /// Frequency gain a, s. Default 0.2 (uncalibrated placeholder: 0.72 m at 1.8 Hz, h = 1.75 m).
    pub a: f64,
    /// Height factor b (dimensionless). Default 0.05.
    pub b: f64,
    /// Offset c, m. Default 0.0.
    pub c: f64,
}

impl Default for StepLengthParams {
    fn default() -> Self {
        Self { height_m: 1.75, a: 0.2, b: 0.05, c: 0.0 }
    }
}

/// Steps are never shorter than this (a model extrapolated to very low frequencies), m.
pub const MIN_STEP_M: f64 = 0.0;
/// Steps are never longer than this, m.
pub const MAX_STEP_M: f64 = 2.5;

impl StepLengthParams {
    /// Checks the values; the error names the key under `prefix`.
    pub fn validate(&self, prefix: &str) -> Result<(), PdrError> {
        for (k, v) in [("height_m", self.height_m), ("a", self.a), ("b", self.b), ("c", self.c)] {
            if !v.is_finite() {
                return Err(PdrError::Value {
                    key: format!("{prefix}.{k}"),
                    reason: format!("must be finite, got {v}"),
                });
            }
        }
        if !(self.height_m > 0.3 && self.height_m < 3.0) {
            return Err(PdrError::Value {
                key: format!("{prefix}.height_m"),
                reason: format!("must be a height in metres (0.3 … 3), got {}", self.height_m),
            });
        }
        Ok(())
    }

    /// Eq 47: the length of a step at frequency `freq_hz`, clamped to [0, 2.5] m.
    pub fn length_m(&self, freq_hz: f64) -> f64 {
        let s = self.height_m * (self.a * freq_hz + self.b) + self.c;
        if s.is_finite() { s.clamp(MIN_STEP_M, MAX_STEP_M) } else { 0.0 }
    }
}

/// One calibration walk: its steps' frequencies and what is known about it.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationWalk {
    /// The walker's height, m.
    pub height_m: f64,
    /// Step frequencies of the walk's detected steps, Hz.
    pub freqs_hz: Vec<f64>,
    /// What is known.
    pub known: Known,
}

/// The reference of a calibration walk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Known {
    /// The walked distance, m: one equation Σ_k s_k = D.
    Distance(f64),
    /// The walking speed, m/s: one equation per step, s_k = v / f_k (the paper's §8.3 fit).
    Speed(f64),
}

/// Which parameters the fit may change; fixed ones keep the value of `start`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FreeParams {
    /// Fit a.
    pub a: bool,
    /// Fit b.
    pub b: bool,
    /// Fit c.
    pub c: bool,
}

/// Result of a calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// The fitted parameters (height from `start`).
    pub params: StepLengthParams,
    /// RMS residual of the equations, m.
    pub rms_residual_m: f64,
    /// Number of equations.
    pub equations: usize,
}

/// Least-squares fit of the free ones of {a, b, c} (Eq 47 is linear in them).
///
/// Rows: a distance walk gives `[h Σf, h N, N] · [a b c]ᵀ = D`, a speed walk one row
/// `[h f_k, h, 1] · [a b c]ᵀ = v / f_k` per step. With one walker (one h) the b and c columns
/// are collinear (math §9, identifiability): the fit then refuses unless b or c is fixed.
pub fn calibrate(
    walks: &[CalibrationWalk],
    start: StepLengthParams,
    free: FreeParams,
) -> Result<Calibration, PdrError> {
    let idx: Vec<usize> =
        [free.a, free.b, free.c].iter().enumerate().filter(|(_, f)| **f).map(|(i, _)| i).collect();
    if idx.is_empty() {
        return Err(PdrError::Calibration("no parameter is free".into()));
    }
    let fixed = [start.a, start.b, start.c];
    let mut rows: Vec<([f64; 3], f64)> = Vec::new();
    for (w, walk) in walks.iter().enumerate() {
        let h = walk.height_m;
        if !(h.is_finite() && h > 0.0) {
            return Err(PdrError::Calibration(format!("walk {w}: height {h} is not a height")));
        }
        if walk.freqs_hz.iter().any(|f| !(f.is_finite() && *f > 0.0)) {
            return Err(PdrError::Calibration(format!("walk {w}: a step frequency is not > 0")));
        }
        if walk.freqs_hz.is_empty() {
            return Err(PdrError::Calibration(format!("walk {w}: no steps")));
        }
        match walk.known {
            Known::Distance(d) => {
                if !(d.is_finite() && d > 0.0) {
                    return Err(PdrError::Calibration(format!("walk {w}: distance {d} m")));
                }
                let n = walk.freqs_hz.len() as f64;
                let sf: f64 = walk.freqs_hz.iter().sum();
                rows.push(([h * sf, h * n, n], d));
            }
            Known::Speed(v) => {
                if !(v.is_finite() && v > 0.0) {
                    return Err(PdrError::Calibration(format!("walk {w}: speed {v} m/s")));
                }
                for f in &walk.freqs_hz {
                    rows.push(([h * f, h, 1.0], v / f));
                }
            }
        }
    }
    // Reduce to the free columns: y - Σ_fixed x_j θ_j = Σ_free x_j θ_j.
    let m = idx.len();
    let mut ata = [[0.0_f64; 3]; 3];
    let mut atb = [0.0_f64; 3];
    for (x, y) in &rows {
        let mut r = *y;
        for j in 0..3 {
            if !idx.contains(&j) {
                r -= x[j] * fixed[j];
            }
        }
        for (ii, &i) in idx.iter().enumerate() {
            atb[ii] += x[i] * r;
            for (jj, &j) in idx.iter().enumerate() {
                ata[ii][jj] += x[i] * x[j];
            }
        }
    }
    if rows.len() < m {
        return Err(PdrError::Calibration(format!(
            "{} equation(s) for {m} free parameter(s): add walks (a distance walk is one equation) or fix parameters",
            rows.len()
        )));
    }
    let theta = solve_spd(&ata, &atb, m).ok_or_else(|| {
        PdrError::Calibration(
            "the free parameters are not identifiable from these walks (with one walker's height, b and c are collinear: fix b or c; with distance walks at one cadence, a and the rest are too)".into(),
        )
    })?;
    let mut all = fixed;
    for (ii, &i) in idx.iter().enumerate() {
        all[i] = theta[ii];
    }
    let mut ss = 0.0;
    for (x, y) in &rows {
        let r = y - (x[0] * all[0] + x[1] * all[1] + x[2] * all[2]);
        ss += r * r;
    }
    Ok(Calibration {
        params: StepLengthParams { height_m: start.height_m, a: all[0], b: all[1], c: all[2] },
        rms_residual_m: (ss / rows.len() as f64).sqrt(),
        equations: rows.len(),
    })
}

/// Solves the m×m (m ≤ 3) normal equations by Gaussian elimination with partial pivoting,
/// after scaling to a unit diagonal; `None` when the matrix is numerically singular.
fn solve_spd(a: &[[f64; 3]; 3], b: &[f64; 3], m: usize) -> Option<[f64; 3]> {
    let mut d = [1.0_f64; 3];
    for i in 0..m {
        if a[i][i].is_nan() || a[i][i] <= 0.0 {
            return None;
        }
        d[i] = 1.0 / a[i][i].sqrt();
    }
    let mut s = [[0.0_f64; 4]; 3];
    for i in 0..m {
        for j in 0..m {
            s[i][j] = a[i][j] * d[i] * d[j];
        }
        s[i][3] = b[i] * d[i];
    }
    for col in 0..m {
        let piv = (col..m).max_by(|&x, &y| s[x][col].abs().total_cmp(&s[y][col].abs()))?;
        if s[piv][col].abs() < 1e-9 {
            return None;
        }
        s.swap(col, piv);
        for r in 0..m {
            if r != col {
                let f = s[r][col] / s[col][col];
                let pivot_row = s[col];
                for (v, p) in s[r].iter_mut().zip(pivot_row).skip(col) {
                    *v -= f * p;
                }
            }
        }
    }
    let mut x = [0.0_f64; 3];
    for i in 0..m {
        x[i] = s[i][3] / s[i][i] * d[i];
    }
    Some(x)
}
