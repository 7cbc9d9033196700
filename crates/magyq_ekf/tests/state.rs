//! `EkfState` resumes an engine exactly (JSON round trip included), refuses a state of another
//! layout, and its serde form is checked when read; `workspace_req` sizes the scratch.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_ekf::{BlockKind, Ekf, EkfState, MatWriter, ModelError, StateLayout};

fn layout() -> StateLayout {
    StateLayout::new()
        .with_block("attitude", BlockKind::RotationError, 4)
        .unwrap()
        .with_block("gyro_bias", BlockKind::Vector, 3)
        .unwrap()
}

/// One predict and one 3-row update at step `k` (F, Q, H, R and y depend on k).
fn cycle(ekf: &mut Ekf, k: usize) {
    let t = k as f64 * 0.01;
    ekf.predict_with("p", |x, f: &mut MatWriter<'_>, q: &mut MatWriter<'_>| {
        x[4] += 1e-4 * t.sin();
        f.set_identity_block(0, 0, 6, 1.0);
        f.set_block(0, 3, &(nalgebra::Matrix3::identity() * -0.01));
        q.set_diagonal_block(0, &[1e-5, 2e-5, 3e-5, 1e-8, 1e-8, 1e-8]);
        Ok::<(), ModelError>(())
    })
    .unwrap();
    ekf.update_with("u", 3, None, |_, y, h, r| {
        y.copy_from_slice(&[0.01 * t.cos(), -0.02 * t.sin(), 0.005]);
        h.set_identity_block(0, 0, 3, 1.0);
        r.set_diagonal_block(0, &[1e-3, 1e-3, 2e-3]);
        Ok(true)
    })
    .unwrap();
}

fn bits(ekf: &Ekf) -> Vec<u64> {
    let n = ekf.layout().dx_dim();
    let p = (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| ekf.p(i, j));
    ekf.x().iter().copied().chain(p).map(f64::to_bits).collect()
}

#[test]
fn a_restored_engine_continues_bit_for_bit() {
    let mut a = Ekf::new(layout(), 3);
    a.set_p_diagonal(0, &[0.1, 0.1, 0.1, 1e-4, 1e-4, 1e-4]);
    for k in 0..50 {
        cycle(&mut a, k);
    }
    let json = serde_json::to_string(a.state()).unwrap();
    let state: EkfState = serde_json::from_str(&json).unwrap();
    assert_eq!(&state, a.state());
    let mut b = Ekf::new(layout(), 3);
    b.restore(&state).unwrap();
    assert_eq!(bits(&a), bits(&b));
    for k in 50..120 {
        cycle(&mut a, k);
        cycle(&mut b, k);
        assert_eq!(bits(&a), bits(&b), "step {k}");
    }
}

#[test]
fn a_state_of_another_layout_is_refused_and_changes_nothing() {
    let other = StateLayout::new().with_block("attitude", BlockKind::Quaternion, 4).unwrap();
    let mut a = Ekf::new(layout(), 3);
    cycle(&mut a, 1);
    let before = bits(&a);
    assert!(a.restore(Ekf::new(other, 3).state()).is_err());
    assert_eq!(bits(&a), before);
}

#[test]
fn a_bad_serde_form_is_refused() {
    let mut a = Ekf::new(layout(), 3);
    a.set_p_diagonal(0, &[0.1; 6]);
    let v: serde_json::Value = serde_json::to_value(a.state()).unwrap();
    let read = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut w = v.clone();
        edit(&mut w);
        serde_json::from_value::<EkfState>(w)
    };
    assert!(read(&|_| {}).is_ok());
    assert!(read(&|w| w["x"][0] = 3.0.into()).is_err(), "not a unit quaternion");
    assert!(read(&|w| w["p"][1][0] = 0.5.into()).is_err(), "P not symmetric");
    assert!(read(&|w| w["p"][2] = serde_json::json!([0.0])).is_err(), "short row of P");
    assert!(read(&|w| w["layout"][1]["len"] = 0.into()).is_err(), "invalid block");
    assert!(read(&|w| w["layout"][0]["kind"] = "euler".into()).is_err(), "unknown kind");
    assert!(read(&|w| w["x"] = serde_json::json!([1.0])).is_err(), "short x");
}

#[test]
fn workspace_req_counts_the_scratch_only() {
    let l = layout();
    let r = Ekf::workspace_req(&l, 3, 3);
    let (nx, n, n4, m) = (7, 6, 8, 3);
    // faer's Cholesky scratch of the reference update (one column of m, aligned).
    let chol = faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
        m,
        faer::Par::Seq,
        Default::default(),
    );
    let f64s = nx
        + 4 * n4 * n
        + n * n
        + 3 * n4
        + m * n
        + m * m
        + m
        + n4
        + 2 * n
        + (m * m + 2 * m + 5 * n * m)
        + chol.unaligned_bytes_required().div_ceil(8);
    assert_eq!(r.f64s, f64s);
    assert_eq!(r.indices, 4 * m);
    assert!(Ekf::workspace_req(&l, 6, 12).bytes() > r.bytes());
}
