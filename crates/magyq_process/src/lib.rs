//! Process models: the MAGYQ gyroscope quaternion model (paper §3.3–§4), the rate-bias
//! baselines (additive quaternion, multiplicative rotation error, ZYX Euler angles) and the
//! attitude process trait the filter pipeline runs.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod accumulated;
pub mod attitude;
pub mod euler_kinematics;
pub mod euler_rates;
pub mod gyro_quaternion;
mod part;
pub mod quaternion_kinematics;
pub mod rate_bias;
pub mod rate_hold;
pub mod rate_noise;
pub mod rotation_error_kinematics;
pub mod slots;
pub mod so3;
pub mod transition;

pub use magyq_sensors::blocks;

pub use attitude::{AttitudeProcess, InitialConditions, ProcessModelSpec, VarianceCeiling};
pub use euler_kinematics::{EulerKinematics, EulerKinematicsModel, EulerKinematicsSpec};
pub use gyro_quaternion::{GyroQuaternionModel, GyroQuaternionSpec, InitialGyroBias};
pub use part::process_part;
pub use quaternion_kinematics::{
    QuaternionKinematics, QuaternionKinematicsModel, QuaternionKinematicsSpec,
};
pub use rate_bias::{Kinematics, RateBiasModel};
pub use rate_hold::GyroSample;
pub use rotation_error_kinematics::{
    RotationErrorKinematics, RotationErrorKinematicsModel, RotationErrorKinematicsSpec,
};
pub use slots::BlockSlot;
pub use transition::Transition;
