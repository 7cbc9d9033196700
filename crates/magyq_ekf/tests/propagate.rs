//! Propagation with diagonal rows of F (the small-filter kernel when only the first four rows
//! are general and n ≤ 12, the reference otherwise) equals the dense F P Fᵀ + Q.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_ekf::{BlockKind, Ekf, StateLayout};
use nalgebra::DMatrix;

mod common;

use common::Lcg;

/// An engine over a vector state of `n` with a random positive definite P (returned too).
fn engine_with_random_p(n: usize, rng: &mut Lcg) -> (Ekf, DMatrix<f64>) {
    let layout = StateLayout::new().with_block("v", BlockKind::Vector, n).unwrap();
    let mut e = Ekf::new(layout, 1);
    let l = DMatrix::from_fn(n, n, |_, _| rng.sym());
    let p0 = &l * l.transpose() + DMatrix::identity(n, n) * 0.1;
    for i in 0..n {
        for j in 0..=i {
            e.set_p_entry(i, j, p0[(i, j)]);
        }
    }
    (e, p0)
}

fn check(n: usize, diagonal_rows: &[usize], seed: u64) {
    let mut rng = Lcg(seed);
    let (mut e, p0) = engine_with_random_p(n, &mut rng);
    let f = DMatrix::from_fn(n, n, |i, j| {
        if diagonal_rows.contains(&i) {
            if i == j { 0.9 + 0.1 * rng.sym() } else { 0.0 }
        } else if j + 2 < i {
            0.0 // general rows that do not touch the first columns of later rows
        } else {
            f64::from(u8::from(i == j)) + 0.3 * rng.sym()
        }
    });
    let qh = DMatrix::from_fn(n, n, |_, _| 0.01 * rng.sym());
    let q = &qh * qh.transpose();
    e.predict_with("structured", |_, fw, qw| {
        fw.set_block(0, 0, &f);
        qw.set_block(0, 0, &q);
        Ok(())
    })
    .unwrap();
    let expect = &f * &p0 * f.transpose() + &q;
    let got = DMatrix::from_fn(n, n, |i, j| e.p(i, j));
    assert_eq!(got, got.transpose(), "n = {n}, diagonal rows {diagonal_rows:?}: not symmetric");
    let err = (&got - &expect).abs().max();
    assert!(err < 1e-12 * expect.abs().max(), "n = {n}, rows {diagonal_rows:?}: {err:e}");
}

#[test]
fn structured_propagation_matches_dense() {
    let mut seed = 1;
    for (n, rows) in [
        (11, vec![4, 5, 6, 7, 8, 9, 10]), // MAGYQ-like: identity bias rows, Gauss–Markov rows
        (11, vec![8, 9, 10]),
        (7, vec![0, 3, 6]),          // interleaved
        (6, vec![0, 1, 2, 3, 4, 5]), // all diagonal
        (5, vec![]),                 // dense
        (1, vec![0]),
        (9, vec![2]),
        (8, vec![0, 2, 4, 5, 6, 7]), // general rows 1 and 3 only (the small-filter kernel)
        (3, vec![1]),                // fewer states than one group of four
    ] {
        for _ in 0..5 {
            check(n, &rows, seed);
            seed += 1;
        }
    }
}

#[test]
fn identity_f_keeps_p_plus_q() {
    let layout = StateLayout::new().with_block("v", BlockKind::Vector, 3).unwrap();
    let mut e = Ekf::new(layout, 1);
    e.set_p_diagonal(0, &[1.0, 2.0, 3.0]);
    e.set_p_entry(0, 2, 0.5);
    e.predict_with("id", |_, f, q| {
        f.set_identity_block(0, 0, 3, 1.0);
        q.set_diagonal_block(0, &[0.1, 0.2, 0.3]);
        Ok(())
    })
    .unwrap();
    assert_eq!((e.p(0, 0), e.p(1, 1), e.p(2, 2), e.p(0, 2), e.p(2, 0)), (1.1, 2.2, 3.3, 0.5, 0.5));
    assert_eq!(e.p(0, 1), 0.0);
}

/// F and Q written the way the attitude models write them (a leading block of general rows,
/// then a diagonal run) take the small-filter kernel, which scans only the rows F's writer
/// marked; an asymmetric Q, including entries of the leading rows in later columns, enters
/// as ½(Q + Qᵀ).
#[test]
fn block_written_f_and_asymmetric_q_match_dense() {
    let mut rng = Lcg(77);
    for (n, g) in [(11, 4), (10, 3), (6, 1), (12, 4)] {
        let (mut e, p0) = engine_with_random_p(n, &mut rng);
        let lead = DMatrix::from_fn(g, n - 1, |i, j| f64::from(u8::from(i == j)) + 0.3 * rng.sym());
        let diag: Vec<f64> = (g..n).map(|_| 0.9 + 0.1 * rng.sym()).collect();
        let q_lead = DMatrix::from_fn(g, n, |_, _| 0.01 * rng.sym());
        let q_diag: Vec<f64> = (g..n).map(|_| 0.01 + 0.001 * rng.sym()).collect();
        e.predict_with("blocks", |_, fw, qw| {
            fw.set_block(0, 0, &lead);
            fw.set_diagonal_block(g, &diag);
            qw.set_block(0, 0, &q_lead);
            qw.set_diagonal_block(g, &q_diag);
            Ok(())
        })
        .unwrap();
        let mut f = DMatrix::zeros(n, n);
        f.view_mut((0, 0), (g, n - 1)).copy_from(&lead);
        let mut q = DMatrix::zeros(n, n);
        q.view_mut((0, 0), (g, n)).copy_from(&q_lead);
        for (k, i) in (g..n).enumerate() {
            f[(i, i)] = diag[k];
            q[(i, i)] = q_diag[k];
        }
        let expect = &f * &p0 * f.transpose() + (&q + q.transpose()) * 0.5;
        let got = DMatrix::from_fn(n, n, |i, j| e.p(i, j));
        assert_eq!(got, got.transpose(), "n = {n}, g = {g}: not symmetric");
        let err = (&got - &expect).abs().max();
        assert!(err < 1e-12 * expect.abs().max(), "n = {n}, g = {g}: {err:e}");
    }
}
