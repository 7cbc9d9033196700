//! Euler-angle (DCM) EKF process model, `kind = "euler_kinematics"` (paper §2.1.1):
//! x = [e = (φ, θ, ψ) ZYX roll/pitch/yaw (rad, `Vector` block `attitude`), b_ω (3, rad/s)],
//! ė = W(e)(ω − b) (see [`crate::euler_rates`]), ḃ = 0 + random walk.
//!
//! Discretisation: explicit midpoint (RK2) with the rate u = ω − b held over the step,
//!
//! ```text
//! e_m = e + ½Ts·W(e)u,   e⁺ = canon(e + Ts·W(e_m)u)
//! ∂e⁺/∂e = D⁺·(I + Ts·A(e_m)(I + ½Ts·A(e)))·D,   ∂e⁺/∂b = −Ts·D⁺·(W(e_m) + ½Ts·A(e_m)W(e))
//! Q = blkdiag( G·diag(N²/Ts)·Gᵀ,  diag(σ_bω²)·Ts ),  G = ∂e⁺/∂b
//! ```
//!
//! with A = ∂(W u)/∂e, and `canon` the equivalent angles with θ ∈ [−90°, 90°], φ, ψ ∈ [−180°,
//! 180°) (D, D⁺ = diag(1, −1, 1) when θ is reflected, else I). The input is canonicalised first
//! because the updates may leave θ past ±90°.
//!
//! **Gimbal lock**: |cos θ| is clamped to ≥ `min_cos_pitch` inside W (sign kept), so the
//! model never produces NaN or Inf. Near ±90° rate errors reach roll and yaw amplified by
//! 1/cos θ, and inside the clamp those rates saturate at |u|/`min_cos_pitch`: the propagated
//! attitude degrades — a property of the parameterization that the gravity and magnetic
//! updates have to repair. Measured on a simulated sweep through the lock (tests/
//! baselines_broad.rs): 20 s of propagation alone 1.17° against 0.12° for the MEKF; with the
//! vector updates 0.52° near the lock against 0.04°.

use magyq_ekf::BlockKind;
use magyq_geometry::{
    EulerZyx, Quat, euler_zyx_from_quat, quat_from_euler_zyx, quat_from_rotation_vector,
};
use magyq_spec::{KeyPath, SpecError, positive};
use nalgebra::{Matrix3, SVector, Vector3};

use crate::attitude::VarianceCeiling;
use crate::euler_rates::{canonical_euler, euler_rate_jacobian, euler_rate_matrix};
use crate::rate_bias::{AttitudeInit, Kinematics, RateBiasModel, RateStep, rate_bias_spec};
use crate::slots::BlockSlot;
use crate::transition::Transition;

/// Default variance ceiling of the Euler angles, rad² (σ = 100 rad): far past any angle, so
/// that the updates still treat an angle lost at gimbal lock as unknown. π²/3 (an angle
/// uniform over a turn) slowed the repair after the lock on BROAD trials 28 and 29
/// (4.49° → 7.54°, 2.73° → 3.22° total RMSE); 10⁴ is never reached on the 20 BROAD trials.
pub const DEFAULT_MAX_ANGLE_VARIANCE: f64 = 1e4;

rate_bias_spec! {
    /// Spec of `kind = "euler_kinematics"`. Noise values are continuous densities (σ²·Ts).
    pub struct EulerKinematicsSpec;
    kind: "euler_kinematics",
    summary: "roll/pitch/yaw Euler-rate kinematics with rate bias (DCM EKF)",
    attitude_std_doc: "Initial std of each Euler angle, rad. Default 2°.",
    fields: {
        /// Gimbal-lock clamp: smallest |cos θ| used in W(e) (0 < value ≤ 1); |tan θ| and
        /// |1/cos θ| never exceed its inverse. Default 1e-3 (pitch within 0.057° of ±90°).
        pub min_cos_pitch: f64 = 1e-3,
        /// Variance ceiling of the Euler-angle block, rad²: after every propagation, directions
        /// of the block whose variance passes it are shrunk to it (the others and their
        /// correlations are kept). Near gimbal lock with rejected updates the variances
        /// otherwise grow by up to 1/`min_cos_pitch`² per step until P is numerically singular.
        /// Default [`DEFAULT_MAX_ANGLE_VARIANCE`] (10⁴ rad²).
        pub max_angle_variance_rad2: f64 = DEFAULT_MAX_ANGLE_VARIANCE,
    }
}

impl EulerKinematicsSpec {
    /// Validates and builds the concrete model.
    pub fn build_model(&self, path: &KeyPath) -> Result<EulerKinematicsModel, SpecError> {
        let noise = self.rate_noise(path)?;
        positive(path, "min_cos_pitch", self.min_cos_pitch)?;
        if self.min_cos_pitch > 1.0 {
            return Err(SpecError::new(
                path.key("min_cos_pitch"),
                format!("must be ≤ 1 (a cosine), got {}", self.min_cos_pitch),
            ));
        }
        positive(path, "max_angle_variance_rad2", self.max_angle_variance_rad2)?;
        let kinematics = EulerKinematics {
            min_cos: self.min_cos_pitch,
            max_angle_variance: self.max_angle_variance_rad2,
        };
        RateBiasModel::new(path, noise, kinematics)
    }
}

/// The Euler-rate kinematics (module docs) with the gimbal-lock clamp and the variance ceiling.
#[derive(Debug, Clone, Copy)]
pub struct EulerKinematics {
    min_cos: f64,
    max_angle_variance: f64,
}

/// The Euler-angle rate-bias model built from an [`EulerKinematicsSpec`].
pub type EulerKinematicsModel = RateBiasModel<EulerKinematics, 6, 6>;

/// diag(1, −1, 1) when θ was reflected, else I (the Jacobian of [`canonical_euler`]).
fn reflection(flipped: bool) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, if flipped { -1.0 } else { 1.0 }, 1.0))
}

impl EulerKinematicsModel {
    /// The gimbal-lock clamp on |cos θ|.
    pub fn min_cos_pitch(&self) -> f64 {
        self.kinematics.min_cos
    }
}

impl Kinematics<6, 6> for EulerKinematics {
    const KIND: &'static str = "euler_kinematics";
    const ATTITUDE: (BlockKind, usize) = (BlockKind::Vector, 3);
    type Memory = ();

    /// x = [e, b]; x⁺ (in canonical angles), F and Q as in the module docs.
    fn transition(m: &EulerKinematicsModel, x: &SVector<f64, 6>, r: &RateStep) -> Step {
        let (e, flip_in) = canonical_euler(&m.attitude.vec3(x.as_slice()));
        let u = r.gyro_b - m.gyro_bias_at(x.as_slice());
        let (c, dt_s) = (m.kinematics.min_cos, r.dt_s);
        let w0 = euler_rate_matrix(&e, c);
        let a0 = euler_rate_jacobian(&e, &u, c);
        let e_m = e + w0 * u * (0.5 * dt_s);
        let w_m = euler_rate_matrix(&e_m, c);
        let a_m = euler_rate_jacobian(&e_m, &u, c);
        let (e_next, flip_out) = canonical_euler(&(e + w_m * u * dt_s));
        let d_out = reflection(flip_out);
        let i3 = Matrix3::identity();
        let f_ee = d_out * (i3 + a_m * (i3 + a0 * (0.5 * dt_s)) * dt_s) * reflection(flip_in);
        let g = d_out * (w_m + a_m * w0 * (0.5 * dt_s)) * (-dt_s);
        let increment = quat_from_rotation_vector(&(u * dt_s));
        m.assemble(x, &e_next, &f_ee, &g, &u, dt_s, increment)
    }

    fn initial_attitude(&self, init: AttitudeInit<'_>) {
        let a = init.slot;
        let e = euler_zyx_from_quat(init.q);
        a.set_vec3(init.x, &Vector3::new(e.roll_rad, e.pitch_rad, e.yaw_rad));
        for i in 0..3 {
            init.p0[(a.dx + i, a.dx + i)] = init.std_rad.powi(2);
        }
    }

    fn attitude(&self, slot: BlockSlot, x: &[f64]) -> Quat {
        let e = slot.vec3(x);
        quat_from_euler_zyx(&EulerZyx { roll_rad: e[0], pitch_rad: e[1], yaw_rad: e[2] })
    }

    fn variance_ceiling(&self, attitude_dx: usize) -> Option<VarianceCeiling> {
        Some(VarianceCeiling { dx_offset: attitude_dx, max_variance: self.max_angle_variance })
    }
}

/// One step of the Euler-angle model.
type Step = Transition<6, 6>;
