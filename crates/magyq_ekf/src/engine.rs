//! `Ekf`: the allocation-free predict/update engine.

use crate::block_kernel::BlockOut;
use crate::ceiling::Ceiling;
use crate::dense::all_finite;
use crate::error::{EkfError, Fail, ModelError};
use crate::layout::StateLayout;
use crate::model::{MeasurementModel, ProcessModel};
use crate::report::{UpdateOutcome, UpdateReport};
use crate::retract::{normalize_quaternions, retract};
use crate::scalar::non_finite_block;
use crate::state::EkfState;
use crate::workspace::{Workspace, WorkspaceReq};
use crate::writer::MatWriter;
use magyq_state::StateError;

/// Generic error-state EKF over a [`StateLayout`]: its [`EkfState`] (layout, x, P) and the
/// scratch [`Workspace`] of its steps.
///
/// All buffers are allocated in [`Ekf::new`] / [`Ekf::with_capacity`]; `predict`, `update`
/// and `update_stacked` do not allocate (except to build an error value). On any error, x and
/// P are left unchanged.
pub struct Ekf {
    pub(crate) state: EkfState,
    pub(crate) ws: Workspace,
    /// Error-state dimension n (P is n × n).
    pub(crate) n: usize,
    /// n rounded up to a multiple of 4: leading dimension of P, F, Q and the working covariance.
    pub(crate) n4: usize,
    /// Largest single measurement dimension.
    pub(crate) max_m: usize,
    /// Row capacity L of a stacked update (≥ max_m); the leading dimension of the stacked H, R, S.
    pub(crate) max_rows: usize,
    /// The instruction set of the update kernels, detected once.
    pub(crate) arch: pulp::Arch,
    /// A variance ceiling applied in every propagation (`ceiling.rs`).
    pub(crate) ceiling: Option<Ceiling>,
}

impl Ekf {
    /// Engine for `layout`, with measurement updates of up to `max_meas_dim` rows.
    ///
    /// x = 0 except quaternion blocks = (1, 0, 0, 0); P = 0. Stacked updates can hold
    /// `max_meas_dim` rows in total; use [`Ekf::with_capacity`] for more.
    pub fn new(layout: StateLayout, max_meas_dim: usize) -> Self {
        Self::with_capacity(layout, max_meas_dim, max_meas_dim)
    }

    /// Like [`Ekf::new`], with room for `max_stacked_rows` rows in one
    /// [`Ekf::update_stacked`] (raised to at least `max_meas_dim`).
    pub fn with_capacity(
        layout: StateLayout,
        max_meas_dim: usize,
        max_stacked_rows: usize,
    ) -> Self {
        let (nx, n) = (layout.x_dim(), layout.dx_dim());
        let state = EkfState::initial(layout);
        let mut ws = Workspace::new(nx, n, max_meas_dim, max_stacked_rows);
        ws.x_alt.copy_from_slice(&state.x);
        Self {
            state,
            ws,
            n,
            n4: n.next_multiple_of(4),
            max_m: max_meas_dim,
            max_rows: max_stacked_rows.max(max_meas_dim.max(1)),
            arch: pulp::Arch::new(),
            ceiling: None,
        }
    }

    /// The scratch an engine for `layout` with these capacities allocates (faer's
    /// `*_scratch()` sizing): everything but its [`EkfState`].
    pub fn workspace_req(
        layout: &StateLayout,
        max_meas_dim: usize,
        max_stacked_rows: usize,
    ) -> WorkspaceReq {
        Workspace::req(layout.x_dim(), layout.dx_dim(), max_meas_dim, max_stacked_rows)
    }

    /// The state (layout, x, P): cloned, it resumes the engine exactly ([`Ekf::restore`]).
    pub fn state(&self) -> &EkfState {
        &self.state
    }

    /// Replaces x and P (and the pending flag) by `state`'s, which must have this engine's
    /// layout; nothing changes on an error. Does not allocate.
    pub fn restore(&mut self, state: &EkfState) -> Result<(), StateError> {
        if state.layout != self.state.layout {
            let names = |l: &StateLayout| l.dx_names().join(", ");
            let reason = format!(
                "layout [{}] does not match the filter's [{}]",
                names(&state.layout),
                names(&self.state.layout)
            );
            return Err(StateError::invalid("ekf.layout", reason));
        }
        self.state.x.copy_from_slice(&state.x);
        self.state.p.copy_from_slice(&state.p);
        self.state.pending = state.pending;
        self.state.capped = state.capped;
        Ok(())
    }

    /// The state layout.
    pub fn layout(&self) -> &StateLayout {
        &self.state.layout
    }

    /// Maximum measurement dimension accepted by [`Ekf::update`].
    pub fn max_meas_dim(&self) -> usize {
        self.max_m
    }

    /// Maximum total rows of one [`Ekf::update_stacked`].
    pub fn max_stacked_rows(&self) -> usize {
        self.max_rows
    }

    /// Nominal state x (length `layout().x_dim()`).
    pub fn x(&self) -> &[f64] {
        &self.state.x
    }

    /// Mutable nominal state. The caller must keep quaternion blocks unit.
    pub fn x_mut(&mut self) -> &mut [f64] {
        &mut self.state.x
    }

    /// Covariance entry P(i, j). Panics if out of range.
    pub fn p(&self, i: usize, j: usize) -> f64 {
        assert!(i < self.n && j < self.n, "P index ({i}, {j}) out of range");
        self.state.p[j * self.n4 + i]
    }

    /// Copies the diagonal of P into `out` (the first `min(out.len(), dx_dim)` entries).
    pub fn p_diagonal_into(&self, out: &mut [f64]) {
        for (k, o) in out.iter_mut().take(self.n).enumerate() {
            *o = self.state.p[k * self.n4 + k];
        }
    }

    /// Sets P = 0.
    pub fn set_p_zero(&mut self) {
        self.state.p.fill(0.0);
    }

    /// Writes `values` on the diagonal of P starting at (offset, offset). Panics if out of range.
    pub fn set_p_diagonal(&mut self, offset: usize, values: &[f64]) {
        assert!(offset + values.len() <= self.n, "P diagonal out of range");
        for (k, &v) in values.iter().enumerate() {
            let i = offset + k;
            self.state.p[i * self.n4 + i] = v;
        }
    }

    /// Sets P(i, j) = P(j, i) = v. Panics if out of range.
    pub fn set_p_entry(&mut self, i: usize, j: usize, v: f64) {
        assert!(i < self.n && j < self.n, "P index ({i}, {j}) out of range");
        self.state.p[j * self.n4 + i] = v;
        self.state.p[i * self.n4 + j] = v;
    }

    /// Propagates x and P with a process model: P ← F P Fᵀ + Q.
    pub fn predict<C: ?Sized, M: ProcessModel<C> + ?Sized>(
        &mut self,
        model: &mut M,
        ctx: &C,
    ) -> Result<(), EkfError> {
        self.flush(model)?;
        self.predict_core(|x, f, q| model.predict(ctx, x, f, q)).map_err(|e| e.named(model.name()))
    }

    /// Applies one measurement update of a model.
    pub fn update<C: ?Sized, M: MeasurementModel<C> + ?Sized>(
        &mut self,
        model: &mut M,
        ctx: &C,
    ) -> Result<UpdateReport, EkfError> {
        self.refuse_pending().map_err(|e| e.named(model.name()))?;
        self.update_model(model, ctx, |_| Ok(()))
    }

    /// One update of `model`; `before_p` as in `update_core`.
    pub(crate) fn update_model<C, M, B>(
        &mut self,
        model: &mut M,
        ctx: &C,
        before_p: B,
    ) -> Result<UpdateReport, EkfError>
    where
        C: ?Sized,
        M: MeasurementModel<C> + ?Sized,
        B: FnOnce(&mut Self) -> Result<(), Fail>,
    {
        let (m, gate, consider) = (model.dim(), model.chi2_gate(), model.consider_mask());
        let gain = model.consider_gain();
        if !(0.0..=1.0).contains(&gain) {
            return Err(EkfError::Model {
                model: model.name().to_string(),
                source: ModelError::new(format!("consider_gain {gain} is outside [0, 1]")),
            });
        }
        self.update_core(
            m,
            gate,
            (consider, gain),
            |x, y, h, r, u| {
                let applies = model.measure(ctx, x, y, h, r)?;
                Ok((applies, applies && model.consider_direction(x, u)))
            },
            before_p,
        )
        .map_err(|e| e.named(model.name()))
    }

    /// An update on a pending (deferred, not flushed) covariance would use a P that lags x.
    pub(crate) fn refuse_pending(&self) -> Result<(), Fail> {
        if self.state.pending {
            return Err(Fail::Model(ModelError::new(
                "the covariance propagation is deferred: flush it or use update_deferred",
            )));
        }
        Ok(())
    }

    /// [`Ekf::predict`] with a closure `(x, F, Q)`; `name` is used in errors.
    pub fn predict_with<F>(&mut self, name: &str, f: F) -> Result<(), EkfError>
    where
        F: FnOnce(&mut [f64], &mut MatWriter<'_>, &mut MatWriter<'_>) -> Result<(), ModelError>,
    {
        self.refuse_pending().map_err(|e| e.named(name))?;
        self.predict_core(f).map_err(|e| e.named(name))
    }

    /// [`Ekf::update`] with a closure `(x, y, H, R)` of `m` rows; `name` is used in errors.
    pub fn update_with<F>(
        &mut self,
        name: &str,
        m: usize,
        chi2_gate: Option<f64>,
        f: F,
    ) -> Result<UpdateReport, EkfError>
    where
        F: FnOnce(
            &[f64],
            &mut [f64],
            &mut MatWriter<'_>,
            &mut MatWriter<'_>,
        ) -> Result<bool, ModelError>,
    {
        self.refuse_pending().map_err(|e| e.named(name))?;
        self.update_core(
            m,
            chi2_gate,
            (0, 0.0),
            |x, y, h, r, _| Ok((f(x, y, h, r)?, false)),
            |_| Ok(()),
        )
        .map_err(|e| e.named(name))
    }

    fn predict_core<F>(&mut self, model: F) -> Result<(), Fail>
    where
        F: FnOnce(&mut [f64], &mut MatWriter<'_>, &mut MatWriter<'_>) -> Result<(), ModelError>,
    {
        let n = self.n;
        self.ws.f.fill(0.0);
        self.ws.q.fill(0.0);
        self.ws.x_alt.copy_from_slice(&self.state.x);
        let n4 = self.n4;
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
        if self.propagate_covariance(marked, q_rows) {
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

    /// One update; `before_p` runs once the measurement applies, before P is read (a pending
    /// deferred propagation is flushed there).
    pub(crate) fn update_core<F, B>(
        &mut self,
        m: usize,
        gate: Option<f64>,
        (consider, consider_gain): (u64, f64),
        model: F,
        before_p: B,
    ) -> Result<UpdateReport, Fail>
    where
        B: FnOnce(&mut Self) -> Result<(), Fail>,
        F: FnOnce(
            &[f64],
            &mut [f64],
            &mut MatWriter<'_>,
            &mut MatWriter<'_>,
            &mut [f64],
        ) -> Result<(bool, bool), ModelError>,
    {
        let n = self.n;
        if m == 0 || m > self.max_m {
            return Err(Fail::Dimension { expected: self.max_m, got: m });
        }
        let (y, h, r) = (&mut self.ws.y[..m], &mut self.ws.h[..m * n], &mut self.ws.r[..m * m]);
        y.fill(0.0);
        h.fill(0.0);
        r.fill(0.0);
        let mut hw = MatWriter::new(h, m, n, m);
        self.ws.u_dir.fill(0.0);
        let (applies, direction) =
            model(&self.state.x, y, &mut hw, &mut MatWriter::new(r, m, m, m), &mut self.ws.u_dir)
                .map_err(Fail::Model)?;
        let cols = hw.footprint().cols;
        if !applies {
            return Ok(UpdateReport {
                outcome: UpdateOutcome::NotApplicable,
                nis: f64::NAN,
                dim: m,
            });
        }
        // One cheap check of everything; only on failure find the culprit.
        if !(all_finite(&self.ws.y[..m])
            && all_finite(&self.ws.h[..m * n])
            && all_finite(&self.ws.r[..m * m]))
            && let Some(what) = non_finite_block(&self.ws.y, &self.ws.h, &self.ws.r, n, m, 0, m)
        {
            return Err(Fail::NonFiniteInput(what));
        }
        before_p(self)?;
        self.load_working();
        self.ws.dx.fill(0.0);
        let nis = match self.apply_block(0, m, m, gate, cols) {
            BlockOut::Applied(nis) => nis,
            BlockOut::Gated(nis) => {
                return Ok(UpdateReport { outcome: UpdateOutcome::Gated, nis, dim: m });
            }
            BlockOut::NotPositiveDefinite => return Err(Fail::NotPositiveDefinite),
            BlockOut::NonFinite => return Err(Fail::NonFiniteState("update")),
        };
        if direction {
            self.keep_consider_subspace(consider, consider_gain);
        }
        if consider != 0 {
            // (after a direction too: the masked block then is P's exactly, not up to rounding)
            self.keep_consider_states(consider, consider_gain);
        }
        self.commit_update()?;
        Ok(UpdateReport { outcome: UpdateOutcome::Applied, nis, dim: m })
    }

    /// x ← x ⊕ δx and P ← Pw when both are finite (else nothing changes).
    pub(crate) fn commit_update(&mut self) -> Result<(), Fail> {
        let p_ok = self.store_working();
        retract(&self.state.layout, &self.state.x, &self.ws.dx, &mut self.ws.x_alt);
        if !(p_ok && all_finite(&self.ws.x_alt)) {
            return Err(Fail::NonFiniteState("update"));
        }
        std::mem::swap(&mut self.state.p, &mut self.ws.p_new);
        std::mem::swap(&mut self.state.x, &mut self.ws.x_alt);
        Ok(())
    }
}

impl Clone for Ekf {
    /// The same state, capacities and variance ceiling, with a workspace of its own.
    fn clone(&self) -> Self {
        let mut e = Ekf::with_capacity(self.state.layout.clone(), self.max_m, self.max_rows);
        e.state.clone_from(&self.state);
        e.ceiling = self.ceiling;
        e
    }
}

impl std::fmt::Debug for Ekf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ekf")
            .field("layout", &self.state.layout)
            .field("max_meas_dim", &self.max_m)
            .field("max_stacked_rows", &self.max_rows)
            .field("x", &self.state.x)
            .field(
                "p",
                &self.state.p.chunks_exact(self.n4).map(|c| &c[..self.n]).collect::<Vec<_>>(),
            )
            .finish()
    }
}
