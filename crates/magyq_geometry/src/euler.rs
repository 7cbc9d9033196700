//! Aerospace ZYX Euler angles (math §10.1).

use serde::{Deserialize, Serialize};

use crate::{Quat, normalize, quat};

/// Aerospace ZYX Euler angles (rad) of q_b^n: `C_b^n = Rz(yaw) Ry(pitch) Rx(roll)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EulerZyx {
    /// Roll φ about body x (rad).
    pub roll_rad: f64,
    /// Pitch θ about the intermediate y axis (rad), in [−π/2, π/2].
    pub pitch_rad: f64,
    /// Yaw (heading) ψ about nav z (rad).
    pub yaw_rad: f64,
}

/// Euler angles of `q` by the formulas of math §10.1.
///
/// `q` is normalised first when possible. The asin argument is clamped to [−1, 1], so gimbal
/// lock gives finite angles (roll/yaw split is then arbitrary).
pub fn euler_zyx_from_quat(q: &Quat) -> EulerZyx {
    let q = normalize(q).unwrap_or(*q);
    let (q1, q2, q3, q4) = (q[0], q[1], q[2], q[3]);
    let roll_rad = (2.0 * (q1 * q2 + q3 * q4)).atan2(1.0 - 2.0 * (q2 * q2 + q3 * q3));
    let pitch_rad = (2.0 * (q1 * q3 - q2 * q4)).clamp(-1.0, 1.0).asin();
    let yaw_rad = (2.0 * (q1 * q4 + q2 * q3)).atan2(1.0 - 2.0 * (q3 * q3 + q4 * q4));
    EulerZyx { roll_rad, pitch_rad, yaw_rad }
}

/// Unit quaternion `q = q_z(yaw) ⊗ q_y(pitch) ⊗ q_x(roll)`.
pub fn quat_from_euler_zyx(e: &EulerZyx) -> Quat {
    let (sr, cr) = (0.5 * e.roll_rad).sin_cos();
    let (sp, cp) = (0.5 * e.pitch_rad).sin_cos();
    let (sy, cy) = (0.5 * e.yaw_rad).sin_cos();
    quat(
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )
}
