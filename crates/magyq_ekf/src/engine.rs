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
use crate::writer::MatWriter;

/// Generic error-state EKF over a [`StateLayout`].
///
/// All buffers are allocated in [`Ekf::new`] / [`Ekf::with_capacity`]; `predict`, `update`
/// and `update_stacked` do not allocate (except to build an error value). On any error, x and
/// P are left unchanged.
pub struct Ekf {
    pub(crate) layout: StateLayout,
    /// Error-state dimension n (P is n × n).
    pub(crate) n: usize,
    /// Largest single measurement dimension.
    pub(crate) max_m: usize,
    /// Row capacity L of a stacked update (≥ max_m); the leading dimension of the stacked H, R, S.
    pub(crate) max_rows: usize,
    pub(crate) x: Vec<f64>,
    /// Backup of x during predict / candidate x during update.
    pub(crate) x_alt: Vec<f64>,
    /// P, its successor, F and Q: n × n, column-major with leading dimension n4 (the padding
    /// rows stay zero).
    pub(crate) p: Vec<f64>,
    pub(crate) p_new: Vec<f64>,
    pub(crate) f: Vec<f64>,
    pub(crate) q: Vec<f64>,
    /// Scratch of the propagation (F·P, or the structured path's pieces).
    pub(crate) tmp: Vec<f64>,
    pub(crate) tmp2: Vec<f64>,
    /// Rows of F that are not diagonal (structured propagation), and each row's slot in them.
    pub(crate) f_rows: Vec<usize>,
    pub(crate) f_slot: Vec<usize>,
    /// diag(F), and which rows of F are general (not diagonal).
    pub(crate) f_diag: Vec<f64>,
    pub(crate) f_general: Vec<bool>,
    /// H (m × n), R (m × m), y (m): leading dimension m for `update`, L for `update_stacked`.
    pub(crate) h: Vec<f64>,
    pub(crate) r: Vec<f64>,
    pub(crate) y: Vec<f64>,
    /// Noise variances of the rows of the block being applied (after decorrelation).
    pub(crate) r_diag: Vec<f64>,
    /// Cholesky factor of a non-diagonal block R (max_m × max_m).
    pub(crate) chol: Vec<f64>,
    /// Column indices and values of the non-zeros of one row of H.
    pub(crate) nz_idx: Vec<usize>,
    pub(crate) nz_val: Vec<f64>,
    /// Scratch of a scalar row (b, k, v; 3 × n4) for large n.
    pub(crate) kb: Vec<f64>,
    /// n rounded up to a multiple of 4: leading dimension of the working covariance.
    pub(crate) n4: usize,
    /// Working covariance of an update (n × n, leading dimension n4), and its checkpoint
    /// before a stacked block.
    pub(crate) pw: Vec<f64>,
    pub(crate) pw_ck: Vec<f64>,
    /// Whether every block applied to Pw since it was loaded went through the small-block
    /// kernel, which leaves Pw exactly symmetric outside its diagonal 4 × 4 tiles.
    pub(crate) pw_tiled: bool,
    /// The instruction set of the update kernels, detected once.
    pub(crate) arch: pulp::Arch,
    /// Accumulated correction δx of the update (padded to n4; the padding stays zero), and
    /// its checkpoint before a stacked block.
    pub(crate) dx: Vec<f64>,
    pub(crate) dx_ck: Vec<f64>,
    /// A consider direction of the current update, and (P − Pw) û: n each, see `consider.rs`.
    pub(crate) u_dir: Vec<f64>,
    pub(crate) dir_w: Vec<f64>,
    /// Row blocks of a stacked update: (model index, first row, rows, columns of H written).
    pub(crate) blocks: Vec<(usize, usize, usize, u64)>,
    /// A variance ceiling applied in every propagation (`ceiling.rs`), and how often it acted.
    pub(crate) ceiling: Option<Ceiling>,
    pub(crate) capped: u64,
    /// A deferred propagation is pending: P lags x (`deferred.rs`).
    pub(crate) pending: bool,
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
        let n = layout.dx_dim();
        let nx = layout.x_dim();
        let mm = max_meas_dim.max(1);
        let n4 = n.next_multiple_of(4);
        let l = max_stacked_rows.max(mm);
        let mut x = vec![0.0; nx];
        for b in layout.blocks() {
            if b.kind.is_quaternion() {
                x[b.x_offset] = 1.0;
            }
        }
        Self {
            layout,
            n,
            max_m: max_meas_dim,
            max_rows: l,
            x_alt: x.clone(),
            x,
            p: vec![0.0; n4 * n],
            p_new: vec![0.0; n4 * n],
            f: vec![0.0; n4 * n],
            q: vec![0.0; n4 * n],
            tmp: vec![0.0; n * n],
            tmp2: vec![0.0; 2 * n * n],
            f_rows: Vec::with_capacity(n),
            f_slot: vec![0; n],
            f_diag: vec![0.0; n],
            f_general: vec![false; n],
            h: vec![0.0; l * n],
            r: vec![0.0; l * l],
            y: vec![0.0; l],
            r_diag: vec![0.0; mm],
            chol: vec![0.0; mm * mm],
            nz_idx: vec![0; n],
            nz_val: vec![0.0; n],
            kb: vec![0.0; 3 * n4],
            n4,
            pw: vec![0.0; n4 * n],
            pw_ck: vec![0.0; n4 * n],
            pw_tiled: true,
            arch: pulp::Arch::new(),
            dx: vec![0.0; n4],
            dx_ck: vec![0.0; n4],
            u_dir: vec![0.0; n],
            dir_w: vec![0.0; n],
            blocks: Vec::with_capacity(l),
            ceiling: None,
            capped: 0,
            pending: false,
        }
    }

    /// The state layout.
    pub fn layout(&self) -> &StateLayout {
        &self.layout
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
        &self.x
    }

    /// Mutable nominal state. The caller must keep quaternion blocks unit.
    pub fn x_mut(&mut self) -> &mut [f64] {
        &mut self.x
    }

    /// Covariance entry P(i, j). Panics if out of range.
    pub fn p(&self, i: usize, j: usize) -> f64 {
        assert!(i < self.n && j < self.n, "P index ({i}, {j}) out of range");
        self.p[j * self.n4 + i]
    }

    /// Copies the diagonal of P into `out` (the first `min(out.len(), dx_dim)` entries).
    pub fn p_diagonal_into(&self, out: &mut [f64]) {
        for (k, o) in out.iter_mut().take(self.n).enumerate() {
            *o = self.p[k * self.n4 + k];
        }
    }

    /// Sets P = 0.
    pub fn set_p_zero(&mut self) {
        self.p.fill(0.0);
    }

    /// Writes `values` on the diagonal of P starting at (offset, offset). Panics if out of range.
    pub fn set_p_diagonal(&mut self, offset: usize, values: &[f64]) {
        assert!(offset + values.len() <= self.n, "P diagonal out of range");
        for (k, &v) in values.iter().enumerate() {
            let i = offset + k;
            self.p[i * self.n4 + i] = v;
        }
    }

    /// Sets P(i, j) = P(j, i) = v. Panics if out of range.
    pub fn set_p_entry(&mut self, i: usize, j: usize, v: f64) {
        assert!(i < self.n && j < self.n, "P index ({i}, {j}) out of range");
        self.p[j * self.n4 + i] = v;
        self.p[i * self.n4 + j] = v;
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
        if self.pending {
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
        self.f.fill(0.0);
        self.q.fill(0.0);
        self.x_alt.copy_from_slice(&self.x);
        let n4 = self.n4;
        let mut fw = MatWriter::new(&mut self.f, n, n, n4);
        let mut qw = MatWriter::new(&mut self.q, n, n, n4);
        let res = model(&mut self.x, &mut fw, &mut qw);
        let (marked, q_rows) = (fw.footprint().off_diagonal_rows, qw.footprint().off_diagonal_rows);
        if let Err(e) = res {
            self.x.copy_from_slice(&self.x_alt);
            return Err(Fail::Model(e));
        }
        let failed = self.propagate_written(marked, q_rows);
        normalize_quaternions(&self.layout, &mut self.x);
        if failed.is_some() || !all_finite(&self.x) {
            self.x.copy_from_slice(&self.x_alt);
            return Err(failed.unwrap_or(Fail::NonFiniteState("predict")));
        }
        std::mem::swap(&mut self.p, &mut self.p_new);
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
        Some(if !all_finite(&self.f) {
            Fail::NonFiniteInput("F")
        } else if !all_finite(&self.q) {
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
        let (y, h, r) = (&mut self.y[..m], &mut self.h[..m * n], &mut self.r[..m * m]);
        y.fill(0.0);
        h.fill(0.0);
        r.fill(0.0);
        let mut hw = MatWriter::new(h, m, n, m);
        self.u_dir.fill(0.0);
        let (applies, direction) =
            model(&self.x, y, &mut hw, &mut MatWriter::new(r, m, m, m), &mut self.u_dir)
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
        if !(all_finite(&self.y[..m])
            && all_finite(&self.h[..m * n])
            && all_finite(&self.r[..m * m]))
            && let Some(what) = non_finite_block(&self.y, &self.h, &self.r, n, m, 0, m)
        {
            return Err(Fail::NonFiniteInput(what));
        }
        before_p(self)?;
        self.load_working();
        self.dx.fill(0.0);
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
        retract(&self.layout, &self.x, &self.dx, &mut self.x_alt);
        if !(p_ok && all_finite(&self.x_alt)) {
            return Err(Fail::NonFiniteState("update"));
        }
        std::mem::swap(&mut self.p, &mut self.p_new);
        std::mem::swap(&mut self.x, &mut self.x_alt);
        Ok(())
    }
}

impl Clone for Ekf {
    fn clone(&self) -> Self {
        let mut e = Ekf::with_capacity(self.layout.clone(), self.max_m, self.max_rows);
        e.x.copy_from_slice(&self.x);
        e.p.copy_from_slice(&self.p);
        e
    }
}

impl std::fmt::Debug for Ekf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ekf")
            .field("layout", &self.layout)
            .field("max_meas_dim", &self.max_m)
            .field("max_stacked_rows", &self.max_rows)
            .field("x", &self.x)
            .field("p", &self.p.chunks_exact(self.n4).map(|c| &c[..self.n]).collect::<Vec<_>>())
            .finish()
    }
}
