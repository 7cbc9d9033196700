//! The textbook EKF on faer, step by step as GTSAM's `gtsam/navigation/ManifoldEKF.h` writes
//! it: predict P ← F P Fᵀ + Q; update with the innovation ỹ, S = H P Hᵀ + R, the gain
//! K = P Hᵀ S⁻¹, the correction δx = K ỹ and the Joseph form
//! P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ (positive semi-definite for any K, so insensitive to
//! rounding in K; math §10.2). The retraction x ⊕ δx is in `retract.rs`.
//!
//! Every propagation and update outside the two fast kernels (`kernels/`) runs here, and the
//! kernels' tests check them against it. The Joseph products are associated so that none is
//! n × n × n: (I − K H) P = P − K (H P) and A (I − K H)ᵀ = A − (A Hᵀ) Kᵀ. The engine
//! symmetrises P after each step. No allocation: the scratch is an [`UpdateScratch`].

use std::mem::MaybeUninit;

use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::llt::{factor, solve};
use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef};

use crate::SEQ;
use crate::dense::{symmetrize, view, view_ld, view_mut, view_mut_ld};
use crate::update::BlockOut;

/// P_next ← F P Fᵀ + Q, then ½(P_next + P_nextᵀ); returns whether P_next is finite. F, P, Q
/// and P_next are n × n with leading dimension `ld` (P_next's padding is Q's); `fp` holds F P.
pub(crate) fn predict(
    n: usize,
    ld: usize,
    [f, p, q]: [&[f64]; 3],
    fp: &mut [f64],
    p_next: &mut [f64],
) -> bool {
    let (f, p) = (view_ld(f, n, n, ld), view_ld(p, n, n, ld));
    // F P
    matmul(view_mut(fp, n, n), Accum::Replace, f, p, 1.0, SEQ);
    // (F P) Fᵀ + Q
    p_next.copy_from_slice(q);
    matmul(view_mut_ld(p_next, n, n, ld), Accum::Add, view(fp, n, n), f.transpose(), 1.0, SEQ);
    symmetrize(p_next, n, ld)
}

/// One block of measurement rows: the innovation y (m × 1), H (m × n) and R (m × m).
pub(crate) struct Measurement<'a> {
    pub y: MatRef<'a, f64>,
    pub h: MatRef<'a, f64>,
    pub r: MatRef<'a, f64>,
}

/// The Joseph update of P (n × n) and δx (n × 1, holding the corrections of the blocks of the
/// same update applied before), gated on the NIS ỹᵀ S⁻¹ ỹ. Unless the outcome is `Applied`,
/// P and δx are unchanged.
pub(crate) fn update(
    mut p: MatMut<'_, f64>,
    mut dx: MatMut<'_, f64>,
    Measurement { y, h, r }: Measurement<'_>,
    gate: Option<f64>,
    ws: &mut UpdateScratch,
) -> BlockOut {
    let (m, n) = h.shape();
    let mut buf = &mut ws.f64s[..];
    let [mut s, mut innovation, mut z] =
        [(m, m), (m, 1), (m, 1)].map(|(r, c)| take(&mut buf, r, c));
    let [mut pht, mut a_ht, mut kr] = [(); 3].map(|()| take(&mut buf, n, m));
    let [mut kt, mut hp] = [(); 2].map(|()| take(&mut buf, m, n));
    let stack = MemStack::new_any(&mut ws.stack);

    // S = H P Hᵀ + R, averaged with Sᵀ (a non-finite entry anywhere reaches the lower
    // triangle), factored S = L Lᵀ: S must be positive definite.
    matmul(pht.rb_mut(), Accum::Replace, p.rb(), h.transpose(), 1.0, SEQ);
    s.copy_from(r);
    matmul(s.rb_mut(), Accum::Add, h, pht.rb(), 1.0, SEQ);
    for j in 0..m {
        for i in j + 1..m {
            s[(i, j)] = 0.5 * (s[(i, j)] + s[(j, i)]);
        }
    }
    if factor::cholesky_in_place(s.rb_mut(), Default::default(), SEQ, stack, Default::default())
        .is_err()
    {
        return BlockOut::NotPositiveDefinite;
    }
    let l = s.rb();
    // ỹ = y − H δx
    innovation.copy_from(y);
    matmul(innovation.rb_mut(), Accum::Add, h, dx.rb(), -1.0, SEQ);
    if !(0..m).all(|i| innovation[(i, 0)].is_finite()) {
        return BlockOut::NonFinite;
    }
    // NIS = ỹᵀ S⁻¹ ỹ
    z.copy_from(innovation.rb());
    solve::solve_in_place(l, z.rb_mut(), SEQ, stack);
    let nis: f64 = (0..m).map(|i| innovation[(i, 0)] * z[(i, 0)]).sum();
    if nis.is_nan() {
        return BlockOut::NonFinite;
    }
    if gate.is_some_and(|g| nis > g) {
        return BlockOut::Gated(nis);
    }
    // K = P Hᵀ S⁻¹, formed as Kᵀ = S⁻¹ (P Hᵀ)ᵀ
    kt.copy_from(pht.rb().transpose());
    solve::solve_in_place(l, kt.rb_mut(), SEQ, stack);
    let k = kt.rb().transpose();
    // δx ← δx + K ỹ
    matmul(dx.rb_mut(), Accum::Add, k, innovation.rb(), 1.0, SEQ);
    // A = (I − K H) P = P − K (H P)
    matmul(hp.rb_mut(), Accum::Replace, h, p.rb(), 1.0, SEQ);
    matmul(p.rb_mut(), Accum::Add, k, hp.rb(), -1.0, SEQ);
    // A (I − K H)ᵀ = A − (A Hᵀ) Kᵀ
    matmul(a_ht.rb_mut(), Accum::Replace, p.rb(), h.transpose(), 1.0, SEQ);
    matmul(p.rb_mut(), Accum::Add, a_ht.rb(), kt.rb(), -1.0, SEQ);
    // P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ
    matmul(kr.rb_mut(), Accum::Replace, k, r, 1.0, SEQ);
    matmul(p, Accum::Add, kr.rb(), kt.rb(), 1.0, SEQ);
    BlockOut::Applied(nis)
}

/// The scratch of [`update`] for blocks of up to `m` rows in a state of `n`.
#[derive(Debug)]
pub(crate) struct UpdateScratch {
    /// S, ỹ, S⁻¹ ỹ (m² + 2m); P Hᵀ, A Hᵀ, K R (3 n m); Kᵀ, H P (2 m n).
    f64s: Vec<f64>,
    /// faer's Cholesky scratch.
    stack: Vec<MaybeUninit<f64>>,
}

impl UpdateScratch {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        let (f64s, stack) = Self::lens(n, m);
        Self { f64s: vec![0.0; f64s], stack: vec![MaybeUninit::uninit(); stack] }
    }

    /// The f64 values it holds (products and faer's scratch).
    pub(crate) fn len(n: usize, m: usize) -> usize {
        let (f64s, stack) = Self::lens(n, m);
        f64s + stack
    }

    fn lens(n: usize, m: usize) -> (usize, usize) {
        let chol = factor::cholesky_in_place_scratch::<f64>(m, SEQ, Default::default());
        (m * m + 2 * m + 5 * n * m, chol.unaligned_bytes_required().div_ceil(size_of::<f64>()))
    }
}

/// The next r × c of `buf` as a matrix (column-major, no padding).
fn take<'a>(buf: &mut &'a mut [f64], r: usize, c: usize) -> MatMut<'a, f64> {
    let (head, tail) = std::mem::take(buf).split_at_mut(r * c);
    *buf = tail;
    view_mut(head, r, c)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // test: a failed factorisation is a failure
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;

    /// `a` in a buffer with leading dimension `ld` (zero padding).
    fn padded(a: &DMatrix<f64>, ld: usize) -> Vec<f64> {
        let mut v = vec![0.0; ld * a.ncols()];
        for (j, col) in a.column_iter().enumerate() {
            v[j * ld..j * ld + a.nrows()].copy_from_slice(col.as_slice());
        }
        v
    }

    /// The n × n matrix of a padded buffer.
    fn unpadded(v: &[f64], n: usize, ld: usize) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, j| v[j * ld + i])
    }

    /// On random sizes (n up to 70, m up to 7, with m > n too): the predict equals
    /// F P Fᵀ + ½(Q + Qᵀ), exactly symmetric; the update equals nalgebra's literal
    /// K = P Hᵀ S⁻¹, δx + K (y − H δx), NIS and (I − K H) P (I − K H)ᵀ + K R Kᵀ, and its
    /// symmetrised P is positive definite, also for a measurement far more precise than P
    /// (R = 10⁻¹⁰ I, m ≤ n so that S stays well conditioned), where the Joseph form matters;
    /// a gate below the NIS changes nothing.
    #[test]
    fn predict_and_update_match_the_formulas_on_random_sizes() {
        let mut rnd = crate::test_rng::uniform(23);
        let sizes: [(usize, usize); 9] =
            [(1, 1), (2, 3), (5, 4), (12, 2), (13, 1), (13, 6), (17, 3), (30, 7), (70, 5)];
        for (n, m) in sizes {
            for tiny_r in [false, true].into_iter().filter(|&t| !t || m <= n) {
                let what = format!("n {n} m {m} tiny R {tiny_r}");
                let ld = n.next_multiple_of(4);
                let mut mat = |r, c, s: f64| DMatrix::from_fn(r, c, |_, _| s * rnd());
                let a = mat(n, n, 1.0);
                let p0 = &a * a.transpose() + DMatrix::identity(n, n);
                let f = DMatrix::identity(n, n) + mat(n, n, 0.1);
                let q = mat(n, n, 0.01);
                let h = mat(m, n, 1.0);
                let l = mat(m, m, 1.0);
                let r = if tiny_r {
                    DMatrix::identity(m, m) * 1e-10
                } else {
                    &l * l.transpose() + DMatrix::identity(m, m) * 0.1
                };
                let (y, dx0) = (mat(m, 1, 1.0), mat(n, 1, 0.1));

                let (mut fp, mut pn) = (vec![0.0; n * n], vec![0.0; ld * n]);
                let bufs = [&padded(&f, ld)[..], &padded(&p0, ld)[..], &padded(&q, ld)[..]];
                assert!(predict(n, ld, bufs, &mut fp, &mut pn), "{what}");
                let got = unpadded(&pn, n, ld);
                let want = &f * &p0 * f.transpose() + (&q + q.transpose()) * 0.5;
                assert_eq!(got, got.transpose(), "{what}: predict not symmetric");
                assert!((&got - &want).amax() < 1e-12 * want.amax(), "{what}: predict");

                let s = &h * &p0 * h.transpose() + &r;
                let s_inv = s.clone().try_inverse().unwrap();
                let k = &p0 * h.transpose() * &s_inv;
                let innovation = &y - &h * &dx0;
                let nis_want = (innovation.transpose() * &s_inv * &innovation)[(0, 0)];
                let ikh = DMatrix::identity(n, n) - &k * &h;
                let p_want = &ikh * &p0 * ikh.transpose() + &k * &r * k.transpose();
                let dx_want = &dx0 + &k * &innovation;

                let run = |gate| {
                    let (mut pw, mut dx) = (padded(&p0, ld), dx0.as_slice().to_vec());
                    let rows = Measurement {
                        y: view(y.as_slice(), m, 1),
                        h: view(h.as_slice(), m, n),
                        r: view(r.as_slice(), m, m),
                    };
                    let p = view_mut_ld(&mut pw, n, n, ld);
                    let out = update(
                        p,
                        view_mut(&mut dx, n, 1),
                        rows,
                        gate,
                        &mut UpdateScratch::new(n, m),
                    );
                    (out, pw, dx)
                };
                let (out, mut pw, dx) = run(None);
                let BlockOut::Applied(nis) = out else { panic!("{what}: {out:?}") };
                assert!((nis - nis_want).abs() < 1e-9 * (1.0 + nis_want), "{what}: NIS");
                let scale = p0.amax();
                let dx = DVector::from_vec(dx);
                assert!((&dx - &dx_want).amax() < 1e-9 * (1.0 + dx_want.amax()), "{what}: dx");
                assert!(symmetrize(&mut pw, n, ld), "{what}");
                let got = unpadded(&pw, n, ld);
                assert!((&got - &p_want).amax() < 1e-11 * scale, "{what}: P");
                assert!(pw.chunks(ld).all(|c| c[n..].iter().all(|&v| v == 0.0)), "{what}: padding");
                let smallest = got.clone().symmetric_eigenvalues().min();
                assert!(smallest > -1e-12 * scale, "{what}: P not PSD ({smallest:e})");
                if !tiny_r {
                    assert!(got.cholesky().is_some(), "{what}: P not PD");
                }
                let (out, pw, dx) = run(Some(0.5 * nis_want));
                assert!(matches!(out, BlockOut::Gated(_)), "{what}: {out:?}");
                assert!(pw == padded(&p0, ld) && dx == dx0.as_slice(), "{what}: gated");
            }
        }
    }
}
