//! Multiplicative error-state EKF (MEKF) process model, `kind = "rotation_error_kinematics"`
//! (Lefferts, Markley & Shuster 1982; Markley 2003): nominal unit q_b^n with a 3-dim error
//! q = q̂ ⊗ (1, δθ/2) (`BlockKind::RotationError`), and b_ω (3, rad/s).
//!
//! q⁺ = q ⊗ q_ω, q_ω = exp(φ), φ = (ω − b)·Ts; b⁺ = b. Writing the truth as
//! q̂ ⊗ δq ⊗ exp(φ − δb·Ts) and exp(φ + δ) ≈ exp(φ) ⊗ exp(J_r(φ) δ) gives
//!
//! ```text
//! F = | h2(q_ω)ᵀ   −J_r(φ)·Ts |     h2(q_ω)ᵀ = exp(−[φ]×) ≈ I − [ω̂]×Ts,  J_r ≈ I
//!     | 0           I3        |
//! Q = blkdiag( J_r·diag(N²)·J_rᵀ·Ts,  diag(σ_bω²)·Ts )
//! ```

use magyq_ekf::{BlockKind, MatWriter, ModelError};
use magyq_geometry::{Quat, h2, quat_from_rotation_vector, quat_mul};
use magyq_spec::{KeyPath, SpecError};
use nalgebra::{Matrix3, SVector};

use crate::accumulated::AccumulatedTransition;
use crate::rate_bias::{AttitudeInit, Kinematics, RateBiasModel, RateStep, rate_bias_spec};
use crate::slots::BlockSlot;
use crate::so3::right_jacobian;
use crate::transition::Transition;

rate_bias_spec! {
    /// Spec of `kind = "rotation_error_kinematics"`. Noise values are continuous densities (σ²·Ts).
    pub struct RotationErrorKinematicsSpec;
    kind: "rotation_error_kinematics",
    summary: "multiplicative error-state (3-D attitude error) with rate bias",
    attitude_std_doc: "Initial std of each component of δθ, rad. Default 2°.",
    fields: {}
}

impl RotationErrorKinematicsSpec {
    /// Validates and builds the concrete model.
    pub fn build_model(&self, path: &KeyPath) -> Result<RotationErrorKinematicsModel, SpecError> {
        let kinematics = RotationErrorKinematics::default();
        RateBiasModel::new(path, self.rate_noise(path)?, kinematics)
    }
}

/// The kinematics of the multiplicative-error model (module docs), with the accumulator of
/// the deferred covariance propagation.
#[derive(Debug, Clone, Copy, Default)]
pub struct RotationErrorKinematics {
    accumulated: AccumulatedTransition,
}

/// The multiplicative-error rate-bias model built from a [`RotationErrorKinematicsSpec`].
pub type RotationErrorKinematicsModel = RateBiasModel<RotationErrorKinematics, 7, 6>;

impl Kinematics<7, 6> for RotationErrorKinematics {
    const KIND: &'static str = "rotation_error_kinematics";
    const ATTITUDE: (BlockKind, usize) = (BlockKind::RotationError, 4);
    type Memory = AccumulatedTransition;

    /// x = [q, b] (nominal, 7); F and Q act on the error state [δθ, δb] (6), as in the
    /// module docs.
    fn transition(m: &RotationErrorKinematicsModel, x: &SVector<f64, 7>, r: &RateStep) -> Step {
        let q = m.attitude.quat(x.as_slice());
        let u = r.gyro_b - m.gyro_bias_at(x.as_slice());
        let phi = u * r.dt_s;
        let q_w = quat_from_rotation_vector(&phi);
        let g: Matrix3<f64> = right_jacobian(&phi) * (-r.dt_s);
        m.assemble(x, &quat_mul(&q, &q_w), &h2(&q_w).transpose(), &g, &u, r.dt_s, q_w)
    }

    fn initial_attitude(&self, init: AttitudeInit<'_>) {
        let a = init.slot;
        a.set_quat(init.x, init.q);
        for i in 0..3 {
            init.p0[(a.dx + i, a.dx + i)] = init.std_rad.powi(2);
        }
    }

    fn attitude(&self, slot: BlockSlot, x: &[f64]) -> Quat {
        slot.quat(x)
    }

    fn memory(&self) -> Self::Memory {
        self.accumulated
    }

    fn restore_memory(&mut self, memory: Self::Memory) {
        self.accumulated = memory;
    }

    fn reset(&mut self) {
        self.accumulated = AccumulatedTransition::default();
    }

    fn accumulates() -> bool {
        true
    }

    /// The mean of [`RotationErrorKinematicsModel::transition`], F and Q folded into the
    /// accumulator (`accumulated.rs`).
    fn accumulate(
        m: &mut RotationErrorKinematicsModel,
        x: &mut [f64],
        r: &RateStep,
    ) -> Result<Quat, ModelError> {
        let q = m.attitude.quat(x);
        let u = r.gyro_b - m.gyro_bias_at(x);
        let phi = u * r.dt_s;
        let q_w = quat_from_rotation_vector(&phi);
        m.attitude.set_quat(x, &quat_mul(&q, &q_w));
        let g: Matrix3<f64> = right_jacobian(&phi) * (-r.dt_s);
        let q_aa = m.noise.attitude_q(&g, r.dt_s, &u);
        let q_bb = m.noise.bias_q(r.dt_s);
        m.kinematics.accumulated.push(&h2(&q_w).transpose(), &g, &q_aa, &q_bb);
        Ok(q_w)
    }

    fn take_accumulated(&mut self, f: &mut MatWriter<'_>, q: &mut MatWriter<'_>) {
        self.accumulated.take(f, q);
    }
}

/// One step of the multiplicative-error model.
type Step = Transition<7, 6>;
