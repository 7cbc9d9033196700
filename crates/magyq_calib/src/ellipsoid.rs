//! Magnetometer hard and soft iron from readings in many orientations: m_cal = S (m − h).
//!
//! Method: the ellipsoid-specific algebraic least squares of Q. Li and J. G. Griffiths, "Least
//! squares ellipsoid specific fitting", Proc. Geometric Modeling and Processing 2004, pp.
//! 335–340. The quadric a x² + b y² + c z² + 2f yz + 2g xz + 2h xy + 2p x + 2q y + 2r z + d = 0
//! minimises ‖D v‖² subject to k J − I² = 1 (I = a + b + c, J = ab + bc + ca − f² − g² − h²),
//! which for k = 4 admits only ellipsoids. With the scatter DᵀD split into [S11 S12; S12ᵀ S22]
//! (quadratic terms, the rest), v₁ is the eigenvector of the one positive eigenvalue of
//! C₁ v₁ = μ (S11 − S12 S22⁻¹ S12ᵀ) v₁, and v₂ = −S22⁻¹ S12ᵀ v₁. The readings are centred and
//! scaled to unit RMS radius before the fit, for conditioning.
//!
//! From xᵀA x + bᵀx + c = 0: centre h = −½ A⁻¹ b; (m − h)ᵀ M (m − h) = 1 with M = A / (hᵀA h −
//! c); S = F M^½ (symmetric positive definite square root), so ‖S (m − h)‖ = F, the local field
//! norm. S is the symmetric solution: a rotation of the sensor axes (non-symmetric part of a
//! distortion) is not observable from the magnetometer alone.

use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};
use serde::Serialize;

use crate::coverage::{Coverage, coverage};
use crate::error::CalibError;

type Mat6 = SMatrix<f64, 6, 6>;
type Mat10 = SMatrix<f64, 10, 10>;

/// Options of [`fit_ellipsoid`].
#[derive(Debug, Clone, PartialEq)]
pub struct EllipsoidOptions {
    /// Local field norm F, µT; `None`: the mean of ‖m − h‖ over the readings.
    pub field_norm_ut: Option<f64>,
    /// Smallest fraction of direction cells visited ([`crate::coverage`]) to accept a fit.
    pub min_coverage: f64,
    /// Fewest finite readings.
    pub min_samples: usize,
}

impl Default for EllipsoidOptions {
    fn default() -> Self {
        Self { field_norm_ut: None, min_coverage: 0.3, min_samples: 50 }
    }
}

/// Where the field norm F came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldNormSource {
    /// Given by the caller (`--field-norm-ut`).
    Given,
    /// The mean of ‖m − h‖ over the readings.
    MeanRadius,
}

/// A magnetometer calibration and how well it fits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EllipsoidFit {
    /// Hard-iron offset h, µT.
    pub offset_ut: Vector3<f64>,
    /// Soft-iron matrix S (symmetric positive definite), m_cal = S (m − h); serialised as rows.
    #[serde(serialize_with = "rows")]
    pub soft_iron: Matrix3<f64>,
    /// Field norm F the calibrated readings have, µT.
    pub field_norm_ut: f64,
    /// Where F came from.
    pub field_norm_source: FieldNormSource,
    /// Mean of ‖m − h‖ over the readings, µT (F when none is given).
    pub mean_radius_ut: f64,
    /// RMS over the readings of ‖S (m − h)‖ − F, µT.
    pub residual_rms_ut: f64,
    /// Condition number of the scatter matrix DᵀD of the (normalised) design matrix.
    pub condition_number: f64,
    /// Eigenvalues of S, ascending: the axis scales.
    pub axis_scales: [f64; 3],
    /// Finite readings used.
    pub samples_used: usize,
    /// Non-finite readings skipped.
    pub skipped_non_finite: usize,
    /// Coverage of the directions of S (m − h).
    pub coverage: Coverage,
}

impl EllipsoidFit {
    /// The calibrated reading S (m − h), µT.
    pub fn apply(&self, m_ut: &Vector3<f64>) -> Vector3<f64> {
        self.soft_iron * (m_ut - self.offset_ut)
    }
}

/// A matrix as a list of rows, the layout of `soft_iron` in `[input.calibration.mag]`.
fn rows<S: serde::Serializer>(m: &Matrix3<f64>, ser: S) -> Result<S::Ok, S::Error> {
    let r: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
    serde::Serialize::serialize(&r, ser)
}

/// The method's name, for reports.
pub const METHOD: &str = "ellipsoid-specific least squares (Li & Griffiths 2004, k = 4)";

/// Largest residual RMS accepted, as a fraction of the field norm.
pub const MAX_RELATIVE_RESIDUAL: f64 = 0.2;

/// Fits hard and soft iron to `readings_ut`; non-finite readings are skipped and counted.
///
/// Refused: fewer than `min_samples` finite readings, directions covering less than
/// `min_coverage`, readings on no ellipsoid (a plane, a line) or far from the best one (residual RMS above
/// [`MAX_RELATIVE_RESIDUAL`] of F).
pub fn fit_ellipsoid(
    readings_ut: &[Vector3<f64>],
    opts: &EllipsoidOptions,
) -> Result<EllipsoidFit, CalibError> {
    if !(opts.min_coverage.is_finite() && (0.0..=1.0).contains(&opts.min_coverage)) {
        return Err(CalibError::InvalidParameter {
            name: "min_coverage",
            must: "between 0 and 1",
            value: opts.min_coverage,
        });
    }
    if let Some(f) = opts.field_norm_ut
        && !(f.is_finite() && f > 0.0)
    {
        return Err(CalibError::InvalidParameter {
            name: "field_norm_ut",
            must: "positive",
            value: f,
        });
    }
    let points: Vec<Vector3<f64>> =
        readings_ut.iter().filter(|m| m.iter().all(|c| c.is_finite())).copied().collect();
    let skipped_non_finite = readings_ut.len() - points.len();
    let needed = opts.min_samples.max(10);
    if points.len() < needed {
        return Err(CalibError::TooFewSamples {
            sensor: "magnetometer",
            found: points.len(),
            needed,
        });
    }
    let (quadric, condition_number) = match fit_quadric(&points) {
        Ok(q) => q,
        Err(e) => {
            // a record on no ellipsoid is most often a record of too few orientations
            refuse_coverage(&points, box_centre(&points), &Matrix3::identity(), opts.min_coverage)?;
            return Err(e);
        }
    };
    let (offset_ut, shape) = quadric;
    let mean_radius_ut =
        points.iter().map(|m| (m - offset_ut).norm()).sum::<f64>() / points.len() as f64;
    let field_norm_ut = opts.field_norm_ut.unwrap_or(mean_radius_ut);
    let eig = shape.symmetric_eigen();
    let root = eig.eigenvalues.map(|l| field_norm_ut * l.max(0.0).sqrt());
    let soft_iron = eig.eigenvectors * Matrix3::from_diagonal(&root) * eig.eigenvectors.transpose();
    let soft_iron = 0.5 * (soft_iron + soft_iron.transpose());
    let mut axis_scales = [root[0], root[1], root[2]];
    axis_scales.sort_by(f64::total_cmp);
    let coverage = refuse_coverage(&points, offset_ut, &soft_iron, opts.min_coverage)?;
    let sq: f64 =
        points.iter().map(|m| ((soft_iron * (m - offset_ut)).norm() - field_norm_ut).powi(2)).sum();
    let residual_rms_ut = (sq / points.len() as f64).sqrt();
    if !residual_rms_ut.is_finite() || residual_rms_ut > MAX_RELATIVE_RESIDUAL * field_norm_ut {
        return Err(CalibError::NotEllipsoid {
            reason: format!(
                "the best ellipsoid leaves a residual of {residual_rms_ut:.2} µT RMS, above {:.0} % \
                 of the field norm {field_norm_ut:.2} µT (a disturbed field or a wrong axis \
                 mapping)",
                100.0 * MAX_RELATIVE_RESIDUAL
            ),
        });
    }
    Ok(EllipsoidFit {
        offset_ut,
        soft_iron,
        field_norm_ut,
        field_norm_source: match opts.field_norm_ut {
            Some(_) => FieldNormSource::Given,
            None => FieldNormSource::MeanRadius,
        },
        mean_radius_ut,
        residual_rms_ut,
        condition_number,
        axis_scales,
        samples_used: points.len(),
        skipped_non_finite,
        coverage,
    })
}

/// The coverage of the directions of `s (m − centre)`, or the refusal below `threshold`.
fn refuse_coverage(
    points: &[Vector3<f64>],
    centre: Vector3<f64>,
    s: &Matrix3<f64>,
    threshold: f64,
) -> Result<Coverage, CalibError> {
    let c = coverage(points.iter().map(|m| s * (m - centre)));
    if c.fraction < threshold {
        return Err(CalibError::InsufficientCoverage {
            coverage: c.fraction,
            threshold,
            visited: c.visited,
            bins: c.bins,
            min_per_bin: c.min_per_bin,
            largest_gap_deg: c.largest_gap_deg,
        });
    }
    Ok(c)
}

/// The middle of the bounding box, a centre guess when no ellipsoid fits.
fn box_centre(points: &[Vector3<f64>]) -> Vector3<f64> {
    let lo = points.iter().fold(Vector3::repeat(f64::INFINITY), |a, p| a.inf(p));
    let hi = points.iter().fold(Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
    0.5 * (lo + hi)
}

fn not_ellipsoid(reason: &str) -> CalibError {
    CalibError::NotEllipsoid { reason: reason.to_owned() }
}

/// The centre h and shape M ((m − h)ᵀ M (m − h) = 1) of the Li–Griffiths ellipsoid, and the
/// condition number of the scatter matrix.
#[allow(clippy::type_complexity)]
fn fit_quadric(points: &[Vector3<f64>]) -> Result<((Vector3<f64>, Matrix3<f64>), f64), CalibError> {
    let n = points.len() as f64;
    let mean = points.iter().sum::<Vector3<f64>>() / n;
    let radius = (points.iter().map(|p| (p - mean).norm_squared()).sum::<f64>() / n).sqrt();
    if !(radius.is_finite() && radius > 0.0) {
        return Err(not_ellipsoid("every reading is the same"));
    }
    let mut scatter = Mat10::zeros();
    for p in points {
        let q = (p - mean) / radius;
        let (x, y, z) = (q.x, q.y, q.z);
        let d = SVector::<f64, 10>::from([
            x * x,
            y * y,
            z * z,
            2.0 * y * z,
            2.0 * x * z,
            2.0 * x * y,
            2.0 * x,
            2.0 * y,
            2.0 * z,
            1.0,
        ]);
        scatter += d * d.transpose();
    }
    let ev = scatter.symmetric_eigen().eigenvalues;
    let (lo, hi) = ev.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &e| (l.min(e), h.max(e)));
    let condition_number = if lo > 0.0 { hi / lo } else { f64::INFINITY };
    let s11: Mat6 = scatter.fixed_view::<6, 6>(0, 0).into_owned();
    let s12: SMatrix<f64, 6, 4> = scatter.fixed_view::<6, 4>(0, 6).into_owned();
    let s22: SMatrix<f64, 4, 4> = scatter.fixed_view::<4, 4>(6, 6).into_owned();
    let s22_inv =
        inverse_spd(&s22).ok_or_else(|| not_ellipsoid("the readings lie on a plane or a line"))?;
    let reduced = s11 - s12 * s22_inv * s12.transpose();
    // reduced = L Lᵀ with L⁻¹ = Λ^(−½) Vᵀ
    let l_inv = inv_sqrt_spd(&reduced).ok_or_else(|| {
        not_ellipsoid("the readings lie on a degenerate quadric (too few distinct directions)")
    })?;
    // C₁ of k J − I² for k = 4: −1 on the squares' diagonal, k/2 − 1 = 1 between them, −k on
    // the cross terms
    let mut c1 = Mat6::zeros();
    for i in 0..3 {
        for j in 0..3 {
            c1[(i, j)] = if i == j { -1.0 } else { 1.0 };
        }
        c1[(i + 3, i + 3)] = -4.0;
    }
    let t = l_inv * c1 * l_inv.transpose();
    let eig = (0.5 * (t + t.transpose())).symmetric_eigen();
    let (k, mu) = eig
        .eigenvalues
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| not_ellipsoid("no eigenvalue"))?;
    if !(mu > 0.0 && mu.is_finite()) {
        return Err(not_ellipsoid("no positive eigenvalue of the constrained problem"));
    }
    let v1 = l_inv.transpose() * eig.eigenvectors.column(k);
    let v2 = -(s22_inv * s12.transpose() * v1);
    let mut a = Matrix3::new(v1[0], v1[5], v1[4], v1[5], v1[1], v1[3], v1[4], v1[3], v1[2]);
    let mut b = 2.0 * Vector3::new(v2[0], v2[1], v2[2]);
    let mut c = v2[3];
    if a.trace() < 0.0 {
        a = -a;
        b = -b;
        c = -c;
    }
    let min_eig = a.symmetric_eigen().eigenvalues.min();
    if !min_eig.is_finite() || min_eig <= 0.0 {
        return Err(not_ellipsoid("the fitted quadric is not positive definite"));
    }
    let a_inv = a.try_inverse().ok_or_else(|| not_ellipsoid("the fitted quadric is singular"))?;
    let h = -0.5 * a_inv * b;
    let kappa = h.dot(&(a * h)) - c;
    if !(kappa > 0.0 && kappa.is_finite()) {
        return Err(not_ellipsoid("the fitted ellipsoid is imaginary"));
    }
    let shape = a / (radius * radius * kappa);
    Ok(((mean + radius * h, 0.5 * (shape + shape.transpose())), condition_number))
}

/// Relative size of the smallest eigenvalue below which a scatter matrix counts as singular.
const SINGULAR: f64 = 1e-11;

/// Λ^(−½) Vᵀ of a symmetric positive definite `m` = V Λ Vᵀ (so that its inverse square root
/// factor X satisfies Xᵀ X = m⁻¹); `None` when `m` is singular to [`SINGULAR`].
fn inv_sqrt_spd<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    let m = DMatrix::from_column_slice(N, N, m.as_slice());
    let eig = (0.5 * (&m + m.transpose())).symmetric_eigen();
    let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    if !(hi > 0.0 && lo > SINGULAR * hi && lo.is_finite()) {
        return None;
    }
    let d = DMatrix::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.sqrt()));
    Some(SMatrix::from_column_slice((d * eig.eigenvectors.transpose()).as_slice()))
}

/// The inverse of a symmetric positive definite `m`; `None` when singular to [`SINGULAR`].
fn inverse_spd<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    inv_sqrt_spd(m).map(|x| x.transpose() * x)
}

#[cfg(test)]
mod tests;
