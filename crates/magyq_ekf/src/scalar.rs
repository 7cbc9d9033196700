//! The measurement update as a sequence of scalar Joseph-form updates (engine-internal).
//!
//! A block of m rows with noise R is first decorrelated (R = L Lᵀ, rows of y and H multiplied
//! by L⁻¹, unless R is already diagonal); its rows are then applied one at a time at the same
//! linearisation point, the innovation of row i corrected by the δx of the rows before it.
//! In exact arithmetic this is the batch update: the same K y, the same posterior P, and
//! Σ ỹᵢ² / sᵢ = yᵀ S⁻¹ y (the innovations form of the NIS).
//!
//! Per row, with b = P h, s = hᵀ b + r and any gain k, the Joseph form
//! (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ equals P − k bᵀ − b kᵀ + s k kᵀ = P + k wᵀ − b kᵀ with
//! w = s k − b (zero for the optimal k, but kept: this is what makes the form insensitive to
//! rounding in k). P is symmetrised once per update. Only the non-zero entries of h enter b
//! (the attitude updates touch few state columns).

use crate::block_kernel::{BlockOut, MAX_N4, MAX_ROWS, SmallBlock};
use crate::dense::{Pairs, all_finite, symmetrize_dispatched};
use crate::engine::Ekf;
use crate::error::Fail;
use crate::row_kernel::Rows;

/// The first non-finite quantity of the row block `row..row + m` ("innovation", "H" or "R");
/// H and R have leading dimension `ld`.
pub(crate) fn non_finite_block(
    y: &[f64],
    h: &[f64],
    r: &[f64],
    n: usize,
    ld: usize,
    row: usize,
    m: usize,
) -> Option<&'static str> {
    if !all_finite(&y[row..row + m]) {
        return Some("innovation");
    }
    if !(0..n).all(|j| all_finite(&h[j * ld + row..j * ld + row + m])) {
        return Some("H");
    }
    if !(row..row + m).all(|j| all_finite(&r[j * ld + row..j * ld + row + m])) {
        return Some("R");
    }
    None
}

impl Ekf {
    /// Pw ← P (both padded, padding rows zero).
    pub(crate) fn load_working(&mut self) {
        self.ws.pw.copy_from_slice(&self.state.p);
        self.ws.pw_tiled = true;
    }

    /// `p_new` ← ½(Pw + Pwᵀ) (exactly symmetric; Pw becomes scratch); returns whether it is
    /// finite. After small-block kernels only, only the diagonal tiles need averaging.
    pub(crate) fn store_working(&mut self) -> bool {
        let pairs = if self.ws.pw_tiled { Pairs::DiagonalTiles } else { Pairs::All };
        let ok = symmetrize_dispatched(self.arch, &mut self.ws.pw, self.n, self.n4, pairs);
        std::mem::swap(&mut self.ws.pw, &mut self.ws.p_new);
        ok
    }

    /// Whether a block of `m` rows goes to the small-block kernel (m ≤ 3, n ≤ 12).
    pub(crate) fn small_block(&self, m: usize) -> bool {
        m <= MAX_ROWS && self.n4 <= MAX_N4
    }

    /// Applies rows `row..row + m` of y, H and R (leading dimension `ld`) to Pw and `dx` as
    /// one block, gated on `gate`; `cols` marks the columns of H the model wrote (H is zero
    /// elsewhere). Unless the outcome is `Applied`, Pw and `dx` are unchanged.
    ///
    /// Blocks of up to three rows (n ≤ 12) are applied at once (the NIS is known before Pw is
    /// touched); larger ones (or n > 12) as scalar rows from a checkpoint. Overwrites the
    /// block's rows of y and H in the second case when R is not diagonal.
    pub(crate) fn apply_block(
        &mut self,
        row: usize,
        m: usize,
        ld: usize,
        gate: Option<f64>,
        cols: u64,
    ) -> BlockOut {
        if self.small_block(m) {
            let blk = SmallBlock {
                pw: &mut self.ws.pw,
                n: self.n,
                n4: self.n4,
                h: &self.ws.h,
                r: &self.ws.r,
                y: &self.ws.y,
                ld,
                row,
                m,
                dx: &mut self.ws.dx,
                gate,
                cols,
            };
            return blk.apply(self.arch);
        }
        self.ws.pw_ck.copy_from_slice(&self.ws.pw);
        self.ws.dx_ck.copy_from_slice(&self.ws.dx);
        self.ws.pw_tiled = false;
        let out = match self.apply_rows(row, m, ld) {
            Ok(nis) if gate.is_some_and(|g| nis > g) => BlockOut::Gated(nis),
            Ok(nis) => BlockOut::Applied(nis),
            Err(Fail::NotPositiveDefinite) => BlockOut::NotPositiveDefinite,
            Err(_) => BlockOut::NonFinite,
        };
        if !matches!(out, BlockOut::Applied(_)) {
            self.ws.pw.copy_from_slice(&self.ws.pw_ck);
            self.ws.dx.copy_from_slice(&self.ws.dx_ck);
        }
        out
    }

    /// Applies rows `row..row + m` of y, H and R (leading dimension `ld`) to the working
    /// covariance Pw and the accumulated correction `dx`; returns the block's NIS.
    ///
    /// Overwrites those rows of y and H when R is not diagonal. On `Err` Pw and `dx` are
    /// partly updated (the caller restores or discards them).
    fn apply_rows(&mut self, row: usize, m: usize, ld: usize) -> Result<f64, Fail> {
        let (n, n4) = (self.n, self.n4);
        self.decorrelate(row, m, ld)?;
        let rows = Rows {
            pw: &mut self.ws.pw,
            n,
            n4,
            h: &self.ws.h,
            ld,
            row,
            m,
            y: &self.ws.y,
            r: &self.ws.r_diag,
            dx: &mut self.ws.dx,
            nz_idx: &mut self.ws.nz_idx,
            nz_val: &mut self.ws.nz_val,
            scratch: &mut self.ws.kb,
        };
        let Some(nis) = rows.apply(self.arch) else { return Err(Fail::NotPositiveDefinite) };
        if nis.is_nan() {
            return Err(Fail::NonFiniteState("update"));
        }
        Ok(nis)
    }

    /// Fills `r_diag` with the block's noise variances; for a non-diagonal R, first replaces
    /// y and H of the block by L⁻¹ y and L⁻¹ H (R = L Lᵀ) and sets the variances to 1.
    fn decorrelate(&mut self, row: usize, m: usize, ld: usize) -> Result<(), Fail> {
        let n = self.n;
        let at = |r: &[f64], i: usize, j: usize| r[(row + j) * ld + row + i];
        let diagonal = (0..m).all(|j| (0..m).all(|i| i == j || at(&self.ws.r, i, j) == 0.0));
        if diagonal {
            for i in 0..m {
                self.ws.r_diag[i] = at(&self.ws.r, i, i);
            }
            return Ok(());
        }
        // Cholesky R = L Lᵀ of the block (lower triangle, column-major m × m in `chol`).
        let l = &mut self.ws.chol[..m * m];
        for j in 0..m {
            for i in j..m {
                let mut v = at(&self.ws.r, i, j);
                for k in 0..j {
                    v -= l[k * m + i] * l[k * m + j];
                }
                if i == j {
                    if !(v > 0.0 && v.is_finite()) {
                        return Err(Fail::NotPositiveDefinite);
                    }
                    l[j * m + j] = v.sqrt();
                } else {
                    l[j * m + i] = v / l[j * m + j];
                }
            }
        }
        // Forward substitution on y and on every column of H (rows row..row + m).
        let solve = |z: &mut [f64]| {
            for i in 0..m {
                let mut v = z[i];
                for k in 0..i {
                    v -= l[k * m + i] * z[k];
                }
                z[i] = v / l[i * m + i];
            }
        };
        solve(&mut self.ws.y[row..row + m]);
        for j in 0..n {
            solve(&mut self.ws.h[j * ld + row..j * ld + row + m]);
        }
        self.ws.r_diag[..m].fill(1.0);
        Ok(())
    }
}
