//! ZYX Euler-angle kinematics (paper §2.1.1): ė = W(e) ω with e = (φ roll, θ pitch, ψ yaw),
//! C_b^n = Rz(ψ) Ry(θ) Rx(φ) (math §10.1) and ω the body rate ω^b_nb.
//!
//! ```text
//!        | 1   sφ tθ   cφ tθ |
//! W(e) = | 0   cφ      −sφ   |        tθ = sθ / cθ,  1/cθ: singular at θ = ±90° (gimbal lock)
//!        | 0   sφ/cθ   cφ/cθ |
//! ```
//!
//! Gimbal-lock policy: cos θ is replaced by `±min_cos` (its sign kept) when |cos θ| < `min_cos`,
//! so |tan θ| and |1/cos θ| stay ≤ 1/min_cos and nothing becomes infinite or NaN. Near the
//! singularity any rate error (noise, bias) reaches roll and yaw amplified by 1/cos θ, and
//! inside the clamp the roll and yaw rates saturate: the propagated attitude degrades (the
//! Euler parameterization cannot represent the motion well there) and the vector updates must
//! pull it back afterwards.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Matrix3, Vector3};

/// cos θ with the gimbal-lock clamp: (value used, whether it was clamped).
fn clamped_cos(theta: f64, min_cos: f64) -> (f64, bool) {
    let c = theta.cos();
    if c.abs() < min_cos { (min_cos.copysign(c), true) } else { (c, false) }
}

/// W(e): body rate → Euler-angle rate, with the gimbal-lock clamp on cos θ.
pub fn euler_rate_matrix(e: &Vector3<f64>, min_cos: f64) -> Matrix3<f64> {
    let (sf, cf) = e[0].sin_cos();
    let st = e[1].sin();
    let (c, _) = clamped_cos(e[1], min_cos);
    let (t, s) = (st / c, 1.0 / c);
    Matrix3::new(1.0, sf * t, cf * t, 0.0, cf, -sf, 0.0, sf * s, cf * s)
}

/// ∂(W(e) u)/∂e (3 × 3; columns φ, θ, ψ) of the clamped W, for a fixed body rate `u`.
///
/// With a = sφ u_y + cφ u_z, b = cφ u_y − sφ u_z, T = sθ/c, S = 1/c:
/// W u = (u_x + a T, b, a S); ∂/∂φ = (b T, −a, b S); ∂/∂θ = (a T′, 0, a S′) with
/// T′ = 1/c², S′ = sθ/c² (unclamped) or T′ = cθ/c, S′ = 0 (clamped, c constant).
pub fn euler_rate_jacobian(e: &Vector3<f64>, u: &Vector3<f64>, min_cos: f64) -> Matrix3<f64> {
    let (sf, cf) = e[0].sin_cos();
    let (st, ct) = e[1].sin_cos();
    let (c, clamped) = clamped_cos(e[1], min_cos);
    let (t, s) = (st / c, 1.0 / c);
    let (dt, ds) = if clamped { (ct / c, 0.0) } else { (1.0 / (c * c), st / (c * c)) };
    let a = sf * u[1] + cf * u[2];
    let b = cf * u[1] - sf * u[2];
    Matrix3::new(b * t, a * dt, 0.0, -a, 0.0, 0.0, b * s, a * ds, 0.0)
}

/// Wraps an angle into [−π, π).
pub fn wrap_angle(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

/// The same rotation with θ ∈ [−π/2, π/2] and φ, ψ ∈ [−π, π): (φ, θ, ψ) ~ (φ + π, π − θ, ψ + π).
/// Returns the angles and whether θ was reflected (then ∂θ_out/∂θ_in = −1, the other
/// derivatives are 1).
pub fn canonical_euler(e: &Vector3<f64>) -> (Vector3<f64>, bool) {
    let theta = wrap_angle(e[1]);
    if theta.abs() > FRAC_PI_2 {
        let reflected = PI.copysign(theta) - theta;
        (Vector3::new(wrap_angle(e[0] + PI), reflected, wrap_angle(e[2] + PI)), true)
    } else {
        (Vector3::new(wrap_angle(e[0]), theta, wrap_angle(e[2])), false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_ekf::numdiff::jacobian_central;
    use magyq_geometry::{EulerZyx, angle_between, quat_from_euler_zyx};

    fn q(e: &Vector3<f64>) -> magyq_geometry::Quat {
        quat_from_euler_zyx(&EulerZyx { roll_rad: e[0], pitch_rad: e[1], yaw_rad: e[2] })
    }

    #[test]
    fn rate_jacobian_matches_finite_differences_also_when_clamped() {
        let u = Vector3::new(0.4, -1.1, 0.7);
        for (e, min_cos) in [
            (Vector3::new(0.3, -0.4, 2.0), 1e-3),
            (Vector3::new(-2.5, 1.2, -0.3), 1e-3),
            (Vector3::new(1.0, FRAC_PI_2 - 0.02, 0.1), 1e-3),
            (Vector3::new(1.0, FRAC_PI_2 - 1e-4, 0.1), 1e-3), // clamped
            (Vector3::new(0.7, -FRAC_PI_2 + 0.05, 3.0), 0.1), // clamped
        ] {
            let num = jacobian_central(
                |x, out| {
                    let w = euler_rate_matrix(&Vector3::new(x[0], x[1], x[2]), min_cos) * u;
                    out.copy_from_slice(w.as_slice());
                },
                e.as_slice(),
                3,
                1e-7,
            );
            let j = euler_rate_jacobian(&e, &u, min_cos);
            let scale = j.abs().max().max(1.0);
            let d = (nalgebra::DMatrix::from_fn(3, 3, |i, k| j[(i, k)]) - num).abs().max();
            assert!(d < 1e-6 * scale, "{e}: {d:e} (scale {scale})");
        }
    }

    #[test]
    fn euler_rates_match_the_quaternion_kinematics() {
        // ė = W(e) ω reproduces q ⊗ (0, ω/2) = dq/dt (Eq 10) away from gimbal lock
        let e = Vector3::new(0.4, 0.6, -1.2);
        let w = Vector3::new(0.3, -0.5, 0.8);
        let h = 1e-6;
        let de = euler_rate_matrix(&e, 1e-3) * w;
        let q_next = q(&(e + de * h));
        let q_true = magyq_geometry::quat_mul(&q(&e), &magyq_geometry::gyro_quaternion(&w, h));
        assert!(angle_between(&q_next, &q_true) < 1e-11);
    }

    #[test]
    fn canonical_form_is_the_same_rotation() {
        for e in [
            Vector3::new(0.2, 1.9, -0.4),
            Vector3::new(-3.0, -2.0, 3.1),
            Vector3::new(7.0, 0.3, -8.0),
            Vector3::new(0.1, 4.0, 0.2),
        ] {
            let (c, _) = canonical_euler(&e);
            assert!(c[1].abs() <= FRAC_PI_2 && c[0].abs() <= PI && c[2].abs() <= PI, "{c}");
            assert!(angle_between(&q(&e), &q(&c)) < 1e-12, "{e} → {c}");
        }
        assert!(canonical_euler(&Vector3::new(0.0, 2.0, 0.0)).1);
        assert!(!canonical_euler(&Vector3::new(0.0, 1.0, 0.0)).1);
    }
}
