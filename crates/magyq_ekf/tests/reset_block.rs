//! `Ekf::reset_block_past`: a block of P whose variance passed a limit becomes limit·I,
//! uncorrelated with the rest; otherwise P is untouched.
#![allow(clippy::unwrap_used)]

use magyq_ekf::{BlockKind, Ekf, StateLayout};

fn engine() -> Ekf {
    let layout = StateLayout::new()
        .with_block("attitude", BlockKind::Vector, 3)
        .and_then(|l| l.with_block("gyro_bias", BlockKind::Vector, 3))
        .unwrap();
    let mut ekf = Ekf::new(layout, 3);
    for i in 0..6 {
        for j in 0..=i {
            let v = if i == j { 1.0 + i as f64 } else { 0.1 * (i + j) as f64 };
            ekf.set_p_entry(i, j, v);
        }
    }
    ekf
}

#[test]
fn a_block_within_its_limit_is_untouched() {
    let mut ekf = engine();
    let before: Vec<f64> = (0..36).map(|k| ekf.p(k / 6, k % 6)).collect();
    assert!(!ekf.reset_block_past(0, 3, 3.0));
    let after: Vec<f64> = (0..36).map(|k| ekf.p(k / 6, k % 6)).collect();
    assert_eq!(before, after);
}

#[test]
fn a_block_past_its_limit_is_reset_and_decorrelated() {
    let mut ekf = engine();
    ekf.set_p_entry(1, 1, 1e12);
    ekf.set_p_entry(4, 4, f64::NAN); // outside the block: left alone
    assert!(ekf.reset_block_past(0, 3, 2.5));
    for i in 0..3 {
        for j in 0..6 {
            let expected = if i == j { 2.5 } else { 0.0 };
            assert_eq!(ekf.p(i, j), expected, "P[{i},{j}]");
            assert_eq!(ekf.p(j, i), expected, "P[{j},{i}]");
        }
    }
    assert_eq!(ekf.p(5, 3), 0.1 * 8.0);
    // a non-finite variance inside the block also resets it
    let mut ekf = engine();
    ekf.set_p_entry(2, 2, f64::NAN);
    assert!(ekf.reset_block_past(0, 3, 2.5));
    assert_eq!(ekf.p(2, 2), 2.5);
}
