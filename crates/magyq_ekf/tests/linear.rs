//! Engine against closed-form linear Kalman filter answers.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_ekf::{BlockKind, Ekf, StateLayout, UpdateOutcome};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

fn cv_layout() -> StateLayout {
    StateLayout::new()
        .with_block("pos", BlockKind::Vector, 1)
        .and_then(|l| l.with_block("vel", BlockKind::Vector, 1))
        .unwrap()
}

fn assert_close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol * (1.0 + b.abs()), "{a} vs {b}");
}

/// Constant-velocity model: one predict + one position update, against the textbook formulas.
#[test]
fn constant_velocity_matches_textbook() {
    let dt: f64 = 0.1;
    let qc = 0.3;
    let f = Matrix2::new(1.0, dt, 0.0, 1.0);
    let q = Matrix2::new(dt.powi(3) / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * qc;
    let x0 = Vector2::new(1.0, -0.5);
    let p0 = Matrix2::new(2.0, 0.3, 0.3, 1.0);
    let (z, r) = (1.7, 0.25);

    let mut ekf = Ekf::new(cv_layout(), 3);
    ekf.x_mut().copy_from_slice(x0.as_slice());
    ekf.set_p_diagonal(0, &[2.0, 1.0]);
    ekf.set_p_entry(0, 1, 0.3);
    ekf.predict_with("cv", |x, fw, qw| {
        let xn = f * Vector2::new(x[0], x[1]);
        x.copy_from_slice(xn.as_slice());
        fw.set_block(0, 0, &f);
        qw.set_block(0, 0, &q);
        Ok(())
    })
    .unwrap();
    let rep = ekf
        .update_with("pos", 1, None, |x, y, h, rw| {
            y[0] = z - x[0];
            h.set(0, 0, 1.0);
            rw.set(0, 0, r);
            Ok(true)
        })
        .unwrap();
    assert_eq!(rep.outcome, UpdateOutcome::Applied);

    // Textbook.
    let xm = f * x0;
    let pm = f * p0 * f.transpose() + q;
    let hm = nalgebra::RowVector2::new(1.0, 0.0);
    let s = (hm * pm * hm.transpose())[(0, 0)] + r;
    let k = pm * hm.transpose() / s;
    let innov = z - xm[0];
    let xp = xm + k * innov;
    let ikh = Matrix2::identity() - k * hm;
    let p_simple = ikh * pm;
    let p_joseph = ikh * pm * ikh.transpose() + k * r * k.transpose();
    assert!((p_simple - p_joseph).norm() < 1e-12);
    assert_close(rep.nis, innov * innov / s, 1e-12);
    for i in 0..2 {
        assert_close(ekf.x()[i], xp[i], 1e-12);
        for j in 0..2 {
            assert_close(ekf.p(i, j), p_joseph[(i, j)], 1e-12);
        }
    }
}

/// A 2-row update (m < max_meas_dim) with correlated R against the textbook formulas.
#[test]
fn two_row_update_matches_textbook() {
    let p0 = Matrix2::new(1.5, -0.2, -0.2, 0.8);
    let hm = Matrix2::new(1.0, 0.5, -0.3, 2.0);
    let r = Matrix2::new(0.4, 0.1, 0.1, 0.3);
    let y = Vector2::new(0.7, -1.1);
    let mut ekf = Ekf::new(cv_layout(), 4);
    ekf.set_p_diagonal(0, &[1.5, 0.8]);
    ekf.set_p_entry(1, 0, -0.2);
    let rep = ekf
        .update_with("two", 2, Some(100.0), |_, yy, h, rw| {
            yy.copy_from_slice(y.as_slice());
            h.set_block(0, 0, &hm);
            rw.set_block(0, 0, &r);
            Ok(true)
        })
        .unwrap();
    let s = hm * p0 * hm.transpose() + r;
    let si = s.try_inverse().unwrap();
    let k = p0 * hm.transpose() * si;
    let pp = (Matrix2::identity() - k * hm) * p0;
    let xp = k * y;
    assert_close(rep.nis, (y.transpose() * si * y)[(0, 0)], 1e-12);
    for i in 0..2 {
        assert_close(ekf.x()[i], xp[i], 1e-12);
        for j in 0..2 {
            assert_close(ekf.p(i, j), pp[(i, j)], 1e-12);
        }
    }
}

/// A static scalar from N measurements: the posterior is the precision-weighted mean.
#[test]
fn static_scalar_converges_to_weighted_mean() {
    let layout = StateLayout::new().with_block("c", BlockKind::Vector, 1).unwrap();
    let mut ekf = Ekf::new(layout, 1);
    let (x0, p0, sigma2) = (0.0, 100.0, 0.04);
    ekf.set_p_diagonal(0, &[p0]);
    let zs: Vec<f64> = (0..200).map(|k| 3.0 + 0.2 * ((k as f64) * 1.3).sin()).collect();
    for &z in &zs {
        ekf.predict_with("static", |_, f, _| {
            f.set_identity_block(0, 0, 1, 1.0);
            Ok(())
        })
        .unwrap();
        ekf.update_with("z", 1, None, |x, y, h, r| {
            y[0] = z - x[0];
            h.set(0, 0, 1.0);
            r.set(0, 0, sigma2);
            Ok(true)
        })
        .unwrap();
    }
    let n = zs.len() as f64;
    let p_n = 1.0 / (1.0 / p0 + n / sigma2);
    let x_n = p_n * (x0 / p0 + zs.iter().sum::<f64>() / sigma2);
    assert_close(ekf.p(0, 0), p_n, 1e-9);
    assert_close(ekf.x()[0], x_n, 1e-9);
    assert!((ekf.p(0, 0) - sigma2 / n).abs() < 1e-6);
}

/// The engine's predict equals F P Fᵀ + Q for a dense 4 × 4 case (matrices written by add_block etc.).
#[test]
fn predict_dense_matches_nalgebra() {
    let layout = StateLayout::new().with_block("v", BlockKind::Vector, 4).unwrap();
    let mut ekf = Ekf::new(layout, 1);
    let f = DMatrix::from_fn(4, 4, |i, j| {
        0.1 * (i as f64) - 0.05 * (j as f64) + if i == j { 1.0 } else { 0.0 }
    });
    let q = DMatrix::from_diagonal(&DVector::from_vec(vec![0.1, 0.2, 0.3, 0.4]));
    let p0 = DMatrix::from_fn(4, 4, |i, j| if i == j { 2.0 } else { 0.1 });
    for i in 0..4 {
        for j in 0..4 {
            ekf.set_p_entry(i, j, p0[(i, j)]);
        }
    }
    ekf.predict_with("dense", |_, fw, qw| {
        fw.set_identity_block(0, 0, 4, 1.0);
        let off = &f - DMatrix::<f64>::identity(4, 4);
        fw.add_block(0, 0, &off);
        qw.set_diagonal_block(0, &[0.1, 0.2]);
        qw.set_diagonal_block(2, &[0.3]);
        qw.add(3, 3, 0.4);
        assert_eq!((fw.nrows(), fw.ncols()), (4, 4));
        assert_eq!(qw.get(2, 2), 0.3);
        Ok(())
    })
    .unwrap();
    let expect = &f * &p0 * f.transpose() + q;
    let mut diag = [0.0; 4];
    ekf.p_diagonal_into(&mut diag);
    for i in 0..4 {
        assert_close(diag[i], expect[(i, i)], 1e-12);
        for j in 0..4 {
            assert_close(ekf.p(i, j), expect[(i, j)], 1e-12);
        }
    }
}

/// Random P at n = 7, m = 3 (the block kernel), with dense H and correlated R and with sparse
/// H and diagonal R: the engine equals the product-form Joseph update, its NIS is
/// yᵀ S⁻¹ y, and P stays exactly symmetric.
#[test]
fn dense_update_matches_product_form_joseph() {
    dense_or_sparse_update_matches_product_form_joseph(7, false);
}

#[test]
fn sparse_update_with_diagonal_r_matches_product_form_joseph() {
    dense_or_sparse_update_matches_product_form_joseph(7, true);
}

/// n > 12: the reference path (`reference.rs`).
#[test]
fn large_state_update_matches_product_form_joseph() {
    dense_or_sparse_update_matches_product_form_joseph(19, false);
    dense_or_sparse_update_matches_product_form_joseph(19, true);
}

fn dense_or_sparse_update_matches_product_form_joseph(n: usize, sparse: bool) {
    let m = 3;
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    };
    for _trial in 0..20 {
        let l = DMatrix::from_fn(n, n, |_, _| rnd());
        let p0 = &l * l.transpose() + DMatrix::identity(n, n) * 0.1;
        let mut h = DMatrix::from_fn(m, n, |_, _| rnd());
        let lr = DMatrix::from_fn(m, m, |_, _| rnd());
        let mut r = &lr * lr.transpose() + DMatrix::identity(m, m) * 0.05;
        if sparse {
            // Rows touching 2–4 of the 7 columns, as the attitude updates do.
            for i in 0..m {
                for j in 0..n {
                    if (i + 2 * j) % 5 < 2 + i {
                        h[(i, j)] = 0.0;
                    }
                }
            }
            r = DMatrix::from_diagonal(&r.diagonal());
        }
        let y = DVector::from_fn(m, |_, _| rnd());
        let layout = StateLayout::new().with_block("v", BlockKind::Vector, n).unwrap();
        let mut ekf = Ekf::new(layout, 4);
        for i in 0..n {
            for j in 0..=i {
                ekf.set_p_entry(i, j, p0[(i, j)]);
            }
        }
        let rep = ekf
            .update_with("dense", m, None, |_, yy, hw, rw| {
                yy.copy_from_slice(y.as_slice());
                hw.set_block(0, 0, &h);
                rw.set_block(0, 0, &r);
                Ok(true)
            })
            .unwrap();
        let s = &h * &p0 * h.transpose() + &r;
        let si = s.clone().try_inverse().unwrap();
        let k = &p0 * h.transpose() * &si;
        let ikh = DMatrix::identity(n, n) - &k * &h;
        let joseph = &ikh * &p0 * ikh.transpose() + &k * &r * k.transpose();
        let dx = &k * &y;
        assert_close(rep.nis, (y.transpose() * &si * &y)[(0, 0)], 1e-10);
        for i in 0..n {
            for j in 0..n {
                assert_eq!(ekf.p(i, j), ekf.p(j, i), "P not exactly symmetric");
            }
        }
        for i in 0..n {
            assert_close(ekf.x()[i], dx[i], 1e-10);
            for j in 0..n {
                assert_close(ekf.p(i, j), joseph[(i, j)], 1e-10);
            }
        }
    }
}
