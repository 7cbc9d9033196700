//! TRIAD attitude initialisation from a static accelerometer and magnetometer (math §10.1).

use nalgebra::{Matrix3, Vector3};

use crate::{Frame, GeometryError, Quat, convert_q_nav_from_body, quat_from_dcm};

/// Smallest accepted norm of the input vectors.
const MIN_VECTOR_NORM: f64 = 1e-12;

/// Smallest accepted sine of the angle between acceleration and magnetic field.
const MIN_SIN_ANGLE: f64 = 1e-6;

/// Checks that `v` is finite and not zero; returns its norm.
fn checked_norm(v: &Vector3<f64>, what: &'static str) -> Result<f64, GeometryError> {
    if !v.iter().all(|c| c.is_finite()) {
        return Err(GeometryError::NonFinite { what });
    }
    let n = v.norm();
    if n < MIN_VECTOR_NORM {
        return Err(GeometryError::TooSmall { what, norm: n, min: MIN_VECTOR_NORM });
    }
    Ok(n)
}

/// TRIAD in NED: q_nav_from_body (q_b^n) w.r.t. magnetic north, w ≥ 0.
///
/// `acc_b` is specific force (at rest it points up, so D^b = −acc/‖acc‖), `mag_b` the field in any
/// unit. E^b = unit(D^b ∧ m^b), N^b = E^b ∧ D^b, C_n^b = [N^b E^b D^b], q = quat(C_n^bᵀ).
///
/// # Errors
/// [`GeometryError::NonFinite`] / [`GeometryError::TooSmall`] for a bad input vector,
/// [`GeometryError::ParallelVectors`] if acc ∥ mag (sin of their angle < 1e-6).
pub fn triad_ned(acc_b: &Vector3<f64>, mag_b: &Vector3<f64>) -> Result<Quat, GeometryError> {
    let acc_norm = checked_norm(acc_b, "accelerometer vector")?;
    let mag_norm = checked_norm(mag_b, "magnetometer vector")?;
    let down_b = -acc_b / acc_norm;
    let east_raw = down_b.cross(&(mag_b / mag_norm));
    let sin_angle = east_raw.norm();
    if sin_angle < MIN_SIN_ANGLE {
        return Err(GeometryError::ParallelVectors { sin_angle, min: MIN_SIN_ANGLE });
    }
    let east_b = east_raw / sin_angle;
    let north_b = east_b.cross(&down_b);
    let c_nav_to_body = Matrix3::from_columns(&[north_b, east_b, down_b]);
    quat_from_dcm(&c_nav_to_body.transpose())
}

/// TRIAD in the chosen nav frame: NED as [`triad_ned`], ENU = q_enu_from_ned ⊗ triad_ned (w ≥ 0).
///
/// # Errors
/// As [`triad_ned`].
pub fn triad(
    acc_b: &Vector3<f64>,
    mag_b: &Vector3<f64>,
    frame: Frame,
) -> Result<Quat, GeometryError> {
    let q_ned = triad_ned(acc_b, mag_b)?;
    Ok(convert_q_nav_from_body(&q_ned, Frame::Ned, frame))
}
