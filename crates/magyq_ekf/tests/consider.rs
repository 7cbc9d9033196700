//! Schmidt–Kalman consider states (`MeasurementModel::consider_mask`): the engine's update
//! against the dense Joseph form with the consider rows of the gain set to zero, for the
//! block kernel (m ≤ 3), the reference path (m = 4, non-diagonal R) and a 14-state
//! layout; refused by stacked updates. A consider direction (`consider_direction`) against the
//! Joseph form with the gain K̃ = (I − Π) K, Π the projection onto the consider subspace. A
//! partial update (`consider_gain` β) against the Joseph form with the consider rows of the gain
//! scaled by β, with and without a direction.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_ekf::{
    BlockKind, Ekf, MatWriter, MeasurementModel, ModelError, StateLayout, UpdateReport,
};
use nalgebra::{DMatrix, DVector};

mod common;

use common::Lcg;

/// z = H x + v with a consider mask and an optional consider direction.
struct Linear {
    h: DMatrix<f64>,
    r: DMatrix<f64>,
    z: DVector<f64>,
    mask: u64,
    direction: Option<DVector<f64>>,
    gain: f64,
}

impl MeasurementModel<()> for Linear {
    fn name(&self) -> &str {
        "linear"
    }
    fn dim(&self) -> usize {
        self.h.nrows()
    }
    fn consider_mask(&self) -> u64 {
        self.mask
    }
    fn consider_gain(&self) -> f64 {
        self.gain
    }
    fn has_consider_direction(&self) -> bool {
        self.direction.is_some()
    }
    fn consider_direction(&self, _: &[f64], u: &mut [f64]) -> bool {
        let Some(d) = &self.direction else { return false };
        u.copy_from_slice(d.as_slice());
        true
    }
    fn measure(
        &mut self,
        _: &(),
        x: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        let hx = &self.h * DVector::from_column_slice(x);
        for i in 0..self.h.nrows() {
            y[i] = self.z[i] - hx[i];
            for j in 0..self.h.ncols() {
                h.set(i, j, self.h[(i, j)]);
            }
            for j in 0..self.h.nrows() {
                r.set(i, j, self.r[(i, j)]);
            }
        }
        Ok(true)
    }
}

fn layout(blocks: &[usize]) -> StateLayout {
    let mut l = StateLayout::new();
    for (i, &n) in blocks.iter().enumerate() {
        l = l.with_block(&format!("b{i}"), BlockKind::Vector, n).unwrap();
    }
    l
}

/// One update with `mask` on a random prior; returns (engine x, engine P, dense x, dense P).
fn case(blocks: &[usize], m: usize, diagonal_r: bool, mask: u64, seed: u64) {
    case_with(blocks, m, diagonal_r, mask, None, seed);
}

/// [`case_with`] with the consider gain β = 0 (the Schmidt–Kalman update).
fn case_with(
    blocks: &[usize],
    m: usize,
    diagonal_r: bool,
    mask: u64,
    direction: Option<DVector<f64>>,
    seed: u64,
) {
    case_partial(blocks, m, diagonal_r, mask, direction, 0.0, seed);
}

/// [`case`] with a consider direction (any length; its masked components do not count) and
/// the consider gain β.
fn case_partial(
    blocks: &[usize],
    m: usize,
    diagonal_r: bool,
    mask: u64,
    direction: Option<DVector<f64>>,
    gain: f64,
    seed: u64,
) {
    let mut rng = Lcg(seed);
    let layout = layout(blocks);
    let n = layout.dx_dim();
    let p0 = rng.spd(n);
    let x0 = DVector::from_fn(n, |_, _| rng.sym());
    let h = rng.mat(m, n);
    let r = if diagonal_r {
        DMatrix::from_diagonal(&DVector::from_fn(m, |_, _| 0.2 + rng.sym().abs()))
    } else {
        rng.spd(m)
    };
    let z = DVector::from_fn(m, |_, _| rng.sym());

    let mut ekf = Ekf::new(layout, m);
    ekf.x_mut().copy_from_slice(x0.as_slice());
    for i in 0..n {
        for j in 0..=i {
            ekf.set_p_entry(i, j, p0[(i, j)]);
        }
    }
    let mut model = Linear {
        h: h.clone(),
        r: r.clone(),
        z: z.clone(),
        mask,
        direction: direction.clone(),
        gain,
    };
    ekf.update(&mut model, &()).unwrap();

    // Dense Schmidt–Kalman: optimal gain, consider rows scaled by β (zeroed for β = 0; and the
    // gain's component along the normalised direction removed), Joseph form.
    let s = &h * &p0 * h.transpose() + &r;
    let mut k = &p0 * h.transpose() * s.try_inverse().unwrap();
    for i in (0..n).filter(|&i| mask & (1 << i) != 0) {
        k.row_mut(i).scale_mut(gain);
    }
    if let Some(d) = &direction {
        let mut u = d.clone();
        for i in (0..n).filter(|&i| mask & (1 << i) != 0) {
            u[i] = 0.0;
        }
        if u.norm() > 0.0 {
            let u = u.normalize();
            k -= &u * (u.transpose() * &k);
        }
    }
    let x1 = &x0 + &k * (&z - &h * &x0);
    let ikh = DMatrix::identity(n, n) - &k * &h;
    let p1 = &ikh * &p0 * ikh.transpose() + &k * &r * k.transpose();

    if let Some(d) = &direction {
        let dx = DVector::from_column_slice(ekf.x()) - &x0;
        assert!(dx.dot(d).abs() < 1e-10 * d.norm(), "the update moved along the direction");
    }
    for i in 0..n {
        assert!((ekf.x()[i] - x1[i]).abs() < 1e-10, "x[{i}]: {} vs {}", ekf.x()[i], x1[i]);
        if mask & (1 << i) != 0 && gain == 0.0 {
            assert_eq!(ekf.x()[i], x0[i], "consider state {i} changed");
        }
        for j in 0..n {
            let tol = 1e-10 * (1.0 + p1[(i, j)].abs());
            assert!(
                (ekf.p(i, j) - p1[(i, j)]).abs() < tol,
                "P({i},{j}): {} vs {}",
                ekf.p(i, j),
                p1[(i, j)]
            );
            if mask & (1 << i) != 0 && mask & (1 << j) != 0 && gain == 0.0 {
                assert_eq!(ekf.p(i, j), p0[(i, j)], "consider block P({i},{j}) changed");
            }
        }
    }
}

#[test]
fn small_block_kernel_matches_dense_schmidt_update() {
    for seed in 1..20 {
        case(&[3, 3], 3, true, 0b111000, seed);
        case(&[3, 3, 2], 1, true, 0b11000, seed);
        case(&[3, 3], 2, false, 0b000110, seed);
    }
}

#[test]
fn scalar_rows_and_large_layouts_match_dense_schmidt_update() {
    for seed in 1..20 {
        case(&[3, 3], 4, false, 0b111000, seed);
        case(&[4, 3, 3, 4], 3, true, 0b11_1111_0000_0000, seed);
        case(&[4, 3, 3, 4], 5, false, 0b111_0000, seed);
    }
}

#[test]
fn empty_mask_is_the_optimal_update() {
    case(&[3, 3], 3, true, 0, 7);
}

#[test]
fn stacked_updates_refuse_consider_states() {
    let mut ekf = Ekf::with_capacity(layout(&[3, 3]), 3, 6);
    ekf.set_p_diagonal(0, &[1.0; 6]);
    let h = DMatrix::from_fn(3, 6, |i, j| if i == j { 1.0 } else { 0.0 });
    let mut models = vec![
        Box::new(Linear {
            h: h.clone(),
            r: DMatrix::identity(3, 3),
            z: DVector::zeros(3),
            mask: 0,
            direction: None,
            gain: 0.0,
        }),
        Box::new(Linear {
            h: h.clone(),
            r: DMatrix::identity(3, 3),
            z: DVector::zeros(3),
            mask: 0b111000,
            direction: None,
            gain: 0.0,
        }),
    ];
    let mut reports = vec![UpdateReport::not_applicable(0); 2];
    let before = ekf.x().to_vec();
    let err = ekf.update_stacked(&mut models, &(), &mut reports).unwrap_err();
    assert!(err.to_string().contains("consider states need sequential updates"), "{err}");
    assert_eq!(ekf.x(), &before[..]);
}

#[test]
fn consider_direction_matches_dense_projected_gain() {
    for seed in 1..20 {
        let mut rng = Lcg(1000 + seed);
        // a direction inside the first block (as the heading direction of an attitude error)
        let d6 = DVector::from_fn(6, |i, _| if i < 3 { rng.sym() } else { 0.0 });
        case_with(&[3, 3], 3, true, 0, Some(d6.clone()), seed);
        // with the second block masked too, and through the reference path (m = 4)
        case_with(&[3, 3], 3, true, 0b111000, Some(d6.clone()), seed);
        case_with(&[3, 3], 4, false, 0b111000, Some(d6 * 3.0), seed);
        // a direction across blocks, part of it masked (only the unmasked part counts)
        let d14 = DVector::from_fn(14, |_, _| rng.sym());
        case_with(&[4, 3, 3, 4], 3, true, 0b11_1111_0000_0000, Some(d14), seed);
    }
}

#[test]
fn partial_updates_match_the_dense_joseph_form_of_the_scaled_gain() {
    for seed in 1..20 {
        let mut rng = Lcg(2000 + seed);
        let d6 = DVector::from_fn(6, |i, _| if i < 3 { rng.sym() } else { 0.0 });
        for gain in [0.05, 0.5, 1.0] {
            case_partial(&[3, 3], 3, true, 0b111000, None, gain, seed);
            case_partial(&[3, 3], 4, false, 0b111000, None, gain, seed);
            case_partial(&[3, 3], 3, true, 0b111000, Some(d6.clone()), gain, seed);
            case_partial(&[4, 3, 3, 4], 3, true, 0b11_1111_0000_0000, None, gain, seed);
        }
    }
}

#[test]
fn a_gain_of_one_is_the_optimal_update_and_outside_zero_one_is_refused() {
    // β = 1 with a mask equals no mask at all
    let mut one = Ekf::new(layout(&[3, 3]), 3);
    one.set_p_diagonal(0, &[1.0, 2.0, 3.0, 0.5, 0.5, 0.5]);
    let mut none = one.clone();
    let h = DMatrix::from_fn(3, 6, |i, j| if i == j || j == i + 3 { 1.0 } else { 0.0 });
    let z = DVector::from_vec(vec![0.3, -0.2, 0.1]);
    let model = |mask, gain| Linear {
        h: h.clone(),
        r: DMatrix::identity(3, 3) * 0.1,
        z: z.clone(),
        mask,
        direction: None,
        gain,
    };
    one.update(&mut model(0b111000, 1.0), &()).unwrap();
    none.update(&mut model(0, 0.0), &()).unwrap();
    for i in 0..6 {
        assert!((one.x()[i] - none.x()[i]).abs() < 1e-14);
        for j in 0..6 {
            assert!((one.p(i, j) - none.p(i, j)).abs() < 1e-14, "P({i},{j})");
        }
    }
    for bad in [-0.1, 1.5, f64::NAN] {
        let before = one.x().to_vec();
        let err = one.update(&mut model(0b111000, bad), &()).unwrap_err();
        assert!(err.to_string().contains("consider_gain"), "{err}");
        assert_eq!(one.x(), &before[..]);
    }
}

#[test]
fn a_direction_inside_the_mask_is_the_mask_alone() {
    let d = DVector::from_fn(6, |i, _| if i >= 3 { 1.0 } else { 0.0 });
    case_with(&[3, 3], 3, true, 0b111000, Some(d), 3);
}

#[test]
fn stacked_updates_refuse_consider_directions() {
    let mut ekf = Ekf::with_capacity(layout(&[3, 3]), 3, 6);
    ekf.set_p_diagonal(0, &[1.0; 6]);
    let h = DMatrix::from_fn(3, 6, |i, j| if i == j { 1.0 } else { 0.0 });
    let mut models = vec![Box::new(Linear {
        h,
        r: DMatrix::identity(3, 3),
        z: DVector::zeros(3),
        mask: 0,
        direction: Some(DVector::from_element(6, 1.0)),
        gain: 0.0,
    })];
    let mut reports = vec![UpdateReport::not_applicable(0); 1];
    let err = ekf.update_stacked(&mut models, &(), &mut reports).unwrap_err();
    assert!(err.to_string().contains("consider states need sequential updates"), "{err}");
}
