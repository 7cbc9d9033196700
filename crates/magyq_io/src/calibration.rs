//! `[input.calibration]`: sensor corrections every reader applies before the filters see a
//! sample, so one recording's calibration lives beside its mapping.
//!
//! ```toml
//! [input.calibration.gyro]
//! bias_rad_s = [0.0012, -0.0004, 0.0007]        # ω_cal = ω − b
//! [input.calibration.acc]
//! offset_m_s2 = [0.05, -0.02, 0.10]             # a_cal = diag(scale) (a − offset)
//! scale = [1.0, 1.0, 1.0]
//! [input.calibration.mag]
//! offset_ut = [12.0, -3.5, 40.1]                # hard iron h
//! soft_iron = [[1, 0, 0], [0, 1, 0], [0, 0, 1]] # S: m_cal = S (m − h)
//! ```

use magyq_spec::{KeyPath, SpecError};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::IoError;
use crate::input::RecordSource;
use crate::record::Record;
use crate::stats::ReaderStats;

/// Corrections per sensor; each absent table leaves its sensor as read.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Calibration {
    /// Gyroscope bias.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro: Option<GyroCalibration>,
    /// Accelerometer offset and scale.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acc: Option<AccCalibration>,
    /// Magnetometer hard and soft iron.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mag: Option<MagCalibration>,
}

/// ω_cal = ω − b.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroCalibration {
    /// Bias b, rad/s, body axes.
    pub bias_rad_s: [f64; 3],
}

/// a_cal = diag(scale) (a − offset).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccCalibration {
    /// Offset, m/s².
    pub offset_m_s2: [f64; 3],
    /// Scale per axis (default 1).
    #[serde(default = "ones")]
    pub scale: [f64; 3],
}

/// m_cal = S (m − h).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagCalibration {
    /// Hard-iron offset h, µT.
    pub offset_ut: [f64; 3],
    /// Soft-iron matrix S, rows (default identity).
    #[serde(default = "identity")]
    pub soft_iron: [[f64; 3]; 3],
}

fn ones() -> [f64; 3] {
    [1.0; 3]
}

fn identity() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

fn finite(path: &KeyPath, key: &str, v: &[f64]) -> Result<(), SpecError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SpecError::new(path.key(key), "must be finite"))
    }
}

impl Calibration {
    /// Whether any correction is set.
    pub fn is_empty(&self) -> bool {
        self.gyro.is_none() && self.acc.is_none() && self.mag.is_none()
    }

    /// Checks the values; errors name the key under `path`.
    pub fn validate(&self, path: &KeyPath) -> Result<(), SpecError> {
        if let Some(g) = &self.gyro {
            finite(&path.key("gyro"), "bias_rad_s", &g.bias_rad_s)?;
        }
        if let Some(a) = &self.acc {
            finite(&path.key("acc"), "offset_m_s2", &a.offset_m_s2)?;
            finite(&path.key("acc"), "scale", &a.scale)?;
            if a.scale.iter().any(|s| *s <= 0.0) {
                return Err(SpecError::new(path.key("acc").key("scale"), "must be positive"));
            }
        }
        if let Some(m) = &self.mag {
            let p = path.key("mag");
            finite(&p, "offset_ut", &m.offset_ut)?;
            finite(&p, "soft_iron", m.soft_iron.as_flattened())?;
            let s = Matrix3::from_fn(|i, j| m.soft_iron[i][j]);
            if s.determinant().abs() < 1e-9 {
                return Err(SpecError::new(p.key("soft_iron"), "must be invertible"));
            }
        }
        Ok(())
    }
}

/// A source whose readings are corrected by a [`Calibration`].
pub struct Calibrated<S> {
    inner: S,
    gyro: Option<Vector3<f64>>,
    acc: Option<(Vector3<f64>, Vector3<f64>)>,
    mag: Option<(Vector3<f64>, Matrix3<f64>)>,
}

impl<S: RecordSource> Calibrated<S> {
    /// Wraps `inner` (the calibration validated).
    pub fn new(inner: S, c: &Calibration) -> Self {
        Self {
            inner,
            gyro: c.gyro.as_ref().map(|g| Vector3::from(g.bias_rad_s)),
            acc: c.acc.as_ref().map(|a| (Vector3::from(a.offset_m_s2), Vector3::from(a.scale))),
            mag: c
                .mag
                .as_ref()
                .map(|m| (Vector3::from(m.offset_ut), Matrix3::from_fn(|i, j| m.soft_iron[i][j]))),
        }
    }

    fn apply(&self, mut r: Record) -> Record {
        let s = &mut r.sample;
        if let (Some(b), Some(w)) = (self.gyro, s.gyro_b.as_mut()) {
            *w -= b;
        }
        if let (Some((o, k)), Some(a)) = (self.acc, s.acc_b.as_mut()) {
            *a = (*a - o).component_mul(&k);
        }
        if let (Some((h, m_s)), Some(m)) = (self.mag, s.mag_b_ut.as_mut()) {
            *m = m_s * (*m - h);
        }
        r
    }
}

impl<S: RecordSource> Iterator for Calibrated<S> {
    type Item = Result<Record, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.inner.next().map(|r| r.map(|r| self.apply(r)))
    }
}

impl<S: RecordSource> RecordSource for Calibrated<S> {
    fn describe(&self) -> String {
        format!("{} [calibrated: {}]", self.inner.describe(), self.which())
    }
    fn stats(&self) -> ReaderStats {
        self.inner.stats()
    }
    fn sensors(&self) -> Option<magyq_sensors::SensorSet> {
        self.inner.sensors()
    }
    fn nominal_rate_hz(&self) -> Option<f64> {
        self.inner.nominal_rate_hz()
    }
    fn score_mask(&self) -> crate::score_mask::ScoreMask {
        self.inner.score_mask()
    }
}

impl<S> Calibrated<S> {
    fn which(&self) -> String {
        let mut v = Vec::new();
        if self.gyro.is_some() {
            v.push("gyro");
        }
        if self.acc.is_some() {
            v.push("acc");
        }
        if self.mag.is_some() {
            v.push("mag");
        }
        v.join(", ")
    }
}
