//! Propagation P ← F P Fᵀ + Q of a small filter (n4 ≤ 12) whose rows of F from the fifth on
//! are diagonal (engine-internal): every shipped EKF, the attitude block first.
//!
//! With F_G the first four rows of F (one group of four lanes per column of the padded
//! layout) and d = diag(F): T = F_G P (4 × n) and U = T F_Gᵀ (4 × 4) are the only products.
//! Then, with Q entering as ½(Q + Qᵀ):
//! P_new[0..4, j] = T[:, j] dⱼ + Q for j ≥ 4, P_new[i, j] = (dᵢ dⱼ) Pᵢⱼ + Qᵢⱼ for i, j ≥ 4,
//! the leading 4 × 4 block is ½(U + Uᵀ) + Q, and rows ≥ 4 of the first four columns are the
//! mirror of their rows: the result is exactly symmetric, as P is. Rows among the first four
//! that are diagonal are simply rows of F_G. Compiled for AVX2/FMA where the CPU has it (the
//! caller runs inside pulp's dispatch). Any other F goes through `reference::predict`.

use super::{MAX_N4, W, madd};

/// Rows of F that may be general (one group).
pub(crate) const LEAD: usize = W;

/// The sign bit of an f64.
const SIGN: u64 = 1 << 63;

/// Whether the kernel takes this propagation: n4 ≤ [`MAX_N4`] and no row of F from the fifth
/// on has a non-zero off its diagonal. Only the rows in `marked` (written off the diagonal)
/// are scanned; a NaN counts as non-zero, so a non-finite F reaches the result.
#[inline(always)]
pub(crate) fn applies(f: &[f64], n: usize, n4: usize, marked: u64) -> bool {
    let general = |i: usize| {
        marked >> i & 1 == 1 && (0..n).any(|j| j != i && f[j * n4 + i].to_bits() & !SIGN != 0)
    };
    n4 <= MAX_N4 && !(LEAD..n).any(general)
}

/// One propagation: P, F, Q (n × n, leading dimension n4 with zero padding rows) into `out`.
pub(crate) struct Lead<'a> {
    pub p: &'a [f64],
    pub f: &'a [f64],
    /// Made symmetric in place (½(Q + Qᵀ)) on the rows `q_rows` and their mirrors.
    pub q: &'a mut [f64],
    pub out: &'a mut [f64],
    pub n: usize,
    pub n4: usize,
    /// Rows of Q written off the diagonal (bit i for row i).
    pub q_rows: u64,
}

impl Lead<'_> {
    /// Runs the propagation (n4 ≤ [`MAX_N4`]); returns whether `out` is finite.
    #[inline(always)]
    pub(crate) fn run<const FMA: bool>(self) -> bool {
        match self.n4 / W {
            1 => self.sized::<1, FMA>(),
            2 => self.sized::<2, FMA>(),
            _ => self.sized::<3, FMA>(),
        }
    }

    /// The propagation with columns of `C` groups.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // small-matrix algebra reads clearest with indices
    fn sized<const C: usize, const FMA: bool>(self) -> bool {
        let Lead { p, f, q, out, n, n4, q_rows } = self;
        let len = n4 * n;
        // Q enters as ½(Q + Qᵀ). When only the first four rows were written off the diagonal,
        // Qᵢⱼ for i < 4 ≤ j is half the written entry (Qⱼᵢ = 0); otherwise Q is made symmetric
        // in place first.
        let half_lead = if q_rows >> LEAD == 0 {
            0.5
        } else {
            crate::dense::symmetrize_rows(&mut q[..len], n, n4, q_rows);
            1.0
        };
        let (p, f, q, out) = (&p[..len], &f[..len], &q[..len], &mut out[..len]);
        let fc = f.as_chunks::<W>().0.as_chunks::<C>().0;
        let pc = p.as_chunks::<W>().0.as_chunks::<C>().0;
        let qc = q.as_chunks::<W>().0.as_chunks::<C>().0;
        // F_G's columns and d = diag(F), zero past n.
        let mut fg = [[0.0; W]; MAX_N4];
        let mut d = [[0.0; W]; C];
        for (k, (g, col)) in fg.iter_mut().zip(fc).enumerate() {
            *g = col[0];
            d[k / W][k % W] = col[k / W][k % W];
        }
        // T[:, j] = Σₖ F_G[:, k] Pₖⱼ and U[:, b] = Σⱼ T[:, j] F_G[b, j] (k ascending; the
        // padding rows of P are zero).
        let mut t = [[0.0; W]; MAX_N4];
        let mut u = [[0.0; W]; W];
        for ((tj, pj), fj) in t.iter_mut().zip(pc).zip(&fg) {
            let mut acc = [0.0; W];
            for c in 0..C {
                for e in 0..W {
                    let (fk, pv) = (&fg[c * W + e], pj[c][e]);
                    for l in 0..W {
                        acc[l] = madd(FMA, fk[l], pv, acc[l]);
                    }
                }
            }
            *tj = acc;
            for (ub, &fv) in u.iter_mut().zip(fj) {
                for l in 0..W {
                    ub[l] = madd(FMA, acc[l], fv, ub[l]);
                }
            }
        }
        // Columns j ≥ 4; their first group is kept (zero past n) for the mirror below.
        let oc = out.as_chunks_mut::<W>().0.as_chunks_mut::<C>().0;
        let mut g0 = [[0.0; W]; MAX_N4];
        for (j, ((o, pj), qj)) in oc.iter_mut().zip(pc).zip(qc).enumerate().skip(LEAD) {
            let dj = d[j / W][j % W];
            let mut v = [[0.0; W]; C];
            for l in 0..W {
                v[0][l] = madd(FMA, t[j][l], dj, half_lead * qj[0][l]);
            }
            for c in 1..C {
                for l in 0..W {
                    v[c][l] = madd(FMA, d[c][l] * dj, pj[c][l], qj[c][l]);
                }
            }
            g0[j] = v[0];
            *o = v;
        }
        // The leading 4 × 4 block, and rows ≥ 4 of the first four columns as the mirror of
        // those columns' rows.
        let lead =
            |i: usize, j: usize| 0.5 * (u[j][i] + u[i][j]) + 0.5 * (qc[j][0][i] + qc[i][0][j]);
        if n >= LEAD {
            for j in 0..LEAD {
                let mut v = [[0.0; W]; C];
                for i in 0..W {
                    v[0][i] = lead(i, j);
                }
                for c in 1..C {
                    for e in 0..W {
                        v[c][e] = g0[c * W + e][j];
                    }
                }
                oc[j] = v;
            }
        } else {
            for j in 0..n {
                for i in 0..n {
                    oc[j][0][i] = lead(i, j);
                }
            }
        }
        crate::dense::all_finite(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fused and unfused variants equal the reference F P Fᵀ + Q (symmetrised), are exactly
    /// symmetric and keep the padding zero, for every size, general rows among the first four
    /// (leading or not) and an asymmetric Q written off the diagonal in early and late rows;
    /// the kernel takes exactly these Fs.
    #[test]
    fn both_variants_match_the_reference() {
        let mut rnd = crate::test_rng::uniform(5);
        for n in 1..=12usize {
            let n4 = n.next_multiple_of(W);
            for general in [0b1111u64, 0b1010, 0b0001] {
                let a: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
                let pm = |i: usize, j: usize| {
                    (0..n).map(|t| a[t * n + i] * a[t * n + j]).sum::<f64>()
                        + f64::from(u8::from(i == j))
                };
                let fm: Vec<f64> = (0..n * n)
                    .map(|e| {
                        let (i, j) = (e % n, e / n);
                        let diag = 0.9 + 0.1 * rnd();
                        if general >> i & 1 == 1 && j != n - 1 {
                            f64::from(u8::from(i == j)) + 0.3 * rnd()
                        } else if i == j {
                            diag
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let q_rows = 0b101u64 | if n > 6 { 1 << 6 } else { 0 };
                let qm: Vec<f64> = (0..n * n)
                    .map(|e| {
                        let (i, j) = (e % n, e / n);
                        let v = 0.01 * rnd();
                        if i == j {
                            0.02 + v
                        } else if q_rows >> i & 1 == 1 {
                            v
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let padded = |m: &dyn Fn(usize, usize) -> f64| -> Vec<f64> {
                    let mut v = vec![0.0; n4 * n];
                    for j in 0..n {
                        for i in 0..n {
                            v[j * n4 + i] = m(i, j);
                        }
                    }
                    v
                };
                let (p, f) = (padded(&pm), padded(&|i, j| fm[j * n + i]));
                let q0 = padded(&|i, j| qm[j * n + i]);
                let marked = general | if n > LEAD { 1 << (n - 1) } else { 0 };
                assert!(applies(&f, n, n4, marked), "n {n} general {general:b}");
                if n > LEAD {
                    // A general row from the fifth on is the reference's, when marked.
                    let mut g = f.clone();
                    g[n - 1] = 0.1;
                    assert!(!applies(&g, n, n4, marked) && applies(&g, n, n4, general));
                }
                let (mut fp, mut want) = (vec![0.0; n * n], vec![0.0; n4 * n]);
                assert!(crate::reference::predict(n, n4, [&f, &p, &q0], &mut fp, &mut want));
                for fused in [true, false] {
                    let (mut q, mut out) = (q0.clone(), vec![7.0; n4 * n]);
                    for j in 0..n {
                        out[j * n4 + n..(j + 1) * n4].fill(0.0);
                    }
                    let lead = Lead { p: &p, f: &f, q: &mut q, out: &mut out, n, n4, q_rows };
                    let finite = if fused { lead.run::<true>() } else { lead.run::<false>() };
                    assert!(finite);
                    for j in 0..n {
                        for i in 0..n {
                            let (got, v) = (out[j * n4 + i], want[j * n4 + i]);
                            let what =
                                format!("n {n} general {general:b} fused {fused} ({i}, {j})");
                            assert!((got - v).abs() < 1e-12 * (1.0 + v.abs()), "{what}: {got} {v}");
                            assert_eq!(got, out[i * n4 + j], "{what}: not symmetric");
                        }
                        assert!(out[j * n4 + n..(j + 1) * n4].iter().all(|&v| v == 0.0));
                    }
                }
            }
        }
    }

    /// A NaN anywhere in F's first rows, on its diagonal, or in Q reaches the result.
    #[test]
    fn non_finite_inputs_reach_the_result() {
        let (n, n4) = (6, 8);
        let mut p = vec![0.0; n4 * n];
        for i in 0..n {
            p[i * n4 + i] = 1.0;
        }
        for (fi, qi) in [(Some(2 * n4 + 1), None), (Some(5 * n4 + 5), None), (None, Some(3))] {
            let (mut f, mut q, mut out) = (p.clone(), p.clone(), vec![0.0; n4 * n]);
            if let Some(e) = fi {
                f[e] = f64::NAN;
            }
            if let Some(e) = qi {
                q[e] = f64::NAN;
            }
            let lead = Lead { p: &p, f: &f, q: &mut q, out: &mut out, n, n4, q_rows: 0 };
            assert!(!lead.run::<true>(), "F {fi:?} Q {qi:?}");
        }
    }
}
