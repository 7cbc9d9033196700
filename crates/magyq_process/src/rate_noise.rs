//! Gyroscope noise of the rate-bias process models (quaternion, rotation-error, Euler):
//! white rate noise of density N (ARW) and a bias random walk σ_bω (paper Eqs 14–15), as
//! continuous densities discretised with σ²·Ts (math §6, Eq 28).

use magyq_sensors::StaticWindow;
use magyq_spec::{KeyPath, SpecError, non_negative, non_negative_each, positive};
use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::InitialGyroBias;
use crate::rate_hold::GyroSample;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Default gyro white-noise density per axis, rad/s/√Hz: paper Table 2 ARW read as °/s/√Hz
/// (math §4), as in the `gyro_quaternion` model.
pub const DEFAULT_GYRO_NOISE: [f64; 3] = [0.00413 * DEG, 0.00445 * DEG, 0.00442 * DEG];
/// Default gyro bias random walk per axis, rad/s/√s: Table 2 rate random walk read in degrees.
pub const DEFAULT_GYRO_BIAS_RW: [f64; 3] = [0.00158 * DEG, 0.00142 * DEG, 0.00157 * DEG];
/// Default initial attitude std, rad (2°).
pub const DEFAULT_ATTITUDE_STD: f64 = 2.0 * DEG;
/// Default initial gyro bias std, rad/s (0.5 °/s).
pub const DEFAULT_BIAS_STD: f64 = 0.5 * DEG;

/// Validated noise and initial-uncertainty values shared by the rate-bias models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateNoise {
    /// White-noise density N per axis, rad/s/√Hz.
    pub gyro_noise: Vector3<f64>,
    /// Bias random-walk density σ_bω per axis, rad/s/√s.
    pub bias_rw: Vector3<f64>,
    /// Initial attitude std, rad.
    pub attitude_std: f64,
    /// Initial bias std, rad/s.
    pub bias_std: f64,
    /// Where the bias starts.
    pub initial_bias: InitialGyroBias,
    /// Which gyroscope reading a step holds.
    pub gyro_sample: GyroSample,
    /// Rate-proportional noise density k, 1/√Hz: the white-noise density of each axis becomes
    /// √(N² + (k‖ω̂‖)²) (scale-factor and misalignment errors grow with the rate).
    pub scale_noise: f64,
}

/// The spec fields every rate-bias model has, as read from TOML.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateNoiseFields {
    /// `gyro_noise_rad_s_sqrt_hz`.
    pub gyro_noise: [f64; 3],
    /// `gyro_bias_rw_rad_s_sqrt_s`.
    pub bias_rw: [f64; 3],
    /// `initial_attitude_std_rad`.
    pub attitude_std: f64,
    /// `initial_gyro_bias_std_rad_s`.
    pub bias_std: f64,
    /// `initial_gyro_bias`.
    pub initial_bias: InitialGyroBias,
    /// `gyro_sample`.
    pub gyro_sample: GyroSample,
    /// `gyro_scale_noise_sqrt_s`.
    pub scale_noise: f64,
}

impl RateNoise {
    /// Checks the spec values (errors name the key under `path`).
    pub fn new(path: &KeyPath, f: &RateNoiseFields) -> Result<Self, SpecError> {
        non_negative_each(path, "gyro_noise_rad_s_sqrt_hz", &f.gyro_noise)?;
        non_negative_each(path, "gyro_bias_rw_rad_s_sqrt_s", &f.bias_rw)?;
        positive(path, "initial_attitude_std_rad", f.attitude_std)?;
        non_negative(path, "initial_gyro_bias_std_rad_s", f.bias_std)?;
        non_negative(path, "gyro_scale_noise_sqrt_s", f.scale_noise)?;
        Ok(Self {
            gyro_noise: Vector3::from(f.gyro_noise),
            bias_rw: Vector3::from(f.bias_rw),
            attitude_std: f.attitude_std,
            bias_std: f.bias_std,
            initial_bias: f.initial_bias,
            gyro_sample: f.gyro_sample,
            scale_noise: f.scale_noise,
        })
    }

    /// Attitude-block noise G·diag(N²/Ts)·Gᵀ: the per-sample rate noise (variance N²/Ts)
    /// enters the step exactly like a bias error, so G = ∂x_att⁺/∂b = F_att,bias. With a
    /// rate-proportional density k, N² becomes N² + (k‖ω̂‖)² (`rate_rad_s` = ω̂ = y_g − b̂).
    pub fn attitude_q<const R: usize>(
        &self,
        g: &SMatrix<f64, R, 3>,
        dt_s: f64,
        rate_rad_s: &Vector3<f64>,
    ) -> SMatrix<f64, R, R> {
        let extra = (self.scale_noise * rate_rad_s.norm()).powi(2);
        let d = Matrix3::from_diagonal(&self.gyro_noise.map(|n| (n * n + extra) / dt_s));
        g * d * g.transpose()
    }

    /// Bias random-walk noise diag(σ_bω²)·Ts (Eq 28).
    pub fn bias_q(&self, dt_s: f64) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.bias_rw.map(|s| s * s * dt_s))
    }

    /// Initial bias: the mean rate of a true static window, or zero.
    pub fn initial_bias(&self, window: &StaticWindow) -> Vector3<f64> {
        match self.initial_bias {
            InitialGyroBias::StaticWindow if window.from_rest => window.gyro_mean_b,
            _ => Vector3::zeros(),
        }
    }
}
