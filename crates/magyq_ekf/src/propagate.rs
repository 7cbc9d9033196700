//! Covariance propagation P ← F P Fᵀ + Q, exploiting diagonal rows of F.
//!
//! Rows of F whose only non-zero is on the diagonal (identity rows of constant states, the
//! (1 − βTs) rows of first-order Gauss–Markov states) need no matrix product: with G the other
//! rows, T = F_G P and U = T F_Gᵀ are the only products (restricted to the columns F_G
//! touches); every other entry of F P Fᵀ is a scaled entry of P or T. With no diagonal rows
//! this is the dense F P Fᵀ. Either way the result is exactly symmetric (½(a + aᵀ) where the
//! products do not give symmetry by construction).

use faer::Accum;
use faer::linalg::matmul::matmul;

use crate::SEQ;
use crate::dense::{all_finite, symmetrize, view, view_ld, view_mut};
use crate::engine::Ekf;

/// `f_slot` entry of a diagonal row.
const DIAGONAL: usize = usize::MAX;

/// The sign bit of an f64.
const SIGN: u64 = 1 << 63;

impl Ekf {
    /// P_new = F P Fᵀ + Q (symmetric); returns whether it is finite. Only the rows in
    /// `marked` (bit i for row i; all rows when n > 64) can have non-zeros off the diagonal.
    pub(crate) fn propagate_covariance(&mut self, marked: u64) -> bool {
        let n = self.n;
        // Classify the rows of F (column-major): a row is general if it has an off-diagonal
        // non-zero (NaN counts as non-zero, so a non-finite F reaches the result).
        let f = &self.f[..n * n];
        for (i, (di, gi)) in self.f_diag[..n].iter_mut().zip(&mut self.f_general[..n]).enumerate() {
            *di = f[i * n + i];
            *gi = (n > 64 || marked >> i & 1 == 1)
                && (0..n).any(|j| j != i && f[j * n + i].to_bits() & !SIGN != 0);
        }
        let general = &self.f_general[..n];
        let (rows, slot) = (&mut self.f_rows, &mut self.f_slot[..n]);
        rows.clear();
        for (i, (s, &gi)) in slot.iter_mut().zip(general.iter()).enumerate() {
            *s = if gi {
                rows.push(i);
                rows.len() - 1
            } else {
                DIAGONAL
            };
        }
        let g = rows.len();
        if g == n {
            return self.propagate_dense();
        }
        if rows.iter().enumerate().all(|(a, &i)| a == i) {
            return self.propagate_leading(g);
        }
        // tmp2 ← F_G (g × n), tmp ← T = F_G P (g × n), then U = T F_Gᵀ (g × g) into tmp2 after F_G.
        let (fg, u) = self.tmp2.split_at_mut(g * n);
        let (t, u) = (&mut self.tmp[..g * n], &mut u[..g * g]);
        if g > 0 {
            for (fcol, col) in fg.chunks_exact_mut(g).zip(f.chunks_exact(n)) {
                for (x, &i) in fcol.iter_mut().zip(rows.iter()) {
                    *x = col[i];
                }
            }
            let fgv = view(fg, g, n);
            matmul(view_mut(t, g, n), Accum::Replace, fgv, view(&self.p, n, n), 1.0, SEQ);
            matmul(view_mut(u, g, g), Accum::Replace, view(t, g, n), fgv.transpose(), 1.0, SEQ);
        }
        let slot = &self.f_slot[..n];
        let rows = &self.f_rows;
        let (p, q, out) = (&self.p[..n * n], &self.q[..n * n], &mut self.p_new[..n * n]);
        // Diagonal rows: (F P Fᵀ)ᵢⱼ = dᵢ dⱼ Pᵢⱼ, with d = diag(F) (general rows overwritten below).
        let d = &self.f_diag[..n];
        for ((ocol, pcol), &dj) in out.chunks_exact_mut(n).zip(p.chunks_exact(n)).zip(d.iter()) {
            for ((o, &pv), &di) in ocol.iter_mut().zip(pcol).zip(d.iter()) {
                *o = di * dj * pv;
            }
        }
        // General row i (slot a): (F P Fᵀ)ᵢⱼ = T[a, j] dⱼ for diagonal j, U[a, b] for general j.
        for (a, &i) in rows.iter().enumerate() {
            for j in 0..n {
                let sj = slot[j];
                out[j * n + i] = if sj == DIAGONAL { t[j * g + a] * d[j] } else { u[sj * g + a] };
            }
        }
        // Column i of a general row i mirrors its row where j is diagonal (the general × general
        // block holds U and Uᵀ); then + Q and ½(a + aᵀ) everywhere (averaging U and Q): exact
        // symmetry, finiteness checked on the way.
        for &i in rows.iter() {
            for j in 0..n {
                if slot[j] == DIAGONAL {
                    out[i * n + j] = out[j * n + i];
                }
            }
        }
        for (o, &qv) in out.iter_mut().zip(q) {
            *o += qv;
        }
        symmetrize(out, n)
    }

    /// The structured case where the general rows of F are the leading rows 0..g (e.g. an
    /// attitude block first, then constant or Gauss–Markov states): F_G is a view of F and
    /// every block of P_new is written with contiguous columns.
    fn propagate_leading(&mut self, g: usize) -> bool {
        let n = self.n;
        let (f, p, d) = (&self.f[..n * n], &self.p[..n * n], &self.f_diag[..n]);
        let (t, u) = (&mut self.tmp[..g * n], &mut self.tmp2[..g * g]);
        if g > 0 {
            let fg = view_ld(f, g, n, n);
            matmul(view_mut(t, g, n), Accum::Replace, fg, view(p, n, n), 1.0, SEQ);
            matmul(view_mut(u, g, g), Accum::Replace, view(t, g, n), fg.transpose(), 1.0, SEQ);
        }
        // Q enters as ½(Q + Qᵀ). Columns j ≥ g: rows < g are T[:, j] dⱼ, rows ≥ j the
        // scaled P, mirrored into the rows above; the general × general block is ½(U + Uᵀ);
        // the rest of the columns j < g mirrors their rows. Exactly symmetric by construction.
        let q = &mut self.q[..n * n];
        symmetrize(q, n);
        let out = &mut self.p_new[..n * n];
        for j in g..n {
            let dj = d[j];
            let (o, qc, pc) = (&mut out[j * n..(j + 1) * n], &q[j * n..(j + 1) * n], &p[j * n..]);
            for ((o, &tv), &qv) in o[..g].iter_mut().zip(&t[j * g..(j + 1) * g]).zip(qc) {
                *o = tv * dj + qv;
            }
            for (((o, &pv), &qv), &di) in o[j..].iter_mut().zip(&pc[j..n]).zip(&qc[j..]).zip(&d[j..])
            {
                *o = di * dj * pv + qv;
            }
        }
        for j in g..n {
            for i in j + 1..n {
                out[i * n + j] = out[j * n + i];
            }
        }
        for j in 0..g {
            for i in 0..g {
                out[j * n + i] = 0.5 * (u[j * g + i] + u[i * g + j]) + q[j * n + i];
            }
            for i in g..n {
                out[j * n + i] = out[i * n + j];
            }
        }
        all_finite(out)
    }

    /// Dense P_new = F P Fᵀ + Q, symmetrised.
    fn propagate_dense(&mut self) -> bool {
        let n = self.n;
        let (f, p) = (view(&self.f, n, n), view(&self.p, n, n));
        matmul(view_mut(&mut self.tmp, n, n), Accum::Replace, f, p, 1.0, SEQ);
        let fp = view(&self.tmp, n, n);
        self.p_new.copy_from_slice(&self.q);
        matmul(view_mut(&mut self.p_new, n, n), Accum::Add, fp, f.transpose(), 1.0, SEQ);
        symmetrize(&mut self.p_new, n)
    }
}
