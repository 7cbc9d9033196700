//! `Ekf`: the engine's state, workspace and capacities, and access to x and P. Its steps are
//! `predict.rs` and `update.rs` (with `stacked.rs`, `deferred.rs`, `consider.rs`,
//! `ceiling.rs`).

use crate::ceiling::Ceiling;
use crate::error::{Fail, ModelError};
use crate::kernels::W;
use crate::layout::StateLayout;
use crate::state::EkfState;
use crate::workspace::{Workspace, WorkspaceReq};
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
            n4: n.next_multiple_of(W),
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

    /// An update on a pending (deferred, not flushed) covariance would use a P that lags x.
    pub(crate) fn refuse_pending(&self) -> Result<(), Fail> {
        if self.state.pending {
            return Err(Fail::Model(ModelError::new(
                "the covariance propagation is deferred: flush it or use update_deferred",
            )));
        }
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
