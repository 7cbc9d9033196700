//! Local-level navigation frames (NED, ENU) and conversions between them (math §10.1).

use std::fmt;
use std::str::FromStr;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::{GeometryError, Quat, quat, quat_mul};

/// Navigation frame axis convention.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// North-East-Down (the default, math §10.1).
    #[default]
    Ned,
    /// East-North-Up.
    Enu,
}

impl fmt::Display for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Frame::Ned => "ned",
            Frame::Enu => "enu",
        })
    }
}

impl FromStr for Frame {
    type Err = GeometryError;

    /// Parses "ned" or "enu" (ASCII case-insensitive, surrounding whitespace ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("ned") {
            Ok(Frame::Ned)
        } else if t.eq_ignore_ascii_case("enu") {
            Ok(Frame::Enu)
        } else {
            Err(GeometryError::UnknownFrame { name: s.to_owned() })
        }
    }
}

/// q_enu_from_ned = (0, 1/√2, 1/√2, 0): π about (N+E)/√2, i.e.
/// `v_enu = [[0,1,0],[1,0,0],[0,0,−1]] v_ned` = `rotate(q_enu_from_ned, v_ned)`.
pub fn q_enu_from_ned() -> Quat {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    quat(0.0, s, s, 0.0)
}

/// Quaternion taking `from`-frame coordinates to `to`-frame coordinates.
fn q_to_from(from: Frame, to: Frame) -> Option<Quat> {
    match (from, to) {
        (Frame::Ned, Frame::Enu) | (Frame::Enu, Frame::Ned) => Some(q_enu_from_ned()),
        _ => None, // identity; (q_enu_from_ned is its own inverse up to sign)
    }
}

/// Re-expresses an attitude q_{from}_from_body as q_{to}_from_body (left-multiplies by the frame
/// change). The result is flipped to w ≥ 0 (same rotation).
pub fn convert_q_nav_from_body(q: &Quat, from: Frame, to: Frame) -> Quat {
    match q_to_from(from, to) {
        Some(qf) => {
            let r = quat_mul(&qf, q);
            if r[0] < 0.0 { -r } else { r }
        }
        None => *q,
    }
}

/// Re-expresses a nav-frame vector given in `from` coordinates in `to` coordinates.
///
/// Exact: NED ↔ ENU swaps the first two axes and negates the third (= `rotate(q_enu_from_ned, v)`).
pub fn convert_vector(v: &Vector3<f64>, from: Frame, to: Frame) -> Vector3<f64> {
    if from == to { *v } else { Vector3::new(v[1], v[0], -v[2]) }
}

/// Specific force sensed at rest, in nav coordinates: NED (0, 0, −g), ENU (0, 0, +g).
pub fn gravity_nav(frame: Frame, g_m_s2: f64) -> Vector3<f64> {
    match frame {
        Frame::Ned => Vector3::new(0.0, 0.0, -g_m_s2),
        Frame::Enu => Vector3::new(0.0, 0.0, g_m_s2),
    }
}
