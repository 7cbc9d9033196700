//! Deferred covariance propagation (`Ekf::predict_deferred`, `flush`, `update_deferred`):
//! a model that accumulates its transition exactly gives the same x and P as a predict at
//! every step; an update that does not apply leaves the propagation pending; the plain update
//! refuses a pending covariance; a model without an accumulator falls back to `predict`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: failing loudly is the point

use magyq_ekf::{
    BlockKind, Ekf, MatWriter, MeasurementModel, ModelError, ProcessModel, StateLayout,
    UpdateOutcome,
};
use nalgebra::{DMatrix, DVector};

const N: usize = 4;

/// x ← F_k x with a step-dependent F_k and Q_k; accumulates Φ ← F_k Φ and
/// Q ← F_k Q F_kᵀ + Q_k exactly (when `exact`).
struct Linear {
    step: usize,
    phi: DMatrix<f64>,
    q_acc: DMatrix<f64>,
    accumulates: bool,
}

impl Linear {
    fn new(accumulates: bool) -> Self {
        Self { step: 0, phi: DMatrix::identity(N, N), q_acc: DMatrix::zeros(N, N), accumulates }
    }
    fn f_k(k: usize) -> DMatrix<f64> {
        let t = 0.01 * (k as f64 + 1.0);
        DMatrix::from_fn(N, N, |i, j| {
            if i == j { 1.0 } else { 0.05 * ((i * 3 + j * 7 + k) as f64 * 0.37 + t).sin() }
        })
    }
    fn q_k(k: usize) -> DMatrix<f64> {
        DMatrix::from_diagonal(&DVector::from_fn(N, |i, _| 1e-3 * (1.0 + 0.1 * (i + k % 3) as f64)))
    }
    fn advance(&mut self, x: &mut [f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let (f, q) = (Self::f_k(self.step), Self::q_k(self.step));
        let xn = &f * DVector::from_column_slice(x);
        x.copy_from_slice(xn.as_slice());
        self.step += 1;
        (f, q)
    }
}

impl ProcessModel<()> for Linear {
    fn name(&self) -> &str {
        "linear"
    }
    fn predict(
        &mut self,
        _: &(),
        x: &mut [f64],
        fw: &mut MatWriter<'_>,
        qw: &mut MatWriter<'_>,
    ) -> Result<(), ModelError> {
        let (f, q) = self.advance(x);
        fw.set_block(0, 0, &f);
        qw.set_block(0, 0, &q);
        Ok(())
    }
    fn accumulates(&self) -> bool {
        self.accumulates
    }
    fn accumulate(&mut self, _: &(), x: &mut [f64]) -> Result<(), ModelError> {
        let (f, q) = self.advance(x);
        self.phi = &f * &self.phi;
        self.q_acc = &f * &self.q_acc * f.transpose() + q;
        Ok(())
    }
    fn take_accumulated(&mut self, fw: &mut MatWriter<'_>, qw: &mut MatWriter<'_>) {
        fw.set_block(0, 0, &self.phi);
        qw.set_block(0, 0, &self.q_acc);
        self.phi = DMatrix::identity(N, N);
        self.q_acc = DMatrix::zeros(N, N);
    }
}

/// z = x₀ + v, applied only when `applies`.
struct First {
    applies: bool,
}

impl MeasurementModel<()> for First {
    fn name(&self) -> &str {
        "first"
    }
    fn dim(&self) -> usize {
        1
    }
    fn measure(
        &mut self,
        _: &(),
        x: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError> {
        y[0] = 0.3 - x[0];
        h.set(0, 0, 1.0);
        r.set(0, 0, 0.01);
        Ok(self.applies)
    }
}

fn engine() -> Ekf {
    let layout = StateLayout::new().with_block("v", BlockKind::Vector, N).unwrap();
    let mut e = Ekf::new(layout, 1);
    e.x_mut().copy_from_slice(&[1.0, -0.5, 0.25, 2.0]);
    for i in 0..N {
        e.set_p_entry(i, i, 0.5 + i as f64 * 0.1);
        if i > 0 {
            e.set_p_entry(i, i - 1, 0.05);
        }
    }
    e
}

fn assert_same(a: &Ekf, b: &Ekf, tol: f64) {
    for i in 0..N {
        assert!((a.x()[i] - b.x()[i]).abs() <= tol, "x[{i}]: {} vs {}", a.x()[i], b.x()[i]);
        for j in 0..N {
            let (pa, pb) = (a.p(i, j), b.p(i, j));
            assert!((pa - pb).abs() <= tol * (1.0 + pb.abs()), "P[{i},{j}]: {pa} vs {pb}");
        }
    }
}

#[test]
fn deferred_steps_with_an_exact_accumulator_equal_a_predict_at_every_step() {
    let (mut every, mut deferred) = (engine(), engine());
    let (mut m_every, mut m_deferred) = (Linear::new(true), Linear::new(true));
    for step in 0..60 {
        every.predict(&mut m_every, &()).unwrap();
        deferred.predict_deferred(&mut m_deferred, &()).unwrap();
        assert!(deferred.covariance_pending());
        // an update every tenth step; the others do not apply and keep P pending
        let applies = step % 10 == 9;
        let r1 = every.update(&mut First { applies }, &()).unwrap();
        let r2 = deferred.update_deferred(&mut m_deferred, &mut First { applies }, &()).unwrap();
        assert_eq!(r1.outcome, r2.outcome);
        assert_eq!(deferred.covariance_pending(), !applies, "step {step}");
        if applies {
            assert_eq!(r1.outcome, UpdateOutcome::Applied);
            assert!((r1.nis - r2.nis).abs() <= 1e-9 * r1.nis.abs());
            assert_same(&every, &deferred, 1e-10);
        }
    }
    deferred.flush(&mut m_deferred).unwrap();
    assert!(!deferred.covariance_pending());
    assert_same(&every, &deferred, 1e-10);
}

#[test]
fn a_pending_covariance_is_refused_by_the_plain_update_and_flushed_by_predict() {
    let mut e = engine();
    let mut m = Linear::new(true);
    e.predict_deferred(&mut m, &()).unwrap();
    let err = e.update(&mut First { applies: true }, &()).unwrap_err();
    assert!(err.to_string().contains("deferred"), "{err}");
    // a full predict flushes first: the same as two predicts
    e.predict(&mut m, &()).unwrap();
    assert!(!e.covariance_pending());
    let mut reference = engine();
    let mut m2 = Linear::new(true);
    reference.predict(&mut m2, &()).unwrap();
    reference.predict(&mut m2, &()).unwrap();
    assert_same(&reference, &e, 1e-12);
}

#[test]
fn a_model_without_an_accumulator_gets_a_predict_at_every_step() {
    let (mut every, mut deferred) = (engine(), engine());
    let (mut m1, mut m2) = (Linear::new(false), Linear::new(false));
    for _ in 0..5 {
        every.predict(&mut m1, &()).unwrap();
        deferred.predict_deferred(&mut m2, &()).unwrap();
        assert!(!deferred.covariance_pending());
    }
    assert_same(&every, &deferred, 0.0);
}

#[test]
fn discarding_a_pending_propagation_keeps_p() {
    let mut e = engine();
    let p00 = e.p(0, 0);
    let mut m = Linear::new(true);
    e.predict_deferred(&mut m, &()).unwrap();
    e.discard_pending();
    assert!(!e.covariance_pending());
    e.flush(&mut m).unwrap();
    assert_eq!(e.p(0, 0), p00);
}
