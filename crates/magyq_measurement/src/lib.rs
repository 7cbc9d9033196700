//! Measurement models (paper §6) and the spec trait that lets TOML configs name them.
//!
//! | kind | update | equations |
//! |---|---|---|
//! | `qsf_magnetic` | magnetic quasi-static field | 35, 37, 38 |
//! | `qsf_acceleration` | acceleration quasi-static field | 36, 37, 38 |
//! | `maru` | magnetic angular rate update | 39–43 |
//! | `agu` | acceleration gyroscope update | 44–46 |
//! | `inertial_gravity` | gravity direction from the accelerometer low-passed in a strapdown frame | 36–37 on f̄_b (VQF §III-B) |
//! | `heading_magnetic` | heading-only magnetometer update with disturbance rejection | (VQF §III-C/D) |
//! | `zero_rate` | rest detection → gyro rate-bias update | (VQF §III-E) |
//!
//! Each model has a pure function computing (y, H) from explicit inputs
//! ([`qsf_magnetic_innovation`], [`qsf_acceleration_innovation`], [`maru_innovation`],
//! [`agu_innovation`]); `measure()` uses the same code and does not allocate.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod agu;
pub mod common;
pub mod heading_magnetic;
pub mod inertial_gravity;
pub mod lowpass;
pub mod maru;
mod part;
pub mod qsf_acceleration;
pub mod qsf_magnetic;
pub mod spec;
pub mod zero_rate;

pub use agu::{Agu, AguSpec, agu_innovation};
pub use common::{
    AttitudeParam, AttitudeSlot, euler_attitude_jacobian, euler_zyx_quat_jacobian,
    gyro_quat_noise_cov, rotation_error_jacobian,
};
pub use heading_magnetic::{HeadingMagnetic, HeadingMagneticSpec};
pub use inertial_gravity::{InertialGravity, InertialGravitySpec};
pub use lowpass::Lowpass3;
pub use maru::{Maru, MaruSpec, maru_innovation};
pub use part::measurement_part;
pub use qsf_acceleration::{
    QsfAcceleration, QsfAccelerationSpec, qsf_acceleration_innovation,
    qsf_acceleration_innovation_rotation_error,
};
pub use qsf_magnetic::{
    QsfMagnetic, QsfMagneticSpec, qsf_magnetic_innovation, qsf_magnetic_innovation_rotation_error,
    qsf_residual,
};
pub use spec::{BoxedMeasurement, MeasurementModelSpec};
pub use zero_rate::{ZeroRate, ZeroRateSpec};
