//! Jacobians of the unnormalised rotation expressions w.r.t. the quaternion (Eqs 38, 43).

use nalgebra::{Matrix3x4, Vector3};

use crate::{Quat, vec_part};

/// `2 [ q1 x + s v∧x | (v·x) I + v xᵀ − x vᵀ − s q1 [x]× ]` (v = vec(q), s = ±1), entry by
/// entry: h1 for s = 1, h3 for s = −1. On the diagonal of the 3 × 3 block v_i x_i − x_i v_i
/// and [x]×_ii vanish, leaving v·x.
#[inline]
fn h_matrix(q: &Quat, x: &Vector3<f64>, s: f64) -> Matrix3x4<f64> {
    let (q1, v) = (q[0], vec_part(q));
    let c = v.cross(x) * s;
    let (d, k) = (v.dot(x), q1 * s);
    // (v xᵀ − x vᵀ)_ij
    let w = |i: usize, j: usize| v[i] * x[j] - x[i] * v[j];
    #[rustfmt::skip]
    let h = Matrix3x4::new(
        x[0] * q1 + c[0], d,                  w(0, 1) + k * x[2], w(0, 2) - k * x[1],
        x[1] * q1 + c[1], w(1, 0) - k * x[2], d,                  w(1, 2) + k * x[0],
        x[2] * q1 + c[2], w(2, 0) + k * x[1], w(2, 1) - k * x[0], d,
    );
    h * 2.0
}

/// h1(q, x) = ∂ vec(q ⊗ x_q ⊗ q̄) / ∂q (Eq 38), valid for any (non-unit) q:
/// `2 [ q1 x + v∧x | (v·x) I + v xᵀ − x vᵀ − q1 [x]× ]`.
#[inline]
pub fn h1(q: &Quat, x: &Vector3<f64>) -> Matrix3x4<f64> {
    h_matrix(q, x, 1.0)
}

/// h3(q, x) = ∂ vec(q̄ ⊗ x_q ⊗ q) / ∂q (Eq 43) = h1(q̄, x)·diag(1, −1, −1, −1):
/// `2 [ q1 x − v∧x | (v·x) I + v xᵀ − x vᵀ + q1 [x]× ]`.
#[inline]
pub fn h3(q: &Quat, x: &Vector3<f64>) -> Matrix3x4<f64> {
    h_matrix(q, x, -1.0)
}
