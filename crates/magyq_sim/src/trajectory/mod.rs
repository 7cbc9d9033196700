//! Trajectories: the walker's path in time ([`walk`], [`timeline`]), the hand holding the device
//! ([`hand`]), combined into the device's exact [`Kinematics`] by [`Trajectory::at`].

mod arm;
pub mod hand;
mod quadrature;
pub mod timeline;
pub mod walk;

use magyq_spec::SpecError;

use crate::jet::{Jet, Jet3};
use crate::kinematics::{Kinematics, attitude_and_rate};
use crate::rng::{Normal, Stream};
use crate::scenario::{Carry, GaitSpec, HandSpec, ScenarioSpec};
use hand::{HandMotion, step_phase};
use timeline::Timeline;

/// The device's motion over a whole scenario: a smooth (C²) function of time.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    timeline: Timeline,
    hand: HandMotion,
    hand_spec: HandSpec,
    gait: GaitSpec,
}

impl Trajectory {
    /// Builds the trajectory of `spec`; the hand's random sinusoids come from its seed.
    pub fn new(spec: &ScenarioSpec) -> Result<Self, SpecError> {
        let timeline = Timeline::new(spec)?;
        let mut rng = Normal::new(spec.seed, Stream::Hand);
        let hand = HandMotion::new(&spec.hand, &spec.gait, &mut rng);
        Ok(Self { timeline, hand, hand_spec: spec.hand.clone(), gait: spec.gait.clone() })
    }

    /// Duration of the scenario, s.
    pub fn duration_s(&self) -> f64 {
        self.timeline.duration_s()
    }

    /// The phases in time.
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    /// The device's exact motion at `t` (s).
    pub fn at(&self, t: f64) -> Kinematics {
        let (w, h) = self.timeline.state(t);
        let hs = &self.hand_spec;
        let phi = step_phase(&self.gait, t);
        let weight = w.speed.scale(1.0 / self.gait.speed_m_s);
        let sway = self.hand.sway(t);
        let gait = self.hand.gait(phi, weight);
        let off = |i: usize| sway.angles[i] + gait.angles[i];
        let pos = |i: usize| sway.position[i] + gait.position[i];
        let c = Jet::constant;
        let table = Jet::constant(1.0) - h;
        // the pose in the hand: (roll, pitch, forward, right, height above the floor)
        let (hold_roll, hold_pitch, hold_fwd, hold_right, hold_down) = match hs.carry {
            Carry::Texting => (
                c(hs.hold_roll_deg.to_radians()),
                c(hs.hold_pitch_deg.to_radians()),
                c(hs.hold_forward_m),
                c(0.0),
                c(-hs.hold_height_m),
            ),
            Carry::Swinging => {
                let arm = arm::arm_pose(&hs.swing, phi, weight);
                (
                    c(hs.swing.roll_deg.to_radians()),
                    arm.pitch,
                    arm.forward,
                    c(hs.swing.shoulder_right_m),
                    arm.down - c(hs.swing.shoulder_height_m),
                )
            }
        };
        let roll = table.scale(hs.table_roll_deg.to_radians()) + h * (hold_roll + off(0));
        let pitch = table.scale(hs.table_pitch_deg.to_radians()) + h * (hold_pitch + off(1));
        let yaw = w.heading + table.scale(hs.table_yaw_deg.to_radians()) + h * off(2);
        let fwd = table.scale(hs.table_forward_m) + h * (hold_fwd + pos(0));
        let right = h * (hold_right + pos(1));
        let down = -table.scale(hs.table_height_m) + h * (hold_down + pos(2));
        let (s, co) = (w.heading.sin(), w.heading.cos());
        let position = Jet3([w.north + fwd * co - right * s, w.east + fwd * s + right * co, down]);
        let (q, omega_b) = attitude_and_rate(roll, pitch, yaw);
        Kinematics {
            t_s: t,
            q_nav_from_body: q,
            omega_b,
            position,
            walker_heading_rad: w.heading.v,
            walker_speed_m_s: w.speed.v,
            step_phase_rad: phi.v,
            hold: h.v,
        }
    }
}
