//! The propagation, start to end.
//!
//! [`Ekf::predict`] → `predict_core`: the model propagates x and writes F and Q (each writer
//! records the rows it wrote off the diagonal) → `propagate_written`: the variance ceiling
//! (`ceiling.rs`), then P_new = F P Fᵀ + Q by the small-filter kernel (`kernels/predict.rs`)
//! when n ≤ 12 and only the first four rows of F are general, else by the textbook
//! `reference::predict` → x and P swapped in only when finite. `deferred.rs` runs the same
//! `propagate_written` once for many steps.

use crate::dense::all_finite;
use crate::engine::Ekf;
use crate::error::{EkfError, Fail, ModelError};
use crate::kernels::predict::{self as kernel, Lead};
use crate::model::ProcessModel;
use crate::reference;
use crate::retract::normalize_quaternions;
use crate::writer::MatWriter;

impl Ekf {
    /// Propagates x and P with a process model: P ← F P Fᵀ + Q.
    pub fn predict<C: ?Sized, M: ProcessModel<C> + ?Sized>(
        &mut self,
        model: &mut M,
        ctx: &C,
    ) -> Result<(), EkfError> {
        self.flush(model)?;
        self.predict_core(|x, f, q| model.predict(ctx, x, f, q)).map_err(|e| e.named(model.name()))
    }

    /// [`Ekf::predict`] with a closure `(x, F, Q)`; `name` is used in errors.
    pub fn predict_with<F>(&mut self, name: &str, f: F) -> Result<(), EkfError>
    where
        F: FnOnce(&mut [f64], &mut MatWriter<'_>, &mut MatWriter<'_>) -> Result<(), ModelError>,
    {
        self.refuse_pending().map_err(|e| e.named(name))?;
        self.predict_core(f).map_err(|e| e.named(name))
    }

    fn predict_core<F>(&mut self, model: F) -> Result<(), Fail>
    where
        F: FnOnce(&mut [f64], &mut MatWriter<'_>, &mut MatWriter<'_>) -> Result<(), ModelError>,
    {
        let (n, n4) = (self.n, self.n4);
        self.ws.f.fill(0.0);
        self.ws.q.fill(0.0);
        self.ws.x_alt.copy_from_slice(&self.state.x);
        let mut fw = MatWriter::new(&mut self.ws.f, n, n, n4);
        let mut qw = MatWriter::new(&mut self.ws.q, n, n, n4);
        let res = model(&mut self.state.x, &mut fw, &mut qw);
        let (marked, q_rows) = (fw.footprint().off_diagonal_rows, qw.footprint().off_diagonal_rows);
        if let Err(e) = res {
            self.state.x.copy_from_slice(&self.ws.x_alt);
            return Err(Fail::Model(e));
        }
        let failed = self.propagate_written(marked, q_rows);
        normalize_quaternions(&self.state.layout, &mut self.state.x);
        if failed.is_some() || !all_finite(&self.state.x) {
            self.state.x.copy_from_slice(&self.ws.x_alt);
            return Err(failed.unwrap_or(Fail::NonFiniteState("predict")));
        }
        std::mem::swap(&mut self.state.p, &mut self.ws.p_new);
        Ok(())
    }

    /// P_new ← F P Fᵀ + Q from the F and Q written (rows `marked` / `q_rows` not diagonal),
    /// after the variance ceiling; the failure, naming the culprit, when P_new is not finite.
    pub(crate) fn propagate_written(&mut self, mut marked: u64, mut q_rows: u64) -> Option<Fail> {
        self.shape_for_ceiling(&mut marked, &mut q_rows);
        // A NaN/Inf in F or Q always makes F P Fᵀ + Q non-finite, so F and Q are only
        // inspected (to name the culprit) when the result is non-finite.
        let arch = self.arch;
        let finite = match arch.dispatch(Propagation { ekf: self, marked, q_rows }) {
            Some(finite) => finite,
            None => {
                let ws = &mut self.ws;
                let fpq = [&ws.f[..], &self.state.p[..], &ws.q[..]];
                reference::predict(self.n, self.n4, fpq, &mut ws.fp, &mut ws.p_new)
            }
        };
        if finite {
            return None;
        }
        Some(if !all_finite(&self.ws.f) {
            Fail::NonFiniteInput("F")
        } else if !all_finite(&self.ws.q) {
            Fail::NonFiniteInput("Q")
        } else {
            Fail::NonFiniteState("predict")
        })
    }
}

/// The small-filter kernel under the CPU's vector instructions (pulp's run-time dispatch):
/// whether P_new is finite, or `None` when F is not the kernel's.
struct Propagation<'a> {
    ekf: &'a mut Ekf,
    marked: u64,
    q_rows: u64,
}

impl pulp::WithSimd for Propagation<'_> {
    type Output = Option<bool>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Option<bool> {
        let Propagation { ekf, marked, q_rows } = self;
        let (n, n4, ws) = (ekf.n, ekf.n4, &mut ekf.ws);
        if !kernel::applies(&ws.f, n, n4, marked) {
            return None;
        }
        let (p, f, q, out) = (&ekf.state.p, &ws.f[..], &mut ws.q, &mut ws.p_new);
        let lead = Lead { p, f, q, out, n, n4, q_rows };
        // With the features enabled here (x86-v3 at most), four f64 lanes means AVX2 + FMA.
        Some(if S::F64_LANES >= 4 { lead.run::<true>() } else { lead.run::<false>() })
    }
}
