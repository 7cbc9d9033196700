//! The variance ceiling (`Ekf::set_variance_ceiling`): the propagation with the ceiling
//! equals the congruence T̃ (F P Fᵀ + Q) T̃ᵀ computed densely, bounds the block's eigenvalues,
//! keeps the directions below the bound, and changes nothing (bit for bit) when the block
//! stays below it; a near-singular amplification (an Euler gimbal lock) stays positive definite.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_ekf::{BlockKind, Ekf, StateLayout};
use nalgebra::{DMatrix, Matrix3, SymmetricEigen};

mod common;

use common::Lcg;

/// Engine over [a (3, the capped block) at `offset`, others], P = p0.
fn engine(n: usize, offset: usize, p0: &DMatrix<f64>) -> Ekf {
    let mut layout = StateLayout::new();
    if offset > 0 {
        layout = layout.with_block("lead", BlockKind::Vector, offset).unwrap();
    }
    layout = layout.with_block("attitude", BlockKind::Vector, 3).unwrap();
    if n > offset + 3 {
        layout = layout.with_block("rest", BlockKind::Vector, n - offset - 3).unwrap();
    }
    let mut e = Ekf::new(layout, 3);
    for i in 0..n {
        for j in 0..=i {
            e.set_p_entry(i, j, p0[(i, j)]);
        }
    }
    e
}

fn p_of(e: &Ekf, n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| e.p(i, j))
}

fn predict(e: &mut Ekf, f: &DMatrix<f64>, q: &DMatrix<f64>) {
    e.predict_with("dense", |_, fw, qw| {
        fw.set_block(0, 0, f);
        qw.set_block(0, 0, q);
        Ok(())
    })
    .unwrap();
}

/// T̃ for the block of `b = (F P Fᵀ + Q)` at `offset` under ceiling `c`.
fn congruence(b_full: &DMatrix<f64>, offset: usize, c: f64) -> DMatrix<f64> {
    let n = b_full.nrows();
    let b = Matrix3::from_fn(|i, j| b_full[(offset + i, offset + j)]);
    let eig = SymmetricEigen::new(b);
    let s = eig.eigenvalues.map(|l| if l > c { (c / l).sqrt() } else { 1.0 });
    let t = eig.eigenvectors * Matrix3::from_diagonal(&s) * eig.eigenvectors.transpose();
    let mut tt = DMatrix::identity(n, n);
    for i in 0..3 {
        for j in 0..3 {
            tt[(offset + i, offset + j)] = t[(i, j)];
        }
    }
    tt
}

#[test]
fn the_ceiling_is_the_congruence_of_the_propagated_covariance() {
    for (n, offset, seed) in [(6, 0, 1u64), (9, 3, 2), (15, 0, 3), (12, 4, 4)] {
        let mut rng = Lcg(seed);
        let p0 = rng.spd(n);
        let mut f = DMatrix::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) + 0.2 * rng.sym());
        // an amplification of the block's second axis, as at an Euler-angle gimbal lock
        for r in 0..3 {
            f[(offset + r, offset + 1)] += 40.0 * (1.0 + r as f64);
        }
        let q = rng.spd(n) * 1e-3;
        let c = 2.0;
        let mut e = engine(n, offset, &p0);
        assert!(e.set_variance_ceiling(offset, c));
        predict(&mut e, &f, &q);
        let free = &f * &p0 * f.transpose() + &q;
        let t = congruence(&free, offset, c);
        let want = &t * &free * t.transpose();
        let got = p_of(&e, n);
        let err = (&got - &want).abs().max() / want.abs().max();
        assert!(err < 1e-12, "n {n} offset {offset}: relative error {err:e}");
        assert_eq!(e.variance_capped(), 1);
        let block = Matrix3::from_fn(|i, j| got[(offset + i, offset + j)]);
        let top = SymmetricEigen::new(block).eigenvalues.max();
        assert!(top <= c * (1.0 + 1e-9), "block eigenvalue {top} above the ceiling {c}");
        // the blocks away from the capped one are the free propagation's
        for i in (0..n).filter(|i| !(offset..offset + 3).contains(i)) {
            for j in (0..n).filter(|j| !(offset..offset + 3).contains(j)) {
                assert!((got[(i, j)] - free[(i, j)]).abs() <= 1e-12 * free.abs().max());
            }
        }
        assert!(got.clone().cholesky().is_some(), "P not positive definite");
    }
}

#[test]
fn below_the_ceiling_nothing_changes_bit_for_bit() {
    let n = 9;
    let mut rng = Lcg(7);
    let p0 = rng.spd(n) * 0.1;
    let f = DMatrix::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) + 0.05 * rng.sym());
    let q = rng.spd(n) * 1e-4;
    let (mut capped, mut free) = (engine(n, 0, &p0), engine(n, 0, &p0));
    assert!(capped.set_variance_ceiling(0, 1e4));
    for _ in 0..20 {
        predict(&mut capped, &f, &q);
        predict(&mut free, &f, &q);
    }
    assert_eq!(capped.variance_capped(), 0);
    for i in 0..n {
        for j in 0..n {
            assert_eq!(capped.p(i, j).to_bits(), free.p(i, j).to_bits(), "P[{i},{j}]");
        }
    }
}

/// A gimbal-lock-like amplification of 10⁵ per step for 2000 steps: without the ceiling P's
/// condition number passes 1/ε; with it P stays positive definite and the well-known
/// combination keeps its small variance.
#[test]
fn a_repeated_huge_amplification_stays_positive_definite() {
    let n = 6;
    let p0 = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
        1e-4, 1e-4, 1e-4, 1e-6, 1e-6, 1e-6,
    ]));
    let mut f = DMatrix::identity(n, n);
    // roll and yaw both move with pitch, by the same gain: roll − yaw is untouched
    f[(0, 1)] = 1e5;
    f[(2, 1)] = 1e5;
    f[(0, 3)] = -0.01;
    f[(2, 3)] = -0.01;
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
        1e-8, 1e-8, 1e-8, 1e-12, 1e-12, 1e-12,
    ]));
    let mut e = engine(n, 0, &p0);
    let c = 1e4;
    assert!(e.set_variance_ceiling(0, c));
    for step in 0..2000 {
        predict(&mut e, &f, &q);
        let p = p_of(&e, n);
        assert!(p.clone().cholesky().is_some(), "step {step}: P not positive definite");
        assert!((0..3).all(|i| p[(i, i)] <= c * (1.0 + 1e-9)), "step {step}: {p}");
    }
    // var(roll − yaw) = P00 + P22 − 2 P02: only the noise and the bias coupling's share, not 10⁴
    let p = p_of(&e, n);
    let diff = p[(0, 0)] + p[(2, 2)] - 2.0 * p[(0, 2)];
    assert!(diff < 1e-2, "roll − yaw variance {diff:e}");
    assert!(e.variance_capped() > 0);
    // the same steps without the ceiling: P's factorisation fails (or P stops being finite)
    let mut free = engine(n, 0, &p0);
    let lost = (0..2000).any(|_| {
        let ok = free
            .predict_with("dense", |_, fw, qw| {
                fw.set_block(0, 0, &f);
                qw.set_block(0, 0, &q);
                Ok(())
            })
            .is_ok();
        !ok || p_of(&free, n).cholesky().is_none()
    });
    assert!(lost, "without the ceiling P stayed positive definite: the test shows nothing");
}

#[test]
fn a_ceiling_outside_the_state_or_not_positive_is_refused() {
    let p0 = DMatrix::identity(6, 6);
    let mut e = engine(6, 0, &p0);
    assert!(!e.set_variance_ceiling(4, 1.0));
    assert!(!e.set_variance_ceiling(0, 0.0));
    assert!(!e.set_variance_ceiling(0, f64::NAN));
    assert!(!e.set_variance_ceiling(0, f64::INFINITY));
}
