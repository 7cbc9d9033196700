//! MARG quaternion EKF process model, `kind = "quaternion_kinematics"` (Marins et al., IROS
//! 2001 style): x = [q_b^n (4, additive error as MAGYQ's Eq 27), b_ω (3, rad/s)].
//!
//! The kinematics q̇ = ½ q ⊗ (0, ω − b) (Eq 10) over one period: q⁺ = q ⊗ exp((ω − b)·Ts)
//! (Eqs 17–18 with the bias-corrected rate), b⁺ = b (Eq 15).
//! Error transition (x = x̂ + δx, derivatives of the unnormalised product, as Eq 32):
//!
//! ```text
//! F = | C(q_ω)   −M(q̂)·J_exp(φ)·Ts |      φ = (ω − b̂)·Ts,  J_exp = ∂exp(φ)/∂φ (4×3)
//!     | 0          I3              |
//! Q = blkdiag( G·diag(N²/Ts)·Gᵀ,  diag(σ_bω²)·Ts ),   G = −M(q̂)·J_exp(φ)·Ts
//! ```

use magyq_ekf::BlockKind;
use magyq_geometry::{Quat, c_matrix, m_matrix, quat_from_rotation_vector, quat_mul};
use magyq_spec::{KeyPath, SpecError};
use nalgebra::{Matrix4, SMatrix, SVector};

use crate::rate_bias::{AttitudeInit, Kinematics, RateBiasModel, RateStep, rate_bias_spec};
use crate::slots::BlockSlot;
use crate::so3::exp_jacobian;
use crate::transition::Transition;

rate_bias_spec! {
    /// Spec of `kind = "quaternion_kinematics"`. Noise values are continuous densities (σ²·Ts).
    pub struct QuaternionKinematicsSpec;
    kind: "quaternion_kinematics",
    summary: "additive quaternion kinematics with gyro rate bias (MARG EKF)",
    attitude_std_doc: "Initial attitude std, rad, mapped as (σ/2)²(I − q qᵀ). Default 2°.",
    fields: {}
}

impl QuaternionKinematicsSpec {
    /// Validates and builds the concrete model.
    pub fn build_model(&self, path: &KeyPath) -> Result<QuaternionKinematicsModel, SpecError> {
        RateBiasModel::new(path, self.rate_noise(path)?, QuaternionKinematics)
    }
}

/// The kinematics of the additive-quaternion model (module docs).
#[derive(Debug, Clone, Copy, Default)]
pub struct QuaternionKinematics;

/// The additive-quaternion rate-bias model built from a [`QuaternionKinematicsSpec`].
pub type QuaternionKinematicsModel = RateBiasModel<QuaternionKinematics, 7, 7>;

impl Kinematics<7, 7> for QuaternionKinematics {
    const KIND: &'static str = "quaternion_kinematics";
    const ATTITUDE: (BlockKind, usize) = (BlockKind::Quaternion, 4);
    type Memory = ();

    /// q⁺ unnormalised (the engine normalises), F and Q as in the module docs.
    fn transition(m: &QuaternionKinematicsModel, x: &SVector<f64, 7>, r: &RateStep) -> Step7 {
        let q = m.attitude.quat(x.as_slice());
        let u = r.gyro_b - m.gyro_bias_at(x.as_slice());
        let phi = u * r.dt_s;
        let q_w = quat_from_rotation_vector(&phi);
        let g: SMatrix<f64, 4, 3> = m_matrix(&q) * exp_jacobian(&phi) * (-r.dt_s);
        m.assemble(x, &quat_mul(&q, &q_w), &c_matrix(&q_w), &g, &u, r.dt_s, q_w)
    }

    fn initial_attitude(&self, init: AttitudeInit<'_>) {
        let (q, a) = (init.q, init.slot);
        a.set_quat(init.x, q);
        let var_q = (init.std_rad / 2.0).powi(2);
        let tangent = Matrix4::identity() - q * q.transpose();
        init.p0.view_mut((a.dx, a.dx), (4, 4)).copy_from(&(tangent * var_q));
    }

    fn attitude(&self, slot: BlockSlot, x: &[f64]) -> Quat {
        slot.quat(x)
    }
}

/// One step of the additive-quaternion model.
type Step7 = Transition<7, 7>;
