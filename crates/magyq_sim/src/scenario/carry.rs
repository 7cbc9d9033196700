//! `[hand] carry` and `[hand.swing]`: how the device is carried while the walker stands and walks.

use magyq_spec::{KeyPath, SpecError, finite, non_negative, positive};
use serde::{Deserialize, Serialize};

/// The carrying mode of the device in the hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Carry {
    /// In front of the walker, screen up (the `hold_*` pose of `[hand]`, the paper's §8).
    #[default]
    Texting,
    /// In the hand of a swinging arm (`[hand.swing]`): a pendulum about the shoulder at half the
    /// step frequency, extremes at the heel strikes.
    Swinging,
}

/// `[hand.swing]`: the arm of [`Carry::Swinging`].
///
/// The arm angle from the vertical (forward positive) is θ(t) = `offset_deg` + w·`amplitude_deg`·
/// cos(φ/2), φ the step phase and w the gait weight (speed / nominal speed): one arm period per
/// stride, the arm forward at even heel strikes and back at odd ones. The hand is at
/// `arm_length_m`·(sin θ, 0, cos θ) (forward, right, down) below the shoulder; the device is turned
/// by θ about the walker's right axis (pitch) on top of its `roll_deg`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwingSpec {
    /// Shoulder-to-device distance L, m. Default 0.65.
    pub arm_length_m: f64,
    /// Swing amplitude at the nominal speed, deg. Default 25.
    pub amplitude_deg: f64,
    /// Mean arm angle, forward positive, deg (the forward swing is the larger one). Default 5.
    pub offset_deg: f64,
    /// Shoulder height above the floor, m. Default 1.45.
    pub shoulder_height_m: f64,
    /// Shoulder to the right of the walker's centre line, m. Default 0.2.
    pub shoulder_right_m: f64,
    /// Roll of the device in the hand (screen facing the leg at 90°), deg. Default 90.
    pub roll_deg: f64,
}

impl Default for SwingSpec {
    fn default() -> Self {
        Self {
            arm_length_m: 0.65,
            amplitude_deg: 25.0,
            offset_deg: 5.0,
            shoulder_height_m: 1.45,
            shoulder_right_m: 0.2,
            roll_deg: 90.0,
        }
    }
}

impl SwingSpec {
    /// Validates the values.
    pub fn validate(&self, path: &KeyPath) -> Result<(), SpecError> {
        let l = positive(path, "arm_length_m", self.arm_length_m)?;
        non_negative(path, "amplitude_deg", self.amplitude_deg)?;
        finite(path, "offset_deg", self.offset_deg)?;
        finite(path, "shoulder_right_m", self.shoulder_right_m)?;
        finite(path, "roll_deg", self.roll_deg)?;
        if self.amplitude_deg + self.offset_deg.abs() >= 70.0 {
            return Err(SpecError::new(
                path.key("amplitude_deg"),
                "amplitude_deg + |offset_deg| must stay below 70° (the arm hangs; Euler pitch)",
            ));
        }
        if positive(path, "shoulder_height_m", self.shoulder_height_m)? <= l {
            return Err(SpecError::new(
                path.key("shoulder_height_m"),
                "must be above arm_length_m (the hand stays above the floor)",
            ));
        }
        Ok(())
    }
}
