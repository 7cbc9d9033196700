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

use magyq_ekf::{BlockKind, MatWriter};
use magyq_geometry::{Quat, c_matrix, m_matrix, quat_from_rotation_vector, quat_mul};
use magyq_spec::{KeyPath, SpecError};
use nalgebra::{DMatrix, Matrix4, SMatrix, SVector, Vector3};

use crate::rate_bias::{Kinematics, RateBiasModel, apply, rate_bias_spec};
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
pub type QuaternionKinematicsModel = RateBiasModel<QuaternionKinematics>;

impl QuaternionKinematicsModel {
    /// One step from x = [q, b] with gyro reading `gyro_b` held for `dt_s`: q⁺ unnormalised
    /// (the engine normalises), F and Q as in the module docs.
    pub fn transition(
        &self,
        x: &SVector<f64, 7>,
        gyro_b: &Vector3<f64>,
        dt_s: f64,
    ) -> Transition<7, 7> {
        let q = self.attitude.quat(x.as_slice());
        let b = self.gyro_bias_at(x.as_slice());
        let phi = (gyro_b - b) * dt_s;
        let q_w = quat_from_rotation_vector(&phi);
        let g: SMatrix<f64, 4, 3> = m_matrix(&q) * exp_jacobian(&phi) * (-dt_s);
        self.assemble(x, &quat_mul(&q, &q_w), &c_matrix(&q_w), &g, &(gyro_b - b), dt_s, q_w)
    }
}

impl Kinematics for QuaternionKinematics {
    const KIND: &'static str = "quaternion_kinematics";
    const ATTITUDE: (BlockKind, usize) = (BlockKind::Quaternion, 4);
    type Memory = ();

    fn step(
        model: &RateBiasModel<Self>,
        x: &mut [f64],
        gyro_b: &Vector3<f64>,
        dt_s: f64,
        f: &mut MatWriter<'_>,
        q: &mut MatWriter<'_>,
    ) -> Quat {
        apply(&model.transition(&SVector::from_column_slice(&x[..7]), gyro_b, dt_s), x, f, q)
    }

    fn initial_attitude(
        model: &RateBiasModel<Self>,
        q: &Quat,
        std_rad: f64,
        x: &mut [f64],
        p0: &mut DMatrix<f64>,
    ) {
        let a = model.attitude;
        a.set_quat(x, q);
        let var_q = (std_rad / 2.0).powi(2);
        let tangent = Matrix4::identity() - q * q.transpose();
        p0.view_mut((a.dx, a.dx), (4, 4)).copy_from(&(tangent * var_q));
    }

    fn attitude(model: &RateBiasModel<Self>, x: &[f64]) -> Quat {
        model.attitude.quat(x)
    }

    fn memory(&self) -> Self::Memory {}

    fn restore_memory(&mut self, _: Self::Memory) {}
}
