//! The engine on random sizes against the textbook linear Kalman filter (nalgebra): states of
//! 1 to 70 and blocks of 1 to 7 rows, with F dense, general in its first four rows only, or
//! general in scattered rows, so that both fast kernels and the reference path are taken.
//! x, P and the NIS agree to 1e-9 over a run of cycles; P is exactly symmetric and positive
//! definite after every step.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_ekf::{BlockKind, Ekf, StateLayout, UpdateOutcome};
use nalgebra::{DMatrix, DVector};

mod common;

use common::Lcg;

/// Which rows of F are general (the others diagonal).
#[derive(Clone, Copy, Debug)]
enum Structure {
    Dense,
    FirstFour,
    Scattered,
}

fn transition(rng: &mut Lcg, n: usize, structure: Structure) -> DMatrix<f64> {
    let general = |i: usize| match structure {
        Structure::Dense => true,
        Structure::FirstFour => i < 4,
        Structure::Scattered => i % 3 == 1,
    };
    DMatrix::from_fn(n, n, |i, j| {
        let d = if i == j { 0.95 } else { 0.0 };
        if general(i) { d + 0.05 * rng.sym() } else { d }
    })
}

fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, what: &str) {
    let err = (a - b).amax();
    assert!(err < 1e-9 * (1.0 + b.amax()), "{what}: {err:e}");
}

#[test]
fn engine_equals_the_textbook_filter_on_random_sizes() {
    let mut rng = Lcg(0x5eed_5123);
    let sizes: [(usize, usize); 10] =
        [(1, 1), (3, 2), (4, 3), (6, 4), (11, 3), (12, 5), (13, 3), (16, 1), (23, 7), (70, 3)];
    for (n, m) in sizes {
        for structure in [Structure::Dense, Structure::FirstFour, Structure::Scattered] {
            let what = format!("n {n} m {m} {structure:?}");
            let layout = StateLayout::new().with_block("v", BlockKind::Vector, n).unwrap();
            let mut e = Ekf::new(layout, m);
            let mut p = rng.spd(n);
            let mut x = DVector::from_fn(n, |_, _| rng.sym());
            e.x_mut().copy_from_slice(x.as_slice());
            for j in 0..n {
                for i in j..n {
                    e.set_p_entry(i, j, p[(i, j)]);
                }
            }
            for cycle in 0..8 {
                let f = transition(&mut rng, n, structure);
                let q = rng.spd(n) * 1e-3;
                e.predict_with("linear", |xe, fw, qw| {
                    let xn = &f * DVector::from_column_slice(xe);
                    xe.copy_from_slice(xn.as_slice());
                    fw.set_block(0, 0, &f);
                    qw.set_block(0, 0, &q);
                    Ok(())
                })
                .unwrap();
                x = &f * &x;
                p = &f * &p * f.transpose() + &q;

                let h = rng.mat(m, n);
                let r = rng.spd(m);
                let z = DVector::from_fn(m, |_, _| rng.sym());
                let rep = e
                    .update_with("linear", m, None, |xe, y, hw, rw| {
                        let yv = &z - &h * DVector::from_column_slice(xe);
                        y.copy_from_slice(yv.as_slice());
                        hw.set_block(0, 0, &h);
                        rw.set_block(0, 0, &r);
                        Ok(true)
                    })
                    .unwrap();
                assert_eq!(rep.outcome, UpdateOutcome::Applied, "{what}");
                let s = &h * &p * h.transpose() + &r;
                let s_inv = s.try_inverse().unwrap();
                let k = &p * h.transpose() * &s_inv;
                let innovation = &z - &h * &x;
                let nis = (innovation.transpose() * &s_inv * &innovation)[(0, 0)];
                x += &k * &innovation;
                let ikh = DMatrix::identity(n, n) - &k * &h;
                p = &ikh * &p * ikh.transpose() + &k * &r * k.transpose();
                p = (&p + p.transpose()) * 0.5;

                let what = format!("{what} cycle {cycle}");
                assert!((rep.nis - nis).abs() < 1e-9 * (1.0 + nis), "{what}: NIS");
                let pe = DMatrix::from_fn(n, n, |i, j| e.p(i, j));
                assert_eq!(pe, pe.transpose(), "{what}: P not symmetric");
                assert!(pe.clone().cholesky().is_some(), "{what}: P not positive definite");
                close(&pe, &p, &format!("{what}: P"));
                let xe = DMatrix::from_column_slice(n, 1, e.x());
                close(&xe, &DMatrix::from_column_slice(n, 1, x.as_slice()), &format!("{what}: x"));
            }
        }
    }
}
