//! `magyq.broad_errors` and `magyq.tyrex_errors`: the CLI's metrics on arrays.

use magyq_eval::{BroadMetric, TyrexMetric, error_angles};
use magyq_geometry::{Frame, Quat, convert_q_nav_from_body, normalize};
use magyq_io::Truth;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;

/// Estimates and references of a metric call, with the mask.
struct Pairs {
    q: Vec<Option<Quat>>,
    q_ref: Vec<Option<Quat>>,
    mask: Vec<bool>,
    frame: Frame,
    ref_frame: Frame,
}

fn quats(obj: &Bound<'_, PyAny>, name: &str, n: Option<usize>) -> PyResult<Vec<Option<Quat>>> {
    let n = match n {
        Some(n) => n,
        None => arrays::f64_values(obj, name)?.0.first().copied().unwrap_or(0),
    };
    let rows = arrays::rows::<4>(obj, name, n)?;
    Ok(rows
        .into_iter()
        .map(|q| q.iter().all(|c| c.is_finite()).then(|| Quat::new(q[0], q[1], q[2], q[3])))
        .collect())
}

fn pairs(
    q: &Bound<'_, PyAny>,
    q_ref: &Bound<'_, PyAny>,
    mask: Option<&Bound<'_, PyAny>>,
    frame: &str,
    ref_frame: &str,
) -> PyResult<Pairs> {
    let q = quats(q, "q", None)?;
    let n = q.len();
    let q_ref = quats(q_ref, "q_ref", Some(n))?;
    let mask = match mask {
        Some(m) if !m.is_none() => arrays::mask(m, "mask", n)?,
        _ => vec![true; n],
    };
    Ok(Pairs {
        q,
        q_ref,
        mask,
        frame: arrays::frame(frame, "frame")?,
        ref_frame: arrays::frame(ref_frame, "ref_frame")?,
    })
}

impl Pairs {
    fn truth(&self, i: usize) -> Truth {
        Truth { q_nav_from_body: self.q_ref[i], frame: self.ref_frame, scored: self.mask[i] }
    }

    /// Per-sample error angles (deg) of the scored samples; NaN elsewhere.
    fn angles(&self) -> [Vec<f64>; 3] {
        let n = self.q.len();
        let mut out = [vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n]];
        let rows = self.q.iter().zip(&self.q_ref).zip(&self.mask).enumerate();
        for (i, ((q, q_ref), scored)) in rows {
            let est = q.and_then(|q| normalize(&q).ok());
            let rf = q_ref.and_then(|q| normalize(&q).ok());
            if let (true, Some(e), Some(r)) = (*scored, est, rf) {
                let e = convert_q_nav_from_body(&e, self.frame, self.ref_frame);
                let a = error_angles(&e, &r);
                out[0][i] = a.total_rad.to_degrees();
                out[1][i] = a.heading_rad.to_degrees();
                out[2][i] = a.inclination_rad.to_degrees();
            }
        }
        out
    }
}

/// The BROAD metric (Laidig et al. 2021) as the CLI computes it: RMSE of the total, heading
/// and inclination error angles over the samples of `mask` (default all) where both `q` and
/// `q_ref` are finite. `q`, `q_ref` (N, 4) q_nav_from_body, scalar first, in `frame` and
/// `ref_frame` (`q` is turned into `ref_frame`). Returns a dict with `total_rmse_deg`,
/// `heading_rmse_deg`, `inclination_rmse_deg`, `n_scored`, `n_missing_truth`,
/// `n_missing_estimate` and the per-sample angles `total_deg`, `heading_deg`,
/// `inclination_deg` (N,) (NaN where not scored).
#[pyfunction]
#[pyo3(signature = (q, q_ref, mask=None, *, frame="enu", ref_frame="enu"))]
pub(crate) fn broad_errors<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    q_ref: &Bound<'py, PyAny>,
    mask: Option<&Bound<'py, PyAny>>,
    frame: &str,
    ref_frame: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let p = pairs(q, q_ref, mask, frame, ref_frame)?;
    let mut m = BroadMetric::new();
    for i in 0..p.q.len() {
        m.push(p.q[i].as_ref(), p.frame, &p.truth(i));
    }
    let s = m.finish();
    let d = PyDict::new(py);
    d.set_item("total_rmse_deg", s.total_rmse_deg)?;
    d.set_item("heading_rmse_deg", s.heading_rmse_deg)?;
    d.set_item("inclination_rmse_deg", s.inclination_rmse_deg)?;
    d.set_item("n_scored", s.n_scored)?;
    d.set_item("n_missing_truth", s.n_missing_truth)?;
    d.set_item("n_missing_estimate", s.n_missing_estimate)?;
    let [t, h, i] = p.angles();
    d.set_item("total_deg", arrays::out1(py, t))?;
    d.set_item("heading_deg", arrays::out1(py, h))?;
    d.set_item("inclination_deg", arrays::out1(py, i))?;
    Ok(d)
}

/// The tyrex metric (Michel et al. 2017) as the CLI computes it: the mean (not RMSE) error
/// angle and mean yaw, pitch and roll differences (Euler ZYX in `ref_frame`) over the samples
/// of `mask` (default all; tyrex: `ref_valid` and 5 s ≤ t ≤ 120 s, as `magyq.read` gives it
/// in `Recording.scored`). Returns a dict with `mean_angle_deg`, `mean_yaw_deg`,
/// `mean_pitch_deg`, `mean_roll_deg`, `n_scored`, `n_missing_truth`, `n_missing_estimate` and
/// the per-sample `angle_deg` (N,).
#[pyfunction]
#[pyo3(signature = (q, q_ref, mask=None, *, frame="enu", ref_frame="enu"))]
pub(crate) fn tyrex_errors<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    q_ref: &Bound<'py, PyAny>,
    mask: Option<&Bound<'py, PyAny>>,
    frame: &str,
    ref_frame: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let p = pairs(q, q_ref, mask, frame, ref_frame)?;
    let mut m = TyrexMetric::new();
    for i in 0..p.q.len() {
        m.push(p.q[i].as_ref(), p.frame, &p.truth(i));
    }
    let s = m.finish();
    let d = PyDict::new(py);
    d.set_item("mean_angle_deg", s.mean_angle_deg)?;
    d.set_item("mean_yaw_deg", s.mean_yaw_deg)?;
    d.set_item("mean_pitch_deg", s.mean_pitch_deg)?;
    d.set_item("mean_roll_deg", s.mean_roll_deg)?;
    d.set_item("n_scored", s.n_scored)?;
    d.set_item("n_missing_truth", s.n_missing_truth)?;
    d.set_item("n_missing_estimate", s.n_missing_estimate)?;
    let [t, _, _] = p.angles();
    d.set_item("angle_deg", arrays::out1(py, t))?;
    Ok(d)
}
