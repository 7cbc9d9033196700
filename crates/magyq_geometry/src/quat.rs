//! Paper quaternions: scalar first, Hamilton product (math §1, Eqs 4, 6, 7).

use nalgebra::{Vector3, Vector4};

use crate::GeometryError;

/// A quaternion in the paper's layout `[q1 = w, q2 = x, q3 = y, q4 = z]` (scalar first, Hamilton).
pub type Quat = Vector4<f64>;

/// Smallest norm accepted by [`normalize`].
pub(crate) const MIN_NORM: f64 = 1e-12;

/// Builds a quaternion from its scalar `w` and vector part `(x, y, z)`.
pub fn quat(w: f64, x: f64, y: f64, z: f64) -> Quat {
    Quat::new(w, x, y, z)
}

/// The identity quaternion I_q = (1, 0, 0, 0).
pub fn identity() -> Quat {
    Quat::new(1.0, 0.0, 0.0, 0.0)
}

/// Hamilton product `a ⊗ b` (Eq 4): `(a1 b1 − <u_a, u_b>, a1 u_b + b1 u_a + u_a ∧ u_b)`.
pub fn quat_mul(a: &Quat, b: &Quat) -> Quat {
    let (a1, ua) = (a[0], vec_part(a));
    let (b1, ub) = (b[0], vec_part(b));
    let u = ub * a1 + ua * b1 + ua.cross(&ub);
    Quat::new(a1 * b1 - ua.dot(&ub), u[0], u[1], u[2])
}

/// Conjugate q̄ = (q1, −u_q) (Eq 6).
pub fn conj(q: &Quat) -> Quat {
    Quat::new(q[0], -q[1], -q[2], -q[3])
}

/// Euclidean norm ‖q‖ = sqrt(q ⊗ q̄) (Eq 6).
pub fn norm(q: &Quat) -> f64 {
    q.norm()
}

/// Returns `q / ‖q‖`.
///
/// # Errors
/// [`GeometryError::NonFinite`] if `q` has a NaN/infinite component,
/// [`GeometryError::TooSmall`] if `‖q‖ < 1e-12`.
pub fn normalize(q: &Quat) -> Result<Quat, GeometryError> {
    if !q.iter().all(|c| c.is_finite()) {
        return Err(GeometryError::NonFinite { what: "quaternion" });
    }
    let n = q.norm();
    if !n.is_finite() || n < MIN_NORM {
        return Err(GeometryError::TooSmall { what: "quaternion", norm: n, min: MIN_NORM });
    }
    Ok(q / n)
}

/// Pure quaternion x_q = (0, x) of a 3-vector (Eq 7).
pub fn pure(v: &Vector3<f64>) -> Quat {
    Quat::new(0.0, v[0], v[1], v[2])
}

/// Vector part u_q = (q2, q3, q4).
pub fn vec_part(q: &Quat) -> Vector3<f64> {
    Vector3::new(q[1], q[2], q[3])
}
