//! The measurement update, start to end.
//!
//! [`Ekf::update`] → `update_core`: the model writes y, H and R (and says whether it applies);
//! they are checked finite; P is copied into the working covariance Pw → `apply_block`: the
//! rows go to the 3-row block kernel (`kernels/update.rs`) when m ≤ 3 and n ≤ 12, else to the
//! textbook Joseph update (`reference::update`); both gate on the NIS before touching Pw →
//! the consider states and directions, if any (`consider.rs`) → `commit_update`: Pw
//! symmetrised into P's successor, x ⊕ δx per block (`retract.rs`), both swapped in only when
//! finite. [`Ekf::update_stacked`] (`stacked.rs`) runs `apply_block` once per model.

use crate::dense::{
    Pairs, all_finite, symmetrize_dispatched, view, view_ld, view_mut, view_mut_ld,
};
use crate::engine::Ekf;
use crate::error::{EkfError, Fail, ModelError};
use crate::kernels::update::{self as kernel, Block};
use crate::model::MeasurementModel;
use crate::reference::{self, Measurement};
use crate::report::{UpdateOutcome, UpdateReport};
use crate::retract::retract;
use crate::writer::MatWriter;

/// What a block of rows did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum BlockOut {
    /// Applied (NIS).
    Applied(f64),
    /// Above the gate (NIS); nothing changed.
    Gated(f64),
    /// S not positive definite; nothing changed.
    NotPositiveDefinite,
    /// The innovation or the NIS is not a number (or the innovation infinite); nothing changed.
    NonFinite,
}

impl Ekf {
    /// Applies one measurement update of a model.
    pub fn update<C: ?Sized, M: MeasurementModel<C> + ?Sized>(
        &mut self,
        model: &mut M,
        ctx: &C,
    ) -> Result<UpdateReport, EkfError> {
        self.refuse_pending().map_err(|e| e.named(model.name()))?;
        self.update_model(model, ctx, |_| Ok(()))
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

    /// Pw ← P (both padded, padding rows zero) and δx ← 0.
    pub(crate) fn load_working(&mut self) {
        self.ws.pw.copy_from_slice(&self.state.p);
        self.ws.pw_tiled = true;
        self.ws.dx.fill(0.0);
    }

    /// Applies rows `row..row + m` of y, H and R (leading dimension `ld`) to Pw and δx as one
    /// block, gated on `gate`; `cols` marks the columns of H the model wrote (H is zero
    /// elsewhere). Unless the outcome is `Applied`, Pw and δx are unchanged.
    pub(crate) fn apply_block(
        &mut self,
        row: usize,
        m: usize,
        ld: usize,
        gate: Option<f64>,
        cols: u64,
    ) -> BlockOut {
        let (n, n4, ws) = (self.n, self.n4, &mut self.ws);
        if kernel::applies(m, n4) {
            let (h, r, y) = (&ws.h[..], &ws.r[..], &ws.y[..]);
            let blk =
                Block { pw: &mut ws.pw, n, n4, h, r, y, ld, row, m, dx: &mut ws.dx, gate, cols };
            return blk.apply(self.arch);
        }
        let rows = Measurement {
            y: view(&ws.y[row..], m, 1),
            h: view_ld(&ws.h[row..], m, n, ld),
            r: view_ld(&ws.r[row * ld + row..], m, m, ld),
        };
        let (pw, dx) = (view_mut_ld(&mut ws.pw, n, n, n4), view_mut(&mut ws.dx, n, 1));
        let out = reference::update(pw, dx, rows, gate, &mut ws.joseph);
        if matches!(out, BlockOut::Applied(_)) {
            // Pw is symmetric only up to rounding now: the commit averages every pair.
            ws.pw_tiled = false;
        }
        out
    }

    /// x ← x ⊕ δx and P ← ½(Pw + Pwᵀ) when both are finite (else nothing changes).
    pub(crate) fn commit_update(&mut self) -> Result<(), Fail> {
        // After the block kernel only, Pw is exactly symmetric outside its diagonal 4 × 4 tiles.
        let pairs = if self.ws.pw_tiled { Pairs::DiagonalTiles } else { Pairs::All };
        let p_ok = symmetrize_dispatched(self.arch, &mut self.ws.pw, self.n, self.n4, pairs);
        retract(&self.state.layout, &self.state.x, &self.ws.dx, &mut self.ws.x_alt);
        if !(p_ok && all_finite(&self.ws.x_alt)) {
            return Err(Fail::NonFiniteState("update"));
        }
        std::mem::swap(&mut self.state.p, &mut self.ws.pw);
        std::mem::swap(&mut self.state.x, &mut self.ws.x_alt);
        Ok(())
    }
}

/// The first non-finite quantity of the row block `row..row + m` ("innovation", "H" or "R");
/// H and R have leading dimension `ld`.
pub(crate) fn non_finite_block(
    y: &[f64],
    h: &[f64],
    r: &[f64],
    n: usize,
    ld: usize,
    row: usize,
    m: usize,
) -> Option<&'static str> {
    if !all_finite(&y[row..row + m]) {
        return Some("innovation");
    }
    if !(0..n).all(|j| all_finite(&h[j * ld + row..j * ld + row + m])) {
        return Some("H");
    }
    if !(row..row + m).all(|j| all_finite(&r[j * ld + row..j * ld + row + m])) {
        return Some("R");
    }
    None
}
