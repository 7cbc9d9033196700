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
//! caller symmetrises those. Blocks of more rows, or larger states, go through
//! `reference::update`.

use super::MAX_N4;
use super::W;
use super::lanes::{Arrays, Lanes, Vectors, array_of};
use crate::update::BlockOut;

/// Largest block handled here.
pub(crate) const MAX_ROWS: usize = 3;

/// Whether a block of `m` rows in a state of padded size `n4` is the kernel's.
pub(crate) fn applies(m: usize, n4: usize) -> bool {
    m <= MAX_ROWS && n4 <= MAX_N4
}

/// Rows `row..row + m` (m ≤ 3) of H, y and R (leading dimension `ld`), gated on `gate`.
pub(crate) struct Block<'a> {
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

impl Block<'_> {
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

impl pulp::WithSimd for Block<'_> {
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
fn block<L: Lanes, const M: usize, const C: usize>(lanes: L, blk: Block<'_>) -> BlockOut {
    let Block { pw, n, n4, h, r, y, ld, row, dx, gate, cols, .. } = blk;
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
    use crate::dense::{view, view_ld, view_mut, view_mut_ld};
    use crate::reference::{self, Measurement, UpdateScratch};

    /// Runs one block at row 1 of the stacked (h, r, y) on copies of `pw0` and `dx0`; variants
    /// 0 and 1 are the fused and unfused arrays, 2 the dispatched kernel, 3 the reference.
    /// Returns the outcome, Pw and δx.
    fn run(
        (pw0, dx0): (&[f64], &[f64]),
        (n, n4, m, ld): (usize, usize, usize, usize),
        (h, r, y): (&[f64], &[f64], &[f64]),
        gate: Option<f64>,
        variant: usize,
    ) -> (BlockOut, Vec<f64>, Vec<f64>) {
        let (mut pw, mut dx) = (pw0.to_vec(), dx0.to_vec());
        let out = if variant == 3 {
            let rows = Measurement {
                y: view(&y[1..], m, 1),
                h: view_ld(&h[1..], m, n, ld),
                r: view_ld(&r[ld + 1..], m, m, ld),
            };
            let (p, d) = (view_mut_ld(&mut pw, n, n, n4), view_mut(&mut dx, n, 1));
            reference::update(p, d, rows, gate, &mut UpdateScratch::new(n, m))
        } else {
            let dx = &mut dx;
            let blk =
                Block { pw: &mut pw, n, n4, h, r, y, ld, row: 1, m, dx, gate, cols: u64::MAX };
            match variant {
                0 => blk.sized(Arrays::<true>),
                1 => blk.sized(Arrays::<false>),
                _ => blk.apply(pulp::Arch::new()),
            }
        };
        assert!(dx[n..].iter().all(|&v| v == 0.0), "dx padding");
        (out, pw, dx)
    }

    /// ½(Pw + Pwᵀ), n × n without padding.
    fn symmetric(pw: &[f64], n: usize, n4: usize) -> Vec<f64> {
        (0..n * n).map(|e| 0.5 * (pw[(e / n) * n4 + e % n] + pw[(e % n) * n4 + e / n])).collect()
    }

    /// Every (rows, groups, fused or not) variant gives the reference Joseph update, with a
    /// prior δx, sparse H and correlated R; a gated, indefinite or non-finite block changes
    /// nothing, in the kernel as in the reference.
    #[test]
    fn every_variant_matches_the_reference() {
        let mut rnd = crate::test_rng::uniform(11);
        for n in [1usize, 3, 4, 6, 9, 11, 12] {
            for m in 1..=MAX_ROWS {
                let n4 = n.next_multiple_of(W);
                // Pw = A Aᵀ + I (padded), H with zeros, R = L Lᵀ + 0.1 I, at row 1 of ld = m + 1.
                let ld = m + 1;
                let a: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
                let mut pw0 = vec![0.0; n4 * n];
                for j in 0..n {
                    for i in 0..n {
                        let v: f64 = (0..n).map(|t| a[t * n + i] * a[t * n + j]).sum();
                        pw0[j * n4 + i] = v + f64::from(u8::from(i == j));
                    }
                }
                let mut h = vec![0.0; ld * n];
                for j in 0..n {
                    for i in 0..m {
                        h[j * ld + 1 + i] = if (i + 2 * j) % 3 == 2 { 0.0 } else { rnd() };
                    }
                }
                let l: Vec<f64> = (0..m * m).map(|_| rnd()).collect();
                let mut r = vec![0.0; ld * ld];
                for j in 0..m {
                    for i in 0..m {
                        let v: f64 = (0..m).map(|t| l[t * m + i] * l[t * m + j]).sum();
                        r[(1 + j) * ld + 1 + i] = v + 0.1 * f64::from(u8::from(i == j));
                    }
                }
                let mut y = vec![0.0; ld];
                y[1..].iter_mut().for_each(|v| *v = rnd());
                let mut dx0 = vec![0.0; n4];
                dx0[..n].iter_mut().for_each(|v| *v = 0.1 * rnd());
                let case = |h: &[f64], r: &[f64], y: &[f64], gate, variant| {
                    run((&pw0, &dx0), (n, n4, m, ld), (h, r, y), gate, variant)
                };
                let (out_ref, p_ref, dx_ref) = case(&h, &r, &y, None, 3);
                let BlockOut::Applied(nis_ref) = out_ref else {
                    panic!("n {n} m {m}: {out_ref:?}")
                };
                let p_ref = symmetric(&p_ref, n, n4);
                let scale = p_ref.iter().fold(1.0f64, |s, v| s.max(v.abs()));
                for variant in 0..3 {
                    let what = format!("n {n} m {m} variant {variant}");
                    let (out, pw, dx) = case(&h, &r, &y, None, variant);
                    let BlockOut::Applied(nis) = out else { panic!("{what}: {out:?}") };
                    assert!((nis - nis_ref).abs() < 1e-12 * (1.0 + nis_ref), "{what}: NIS");
                    let close = |a: &[f64], b: &[f64]| {
                        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12 * scale)
                    };
                    assert!(close(&symmetric(&pw, n, n4), &p_ref), "{what}: P");
                    assert!(close(&dx[..n], &dx_ref[..n]), "{what}: dx");
                    for j in 0..n {
                        // Outside the diagonal tiles, one entry is the other's mirror.
                        for i in (0..n).filter(|i| i / W != j / W) {
                            assert_eq!(
                                pw[j * n4 + i].to_bits(),
                                pw[i * n4 + j].to_bits(),
                                "{what}: mirror"
                            );
                        }
                        assert!(pw[j * n4 + n..(j + 1) * n4].iter().all(|&v| v == 0.0), "{what}");
                    }
                }
                // Gated, indefinite (a negative noise variance dominating) or non-finite
                // blocks: refused untouched by the kernel and the reference alike.
                let mut r_bad = r.clone();
                r_bad[ld + 1] = -1e6;
                let (mut h_nan, mut y_nan) = (h.clone(), y.clone());
                h_nan[(n - 1) * ld + m] = f64::NAN;
                y_nan[m] = f64::INFINITY;
                for variant in [2, 3] {
                    let what = format!("n {n} m {m} variant {variant}");
                    let (out, pw, dx) = case(&h, &r, &y, Some(0.9 * nis_ref), variant);
                    assert!(
                        matches!(out, BlockOut::Gated(v) if (v - nis_ref).abs() < 1e-9),
                        "{what}"
                    );
                    assert!(pw == pw0 && dx == dx0, "{what}: gated");
                    let (out, pw, dx) = case(&h, &r_bad, &y, None, variant);
                    assert_eq!(out, BlockOut::NotPositiveDefinite, "{what}");
                    assert!(pw == pw0 && dx == dx0, "{what}: indefinite");
                    let (out, pw, dx) = case(&h_nan, &r, &y, None, variant);
                    assert_eq!(out, BlockOut::NotPositiveDefinite, "{what}: NaN in H");
                    assert!(pw == pw0 && dx == dx0, "{what}: NaN in H");
                    let (out, pw, dx) = case(&h, &r, &y_nan, None, variant);
                    assert_eq!(out, BlockOut::NonFinite, "{what}: infinite y");
                    assert!(pw == pw0 && dx == dx0, "{what}: infinite y");
                }
            }
        }
    }
}
