//! Deferred covariance propagation: the mean at every step, P only when an update needs it.
//!
//! `predict_deferred` propagates x through [`ProcessModel::accumulate`], which folds the
//! step's transition and noise into the model's accumulator (Φ ← F_k Φ, Q ← Q + …, each
//! model states its own rule). Before P is next used, `flush` propagates it once,
//! P ← Φ P Φᵀ + Q, with the same kernel and variance ceiling as a per-step `predict`.
//! `update_deferred` flushes only when its measurement applies, so epochs without an update
//! cost the mean alone (the strapdown practice of propagating the covariance at the update
//! rate with the accumulated transition).

use crate::dense::all_finite;
use crate::engine::Ekf;
use crate::error::{EkfError, Fail};
use crate::model::{MeasurementModel, ProcessModel};
use crate::report::UpdateReport;
use crate::retract::normalize_quaternions;
use crate::writer::MatWriter;

impl Ekf {
    /// Propagates x by `model.accumulate` and leaves P to [`Ekf::flush`]; a model that does
    /// not accumulate gets a full [`Ekf::predict`] (after a flush). On an error x is unchanged.
    pub fn predict_deferred<C: ?Sized, M: ProcessModel<C> + ?Sized>(
        &mut self,
        model: &mut M,
        ctx: &C,
    ) -> Result<(), EkfError> {
        if !model.accumulates() {
            self.flush(model)?;
            return self.predict(model, ctx);
        }
        self.ws.x_alt.copy_from_slice(&self.state.x);
        let res = model.accumulate(ctx, &mut self.state.x);
        normalize_quaternions(&self.state.layout, &mut self.state.x);
        let fail = match res {
            Err(e) => Some(Fail::Model(e)),
            Ok(()) if !all_finite(&self.state.x) => Some(Fail::NonFiniteState("predict")),
            Ok(()) => None,
        };
        if let Some(f) = fail {
            self.state.x.copy_from_slice(&self.ws.x_alt);
            return Err(f.named(model.name()));
        }
        self.state.pending = true;
        Ok(())
    }

    /// Whether P lags the mean (a deferred propagation not yet flushed).
    pub fn covariance_pending(&self) -> bool {
        self.state.pending
    }

    /// Forgets a pending propagation (after P was set anew, e.g. at initialisation). The
    /// caller resets the model's accumulator.
    pub fn discard_pending(&mut self) {
        self.state.pending = false;
    }

    /// P ← Φ P Φᵀ + Q with the model's accumulated Φ and Q, if a propagation is pending.
    pub fn flush<C: ?Sized, M: ProcessModel<C> + ?Sized>(
        &mut self,
        model: &mut M,
    ) -> Result<(), EkfError> {
        self.flush_pending(model).map_err(|e| e.named(model.name()))
    }

    /// [`Ekf::update`] on an engine whose covariance may be pending: `process` flushes it
    /// first, and only if the measurement applies.
    pub fn update_deferred<C, P, M>(
        &mut self,
        process: &mut P,
        model: &mut M,
        ctx: &C,
    ) -> Result<UpdateReport, EkfError>
    where
        C: ?Sized,
        P: ProcessModel<C> + ?Sized,
        M: MeasurementModel<C> + ?Sized,
    {
        self.update_model(model, ctx, |ekf: &mut Ekf| ekf.flush_pending(process))
    }

    /// P ← Φ P Φᵀ + Q with `model`'s accumulated Φ and Q, if a propagation is pending.
    fn flush_pending<C: ?Sized, M: ProcessModel<C> + ?Sized>(
        &mut self,
        model: &mut M,
    ) -> Result<(), Fail> {
        if !self.state.pending {
            return Ok(());
        }
        self.state.pending = false;
        let (n, n4) = (self.n, self.n4);
        self.ws.f.fill(0.0);
        self.ws.q.fill(0.0);
        let mut fw = MatWriter::new(&mut self.ws.f, n, n, n4);
        let mut qw = MatWriter::new(&mut self.ws.q, n, n, n4);
        model.take_accumulated(&mut fw, &mut qw);
        let (marked, q_rows) = (fw.footprint().off_diagonal_rows, qw.footprint().off_diagonal_rows);
        if let Some(fail) = self.propagate_written(marked, q_rows) {
            return Err(fail);
        }
        std::mem::swap(&mut self.state.p, &mut self.ws.p_new);
        Ok(())
    }
}
