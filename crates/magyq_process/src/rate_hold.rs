//! The gyroscope rate a propagation t_{k−1} → t_k uses: by default the zero-order hold of the
//! previous epoch's reading (math §10.2 step 6, the rule of the MAGYQ model), or the reading
//! of the epoch itself for recordings whose sample k is the rate over [t_{k−1}, t_k].

use magyq_ekf::ModelError;
use magyq_sensors::Epoch;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which gyroscope reading is held over [t_{k−1}, t_k].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GyroSample {
    /// y_g(t_{k−1}): zero-order hold of the previous reading (math §10.2).
    #[default]
    Previous,
    /// y_g(t_k): the reading is the mean rate over the interval ending at t_k.
    Current,
}

/// Zero-order hold of the gyroscope over [t_{k−1}, t_k]; a sample without a gyroscope
/// reading reuses the last one (counted).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateHold {
    which: GyroSample,
    last: Option<Vector3<f64>>,
    held: u64,
}

impl RateHold {
    /// A hold of the `which` reading.
    pub fn new(which: GyroSample) -> Self {
        Self { which, last: None, held: 0 }
    }

    /// The rate for the propagation into `ctx`, rad/s, body frame.
    ///
    /// # Errors
    /// No gyroscope reading has been seen yet.
    pub fn rate(&mut self, ctx: &Epoch) -> Result<Vector3<f64>, ModelError> {
        let reading = match self.which {
            GyroSample::Previous => ctx.previous.as_ref().and_then(|p| p.gyro_b),
            GyroSample::Current => ctx.sample.gyro_b,
        };
        match (reading, self.last) {
            (Some(g), _) => {
                self.last = Some(g);
                Ok(g)
            }
            (None, Some(g)) => {
                self.held += 1;
                Ok(g)
            }
            (None, None) => Err(ModelError::new(format!(
                "sample {}: no gyroscope reading yet to propagate with",
                ctx.index
            ))),
        }
    }

    /// Propagations that reused the previous reading.
    pub fn held(&self) -> u64 {
        self.held
    }

    /// Forgets the last reading.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Sets the reading to hold until the first one arrives (e.g. the static window's mean).
    pub fn seed(&mut self, gyro_b: Vector3<f64>) {
        self.last = Some(gyro_b);
    }

    /// Which reading this hold uses.
    pub fn which(&self) -> GyroSample {
        self.which
    }

    /// Takes the memory of `saved` (a saved copy: same sample rule, else the reason).
    pub fn restore_from(&mut self, saved: &RateHold) -> Result<(), String> {
        if saved.which != self.which {
            return Err(format!(
                "gyro_sample {:?} does not match the filter's {:?}",
                saved.which, self.which
            ));
        }
        self.clone_from(saved);
        Ok(())
    }
}

/// The epoch's time step, s, checked to be finite and > 0.
///
/// # Errors
/// A zero, negative or non-finite step.
pub fn checked_dt(ctx: &Epoch) -> Result<f64, ModelError> {
    let dt_s = ctx.dt_s;
    if dt_s.is_finite() && dt_s > 0.0 {
        Ok(dt_s)
    } else {
        Err(ModelError::new(format!("sample {}: time step {dt_s} s is not > 0", ctx.index)))
    }
}
