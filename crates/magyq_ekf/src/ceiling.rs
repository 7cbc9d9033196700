//! A variance ceiling on a 3-dimensional block of δx, applied inside the propagation: the
//! directions of the block whose propagated variance would pass the bound are shrunk to it,
//! the others keep their variance and correlations exactly.
//!
//! With B = (F P Fᵀ + Q)_bb = V Λ Vᵀ, s_i = min(1, √(c / λ_i)) and T = V diag(s) Vᵀ
//! (symmetric), the engine propagates with F_b· ← T F_b· and Q ← T̃ Q T̃ᵀ (T̃ = T on the block,
//! I elsewhere), which gives P⁺ = T̃ (F P Fᵀ + Q) T̃ᵀ: a congruence, so P⁺ stays positive
//! definite, with the block's eigenvalues min(λ_i, c). Shrinking F before the product matters:
//! near an Euler-angle gimbal lock F amplifies by 10⁵ per step, and the rounding of
//! F P Fᵀ at that scale, shrunk afterwards, would leave errors of 10⁻⁴ in the well-known
//! directions (roll ± yaw), enough to make P indefinite within a few hundred steps.

use nalgebra::{Matrix3, SymmetricEigen};

use crate::engine::Ekf;

/// A bound on the variance of the 3 × 3 block of δx at `offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ceiling {
    pub offset: usize,
    pub max_variance: f64,
}

impl Ekf {
    /// Bounds the variance of the 3-dimensional block of δx at `offset` by `max_variance`
    /// after every propagation (module docs of `ceiling.rs`). Returns false (nothing set)
    /// when the block is not inside δx or the bound is not finite and positive.
    pub fn set_variance_ceiling(&mut self, offset: usize, max_variance: f64) -> bool {
        let ok = offset + 3 <= self.n && max_variance.is_finite() && max_variance > 0.0;
        if ok {
            self.ceiling = Some(Ceiling { offset, max_variance });
        }
        ok
    }

    /// Propagations in which the variance ceiling shrank the propagated covariance.
    pub fn variance_capped(&self) -> u64 {
        self.state.capped
    }

    /// Rewrites F's block rows and Q for the ceiling when the propagated block would pass it;
    /// marks the rows it made general in `marked` / `q_rows`.
    pub(crate) fn shape_for_ceiling(&mut self, marked: &mut u64, q_rows: &mut u64) {
        let Some(Ceiling { offset: o, max_variance: c }) = self.ceiling else { return };
        let (n, ld) = (self.n, self.n4);
        let at = |i: usize, j: usize| j * ld + i;
        // W = F_b· P (3 × n, row r at ceiling_fp[r·n4..]), then B = W F_b·ᵀ + Q_bb
        for r in 0..3 {
            for j in 0..n {
                let mut acc = 0.0;
                for k in 0..n {
                    acc += self.ws.f[at(o + r, k)] * self.state.p[at(k, j)];
                }
                self.ws.ceiling_fp[r * ld + j] = acc;
            }
        }
        let b = Matrix3::from_fn(|r, s| {
            let w = &self.ws.ceiling_fp[r * ld..r * ld + n];
            let fp: f64 = w.iter().enumerate().map(|(j, &wj)| wj * self.ws.f[at(o + s, j)]).sum();
            fp + self.ws.q[at(o + r, o + s)]
        });
        let b = 0.5 * (b + b.transpose());
        if !b.iter().all(|v| v.is_finite()) || (0..3).all(|i| b[(i, i)] <= c) {
            return;
        }
        let eig = SymmetricEigen::new(b);
        if eig.eigenvalues.iter().all(|&l| l <= c) {
            return;
        }
        let s = eig.eigenvalues.map(|l| if l > c { (c / l).sqrt() } else { 1.0 });
        let t = eig.eigenvectors * Matrix3::from_diagonal(&s) * eig.eigenvectors.transpose();
        left_multiply_rows(&mut self.ws.f, ld, n, o, &t);
        // Q ← T̃ Q T̃ᵀ: rows of the block, then its columns (Q symmetric, T symmetric)
        left_multiply_rows(&mut self.ws.q, ld, n, o, &t);
        for i in (0..n).filter(|i| !(o..o + 3).contains(i)) {
            for r in 0..3 {
                self.ws.q[at(i, o + r)] = self.ws.q[at(o + r, i)];
            }
        }
        let qb = Matrix3::from_fn(|r, s| self.ws.q[at(o + r, o + s)]) * t;
        for r in 0..3 {
            for s in 0..3 {
                let v = 0.5 * (qb[(r, s)] + qb[(s, r)]);
                self.ws.q[at(o + r, o + s)] = v;
            }
        }
        let rows = 0b111u64 << o;
        *marked |= rows;
        *q_rows |= rows;
        self.state.capped += 1;
    }
}

/// M_b· ← T M_b· for the three rows of `m` (column-major, leading dimension `ld`) at `o`.
fn left_multiply_rows(m: &mut [f64], ld: usize, n: usize, o: usize, t: &Matrix3<f64>) {
    for j in 0..n {
        let col = &mut m[j * ld + o..j * ld + o + 3];
        let v = [col[0], col[1], col[2]];
        for (r, x) in col.iter_mut().enumerate() {
            *x = t[(r, 0)] * v[0] + t[(r, 1)] * v[1] + t[(r, 2)] * v[2];
        }
    }
}
