//! The names of the state blocks, in one place: the process models declare their layouts with
//! them, the measurement models and the pipeline find their columns by them (math §6, Eq 26),
//! and the logs name the columns of x and P after them.

/// Attitude q_b^n: `Quaternion` (additive, Eq 27), `RotationError` (multiplicative), or
/// `Vector` of 3 ZYX Euler angles (roll, pitch, yaw; rad).
pub const ATTITUDE: &str = "attitude";
/// Gyroscope quaternion bias b_qω (Eq 20), `Vector` of 4 (MAGYQ model).
pub const GYRO_QUAT_BIAS: &str = "gyro_quat_bias";
/// Gyroscope rate bias b_ω (Eq 15), `Vector` of 3, body frame, rad/s (rate-bias models).
pub const GYRO_BIAS: &str = "gyro_bias";
/// Accelerometer bias b_a (Eq 13), `Vector` of 3, body frame, m/s².
pub const ACCEL_BIAS: &str = "accel_bias";
