//! Zero heap allocations per predict/update after `Ekf::new`, on the fast kernels and on the
//! reference path (a state of 14, a 4-row block, a general row of F past the fourth).
#![allow(unsafe_code)] // the counting global allocator (tests/support/counting_alloc.rs)
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use std::sync::atomic::Ordering;

use magyq_ekf::{
    BlockKind, Ekf, MatWriter, MeasurementModel, ModelError, ProcessModel, Refusal, StateLayout,
    UpdateOutcome, UpdateReport,
};

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCS, TRACKED};

/// The allocation count is global: the tests of this file run one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Gyro-like process: rotates the quaternions a little, F = I + small, Q diagonal.
struct Process {
    n: usize,
}

impl ProcessModel<f64> for Process {
    fn name(&self) -> &str {
        "process"
    }
    fn predict(
        &mut self,
        dt: &f64,
        x: &mut [f64],
        f: &mut MatWriter<'_>,
        q: &mut MatWriter<'_>,
    ) -> Result<(), ModelError> {
        x[1] += 0.01 * dt;
        x[5] += 0.02 * dt;
        x[8] += 0.001;
        f.set_identity_block(0, 0, self.n, 1.0);
        f.set_block(0, 3, &(nalgebra::Matrix3::identity() * -dt));
        q.set_diagonal_block(0, &[1e-4; 16][..self.n]);
        Ok(())
    }
}

/// 3-row measurement on the attitude error and bias blocks.
struct Meas3 {
    k: usize,
}

impl MeasurementModel<f64> for Meas3 {
    fn name(&self) -> &str {
        "meas3"
    }
    fn dim(&self) -> usize {
        3
    }
    fn chi2_gate(&self) -> Option<f64> {
        Some(1e9)
    }
    fn measure(
        &mut self,
        _: &f64,
        _: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        self.k += 1;
        let s = (self.k as f64 * 0.37).sin();
        y.copy_from_slice(&[0.01 * s, -0.02 * s, 0.005]);
        h.set_identity_block(0, 0, 3, 1.0);
        h.add_block(0, 3, &(nalgebra::Matrix3::identity() * 0.1));
        h.set(2, 6, 0.3);
        r.set_diagonal_block(0, &[0.01, 0.01, 0.02]);
        Ok(true)
    }
}

/// 1-row measurement with a tight gate; `big` makes it gated.
struct Meas1 {
    big: bool,
}

impl MeasurementModel<f64> for Meas1 {
    fn name(&self) -> &str {
        "meas1"
    }
    fn dim(&self) -> usize {
        1
    }
    fn chi2_gate(&self) -> Option<f64> {
        Some(9.0)
    }
    fn measure(
        &mut self,
        _: &f64,
        _: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        y[0] = if self.big { 1e3 } else { 1e-3 };
        h.set(0, 6, 1.0);
        h.set(0, 9, 0.5);
        r.set(0, 0, 0.1);
        Ok(true)
    }
}

/// Not applicable (`nan == false`) or with a NaN innovation (refused in a stacked update).
struct Odd {
    nan: bool,
}

impl MeasurementModel<f64> for Odd {
    fn name(&self) -> &str {
        "odd"
    }
    fn dim(&self) -> usize {
        2
    }
    fn measure(
        &mut self,
        _: &f64,
        _: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        h.set(0, 1, 1.0);
        h.set(1, 2, 1.0);
        r.set_identity_block(0, 0, 2, 0.1);
        y[1] = if self.nan { f64::NAN } else { 0.0 };
        Ok(self.nan)
    }
}

/// Stacked updates: all applied; a gated block in the middle (compaction); refused and
/// not-applicable blocks.
fn stacked_cycle(ekf: &mut Ekf, m3: &mut Meas3, m1: &mut Meas1, na: &mut Odd, nan: &mut Odd) {
    let dt = 0.01;
    let mut reports = [UpdateReport::not_applicable(0); 4];
    m1.big = false;
    ekf.update_stacked(
        &mut [&mut *m3 as &mut dyn MeasurementModel<f64>, &mut *m1],
        &dt,
        &mut reports[..2],
    )
    .unwrap();
    assert!(reports[..2].iter().all(|r| r.outcome == UpdateOutcome::Applied));
    let mut models: [&mut dyn MeasurementModel<f64>; 4] = [&mut *m3, &mut *m1, &mut *na, &mut *nan];
    ekf.update_stacked(&mut models, &dt, &mut reports).unwrap();
    assert_eq!(reports[0].outcome, UpdateOutcome::Applied);
    assert_eq!(reports[2].outcome, UpdateOutcome::NotApplicable);
    assert_eq!(reports[3].outcome, UpdateOutcome::Refused(Refusal::NonFiniteInput("innovation")));
    m1.big = true;
    let mut models: [&mut dyn MeasurementModel<f64>; 4] = [&mut *m1, &mut *m3, &mut *na, &mut *nan];
    ekf.update_stacked(&mut models, &dt, &mut reports).unwrap();
    assert_eq!(reports[0].outcome, UpdateOutcome::Gated);
    assert_eq!(reports[1].outcome, UpdateOutcome::Applied);
    let mut models: [&mut dyn MeasurementModel<f64>; 2] = [&mut *m3, &mut *m1];
    ekf.update_stacked(&mut models, &dt, &mut reports[..2]).unwrap();
    assert_eq!(reports[1].outcome, UpdateOutcome::Gated);
}

fn cycle(ekf: &mut Ekf, p: &mut Process, m3: &mut Meas3, m1: &mut Meas1, k: usize) {
    let dt = 0.01;
    ekf.predict(p, &dt).unwrap();
    assert_eq!(ekf.update(m3, &dt).unwrap().outcome, UpdateOutcome::Applied);
    m1.big = false;
    assert_eq!(ekf.update(m1, &dt).unwrap().outcome, UpdateOutcome::Applied);
    m1.big = true;
    assert_eq!(ekf.update(m1, &dt).unwrap().outcome, UpdateOutcome::Gated);
    // Closure forms, dyn models, and a not-applicable update.
    let n = p.n;
    ekf.predict_with("closure", |_, f, q| {
        f.set_identity_block(0, 0, n, 1.0);
        q.set(0, 0, 1e-6);
        Ok(())
    })
    .unwrap();
    let rep = ekf
        .update_with("closure1", 1, None, |x, y, h, r| {
            y[0] = 0.001 * (k as f64).cos() - 0.0 * x[0];
            h.set(0, 7, 1.0);
            r.set(0, 0, 0.05);
            Ok(true)
        })
        .unwrap();
    assert_eq!(rep.outcome, UpdateOutcome::Applied);
    let dynm: &mut dyn MeasurementModel<f64> = m3;
    ekf.update(dynm, &dt).unwrap();
    let rep = ekf.update_with("na", 3, None, |_, _, _, _| Ok(false)).unwrap();
    assert_eq!(rep.outcome, UpdateOutcome::NotApplicable);
}

#[test]
fn no_allocations_per_cycle() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    // attitude: RotationError (4/3), gyro bias: Vector 3, q: Quaternion (4/4) → dx = 10.
    TRACKED.with(|t| t.set(true));
    let layout = StateLayout::new()
        .with_block("attitude", BlockKind::RotationError, 4)
        .and_then(|l| l.with_block("gyro_bias", BlockKind::Vector, 3))
        .and_then(|l| l.with_block("q", BlockKind::Quaternion, 4))
        .unwrap();
    let n = layout.dx_dim();
    let mut ekf = Ekf::with_capacity(layout, 4, 8);
    ekf.set_p_diagonal(0, &vec![0.1; n]);
    let (mut p, mut m3, mut m1) = (Process { n }, Meas3 { k: 0 }, Meas1 { big: false });
    let (mut na, mut nan) = (Odd { nan: false }, Odd { nan: true });
    cycle(&mut ekf, &mut p, &mut m3, &mut m1, 0); // warm-up
    stacked_cycle(&mut ekf, &mut m3, &mut m1, &mut na, &mut nan);
    let before = ALLOCS.load(Ordering::SeqCst);
    for k in 0..1000 {
        cycle(&mut ekf, &mut p, &mut m3, &mut m1, k);
        stacked_cycle(&mut ekf, &mut m3, &mut m1, &mut na, &mut nan);
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "heap allocations during 1000 cycles");
    assert!(ekf.x().iter().all(|v| v.is_finite()));
    // The counter works: an error path allocates (the model name in the error).
    let err = ekf.update_with("neg_r", 1, None, |_, y, _, r| {
        y[0] = 1.0;
        r.set(0, 0, -1.0);
        Ok(true)
    });
    assert!(err.is_err());
    assert!(ALLOCS.load(Ordering::SeqCst) > after);
    // (before the lock is released: the thread's exit must not count in the next test)
    TRACKED.with(|t| t.set(false));
}

/// The reference path: every step of a 14-state engine, and on a 10-state one a 4-row update
/// and an F with a general row past the fourth.
#[test]
fn no_allocations_on_the_reference_path() {
    let _serial = ONE_AT_A_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    TRACKED.with(|t| t.set(true));
    let layout = StateLayout::new()
        .with_block("attitude", BlockKind::RotationError, 4)
        .and_then(|l| l.with_block("gyro_bias", BlockKind::Vector, 3))
        .and_then(|l| l.with_block("q", BlockKind::Quaternion, 4))
        .unwrap();
    let large = layout.clone().with_block("extra", BlockKind::Vector, 4).unwrap();
    let mut engines = [Ekf::with_capacity(large, 4, 8), Ekf::with_capacity(layout, 4, 8)];
    for e in &mut engines {
        let n = e.layout().dx_dim();
        e.set_p_diagonal(0, &vec![0.1; n]);
    }
    let (mut m3, mut m1) = (Meas3 { k: 0 }, Meas1 { big: false });
    let (mut na, mut nan) = (Odd { nan: false }, Odd { nan: true });
    let steps = |e: &mut Ekf, m3: &mut Meas3, m1: &mut Meas1, na: &mut Odd, nan: &mut Odd, k| {
        let n = e.layout().dx_dim();
        cycle(e, &mut Process { n }, m3, m1, k);
        stacked_cycle(e, m3, m1, na, nan);
        e.predict_with("general_row", |_, f, q| {
            f.set_identity_block(0, 0, n, 1.0);
            f.set(7, 1, 0.01);
            q.set(7, 7, 1e-6);
            Ok(())
        })
        .unwrap();
        let rep = e
            .update_with("four_rows", 4, None, |_, y, h, r| {
                y.copy_from_slice(&[1e-3, -1e-3, 2e-3, 0.0]);
                h.set_identity_block(0, 0, 4, 1.0);
                r.set_identity_block(0, 0, 4, 0.1);
                r.set(0, 1, 0.01);
                r.set(1, 0, 0.01);
                Ok(true)
            })
            .unwrap();
        assert_eq!(rep.outcome, UpdateOutcome::Applied);
    };
    for e in &mut engines {
        steps(e, &mut m3, &mut m1, &mut na, &mut nan, 0); // warm-up
    }
    let before = ALLOCS.load(Ordering::SeqCst);
    for k in 0..200 {
        for e in &mut engines {
            steps(e, &mut m3, &mut m1, &mut na, &mut nan, k);
        }
    }
    assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 0, "heap allocations on the reference path");
    assert!(engines.iter().all(|e| e.x().iter().all(|v| v.is_finite())));
    TRACKED.with(|t| t.set(false));
}
