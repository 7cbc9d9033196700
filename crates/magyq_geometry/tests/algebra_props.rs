//! Property tests of the quaternion algebra (Eqs 4–7, 38, 43).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{any_quat, unit_quat, vec3};
use magyq_geometry::{
    Quat, c_matrix, conj, h1, h2, h3, m_matrix, norm, normalize, pure, quat_mul, rotate,
    rotate_inv, skew, vec_part,
};
use nalgebra::{Matrix4, Vector4};
use proptest::prelude::*;

fn j() -> Matrix4<f64> {
    Matrix4::from_diagonal(&Vector4::new(1.0, -1.0, -1.0, -1.0))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn product_is_associative(a in any_quat(), b in any_quat(), c in any_quat()) {
        let l = quat_mul(&quat_mul(&a, &b), &c);
        let r = quat_mul(&a, &quat_mul(&b, &c));
        prop_assert!((l - r).amax() < 1e-12);
    }

    #[test]
    fn product_matrices_agree_with_product(x in any_quat(), y in any_quat()) {
        let p = quat_mul(&x, &y);
        prop_assert!((m_matrix(&x) * y - p).amax() < 1e-13);
        prop_assert!((c_matrix(&y) * x - p).amax() < 1e-13);
    }

    #[test]
    fn product_matrices_of_conjugate_are_transposes(q in any_quat()) {
        prop_assert_eq!(m_matrix(&conj(&q)), m_matrix(&q).transpose());
        prop_assert_eq!(c_matrix(&conj(&q)), c_matrix(&q).transpose());
    }

    #[test]
    fn product_matrices_orthogonal_for_unit(q in unit_quat()) {
        let i4 = Matrix4::identity();
        prop_assert!((m_matrix(&q).transpose() * m_matrix(&q) - i4).amax() < 1e-14);
        prop_assert!((c_matrix(&q).transpose() * c_matrix(&q) - i4).amax() < 1e-14);
        // M diag(0,1,1,1) Mᵀ = I − q qᵀ (math §3).
        let d = Matrix4::from_diagonal(&Vector4::new(0.0, 1.0, 1.0, 1.0));
        let lhs = m_matrix(&q) * d * m_matrix(&q).transpose();
        prop_assert!((lhs - (i4 - q * q.transpose())).amax() < 1e-14);
    }

    #[test]
    fn normalize_gives_unit_and_unit_products_stay_unit(a in any_quat(), b in any_quat()) {
        let (ua, ub) = (normalize(&a).unwrap(), normalize(&b).unwrap());
        prop_assert!((norm(&ua) - 1.0).abs() < 1e-15);
        prop_assert!((norm(&quat_mul(&ua, &ub)) - 1.0).abs() < 1e-14);
        // normalisation keeps the direction.
        prop_assert!((ua * norm(&a) - a).amax() < 1e-14);
    }

    #[test]
    fn norm_is_multiplicative_and_conj_inverts(a in any_quat(), b in any_quat()) {
        prop_assert!((norm(&quat_mul(&a, &b)) - norm(&a) * norm(&b)).abs() < 1e-13);
        let aa = quat_mul(&a, &conj(&a));
        prop_assert!((aa - Quat::new(norm(&a).powi(2), 0.0, 0.0, 0.0)).amax() < 1e-13);
    }

    #[test]
    fn rotate_is_the_sandwich_product(q in any_quat(), x in vec3(10.0)) {
        let fwd = vec_part(&quat_mul(&quat_mul(&q, &pure(&x)), &conj(&q)));
        let inv = vec_part(&quat_mul(&quat_mul(&conj(&q), &pure(&x)), &q));
        prop_assert!((rotate(&q, &x) - fwd).amax() < 1e-12);
        prop_assert!((rotate_inv(&q, &x) - inv).amax() < 1e-12);
        prop_assert!((h2(&conj(&q)) - h2(&q).transpose()).amax() < 1e-15);
    }

    #[test]
    fn h2_is_block_of_m_c(q in any_quat()) {
        let mc = m_matrix(&q) * c_matrix(&conj(&q));
        prop_assert!((mc.fixed_view::<3, 3>(1, 1) - h2(&q)).amax() < 1e-13);
    }

    #[test]
    fn h2_is_a_rotation_for_unit(q in unit_quat()) {
        let r = h2(&q);
        prop_assert!((r.transpose() * r - nalgebra::Matrix3::identity()).amax() < 1e-14);
        prop_assert!((r.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn h1_radial_direction_is_twice_h2(q in any_quat(), x in vec3(10.0)) {
        let lhs = h1(&q, &x) * q;
        prop_assert!((lhs - 2.0 * h2(&q) * x).amax() < 1e-12);
    }

    #[test]
    fn h3_is_h1_of_conjugate_times_j(q in any_quat(), x in vec3(10.0)) {
        prop_assert!((h3(&q, &x) - h1(&conj(&q), &x) * j()).amax() < 1e-13);
    }

    #[test]
    fn h1_h3_product_matrix_forms(q in any_quat(), x in vec3(10.0)) {
        // Eq 38: rows 2..4 of C(x_q ⊗ q̄) + M(q ⊗ x_q) J; Eq 43: M(q̄ ⊗ x_q) + C(x_q ⊗ q) J.
        let xq = pure(&x);
        let f1 = c_matrix(&quat_mul(&xq, &conj(&q))) + m_matrix(&quat_mul(&q, &xq)) * j();
        let f3 = m_matrix(&quat_mul(&conj(&q), &xq)) + c_matrix(&quat_mul(&xq, &q)) * j();
        prop_assert!((f1.fixed_rows::<3>(1) - h1(&q, &x)).amax() < 1e-12);
        prop_assert!((f3.fixed_rows::<3>(1) - h3(&q, &x)).amax() < 1e-12);
    }

    #[test]
    fn skew_is_cross_product(v in vec3(10.0), w in vec3(10.0)) {
        prop_assert!((skew(&v) * w - v.cross(&w)).amax() < 1e-12);
        prop_assert_eq!(skew(&v).transpose(), -skew(&v));
    }
}
