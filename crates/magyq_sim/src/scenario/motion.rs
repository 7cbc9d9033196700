//! `[gait]` and `[hand]`: how the walker walks and how the hand holds the device.

use magyq_spec::{
    KeyPath, SpecError, finite, finite_each, non_negative, non_negative_each, positive,
};
use serde::{Deserialize, Serialize};

use super::carry::{Carry, SwingSpec};

/// `[gait]`: walking speed, cadence, turns and the gait-induced motion of the hand.
///
/// The gait motion is scaled by speed / `speed_m_s`, so it fades in and out with the walk. The
/// step phase φ advances at the cadence f(t) = `cadence_hz` + `cadence_variation_hz`·sin(2πt/
/// `cadence_period_s`); a step event is each crossing of φ = 2πk while walking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitSpec {
    /// Walking speed, m/s. Default 1.3.
    pub speed_m_s: f64,
    /// Mean step cadence, Hz (steps per second; 1.6–2.2 for walking). Default 1.9.
    pub cadence_hz: f64,
    /// Amplitude of the slow cadence variation, Hz. Default 0.1.
    pub cadence_variation_hz: f64,
    /// Period of that variation, s. Default 120.
    pub cadence_period_s: f64,
    /// Mean yaw rate of a turn (at a corner or in place), deg/s. Default 60.
    pub turn_rate_deg_s: f64,
    /// Duration of the speed ramps at the start and end of a walk, s. Default 1.5.
    pub ramp_s: f64,
    /// Vertical bounce of the device at the step frequency, amplitude, m. Default 0.02.
    pub bounce_m: f64,
    /// Lateral sway at half the step frequency, amplitude, m. Default 0.015.
    pub lateral_m: f64,
    /// Forward surge at the step frequency, amplitude, m. Default 0.01.
    pub surge_m: f64,
    /// Pitch oscillation at the step frequency, amplitude, deg. Default 1.5.
    pub pitch_deg: f64,
    /// Roll oscillation at half the step frequency, amplitude, deg. Default 1.5.
    pub roll_deg: f64,
    /// Yaw oscillation at half the step frequency, amplitude, deg. Default 2.0.
    pub yaw_deg: f64,
}

impl Default for GaitSpec {
    fn default() -> Self {
        Self {
            speed_m_s: 1.3,
            cadence_hz: 1.9,
            cadence_variation_hz: 0.1,
            cadence_period_s: 120.0,
            turn_rate_deg_s: 60.0,
            ramp_s: 1.5,
            bounce_m: 0.02,
            lateral_m: 0.015,
            surge_m: 0.01,
            pitch_deg: 1.5,
            roll_deg: 1.5,
            yaw_deg: 2.0,
        }
    }
}

impl GaitSpec {
    /// Validates the values.
    pub fn validate(&self, path: &KeyPath) -> Result<(), SpecError> {
        positive(path, "speed_m_s", self.speed_m_s)?;
        positive(path, "cadence_hz", self.cadence_hz)?;
        non_negative(path, "cadence_variation_hz", self.cadence_variation_hz)?;
        if self.cadence_variation_hz >= self.cadence_hz {
            return Err(SpecError::new(
                path.key("cadence_variation_hz"),
                "must be smaller than cadence_hz (the cadence must stay positive)",
            ));
        }
        positive(path, "cadence_period_s", self.cadence_period_s)?;
        positive(path, "turn_rate_deg_s", self.turn_rate_deg_s)?;
        positive(path, "ramp_s", self.ramp_s)?;
        for (k, v) in [
            ("bounce_m", self.bounce_m),
            ("lateral_m", self.lateral_m),
            ("surge_m", self.surge_m),
            ("pitch_deg", self.pitch_deg),
            ("roll_deg", self.roll_deg),
            ("yaw_deg", self.yaw_deg),
        ] {
            non_negative(path, k, v)?;
        }
        Ok(())
    }
}

/// `[hand]`: the device's pose in the hand and on the table, hand sway and tremor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HandSpec {
    /// Carrying mode while standing and walking: "texting" (the `hold_*` pose) or "swinging"
    /// (`[hand.swing]`). Default "texting".
    pub carry: Carry,
    /// The swinging arm of `carry = "swinging"`.
    pub swing: SwingSpec,
    /// Roll of the texting position, deg. Default 0.
    pub hold_roll_deg: f64,
    /// Pitch of the texting position (top edge up), deg. Default 20.
    pub hold_pitch_deg: f64,
    /// Height of the device above the floor in the hand, m. Default 1.2.
    pub hold_height_m: f64,
    /// Distance of the device ahead of the walker in the hand, m. Default 0.35.
    pub hold_forward_m: f64,
    /// Roll of the device lying on the table, deg. Default 0.
    pub table_roll_deg: f64,
    /// Pitch of the device on the table, deg. Default 0.
    pub table_pitch_deg: f64,
    /// Yaw of the device on the table relative to the walker's heading, deg. Default 0.
    pub table_yaw_deg: f64,
    /// Table height, m. Default 0.75.
    pub table_height_m: f64,
    /// Distance of the device on the table ahead of the walker, m. Default 0.5.
    pub table_forward_m: f64,
    /// Hand sway: amplitude of roll, pitch, yaw, deg. Default [1.0, 1.0, 1.5].
    pub sway_deg: [f64; 3],
    /// Hand sway: amplitude of the position wander (each axis), m. Default 0.01.
    pub sway_m: f64,
    /// Hand sway frequencies are drawn uniformly in this band, Hz. Default [0.1, 0.4].
    pub sway_band_hz: [f64; 2],
    /// Tremor: amplitude of each attitude angle, deg. Default 0.05.
    pub tremor_deg: f64,
    /// Tremor: amplitude of the position (each axis), m. Default 2e-5.
    pub tremor_m: f64,
    /// Tremor frequencies are drawn uniformly in this band, Hz. Default [8, 12].
    pub tremor_band_hz: [f64; 2],
}

impl Default for HandSpec {
    fn default() -> Self {
        Self {
            carry: Carry::Texting,
            swing: SwingSpec::default(),
            hold_roll_deg: 0.0,
            hold_pitch_deg: 20.0,
            hold_height_m: 1.2,
            hold_forward_m: 0.35,
            table_roll_deg: 0.0,
            table_pitch_deg: 0.0,
            table_yaw_deg: 0.0,
            table_height_m: 0.75,
            table_forward_m: 0.5,
            sway_deg: [1.0, 1.0, 1.5],
            sway_m: 0.01,
            sway_band_hz: [0.1, 0.4],
            tremor_deg: 0.05,
            tremor_m: 2e-5,
            tremor_band_hz: [8.0, 12.0],
        }
    }
}

impl HandSpec {
    /// Validates the values.
    pub fn validate(&self, path: &KeyPath) -> Result<(), SpecError> {
        for (k, v) in [
            ("hold_roll_deg", self.hold_roll_deg),
            ("table_roll_deg", self.table_roll_deg),
            ("table_yaw_deg", self.table_yaw_deg),
            ("hold_forward_m", self.hold_forward_m),
            ("table_forward_m", self.table_forward_m),
            ("hold_height_m", self.hold_height_m),
            ("table_height_m", self.table_height_m),
        ] {
            finite(path, k, v)?;
        }
        for (k, v) in
            [("hold_pitch_deg", self.hold_pitch_deg), ("table_pitch_deg", self.table_pitch_deg)]
        {
            if finite(path, k, v)?.abs() >= 80.0 {
                return Err(SpecError::new(path.key(k), "must be within ±80° (Euler singularity)"));
            }
        }
        non_negative_each(path, "sway_deg", &self.sway_deg)?;
        non_negative(path, "sway_m", self.sway_m)?;
        non_negative(path, "tremor_deg", self.tremor_deg)?;
        non_negative(path, "tremor_m", self.tremor_m)?;
        self.swing.validate(&path.key("swing"))?;
        band(path, "sway_band_hz", &self.sway_band_hz)?;
        band(path, "tremor_band_hz", &self.tremor_band_hz)
    }
}

fn band(path: &KeyPath, key: &str, b: &[f64; 2]) -> Result<(), SpecError> {
    finite_each(path, key, b)?;
    if !(b[0] > 0.0 && b[1] >= b[0]) {
        return Err(SpecError::new(path.key(key), "must be [low, high] with 0 < low <= high"));
    }
    Ok(())
}
