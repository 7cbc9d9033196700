//! Quaternion algebra of the MAGYQ paper (Renaudin & Combettes, Sensors 2014) and the rotation
//! helpers around it.
//!
//! Conventions (math §1): quaternions are `nalgebra::Vector4` **scalar first**
//! `[q1 = w, q2 = x, q3 = y, q4 = z]` with the **Hamilton** product (i ⊗ j = k). The attitude
//! q_b^n = q_nav_from_body maps body to nav coordinates: `x^n = q ⊗ x^b_q ⊗ q̄ = h2(q) x^b`.
//!
//! - [`quat_mul`], [`m_matrix`], [`c_matrix`]: Eqs 4–5; [`conj`], [`norm`], [`pure`]: Eqs 6–7.
//! - [`h1`], [`h2`], [`h3`]: Eqs 38 and 43; [`rotate`], [`rotate_inv`]: Eqs 9 and 39.
//! - [`gyro_quaternion`]: Eqs 18–19; exp/log maps, Euler ZYX, DCM, TRIAD, NED/ENU frames.

#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

mod dcm;
mod error;
mod euler;
mod frame;
mod gyro;
mod interop;
mod jacobians;
mod product;
mod quat;
mod rotate;
mod rotvec;
mod skew;
mod triad;

pub use dcm::{dcm_from_quat, quat_from_dcm};
pub use error::GeometryError;
pub use euler::{EulerZyx, euler_zyx_from_quat, quat_from_euler_zyx};
pub use frame::{Frame, convert_q_nav_from_body, convert_vector, gravity_nav, q_enu_from_ned};
pub use gyro::gyro_quaternion;
pub use interop::{from_unit_quaternion, to_unit_quaternion};
pub use jacobians::{h1, h3};
pub use product::{c_matrix, m_matrix};
pub use quat::{Quat, conj, identity, norm, normalize, pure, quat, quat_mul, vec_part};
pub use rotate::{h2, rotate, rotate_inv};
pub use rotvec::{
    angle_between, quat_from_axis_angle, quat_from_rotation_vector, rotation_vector_from_quat,
};
pub use skew::skew;
pub use triad::{triad, triad_ned};
