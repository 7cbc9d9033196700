//! The Joseph-form update of one block of up to three rows at once (engine-internal).
//!
//! With B = P Hᵀ, S = H B + R, K = B S⁻¹ and W = K S − B, the Joseph form
//! (I − K H) P (I − K H)ᵀ + K R Kᵀ equals P − K Bᵀ − B Kᵀ + K S Kᵀ = P + K Wᵀ − B Kᵀ for any
//! K (W is zero for the optimal gain, and kept: it makes the result insensitive to rounding
//! in K). S⁻¹ is the adjugate over the determinant; S is positive definite iff its leading
//! minors are. The NIS ỹᵀ S⁻¹ ỹ (ỹ = y − H δx) is known before P is touched, so a gated
//! block leaves P and δx as they were. The working covariance Pw is padded (leading dimension
//! n4); B, K and W are held as `C` groups of four lanes, compiled for AVX2/FMA where the CPU
//! has it (pulp's run-time dispatch). Pw is updated on and above its diagonal 4 × 4 tiles
//! and mirrored below them, so it stays exactly symmetric outside the diagonal tiles; the
//! caller symmetrises those.

use crate::lanes::{Arrays, Lanes, Vectors, W, array_of};

/// Largest block handled here.
pub(crate) const MAX_ROWS: usize = 3;

/// Largest n4 handled here (beyond it B, K and W spill from the registers and scalar rows are
/// faster, measured with `benches/ekf.rs`).
pub(crate) const MAX_N4: usize = 12;

/// Rows `row..row + m` (m ≤ 3) of H, y and R (leading dimension `ld`), gated on `gate`.
pub(crate) struct SmallBlock<'a> {
    pub pw: &'a mut [f64],
    pub n: usize,
    pub n4: usize,
    pub h: &'a [f64],
    pub r: &'a [f64],
    pub y: &'a [f64],
    pub ld: usize,
    pub row: usize,
    pub m: usize,
    /// δx, padded to n4 (the padding stays zero).
    pub dx: &'a mut [f64],
    pub gate: Option<f64>,
    /// Columns of H the model wrote (bit j for column j; H is zero elsewhere), n ≤ 64.
    pub cols: u64,
}

/// What a block did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum BlockOut {
    /// Applied (NIS).
    Applied(f64),
    /// Above the gate (NIS); nothing changed.
    Gated(f64),
    /// S not positive definite; nothing changed.
    NotPositiveDefinite,
    /// The innovation or the NIS is not a number (or the innovation infinite); nothing changed.
    NonFinite,
}

impl SmallBlock<'_> {
    /// Applies the block (m ≤ [`MAX_ROWS`], n4 ≤ [`MAX_N4`]).
    pub(crate) fn apply(self, arch: pulp::Arch) -> BlockOut {
        arch.dispatch(self)
    }

    /// The block on `lanes`.
    #[inline(always)]
    pub(crate) fn sized<L: Lanes>(self, lanes: L) -> BlockOut {
        match (self.m, self.n4 / W) {
            (1, 1) => block::<L, 1, 1>(lanes, self),
            (1, 2) => block::<L, 1, 2>(lanes, self),
            (1, _) => block::<L, 1, 3>(lanes, self),
            (2, 1) => block::<L, 2, 1>(lanes, self),
            (2, 2) => block::<L, 2, 2>(lanes, self),
            (2, _) => block::<L, 2, 3>(lanes, self),
            (3, 1) => block::<L, 3, 1>(lanes, self),
            (3, 2) => block::<L, 3, 2>(lanes, self),
            _ => block::<L, 3, 3>(lanes, self),
        }
    }
}

impl pulp::WithSimd for SmallBlock<'_> {
    type Output = BlockOut;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> BlockOut {
        // With the features enabled here (x86-v3 at most), four f64 lanes means AVX2 + FMA.
        match Vectors::new(simd) {
            Some(v) => self.sized(v),
            None => self.sized(Arrays::<false>),
        }
    }
}

/// S⁻¹ of a symmetric M × M matrix (M ≤ 3), or `None` unless S is positive definite.
#[inline(always)]
fn inverse<const M: usize>(s: &[[f64; M]; M]) -> Option<[[f64; M]; M]> {
    let mut inv = [[0.0; M]; M];
    let at = |i: usize, j: usize| s[i.min(M - 1)][j.min(M - 1)];
    let a = at(0, 0);
    let pd = |v: f64| v > 0.0 && v.is_finite();
    match M {
        1 => {
            if !pd(a) {
                return None;
            }
            inv[0][0] = 1.0 / a;
        }
        2 => {
            let (b, d) = (at(0, 1), at(1, 1));
            let det = a * d - b * b;
            if !(pd(a) && pd(det)) {
                return None;
            }
            let id = 1.0 / det;
            let v = [[d * id, -b * id], [-b * id, a * id]];
            for (i, row) in inv.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    *x = v[i][j];
                }
            }
        }
        _ => {
            let (b, c, d, e, f) = (at(0, 1), at(0, 2), at(1, 1), at(1, 2), at(2, 2));
            // Cofactors of the symmetric matrix [[a b c] [b d e] [c e f]].
            let (ca, cb, cc) = (d * f - e * e, c * e - b * f, b * e - c * d);
            let (cd, ce, cf) = (a * f - c * c, b * c - a * e, a * d - b * b);
            let det = a * ca + b * cb + c * cc;
            if !(pd(a) && pd(cf) && pd(det)) {
                return None;
            }
            let id = 1.0 / det;
            let v = [[ca, cb, cc], [cb, cd, ce], [cc, ce, cf]];
            for (i, row) in inv.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    *x = v[i][j] * id;
                }
            }
        }
    }
    Some(inv)
}

/// The block with M rows and columns of `C` groups.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // small-matrix algebra reads clearest with (i, j) indices
fn block<L: Lanes, const M: usize, const C: usize>(lanes: L, blk: SmallBlock<'_>) -> BlockOut {
    let SmallBlock { pw, n, n4, h, r, y, ld, row, dx, gate, cols, .. } = blk;
    // Only the columns the model wrote enter (the others of H are zero); the rows' values
    // there are read from H in place.
    let written = cols & if n >= 64 { u64::MAX } else { (1u64 << n) - 1 };
    let h_at = |j: usize| -> &[f64] { &h[j * ld + row..j * ld + row + M] };
    let zero = lanes.splat(0.0);
    // B = Pw Hᵀ (row i of the block in b[i]).
    let mut b = [[zero; C]; M];
    {
        let pcols = pw[..n4 * n].as_chunks::<W>().0.as_chunks::<C>().0;
        let mut left = written;
        while left != 0 {
            let j = left.trailing_zeros() as usize;
            left &= left - 1;
            let (col, hj) = (&pcols[j], h_at(j));
            let p: [L::V; C] = array_of(zero, |c| lanes.load(&col[c]));
            for i in 0..M {
                let hv = lanes.splat(hj[i]);
                for c in 0..C {
                    b[i][c] = lanes.madd(hv, p[c], b[i][c]);
                }
            }
        }
    }
    let flat: [[f64; MAX_N4]; M] = array_of([0.0; MAX_N4], |i| {
        let mut f = [0.0; MAX_N4];
        for c in 0..C {
            f[c * W..(c + 1) * W].copy_from_slice(&lanes.array(b[i][c]));
        }
        f
    });

    // S = H B + R (upper triangle, mirrored; R enters as ½(R + Rᵀ)) and ỹ = y − H δx.
    let mut s = [[0.0; M]; M];
    let mut innov = [0.0; M];
    let rr = |i: usize, j: usize| r[(row + j) * ld + row + i];
    for i in 0..M {
        innov[i] = y[row + i];
        for j in i..M {
            s[i][j] = 0.5 * (rr(i, j) + rr(j, i));
        }
    }
    let mut left = written;
    while left != 0 {
        let t = left.trailing_zeros() as usize;
        left &= left - 1;
        let ht = h_at(t);
        for i in 0..M {
            innov[i] -= ht[i] * dx[t];
            for j in i..M {
                s[i][j] = lanes.madd1(ht[i], flat[j][t], s[i][j]);
            }
        }
    }
    for i in 0..M {
        for j in 0..i {
            s[i][j] = s[j][i];
        }
    }
    let Some(s_inv) = inverse::<M>(&s) else { return BlockOut::NotPositiveDefinite };
    // S is finite here, hence so are H and R (a non-finite entry of either reaches S); a
    // non-finite y shows in ỹ.
    if !innov.iter().all(|v| v.is_finite()) {
        return BlockOut::NonFinite;
    }
    // z = S⁻¹ ỹ, NIS = ỹᵀ z.
    let mut z = [0.0; M];
    let mut nis = 0.0;
    for i in 0..M {
        for j in 0..M {
            z[i] = lanes.madd1(s_inv[i][j], innov[j], z[i]);
        }
        nis = lanes.madd1(innov[i], z[i], nis);
    }
    if nis.is_nan() {
        return BlockOut::NonFinite;
    }
    if gate.is_some_and(|g| nis > g) {
        return BlockOut::Gated(nis);
    }

    // K = B S⁻¹ and W = K S − B; δx += B z (= K ỹ).
    let mut k = [[zero; C]; M];
    let mut w = [[zero; C]; M];
    for i in 0..M {
        let si: [L::V; M] = array_of(zero, |j| lanes.splat(s_inv[i][j]));
        for c in 0..C {
            let mut v = zero;
            for j in 0..M {
                v = lanes.madd(si[j], b[j][c], v);
            }
            k[i][c] = v;
        }
    }
    for i in 0..M {
        let sr: [L::V; M] = array_of(zero, |j| lanes.splat(s[i][j]));
        for c in 0..C {
            let mut v = lanes.neg(b[i][c]);
            for j in 0..M {
                v = lanes.madd(sr[j], k[j][c], v);
            }
            w[i][c] = v;
        }
    }
    let dxc = dx[..n4].as_chunks_mut::<W>().0;
    let zv: [L::V; M] = array_of(zero, |i| lanes.splat(z[i]));
    for c in 0..C {
        let mut v = lanes.load(&dxc[c]);
        for i in 0..M {
            v = lanes.madd(b[i][c], zv[i], v);
        }
        dxc[c] = lanes.array(v);
    }

    // Pw += K Wᵀ − B Kᵀ on and above the diagonal tiles, mirrored below them.
    let pcols = pw[..n4 * n].as_chunks_mut::<W>().0.as_chunks_mut::<C>().0;
    let nb: [[L::V; C]; M] = array_of([zero; C], |i| array_of(zero, |c| lanes.neg(b[i][c])));
    let kf: [[[f64; W]; C]; M] =
        array_of([[0.0; W]; C], |i| array_of([0.0; W], |c| lanes.array(k[i][c])));
    let wf: [[[f64; W]; C]; M] =
        array_of([[0.0; W]; C], |i| array_of([0.0; W], |c| lanes.array(w[i][c])));
    let f = Factors { k: &k, nb: &nb, kf: &kf, wf: &wf };
    column_group::<L, M, C, 0>(lanes, pcols, &f);
    if C > 1 {
        column_group::<L, M, C, 1>(lanes, pcols, &f);
        mirror::<L, C, 1>(lanes, pcols);
    }
    if C > 2 {
        column_group::<L, M, C, 2>(lanes, pcols, &f);
        mirror::<L, C, 2>(lanes, pcols);
    }
    BlockOut::Applied(nis)
}

/// K and −B of a block as groups, K and W as numbers (broadcast per column).
struct Factors<'a, L: Lanes, const M: usize, const C: usize> {
    k: &'a [[L::V; C]; M],
    nb: &'a [[L::V; C]; M],
    kf: &'a [[[f64; W]; C]; M],
    wf: &'a [[[f64; W]; C]; M],
}

/// Pw += K Wᵀ − B Kᵀ on the columns of group G, rows of groups 0..=G (at M = 3, C = 3 the
/// groups of K and B that do not fit the 16 vector registers are reloaded from L1).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // c runs over the groups 0..=G of three arrays
fn column_group<L: Lanes, const M: usize, const C: usize, const G: usize>(
    lanes: L,
    pcols: &mut [[[f64; W]; C]],
    f: &Factors<'_, L, M, C>,
) {
    for e in 0..W {
        let Some(col) = pcols.get_mut(G * W + e) else { break };
        // Groups above G are loaded only to fill the array (never stored back; measured
        // cheaper than zeros).
        let mut acc: [L::V; C] = array_of(lanes.splat(0.0), |c| lanes.load(&col[c.min(G)]));
        for i in 0..M {
            let wl = lanes.splat(f.wf[i][G][e]);
            let kl = lanes.splat(f.kf[i][G][e]);
            for c in 0..=G {
                acc[c] = lanes.madd(f.k[i][c], wl, lanes.madd(f.nb[i][c], kl, acc[c]));
            }
        }
        for c in 0..=G {
            col[c] = lanes.array(acc[c]);
        }
    }
}

/// The tiles (G, c), c < G, as the transposes of the tiles (c, G) (the padding rows of the
/// last group stay zero: their mirrors are columns beyond n).
#[inline(always)]
fn mirror<L: Lanes, const C: usize, const G: usize>(lanes: L, pcols: &mut [[[f64; W]; C]]) {
    let zero = lanes.splat(0.0);
    for c in 0..G {
        let tile: [L::V; W] =
            array_of(zero, |a| pcols.get(G * W + a).map_or(zero, |col| lanes.load(&col[c])));
        let rows = lanes.transpose(tile);
        for (a, col) in pcols[c * W..(c + 1) * W].iter_mut().enumerate() {
            col[G] = lanes.array(rows[a]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense textbook Joseph update of one block: K = P Hᵀ S⁻¹, P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ.
    fn reference(
        p: &[f64],
        n: usize,
        h: &[Vec<f64>],
        r: &[Vec<f64>],
        y: &[f64],
    ) -> (Vec<f64>, Vec<f64>, f64) {
        let m = h.len();
        let pm = |i: usize, j: usize| p[j * n + i];
        let b: Vec<Vec<f64>> = (0..m)
            .map(|a| (0..n).map(|i| (0..n).map(|j| pm(i, j) * h[a][j]).sum()).collect())
            .collect();
        let s: Vec<Vec<f64>> = (0..m)
            .map(|a| {
                (0..m).map(|c| r[a][c] + (0..n).map(|j| h[a][j] * b[c][j]).sum::<f64>()).collect()
            })
            .collect();
        // S⁻¹ by Gauss–Jordan.
        let mut aug: Vec<Vec<f64>> = (0..m)
            .map(|a| {
                (0..2 * m)
                    .map(|c| if c < m { s[a][c] } else { f64::from(u8::from(c - m == a)) })
                    .collect()
            })
            .collect();
        for c in 0..m {
            let piv = aug[c][c];
            for v in aug[c].iter_mut() {
                *v /= piv;
            }
            for a in 0..m {
                if a != c {
                    let f = aug[a][c];
                    let rowc = aug[c].clone();
                    for (v, rc) in aug[a].iter_mut().zip(rowc) {
                        *v -= f * rc;
                    }
                }
            }
        }
        let si = |a: usize, c: usize| aug[a][m + c];
        let k: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..m).map(|c| (0..m).map(|a| b[a][i] * si(a, c)).sum()).collect())
            .collect();
        let ikh = |i: usize, j: usize| {
            f64::from(u8::from(i == j)) - (0..m).map(|c| k[i][c] * h[c][j]).sum::<f64>()
        };
        let mut out = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut v = 0.0;
                for a in 0..n {
                    for c in 0..n {
                        v += ikh(i, a) * pm(a, c) * ikh(j, c);
                    }
                }
                for a in 0..m {
                    for c in 0..m {
                        v += k[i][a] * r[a][c] * k[j][c];
                    }
                }
                out[j * n + i] = v;
            }
        }
        let dx: Vec<f64> = (0..n).map(|i| (0..m).map(|c| k[i][c] * y[c]).sum()).collect();
        let nis = (0..m).map(|a| (0..m).map(|c| y[a] * si(a, c) * y[c]).sum::<f64>()).sum();
        (out, dx, nis)
    }

    /// Runs one block at row 1 of the stacked (h, r, y) on a copy of `pw0`; variant 0 and 1 are
    /// the fused and unfused kernels, 2 the dispatched one. Returns the outcome, Pw and δx.
    fn run(
        pw0: &[f64],
        (n, n4, m, ld): (usize, usize, usize, usize),
        h: &[f64],
        r: &[f64],
        y: &[f64],
        gate: Option<f64>,
        variant: usize,
    ) -> (BlockOut, Vec<f64>, Vec<f64>) {
        let (mut pw, mut dx) = (pw0.to_vec(), vec![0.0; n4]);
        let blk = SmallBlock {
            pw: &mut pw,
            n,
            n4,
            h,
            r,
            y,
            ld,
            row: 1,
            m,
            dx: &mut dx,
            gate,
            cols: u64::MAX,
        };
        let out = match variant {
            0 => blk.sized(Arrays::<true>),
            1 => blk.sized(Arrays::<false>),
            _ => blk.apply(pulp::Arch::new()),
        };
        assert!(dx[n..].iter().all(|&v| v == 0.0), "dx padding");
        dx.truncate(n);
        (out, pw, dx)
    }

    /// Every (rows, groups, fused or not) variant gives the dense Joseph update; a gated or
    /// indefinite block changes nothing.
    #[test]
    fn every_variant_matches_the_dense_joseph_update() {
        let mut rnd = crate::test_rng::uniform(11);
        for n in [1usize, 3, 4, 6, 9, 11, 12] {
            for m in 1..=MAX_ROWS {
                let n4 = n.next_multiple_of(W);
                let a: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
                let p: Vec<f64> = (0..n * n)
                    .map(|e| {
                        let (i, j) = (e % n, e / n);
                        (0..n).map(|t| a[t * n + i] * a[t * n + j]).sum::<f64>()
                            + f64::from(u8::from(i == j))
                    })
                    .collect();
                let hs: Vec<Vec<f64>> = (0..m)
                    .map(|i| {
                        (0..n).map(|j| if (i + 2 * j) % 3 == 2 { 0.0 } else { rnd() }).collect()
                    })
                    .collect();
                // A correlated R = L Lᵀ + 0.1 I.
                let l: Vec<f64> = (0..m * m).map(|_| rnd()).collect();
                let rs: Vec<Vec<f64>> = (0..m)
                    .map(|i| {
                        (0..m)
                            .map(|j| {
                                (0..m).map(|t| l[t * m + i] * l[t * m + j]).sum::<f64>()
                                    + 0.1 * f64::from(u8::from(i == j))
                            })
                            .collect()
                    })
                    .collect();
                let ys: Vec<f64> = (0..m).map(|_| rnd()).collect();
                let (p_ref, dx_ref, nis_ref) = reference(&p, n, &hs, &rs, &ys);
                // Stacked layout: the block at rows 1.. of a leading dimension m + 1.
                let ld = m + 1;
                let mut h = vec![0.0; ld * n];
                let mut r = vec![0.0; ld * ld];
                let mut y = vec![0.0; ld];
                for i in 0..m {
                    y[1 + i] = ys[i];
                    for j in 0..n {
                        h[j * ld + 1 + i] = hs[i][j];
                    }
                    for j in 0..m {
                        r[(1 + j) * ld + 1 + i] = rs[i][j];
                    }
                }
                let mut pw0 = vec![0.0; n4 * n];
                for j in 0..n {
                    pw0[j * n4..j * n4 + n].copy_from_slice(&p[j * n..(j + 1) * n]);
                }
                for variant in 0..3 {
                    for gate in [None, Some(0.9 * nis_ref)] {
                        let (out, pw, dx) = run(&pw0, (n, n4, m, ld), &h, &r, &y, gate, variant);
                        let what = format!("n {n} m {m} variant {variant} gate {gate:?}");
                        if gate.is_some() {
                            assert!(
                                matches!(out, BlockOut::Gated(v) if (v - nis_ref).abs() < 1e-9),
                                "{what}"
                            );
                            assert!(pw == pw0 && dx.iter().all(|&d| d == 0.0), "{what}");
                            continue;
                        }
                        assert!(
                            matches!(out, BlockOut::Applied(v) if (v - nis_ref).abs() < 1e-9),
                            "{what}"
                        );
                        for j in 0..n {
                            for i in 0..n {
                                let sym = 0.5 * (pw[j * n4 + i] + pw[i * n4 + j]);
                                assert!(
                                    (sym - p_ref[j * n + i]).abs() < 1e-9,
                                    "{what}: P({i}, {j})"
                                );
                                // Outside the diagonal tiles, one entry is the other's mirror.
                                if i / W != j / W {
                                    assert_eq!(
                                        pw[j * n4 + i].to_bits(),
                                        pw[i * n4 + j].to_bits(),
                                        "{what}: mirror ({i}, {j})"
                                    );
                                }
                            }
                            assert!(
                                pw[j * n4 + n..(j + 1) * n4].iter().all(|&v| v == 0.0),
                                "{what}: padding"
                            );
                        }
                        assert!(
                            dx.iter().zip(&dx_ref).all(|(a, b)| (a - b).abs() < 1e-9),
                            "{what}: dx"
                        );
                    }
                }
                // An indefinite S (a negative noise variance dominating) is refused untouched.
                let mut r_bad = r.clone();
                r_bad[ld + 1] = -1e6;
                let (out, pw, _) = run(&pw0, (n, n4, m, ld), &h, &r_bad, &y, None, 2);
                assert_eq!(out, BlockOut::NotPositiveDefinite);
                assert!(pw == pw0);
            }
        }
    }
}
