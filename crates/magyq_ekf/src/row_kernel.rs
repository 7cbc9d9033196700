//! The scalar-row Joseph update on a padded working covariance (engine-internal).
//!
//! The working covariance Pw is n × n column-major with leading dimension n4 (n rounded up
//! to 4, padding rows zero), so that each column is whole groups of four lanes. The kernel is
//! compiled for AVX2/FMA where the CPU has it (pulp's run-time dispatch; faer's own SIMD
//! layer) and keeps b, k and w of a row in registers for n ≤ 16.

/// Lanes of one group.
const W: usize = 4;

/// One scalar row: hᵀ (non-zeros `idx`/`hv`), noise variance r, innovation y (before the
/// correction δx of earlier rows).
pub(crate) struct Row<'a> {
    pub pw: &'a mut [f64],
    pub n: usize,
    pub n4: usize,
    pub idx: &'a [usize],
    pub hv: &'a [f64],
    pub r: f64,
    pub y: f64,
    pub dx: &'a mut [f64],
    /// Scratch of 3·n4 (b, k, w) for n > 16.
    pub scratch: &'a mut [f64],
}

/// What a row did: s = hᵀ P h + r and the corrected innovation ỹ (`None`: s not positive).
pub(crate) type RowOut = Option<(f64, f64)>;

impl Row<'_> {
    /// Applies the row: b = Pw h, s, ỹ = y − hᵀ δx, k = b / s, δx += k ỹ and
    /// Pw += k wᵀ − b kᵀ with w = s k − b (the Joseph form P − k bᵀ − b kᵀ + s k kᵀ; the
    /// caller symmetrises).
    #[cfg(test)]
    pub(crate) fn apply(self) -> RowOut {
        pulp::Arch::new().dispatch(self)
    }
}

/// The rows `row..row + m` of H (leading dimension `ld`), y and their variances `r`, applied
/// one after the other in one dispatch.
pub(crate) struct Rows<'a> {
    pub pw: &'a mut [f64],
    pub n: usize,
    pub n4: usize,
    pub h: &'a [f64],
    pub ld: usize,
    pub row: usize,
    pub m: usize,
    pub y: &'a [f64],
    pub r: &'a [f64],
    pub dx: &'a mut [f64],
    pub nz_idx: &'a mut [usize],
    pub nz_val: &'a mut [f64],
    pub scratch: &'a mut [f64],
}

impl Rows<'_> {
    /// The block's NIS Σ ỹᵢ² / sᵢ, or `None` when some sᵢ is not positive (Pw and dx then
    /// partly updated).
    pub(crate) fn apply(self, arch: pulp::Arch) -> Option<f64> {
        arch.dispatch(self)
    }
}

impl pulp::WithSimd for Rows<'_> {
    type Output = Option<f64>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Option<f64> {
        let Rows { pw, n, n4, h, ld, row, m, y, r, dx, nz_idx, nz_val, scratch } = self;
        let mut nis = 0.0;
        for i in row..row + m {
            // Non-zeros of hᵀ (row i of H).
            // Branch-free compaction (the pattern changes from row to row).
            let mut nz = 0;
            for j in 0..n {
                let hj = h[j * ld + i];
                nz_idx[nz] = j;
                nz_val[nz] = hj;
                nz += usize::from(hj != 0.0);
            }
            let one = Row {
                pw: &mut *pw,
                n,
                n4,
                idx: &nz_idx[..nz],
                hv: &nz_val[..nz],
                r: r[i - row],
                y: y[i],
                dx: &mut *dx,
                scratch: &mut *scratch,
            };
            let (s, innov) = one.with_simd(_simd)?;
            nis += innov * innov / s;
        }
        Some(nis)
    }
}

impl pulp::WithSimd for Row<'_> {
    type Output = RowOut;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> RowOut {
        // With the features enabled here (x86-v3 at most), four f64 lanes means AVX2 + FMA.
        if S::F64_LANES >= 4 { self.sized::<true>() } else { self.sized::<false>() }
    }
}

impl Row<'_> {
    #[inline(always)]
    fn sized<const FMA: bool>(self) -> RowOut {
        match self.n4 / W {
            1 => row_fixed::<1, FMA>(self),
            2 => row_fixed::<2, FMA>(self),
            3 => row_fixed::<3, FMA>(self),
            4 => row_fixed::<4, FMA>(self),
            _ => row_any::<FMA>(self),
        }
    }
}

/// a b + c, fused when `FMA`.
#[inline(always)]
fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// s and ỹ from b, or `None` when s is not a positive finite number.
#[inline(always)]
fn s_and_innovation(row: &Row<'_>, b_at: impl Fn(usize) -> f64) -> RowOut {
    // Two partial sums each (shorter dependency chains).
    let (mut s, mut s2, mut innov, mut innov2) = (row.r, 0.0, row.y, 0.0);
    let (pairs, last) = row.idx.as_chunks::<2>();
    for (&[j0, j1], &[h0, h1]) in pairs.iter().zip(row.hv.as_chunks::<2>().0) {
        s += h0 * b_at(j0);
        s2 += h1 * b_at(j1);
        innov -= h0 * row.dx[j0];
        innov2 -= h1 * row.dx[j1];
    }
    if let (Some(&j), Some(&hj)) = (last.first(), row.hv.last()) {
        s += hj * b_at(j);
        innov -= hj * row.dx[j];
    }
    let (s, innov) = (s + s2, innov + innov2);
    (s > 0.0 && s.is_finite()).then_some((s, innov))
}

/// The row with columns of `C` groups held in registers.
#[inline(always)]
fn row_fixed<const C: usize, const FMA: bool>(row: Row<'_>) -> RowOut {
    let n = row.n;
    // b = Pw h with two independent accumulators (halves the FMA latency chain).
    let (mut b, mut b2) = ([[0.0; W]; C], [[0.0; W]; C]);
    {
        let cols = row.pw[..row.n4 * n].as_chunks::<W>().0.as_chunks::<C>().0;
        let (pairs, last) = row.idx.as_chunks::<2>();
        let hpairs = row.hv.as_chunks::<2>().0;
        for (&[j0, j1], &[h0, h1]) in pairs.iter().zip(hpairs) {
            let (c0, c1) = (&cols[j0], &cols[j1]);
            for c in 0..C {
                for t in 0..W {
                    b[c][t] = madd::<FMA>(h0, c0[c][t], b[c][t]);
                    b2[c][t] = madd::<FMA>(h1, c1[c][t], b2[c][t]);
                }
            }
        }
        if let (Some(&j), Some(&hj)) = (last.first(), row.hv.last()) {
            let col = &cols[j];
            for c in 0..C {
                for t in 0..W {
                    b[c][t] = madd::<FMA>(hj, col[c][t], b[c][t]);
                }
            }
        }
        for c in 0..C {
            for t in 0..W {
                b[c][t] += b2[c][t];
            }
        }
    }
    let flat: [f64; 4 * W] = std::array::from_fn(|i| if i < W * C { b[i / W][i % W] } else { 0.0 });
    let (s, innov) = s_and_innovation(&row, |j| flat[j])?;
    let inv_s = 1.0 / s;
    let (mut k, mut w) = ([[0.0; W]; C], [[0.0; W]; C]);
    for c in 0..C {
        for t in 0..W {
            k[c][t] = b[c][t] * inv_s;
            w[c][t] = madd::<FMA>(s, k[c][t], -b[c][t]);
        }
    }
    for (i, d) in row.dx[..n].iter_mut().enumerate() {
        *d += k[i / W][i % W] * innov;
    }
    let cols = row.pw[..row.n4 * n].as_chunks_mut::<W>().0.as_chunks_mut::<C>().0;
    for (j, col) in cols.iter_mut().enumerate() {
        let (wj, kj) = (w[j / W][j % W], k[j / W][j % W]);
        for c in 0..C {
            for t in 0..W {
                col[c][t] = madd::<FMA>(k[c][t], wj, madd::<FMA>(-b[c][t], kj, col[c][t]));
            }
        }
    }
    Some((s, innov))
}

/// The row for any n (b, k, w in `scratch`).
#[inline(always)]
fn row_any<const FMA: bool>(row: Row<'_>) -> RowOut {
    let (n, n4) = (row.n, row.n4);
    let Row { pw, idx, hv, scratch, .. } = row;
    let (b, rest) = scratch[..3 * n4].split_at_mut(n4);
    let (k, w) = rest.split_at_mut(n4);
    b.fill(0.0);
    for (&j, &hj) in idx.iter().zip(hv) {
        for (bv, &pv) in b.iter_mut().zip(&pw[j * n4..(j + 1) * n4]) {
            *bv = madd::<FMA>(hj, pv, *bv);
        }
    }
    let probe =
        Row { pw: &mut [], n, n4, idx, hv, r: row.r, y: row.y, dx: row.dx, scratch: &mut [] };
    let (s, innov) = s_and_innovation(&probe, |j| b[j])?;
    let dx = probe.dx;
    let inv_s = 1.0 / s;
    for ((kv, wv), &bv) in k.iter_mut().zip(w.iter_mut()).zip(b.iter()) {
        *kv = bv * inv_s;
        *wv = madd::<FMA>(s, *kv, -bv);
    }
    for (d, &kv) in dx[..n].iter_mut().zip(k.iter()) {
        *d += kv * innov;
    }
    for (j, col) in pw[..n4 * n].chunks_exact_mut(n4).enumerate() {
        let (wj, kj) = (w[j], k[j]);
        for ((p, &ki), &bi) in col.iter_mut().zip(k.iter()).zip(b.iter()) {
            *p = madd::<FMA>(ki, wj, madd::<FMA>(-bi, kj, *p));
        }
    }
    Some((s, innov))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // test: a None is a failure
mod tests {
    use super::*;

    /// Every variant (registers or scratch, fused or not) computes the same row update.
    #[test]
    fn all_kernel_variants_agree() {
        let mut rnd = crate::test_rng::uniform(7);
        for n in [3usize, 4, 7, 11, 16] {
            let n4 = n.next_multiple_of(W);
            // Pw = A Aᵀ + I (padded), a sparse row, a prior δx.
            let a: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
            let mut pw0 = vec![0.0; n4 * n];
            for j in 0..n {
                for i in 0..n {
                    let v: f64 = (0..n).map(|k| a[k * n + i] * a[k * n + j]).sum();
                    pw0[j * n4 + i] = v + f64::from(u8::from(i == j));
                }
            }
            let idx: Vec<usize> = (0..n).filter(|j| j % 3 != 1).collect();
            let hv: Vec<f64> = idx.iter().map(|_| rnd()).collect();
            let dx0: Vec<f64> = (0..n).map(|_| rnd()).collect();
            let run = |variant: usize| {
                let (mut pw, mut dx, mut scratch) = (pw0.clone(), dx0.clone(), vec![0.0; 3 * n4]);
                let row = Row {
                    pw: &mut pw,
                    n,
                    n4,
                    idx: &idx,
                    hv: &hv,
                    r: 0.3,
                    y: 0.7,
                    dx: &mut dx,
                    scratch: &mut scratch,
                };
                let out = match variant {
                    0 => row.sized::<true>(),
                    1 => row.sized::<false>(),
                    2 => row_any::<true>(row),
                    3 => row_any::<false>(row),
                    _ => row.apply(),
                };
                (out.map(|o| [o.0, o.1]), pw, dx)
            };
            let (o0, p0, d0) = run(0);
            let [s, _] = o0.unwrap();
            assert!(s > 0.3);
            for variant in 1..5 {
                let (o, p, d) = run(variant);
                let close =
                    |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
                assert!(close(&o.unwrap(), &o0.unwrap()), "n {n} variant {variant}");
                assert!(close(&p, &p0) && close(&d, &d0), "n {n} variant {variant}");
            }
            // The padding rows stay zero.
            assert!((0..n).all(|j| p0[j * n4 + n..(j + 1) * n4].iter().all(|&v| v == 0.0)));
        }
    }
}
