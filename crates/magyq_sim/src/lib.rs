//! magyq_sim: a seeded simulator of handheld pedestrian motion, magnetic environments and
//! inertial/magnetic sensor errors, with exact ground truth — and the statistics used to
//! reproduce the paper's experiments (Renaudin & Combettes, Sensors 2014).
//!
//! - [`scenario`]: the TOML scenario file ([`ScenarioSpec`]) and the built [`Scenario`].
//! - [`trajectory`]: waypoint walks with rounded turns, speed ramps, stops, table periods, the
//!   texting position or a swinging arm (`[hand] carry`) with gait motion, sway and tremor;
//!   smooth (C²) in time, so the body rate is the exact derivative of the attitude and the
//!   acceleration that of the position.
//! - [`field`]: gravity, the geomagnetic field (F, I, D) and perturbations (dipoles, rows of
//!   dipoles, uniform offsets).
//! - [`sensor`]: white noise, random walk, bias instability, Gauss–Markov bias (Eqs 11–15);
//!   profiles in TOML with explicit units.
//! - [`simulate`]: [`Scenario::samples`] streams [`SimSample`]s (readings + truth).
//! - [`stats`]: Welch PSD, log-log slope fits, two-sample Kolmogorov–Smirnov test.
//! - [`gyro_quaternion_study`]: reproduction of paper §3.3.2.
//!
//! Frames: the layout is geographic NED (down positive); the truth is written with magnetic
//! north by default (`truth_north`). Specific force f_b = R_nbᵀ(a_n − g_n), g_n = (0, 0, g).
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod error;
pub mod field;
pub mod gyro_quaternion_study;
pub mod jet;
pub mod kinematics;
pub mod rng;
pub mod scenario;
pub mod sensor;
pub mod simulate;
pub mod smooth;
pub mod stats;
pub mod trajectory;

pub use error::SimError;
pub use kinematics::Kinematics;
pub use scenario::{Scenario, ScenarioSpec};
pub use simulate::{Samples, SimSample, TruthSample};
