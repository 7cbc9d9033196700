//! The accumulated transition of a rate-bias attitude model between two covariance
//! propagations (deferred covariance, `magyq_ekf::Ekf::predict_deferred`).
//!
//! Each step has F_k = [[Γ_k, G_k], [0, I]] and Q_k = blkdiag(Q_aa,k, Q_bb,k) on
//! [δθ, δb]. Their product over the steps since the last flush is kept exactly,
//!
//! ```text
//! Φ = F_k ⋯ F_1 = [[Γ, B], [0, I]],   Γ ← Γ_k Γ,   B ← Γ_k B + G_k
//! Q_aa ← Γ_k Q_aa Γ_kᵀ + Q_aa,k,      Q_bb ← Q_bb + Q_bb,k
//! ```
//!
//! and the noise without the cross terms that the bias noise of the interval feeds into the
//! attitude through G (Q_ab = Σ G_j Q_bb,j … of order σ_bω²·Ts·T, T the interval): 10⁻¹⁶ rad²
//! against the 10⁻⁸ of Q_aa for the shipped values at 0.1 s.

use magyq_ekf::MatWriter;
use nalgebra::{Matrix3, SMatrix};
use serde::{Deserialize, Serialize};

/// Φ and Q of the steps since the last [`AccumulatedTransition::take`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AccumulatedTransition {
    gamma: Matrix3<f64>,
    b: Matrix3<f64>,
    q_aa: Matrix3<f64>,
    q_bb: Matrix3<f64>,
}

impl Default for AccumulatedTransition {
    fn default() -> Self {
        Self {
            gamma: Matrix3::identity(),
            b: Matrix3::zeros(),
            q_aa: Matrix3::zeros(),
            q_bb: Matrix3::zeros(),
        }
    }
}

impl AccumulatedTransition {
    /// Folds in one step: attitude transition Γ_k, bias coupling G_k, noise Q_aa,k and Q_bb,k.
    pub fn push(
        &mut self,
        gamma_k: &Matrix3<f64>,
        g_k: &Matrix3<f64>,
        q_aa_k: &Matrix3<f64>,
        q_bb_k: &Matrix3<f64>,
    ) {
        self.gamma = gamma_k * self.gamma;
        self.b = gamma_k * self.b + g_k;
        self.q_aa = gamma_k * self.q_aa * gamma_k.transpose() + q_aa_k;
        self.q_bb += q_bb_k;
    }

    /// Φ and Q as 6 × 6 matrices on [δθ, δb].
    pub fn matrices(&self) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 6>) {
        let mut f = SMatrix::<f64, 6, 6>::zeros();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.gamma);
        f.fixed_view_mut::<3, 3>(0, 3).copy_from(&self.b);
        f.fixed_view_mut::<3, 3>(3, 3).copy_from(&Matrix3::identity());
        let mut q = SMatrix::<f64, 6, 6>::zeros();
        q.fixed_view_mut::<3, 3>(0, 0).copy_from(&(0.5 * (self.q_aa + self.q_aa.transpose())));
        q.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.q_bb);
        (f, q)
    }

    /// Writes Φ and Q at (0, 0) and starts a new interval.
    pub fn take(&mut self, f: &mut MatWriter<'_>, q: &mut MatWriter<'_>) {
        let (fm, qm) = self.matrices();
        f.set_block(0, 0, &fm);
        q.set_block(0, 0, &qm);
        *self = Self::default();
    }
}
