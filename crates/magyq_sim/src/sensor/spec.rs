//! TOML form of a sensor's error model and of a sensor profile (gyro + accelerometer +
//! magnetometer).

use magyq_spec::{KeyPath, SpecError, finite_each, non_negative_each, positive_each};
use serde::{Deserialize, Serialize};

use super::unit::{Quantity, Unit};
use crate::error::{SimError, parse_toml, read_text};

/// Error model of one three-axis sensor (paper Eqs 11–15; every array is per axis x, y, z).
///
/// Reading = truth + `bias` + turn-on bias + random walk + Gauss–Markov processes + white noise.
/// Every value is in `unit` (densities per √Hz or √s of it). A missing key is 0 (that error term
/// is off); a table left out entirely is an ideal sensor.
///
/// ```toml
/// [gyro]
/// unit = "deg/s"
/// white_noise_density = [0.00413, 0.00445, 0.00442]   # N: unit/√Hz (ARW); σ per sample = N·√rate
/// random_walk_density = [0.00158, 0.00142, 0.00157]   # K: unit/√s (rate random walk, Eq 15)
/// bias_instability = [0.00117, 0.00121, 0.00105]      # B: Allan floor 0.664·B, unit
/// bias_instability_tau_s = [100.0, 100.0, 100.0]      # centre of the floor's τ range, s
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ErrorModelSpec {
    /// Unit of every value in this table. Default: the SI unit (rad/s, m/s², µT).
    pub unit: Option<Unit>,
    /// White noise density N (ARW / VRW), unit/√Hz; per-sample std N·√rate_hz. Default 0.
    pub white_noise_density: [f64; 3],
    /// Random-walk density K of the bias (Eq 15, rate random walk), unit/√s: the bias moves by
    /// N(0, K²·Ts) per sample. Default 0.
    pub random_walk_density: [f64; 3],
    /// Bias instability B, unit (IEEE Std 952): flicker noise, whose Allan deviation is flat at
    /// B·√(2 ln 2/π) ≈ 0.664 B. Simulated as a bank of four first-order Gauss–Markov processes
    /// of equal std, correlation times T·10^(−1.5, −0.5, 0.5, 1.5) with T =
    /// `bias_instability_tau_s`: their Allan deviations add to a floor flat within ±4 % from
    /// about 0.2 T to 30 T, scaled to 0.664 B ([`flicker_bank`]). Default 0.
    pub bias_instability: [f64; 3],
    /// Centre T of the bias instability's flat τ range, s. Default 100.
    pub bias_instability_tau_s: [f64; 3],
    /// Std σ of a first-order Gauss–Markov bias (Eq 13, "correlated noise" of Table 1), unit.
    /// Stationary from the start. Default 0.
    pub gauss_markov_std: [f64; 3],
    /// Correlation time T_c = 1/β of that process, s (Table 1). Default 100.
    pub gauss_markov_tau_s: [f64; 3],
    /// Std of a constant bias drawn once at switch-on, unit. Default 0.
    pub turn_on_bias_std: [f64; 3],
    /// Fixed constant bias, unit. Default 0.
    pub bias: [f64; 3],
}

impl Default for ErrorModelSpec {
    fn default() -> Self {
        Self {
            unit: None,
            white_noise_density: [0.0; 3],
            random_walk_density: [0.0; 3],
            bias_instability: [0.0; 3],
            bias_instability_tau_s: [100.0; 3],
            gauss_markov_std: [0.0; 3],
            gauss_markov_tau_s: [100.0; 3],
            turn_on_bias_std: [0.0; 3],
            bias: [0.0; 3],
        }
    }
}

/// An [`ErrorModelSpec`] converted to SI (rad/s, m/s², µT), validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorModel {
    /// White noise density, SI/√Hz.
    pub white_noise_density: [f64; 3],
    /// Random-walk density, SI/√s.
    pub random_walk_density: [f64; 3],
    /// Std of each Gauss–Markov process of the bias-instability bank, SI
    /// ([`flicker_bank`]).
    pub bias_instability_std: [f64; 3],
    /// Centre T of the bank's correlation times, s.
    pub bias_instability_tau_s: [f64; 3],
    /// Gauss–Markov std, SI.
    pub gauss_markov_std: [f64; 3],
    /// Its correlation time, s.
    pub gauss_markov_tau_s: [f64; 3],
    /// Turn-on bias std, SI.
    pub turn_on_bias_std: [f64; 3],
    /// Fixed bias, SI.
    pub bias: [f64; 3],
}

/// Peak of the Allan deviation of a first-order Gauss–Markov process, in units of its std
/// (reached at τ = 1.8926·T).
pub const GAUSS_MARKOV_ALLAN_PEAK: f64 = 0.617_364;

/// √(2 ln 2 / π): the Allan-deviation floor of flicker noise in units of the bias instability B.
pub const FLICKER_FLOOR: f64 = 0.664_282_089_025_647_6;

/// Correlation times of the bias-instability bank in units of its centre T.
pub const FLICKER_BANK_TAUS: [f64; 4] = [
    0.031_622_776_601_683_79,
    0.316_227_766_016_837_94,
    3.162_277_660_168_379,
    31.622_776_601_683_79,
];

/// Allan variance of a first-order Gauss–Markov process of unit std and correlation time `t_s`
/// at averaging time `tau_s`: (2T/τ)[1 − (T/2τ)(3 − 4e^(−τ/T) + e^(−2τ/T))].
pub fn gauss_markov_allan_variance(t_s: f64, tau_s: f64) -> f64 {
    let r = t_s / tau_s;
    let x = tau_s / t_s;
    2.0 * r * (1.0 - 0.5 * r * (3.0 - 4.0 * (-x).exp() + (-2.0 * x).exp()))
}

/// The std of each process of the bias-instability bank for instability `b`, so that the
/// bank's Allan deviation at its centre τ = T is 0.664·b (flat around it, see
/// [`ErrorModelSpec::bias_instability`]).
pub fn flicker_bank(b: f64) -> f64 {
    let at_centre: f64 =
        FLICKER_BANK_TAUS.iter().map(|&t| gauss_markov_allan_variance(t, 1.0)).sum();
    b * FLICKER_FLOOR / at_centre.sqrt()
}

impl ErrorModelSpec {
    /// Checks the values and converts them to SI; `quantity` is what the sensor measures.
    pub fn resolve(&self, quantity: Quantity, path: &KeyPath) -> Result<ErrorModel, SpecError> {
        let unit = self.unit.unwrap_or(Unit::si(quantity));
        if unit.quantity() != quantity {
            return Err(SpecError::new(
                path.key("unit"),
                format!("{unit:?} does not measure this sensor's quantity ({quantity:?})"),
            ));
        }
        non_negative_each(path, "white_noise_density", &self.white_noise_density)?;
        non_negative_each(path, "random_walk_density", &self.random_walk_density)?;
        non_negative_each(path, "bias_instability", &self.bias_instability)?;
        positive_each(path, "bias_instability_tau_s", &self.bias_instability_tau_s)?;
        non_negative_each(path, "gauss_markov_std", &self.gauss_markov_std)?;
        positive_each(path, "gauss_markov_tau_s", &self.gauss_markov_tau_s)?;
        non_negative_each(path, "turn_on_bias_std", &self.turn_on_bias_std)?;
        finite_each(path, "bias", &self.bias)?;
        let k = unit.to_si();
        let si = |v: &[f64; 3]| v.map(|x| x * k);
        Ok(ErrorModel {
            white_noise_density: si(&self.white_noise_density),
            random_walk_density: si(&self.random_walk_density),
            bias_instability_std: self.bias_instability.map(|b| flicker_bank(b * k)),
            bias_instability_tau_s: self.bias_instability_tau_s,
            gauss_markov_std: si(&self.gauss_markov_std),
            gauss_markov_tau_s: self.gauss_markov_tau_s,
            turn_on_bias_std: si(&self.turn_on_bias_std),
            bias: si(&self.bias),
        })
    }
}

/// A sensor profile file (`configs/sensors/*.toml`): the three sensors' error models.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProfileSpec {
    /// Name of the device.
    pub name: String,
    /// One-line description.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Gyroscope (Eqs 14–15). Unit: rad/s or deg/s.
    pub gyro: ErrorModelSpec,
    /// Accelerometer (Eqs 12–13). Unit: m/s2 or mg.
    pub accel: ErrorModelSpec,
    /// Magnetometer (Eq 11, after calibration). Unit: uT or nT.
    pub mag: ErrorModelSpec,
}

impl ProfileSpec {
    /// Parses a profile from TOML text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, SimError> {
        parse_toml(text, file)
    }

    /// Reads and parses a profile file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, SimError> {
        Self::from_toml_str(&read_text(path)?, &path.display().to_string())
    }
}
