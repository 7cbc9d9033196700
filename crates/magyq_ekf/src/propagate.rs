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
use crate::dense::{all_finite, symmetrize, symmetrize_rows, view, view_ld, view_mut, view_mut_ld};
use crate::engine::Ekf;
use crate::lead_kernel::{self, Lead};

/// `f_slot` entry of a diagonal row.
const DIAGONAL: usize = usize::MAX;

/// The sign bit of an f64.
const SIGN: u64 = 1 << 63;

/// The propagation compiled for the CPU's vector instructions (pulp's run-time dispatch).
struct Propagation<'a> {
    ekf: &'a mut Ekf,
    marked: u64,
    q_rows: u64,
}

impl pulp::WithSimd for Propagation<'_> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> bool {
        self.ekf.propagate_body(simd, self.marked, self.q_rows)
    }
}

impl Ekf {
    /// P_new = F P Fᵀ + Q (symmetric, as P is); returns whether it is finite. Only the rows
    /// in `marked` of F and `q_rows` of Q (bit i for row i; all rows when n > 64) can have
    /// non-zeros off the diagonal.
    pub(crate) fn propagate_covariance(&mut self, marked: u64, q_rows: u64) -> bool {
        let arch = self.arch;
        arch.dispatch(Propagation { ekf: self, marked, q_rows })
    }

    #[inline(always)]
    fn propagate_body<S: pulp::Simd>(&mut self, _simd: S, marked: u64, q_rows: u64) -> bool {
        let (n, ld) = (self.n, self.n4);
        // A row of F (column-major) is general if it has an off-diagonal non-zero (NaN counts
        // as non-zero, so a non-finite F reaches the result).
        let f = &self.ws.f[..ld * n];
        let general = |i: usize| {
            (n > 64 || marked >> i & 1 == 1)
                && (0..n).any(|j| j != i && f[j * ld + i].to_bits() & !SIGN != 0)
        };
        if ld <= lead_kernel::MAX_N4 && !(lead_kernel::LEAD..n).any(general) {
            let (p, q, out) = (&self.state.p, &mut self.ws.q, &mut self.ws.p_new);
            let lead = Lead { p, f, q, out, n, n4: ld, q_rows };
            // With the features enabled here (x86-v3 at most), four f64 lanes means AVX2 + FMA.
            return if S::F64_LANES >= 4 { lead.run::<true>() } else { lead.run::<false>() };
        }
        for (i, (di, gi)) in
            self.ws.f_diag[..n].iter_mut().zip(&mut self.ws.f_general[..n]).enumerate()
        {
            *di = f[i * ld + i];
            *gi = general(i);
        }
        let general = &self.ws.f_general[..n];
        let (rows, slot) = (&mut self.ws.f_rows, &mut self.ws.f_slot[..n]);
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
            return self.propagate_leading(g, q_rows);
        }
        // tmp2 ← F_G (g × n), tmp ← T = F_G P (g × n), then U = T F_Gᵀ (g × g) into tmp2 after F_G.
        let (fg, u) = self.ws.tmp2.split_at_mut(g * n);
        let (t, u) = (&mut self.ws.tmp[..g * n], &mut u[..g * g]);
        if g > 0 {
            for (fcol, col) in fg.chunks_exact_mut(g).zip(f.chunks_exact(ld)) {
                for (x, &i) in fcol.iter_mut().zip(rows.iter()) {
                    *x = col[i];
                }
            }
            let fgv = view(fg, g, n);
            matmul(
                view_mut(t, g, n),
                Accum::Replace,
                fgv,
                view_ld(&self.state.p, n, n, ld),
                1.0,
                SEQ,
            );
            matmul(view_mut(u, g, g), Accum::Replace, view(t, g, n), fgv.transpose(), 1.0, SEQ);
        }
        let slot = &self.ws.f_slot[..n];
        let rows = &self.ws.f_rows;
        let (p, q, out) =
            (&self.state.p[..ld * n], &self.ws.q[..ld * n], &mut self.ws.p_new[..ld * n]);
        // Diagonal rows: (F P Fᵀ)ᵢⱼ = dᵢ dⱼ Pᵢⱼ, with d = diag(F) (general rows overwritten below).
        let d = &self.ws.f_diag[..n];
        for ((ocol, pcol), &dj) in out.chunks_exact_mut(ld).zip(p.chunks_exact(ld)).zip(d.iter()) {
            for ((o, &pv), &di) in ocol.iter_mut().zip(pcol).zip(d.iter()) {
                *o = di * dj * pv;
            }
        }
        // General row i (slot a): (F P Fᵀ)ᵢⱼ = T[a, j] dⱼ for diagonal j, U[a, b] for general j.
        for (a, &i) in rows.iter().enumerate() {
            for j in 0..n {
                let sj = slot[j];
                out[j * ld + i] = if sj == DIAGONAL { t[j * g + a] * d[j] } else { u[sj * g + a] };
            }
        }
        // Column i of a general row i mirrors its row where j is diagonal (the general × general
        // block holds U and Uᵀ); then + Q and ½(a + aᵀ) everywhere (averaging U and Q): exact
        // symmetry, finiteness checked on the way.
        for &i in rows.iter() {
            for j in 0..n {
                if slot[j] == DIAGONAL {
                    out[i * ld + j] = out[j * ld + i];
                }
            }
        }
        for (o, &qv) in out.iter_mut().zip(q) {
            *o += qv;
        }
        symmetrize(out, n, ld)
    }

    /// The structured case where the general rows of F are the leading rows 0..g (e.g. an
    /// attitude block first, then constant or Gauss–Markov states): F_G is a view of F and
    /// every block of P_new is written with contiguous columns.
    #[inline(always)]
    fn propagate_leading(&mut self, g: usize, q_rows: u64) -> bool {
        let (n, ld) = (self.n, self.n4);
        let (f, p, d) = (&self.ws.f[..ld * n], &self.state.p[..ld * n], &self.ws.f_diag[..n]);
        let (t, u) = (&mut self.ws.tmp[..g * n], &mut self.ws.tmp2[..g * g]);
        if g > 0 {
            let fg = view_ld(f, g, n, ld);
            matmul(view_mut(t, g, n), Accum::Replace, fg, view_ld(p, n, n, ld), 1.0, SEQ);
            matmul(view_mut(u, g, g), Accum::Replace, view(t, g, n), fg.transpose(), 1.0, SEQ);
        }
        // Q enters as ½(Q + Qᵀ), formed only where Q has an off-diagonal write (rows `q_rows`
        // and their mirrors; elsewhere Q is diagonal and already symmetric). Columns j ≥ g:
        // rows < g are T[:, j] dⱼ, rows ≥ g the scaled P (symmetric, as P is); the general ×
        // general block is ½(U + Uᵀ); rows ≥ g of the columns j < g mirror those columns' rows.
        symmetrize_rows(&mut self.ws.q[..ld * n], n, ld, q_rows);
        let q = &self.ws.q[..ld * n];
        let out = &mut self.ws.p_new[..ld * n];
        for j in g..n {
            let dj = d[j];
            let (o, qc, pc) = (&mut out[j * ld..j * ld + n], &q[j * ld..j * ld + n], &p[j * ld..]);
            for ((o, &tv), &qv) in o[..g].iter_mut().zip(&t[j * g..(j + 1) * g]).zip(qc) {
                *o = tv * dj + qv;
            }
            for (((o, &pv), &qv), &di) in
                o[g..].iter_mut().zip(&pc[g..n]).zip(&qc[g..]).zip(&d[g..])
            {
                *o = di * dj * pv + qv;
            }
        }
        for j in 0..g {
            for i in 0..g {
                out[j * ld + i] = 0.5 * (u[j * g + i] + u[i * g + j]) + q[j * ld + i];
            }
            for i in g..n {
                out[j * ld + i] = out[i * ld + j];
            }
        }
        all_finite(out)
    }

    /// Dense P_new = F P Fᵀ + Q, symmetrised.
    fn propagate_dense(&mut self) -> bool {
        let (n, ld) = (self.n, self.n4);
        let (f, p) = (view_ld(&self.ws.f, n, n, ld), view_ld(&self.state.p, n, n, ld));
        matmul(view_mut(&mut self.ws.tmp, n, n), Accum::Replace, f, p, 1.0, SEQ);
        let fp = view(&self.ws.tmp, n, n);
        self.ws.p_new.copy_from_slice(&self.ws.q);
        matmul(view_mut_ld(&mut self.ws.p_new, n, n, ld), Accum::Add, fp, f.transpose(), 1.0, SEQ);
        symmetrize(&mut self.ws.p_new, n, ld)
    }
}
