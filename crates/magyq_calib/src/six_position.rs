//! Accelerometer offset o and per-axis scale s from static segments: a_cal = diag(s) (a − o).
//!
//! Static segments are runs of windows of [`StaticOptions::window_s`] in which every axis of
//! the accelerometer (and of the gyroscope, when present) varies less than a limit; their means
//! a_j should satisfy ‖diag(s) (a_j − o)‖ = g. The six parameters are fitted by
//! Levenberg–Marquardt on r_j = ‖diag(s) (a_j − o)‖ − g (the "six-position" or multi-position
//! calibration). It needs at least six distinct orientations with each axis once up and once
//! down (within 60°), or the offset and scale of an axis are not separable.

use nalgebra::{SMatrix, SVector, Vector3};
use serde::Serialize;

use crate::error::CalibError;

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// The method's name, for reports.
pub const METHOD: &str =
    "six-position: static segments, Levenberg–Marquardt on ‖diag(s) (a − o)‖ = g";

/// One reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccReading {
    /// Time, s.
    pub t_s: f64,
    /// Specific force, m/s², body axes.
    pub acc_m_s2: Vector3<f64>,
    /// Angular rate, rad/s, when the record has one.
    pub gyro_rad_s: Option<Vector3<f64>>,
}

/// How static segments are found.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticOptions {
    /// Window length, s.
    pub window_s: f64,
    /// Largest standard deviation of any accelerometer axis in a static window, m/s².
    pub max_acc_std_m_s2: f64,
    /// Largest standard deviation of any gyroscope axis in a static window, rad/s.
    pub max_gyro_std_rad_s: f64,
    /// Shortest static segment kept, s.
    pub min_duration_s: f64,
    /// A static window whose mean differs by more than this from its segment's starts a new
    /// segment, m/s².
    pub max_step_m_s2: f64,
}

impl Default for StaticOptions {
    fn default() -> Self {
        Self {
            window_s: 0.5,
            max_acc_std_m_s2: 0.1,
            max_gyro_std_rad_s: 0.05,
            min_duration_s: 1.0,
            max_step_m_s2: 0.5,
        }
    }
}

/// A static segment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StaticSegment {
    /// First reading's time, s.
    pub start_s: f64,
    /// Last reading's time, s.
    pub end_s: f64,
    /// Readings in it.
    pub readings: usize,
    /// Mean specific force, m/s².
    pub mean_acc_m_s2: Vector3<f64>,
}

/// An accelerometer calibration and how well it fits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccFit {
    /// Offset o, m/s².
    pub offset_m_s2: Vector3<f64>,
    /// Scale s per axis.
    pub scale: Vector3<f64>,
    /// g the fit used, m/s².
    pub gravity_m_s2: f64,
    /// RMS over the segments of ‖diag(s) (a_j − o)‖ − g, m/s².
    pub residual_rms_m_s2: f64,
    /// Static segments used.
    pub segments_used: usize,
    /// Distinct orientations among them (more than 30° apart).
    pub orientations: usize,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

/// Mean and largest per-axis standard deviation of a set of vectors.
fn moments(v: impl Iterator<Item = Vector3<f64>> + Clone) -> (Vector3<f64>, f64, usize) {
    let n = v.clone().count();
    if n == 0 {
        return (Vector3::zeros(), 0.0, 0);
    }
    let mean = v.clone().sum::<Vector3<f64>>() / n as f64;
    let var = v.map(|x| (x - mean).component_mul(&(x - mean))).sum::<Vector3<f64>>()
        / (n.max(2) - 1) as f64;
    (mean, var.max().sqrt(), n)
}

/// The static segments of `readings` (finite readings in time order).
pub fn static_segments(readings: &[AccReading], opts: &StaticOptions) -> Vec<StaticSegment> {
    let mut segments: Vec<StaticSegment> = Vec::new();
    let mut open: Option<(StaticSegment, Vector3<f64>)> = None; // segment, sum of readings
    let mut close = |open: &mut Option<(StaticSegment, Vector3<f64>)>| {
        if let Some((s, _)) = open.take()
            && s.end_s - s.start_s >= opts.min_duration_s
        {
            segments.push(s);
        }
    };
    let mut start = 0;
    while start < readings.len() {
        let t0 = readings[start].t_s;
        let end = start
            + readings[start..].iter().take_while(|r| r.t_s < t0 + opts.window_s).count().max(1);
        let w = &readings[start..end];
        start = end;
        let (mean, acc_std, n) = moments(w.iter().map(|r| r.acc_m_s2));
        let gyro = w.iter().filter_map(|r| r.gyro_rad_s);
        let (_, gyro_std, _) = moments(gyro);
        let still =
            n >= 3 && acc_std <= opts.max_acc_std_m_s2 && gyro_std <= opts.max_gyro_std_rad_s;
        if !still {
            close(&mut open);
            continue;
        }
        let sum = w.iter().map(|r| r.acc_m_s2).sum::<Vector3<f64>>();
        let t_end = w[w.len() - 1].t_s;
        match open.as_mut() {
            Some((s, total)) if (mean - s.mean_acc_m_s2).norm() <= opts.max_step_m_s2 => {
                *total += sum;
                s.readings += n;
                s.end_s = t_end;
                s.mean_acc_m_s2 = *total / s.readings as f64;
            }
            _ => {
                close(&mut open);
                let s =
                    StaticSegment { start_s: t0, end_s: t_end, readings: n, mean_acc_m_s2: mean };
                open = Some((s, sum));
            }
        }
    }
    close(&mut open);
    segments
}

/// Distinct directions among `means`: a mean more than 30° from every earlier representative
/// is a new orientation.
fn distinct_orientations(means: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let cos_30 = 30f64.to_radians().cos();
    let mut reps: Vec<Vector3<f64>> = Vec::new();
    for m in means {
        let u = m.normalize();
        if reps.iter().all(|r| r.dot(&u) < cos_30) {
            reps.push(u);
        }
    }
    reps
}

type Vec6 = SVector<f64, 6>;

/// Residuals r_j = ‖diag(s) (a_j − o)‖ − g and their Jacobian rows (∂/∂o, ∂/∂s).
fn residuals(p: &Vec6, means: &[Vector3<f64>], g: f64) -> (Vec<f64>, Vec<Vec6>) {
    let (o, s) = (p.fixed_rows::<3>(0).into_owned(), p.fixed_rows::<3>(3).into_owned());
    let mut r = Vec::with_capacity(means.len());
    let mut j = Vec::with_capacity(means.len());
    for a in means {
        let d = a - o;
        let u = s.component_mul(&d);
        let n = u.norm().max(f64::MIN_POSITIVE);
        r.push(n - g);
        let mut row = Vec6::zeros();
        for k in 0..3 {
            row[k] = -s[k] * u[k] / n;
            row[k + 3] = d[k] * u[k] / n;
        }
        j.push(row);
    }
    (r, j)
}

/// Fits offset and scale to the means of static segments.
///
/// Refused: fewer than six distinct orientations, a half-axis (±x, ±y, ±z) that never points
/// up, a non-positive `gravity_m_s2`, an iteration that does not converge.
pub fn fit_six_position(
    segments: &[StaticSegment],
    gravity_m_s2: f64,
) -> Result<AccFit, CalibError> {
    if !(gravity_m_s2.is_finite() && gravity_m_s2 > 0.0) {
        return Err(CalibError::InvalidParameter {
            name: "gravity_m_s2",
            must: "positive",
            value: gravity_m_s2,
        });
    }
    let means: Vec<Vector3<f64>> = segments
        .iter()
        .map(|s| s.mean_acc_m_s2)
        .filter(|m| m.iter().all(|c| c.is_finite()) && m.norm() > 0.0)
        .collect();
    let reps = distinct_orientations(&means);
    if reps.len() < 6 {
        return Err(CalibError::TooFewOrientations { found: reps.len(), segments: segments.len() });
    }
    let cos_60 = 0.5;
    for (k, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
        for (sign, sgn) in [('+', 1.0), ('−', -1.0)] {
            if !reps.iter().any(|u| sgn * u[k] >= cos_60) {
                return Err(CalibError::MissingAxisDirection { axis, sign, found: reps.len() });
            }
        }
    }
    let g = gravity_m_s2;
    let mut p = Vec6::from([0.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    let (mut r, mut jac) = residuals(&p, &means, g);
    let mut c = cost(&r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < 200 {
        iterations += 1;
        let mut h = SMatrix::<f64, 6, 6>::zeros();
        let mut grad = Vec6::zeros();
        for (row, ri) in jac.iter().zip(&r) {
            h += row * row.transpose();
            grad += row * *ri;
        }
        let mut damped = h;
        for k in 0..6 {
            damped[(k, k)] += lambda * h[(k, k)].max(1e-12);
        }
        let Some(step) = damped.cholesky().map(|ch| ch.solve(&(-grad))) else {
            return Err(CalibError::FitFailed { reason: "singular normal equations".to_owned() });
        };
        let trial = p + step;
        let (r_t, j_t) = residuals(&trial, &means, g);
        let c_t = cost(&r_t);
        if c_t.is_finite() && c_t <= c {
            let small = step.norm() <= 1e-12 * (1.0 + p.norm()) || c - c_t <= 1e-18 * (1.0 + c);
            (p, r, jac, c) = (trial, r_t, j_t, c_t);
            lambda = (lambda / 10.0).max(1e-12);
            if small {
                converged = true;
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                converged = true; // no step lowers the cost: a minimum to working precision
                break;
            }
        }
    }
    let scale = p.fixed_rows::<3>(3).into_owned();
    if !converged || scale.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(CalibError::FitFailed {
            reason: format!("no convergence in {iterations} iterations (scale {scale:?})"),
        });
    }
    Ok(AccFit {
        offset_m_s2: p.fixed_rows::<3>(0).into_owned(),
        scale,
        gravity_m_s2: g,
        residual_rms_m_s2: (c / means.len() as f64).sqrt(),
        segments_used: means.len(),
        orientations: reps.len(),
        iterations,
    })
}

#[cfg(test)]
mod tests;
