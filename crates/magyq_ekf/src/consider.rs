//! Schmidt–Kalman "consider" states of an update (engine-internal).
//!
//! An update may name error-state components it must not change (a measurement whose error is
//! correlated with those states' estimates, e.g. a reading filtered with the bias-corrected
//! gyro). With the gain rows of the consider states c set to zero, K̃ = [K_a; 0], the Joseph
//! form (I − K̃H) P (I − K̃H)ᵀ + K̃RK̃ᵀ gives P_aa⁺ and P_ac⁺ of the optimal update and leaves
//! P_cc unchanged (Simon 2006, *Optimal State Estimation*, §7.4). So the consider update is the
//! optimal update with δx_c and P_cc restored afterwards: the other states are corrected exactly
//! as before, and P stays positive semi-definite because it is a Joseph form.
//!
//! A partial update (`MeasurementModel::consider_gain` β ∈ (0, 1]; Brink 2017) gives the
//! consider states β of their optimal correction: with the gain K̃ = (I − (1−β) E Eᵀ) K the
//! Joseph form is P_opt + (1−β)² E Eᵀ (P⁻ − P_opt) E Eᵀ, so only the consider block differs
//! from the optimal update: δx_c ← β δx_c, P_cc ← P_cc,opt + (1−β)² (P⁻_cc − P_cc,opt).
//!
//! A consider *direction* u (`MeasurementModel::consider_direction`, e.g. the heading direction
//! of the attitude error for a tilt-only update) is the same in a rotated basis whose first
//! axis is û: with Π the orthogonal projection onto the consider subspace (the masked axes and
//! û), δx ← (I − Π) δx and P ← P_opt + Π (P⁻ − P_opt) Π, which equals the Joseph form with the
//! gain K̃ = (I − Π) K.

use crate::engine::Ekf;

/// Directions shorter than this (after removing the masked components) are ignored.
const MIN_DIRECTION_NORM: f64 = 1e-12;

impl Ekf {
    /// δx_c ← β δx_c and Pw_cc ← Pw_cc + (1−β)² (P_cc − Pw_cc) for the components c whose
    /// bits are set in `mask` (bit j = error-state component j); β = `gain` (0: δx_c ← 0,
    /// Pw_cc ← P_cc exactly).
    pub(crate) fn keep_consider_states(&mut self, mask: u64, gain: f64) {
        let n4 = self.n4;
        let set = |j: usize| j < 64 && mask & (1 << j) != 0;
        let keep = (1.0 - gain) * (1.0 - gain);
        for j in (0..self.n).filter(|&j| set(j)) {
            self.ws.dx[j] *= gain;
            for i in (0..self.n).filter(|&i| set(i)) {
                let k = j * n4 + i;
                self.ws.pw[k] = if gain == 0.0 {
                    self.state.p[k]
                } else {
                    self.ws.pw[k] + keep * (self.state.p[k] - self.ws.pw[k])
                };
            }
        }
    }
}

impl Ekf {
    /// The consider update for the masked components and the direction in `self.ws.u_dir`:
    /// δx ← (I − Π) δx, Pw ← Pw + Π (P − Pw) Π (P: the prior). Returns false (and does
    /// nothing) when the direction vanishes outside the mask. The masked block is restored
    /// exactly afterwards by [`Self::keep_consider_states`].
    ///
    /// With Π = E Eᵀ + û ûᵀ (E: the masked axes, û ⊥ them) and D = P − Pw, w = D û, s = ûᵀ w,
    /// the product is O(n²): (Π D Π)_ij = [i ∈ E] w_i û_j + [j ∈ E] û_i w_j + s û_i û_j outside
    /// the masked block (inside it, D_ij: the restore).
    /// With a partial update (β = `gain` > 0) on the masked axes the cross terms carry (1 − β)
    /// (Π = (1−β) E Eᵀ + û ûᵀ).
    pub(crate) fn keep_consider_subspace(&mut self, mask: u64, gain: f64) -> bool {
        let (n, n4) = (self.n, self.n4);
        let set = |j: usize| j < 64 && mask & (1 << j) != 0;
        let u = &mut self.ws.u_dir[..n];
        for (j, v) in u.iter_mut().enumerate() {
            if set(j) {
                *v = 0.0;
            }
        }
        let norm = u.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm > MIN_DIRECTION_NORM && norm.is_finite()) {
            return false;
        }
        u.iter_mut().for_each(|v| *v /= norm);
        // δx ← δx − û (ûᵀ δx) (the masked components are zeroed by the restore)
        let along: f64 = u.iter().zip(&self.ws.dx[..n]).map(|(a, b)| a * b).sum();
        for (d, v) in self.ws.dx[..n].iter_mut().zip(u.iter()) {
            *d -= along * v;
        }
        // w = (P − Pw) û, s = ûᵀ w (P and Pw symmetric, column-major, leading dimension n4)
        let w = &mut self.ws.dir_w[..n];
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = (0..n).map(|k| (self.state.p[k * n4 + i] - self.ws.pw[k * n4 + i]) * u[k]).sum();
        }
        let s: f64 = w.iter().zip(u.iter()).map(|(a, b)| a * b).sum();
        for j in 0..n {
            for i in 0..n {
                let mut add = s * (u[i] * u[j]);
                if set(i) {
                    add += (1.0 - gain) * w[i] * u[j];
                }
                if set(j) {
                    add += (1.0 - gain) * u[i] * w[j];
                }
                self.ws.pw[j * n4 + i] += add;
            }
        }
        // the three terms are symmetric only up to rounding: let the commit average every pair
        self.ws.pw_tiled = false;
        true
    }
}
