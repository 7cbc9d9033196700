//! Schmidt–Kalman "consider" states of an update (engine-internal).
//!
//! An update may name error-state components it must not change (a measurement whose error is
//! correlated with those states' estimates, e.g. a reading filtered with the bias-corrected
//! gyro). With the gain rows of the consider states c set to zero, K̃ = [K_a; 0], the Joseph
//! form (I − K̃H) P (I − K̃H)ᵀ + K̃RK̃ᵀ gives P_aa⁺ and P_ac⁺ of the optimal update and leaves
//! P_cc unchanged (Simon 2006, *Optimal State Estimation*, §7.4). So the consider update is the
//! optimal update with δx_c and P_cc restored afterwards: the other states are corrected exactly
//! as before, and P stays positive semi-definite because it is a Joseph form.

use crate::engine::Ekf;

impl Ekf {
    /// δx_c ← 0 and Pw_cc ← P_cc for the components c whose bits are set in `mask`
    /// (bit j = error-state component j).
    pub(crate) fn keep_consider_states(&mut self, mask: u64) {
        let n4 = self.n4;
        let set = |j: usize| j < 64 && mask & (1 << j) != 0;
        for j in (0..self.n).filter(|&j| set(j)) {
            self.dx[j] = 0.0;
            for i in (0..self.n).filter(|&i| set(i)) {
                self.pw[j * n4 + i] = self.p[j * n4 + i];
            }
        }
    }
}
