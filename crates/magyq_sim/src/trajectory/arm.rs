//! The swinging arm (`carry = "swinging"`): a pendulum about the shoulder at half the step
//! frequency, with exact jets of the device's pitch and position.

use crate::jet::Jet;
use crate::scenario::SwingSpec;

/// The device on a swinging arm at one instant, in the walker's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmPose {
    /// Arm angle θ from the vertical, forward positive (= the device's added pitch), rad.
    pub pitch: Jet,
    /// Device ahead of the shoulder, m.
    pub forward: Jet,
    /// Device below the shoulder, m.
    pub down: Jet,
}

/// θ = θ₀ + w·A·cos(φ/2) for step phase `phi` and gait weight `weight`; the hand at
/// L·(sin θ, cos θ) forward and down of the shoulder.
pub fn arm_pose(swing: &SwingSpec, phi: Jet, weight: Jet) -> ArmPose {
    let theta = Jet::constant(swing.offset_deg.to_radians())
        + weight * phi.scale(0.5).cos().scale(swing.amplitude_deg.to_radians());
    let l = swing.arm_length_m;
    ArmPose { pitch: theta, forward: theta.sin().scale(l), down: theta.cos().scale(l) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// One arm period per two steps: the arm is forward at even heel strikes, back at odd ones,
    /// and the jets are derivatives (checked by central differences).
    #[test]
    fn the_arm_swings_once_per_stride() {
        let s = SwingSpec::default();
        let f = 1.8;
        let at = |t: f64| arm_pose(&s, Jet::new(TAU * f * t, TAU * f, 0.0), Jet::constant(1.0));
        let a0 = at(0.0).pitch.v.to_degrees();
        let a1 = at(1.0 / f).pitch.v.to_degrees();
        let a2 = at(2.0 / f).pitch.v.to_degrees();
        assert!((a0 - 30.0).abs() < 1e-9 && (a1 + 20.0).abs() < 1e-9 && (a2 - 30.0).abs() < 1e-9);
        let h = 1e-5;
        for k in 0..50 {
            let t = 0.023 * k as f64;
            let (p0, p, p1) = (at(t - h), at(t), at(t + h));
            for (x0, x, x1) in [(p0.forward, p.forward, p1.forward), (p0.down, p.down, p1.down)] {
                assert!(((x1.v - x0.v) / (2.0 * h) - x.d1).abs() < 1e-6);
                assert!(((x1.d1 - x0.d1) / (2.0 * h) - x.d2).abs() < 1e-4);
            }
        }
    }
}
