//! `Ekf::update_stacked`: several measurement models applied as one update (math §10.2).
//!
//! Every model measures at the same prior x̂ into its own row block of one stacked H, y and
//! block-diagonal R; the blocks are then applied in order at that linearisation point.
//! Sequential updates would relinearise each model at the state corrected by the previous
//! ones; the two differ only at second order in the corrections (and not at all for linear
//! models, gating included).

use std::ops::DerefMut;

use crate::engine::Ekf;
use crate::error::{EkfError, Fail, ModelError};
use crate::model::MeasurementModel;
use crate::report::{Refusal, UpdateOutcome, UpdateReport};
use crate::update::{BlockOut, non_finite_block};
use crate::writer::MatWriter;

impl Ekf {
    /// Applies all `models` as one stacked update; `reports[i]` tells what happened to
    /// `models[i]` (`reports.len()` must equal `models.len()`).
    ///
    /// * Each model gets its own row block (rows in model order); `NotApplicable` ones take no
    ///   rows. All are evaluated at the same prior x̂.
    /// * A block with a non-finite innovation, H or R is `Refused` and dropped; the others go on.
    /// * Blocks are applied in model order, each in Joseph form
    ///   ([`Ekf::update`]'s algebra), all linearised at x̂. A block is χ² gated on its NIS given
    ///   the blocks applied before it (exactly what it would see in a sequential run of linear
    ///   models); a gated block leaves x̂, P and δx as they were and is reported `Gated`, a
    ///   block whose innovation covariance is not positive definite likewise `Refused`.
    ///   Reports carry the NIS.
    /// * Then one retraction x̂ ⊕ δx.
    ///
    /// The total of all models' `dim()` must not exceed [`Ekf::max_stacked_rows`] and each
    /// `dim()` must be in 1..=[`Ekf::max_meas_dim`] (else `Dimension`, nothing measured).
    ///
    /// # Errors
    /// On `Err` x and P are unchanged. A non-finite result of the retraction (`NonFiniteState`,
    /// named after the applied blocks joined by `+`) reports every block that would have been
    /// applied as `Refused`; after a model error (`Model`) or a `Dimension` error the reports
    /// are unspecified.
    pub fn update_stacked<C, M, B>(
        &mut self,
        models: &mut [B],
        ctx: &C,
        reports: &mut [UpdateReport],
    ) -> Result<(), EkfError>
    where
        C: ?Sized,
        M: MeasurementModel<C> + ?Sized,
        B: DerefMut<Target = M>,
    {
        let (n, l) = (self.n, self.max_rows);
        self.refuse_pending().map_err(|e| e.named("update_stacked"))?;
        if reports.len() != models.len() {
            return Err(Fail::Dimension { expected: models.len(), got: reports.len() }
                .named("update_stacked reports"));
        }
        let mut total = 0;
        for model in models.iter() {
            if model.consider_mask() != 0 || model.has_consider_direction() {
                return Err(Fail::Model(ModelError::new(
                    "consider states need sequential updates (stack_updates = false)",
                ))
                .named(model.name()));
            }
            let m = model.dim();
            if m == 0 || m > self.max_m {
                return Err(Fail::Dimension { expected: self.max_m, got: m }.named(model.name()));
            }
            total += m;
        }
        if total > l {
            return Err(Fail::Dimension { expected: l, got: total }.named("update_stacked rows"));
        }

        // Measure every model into its row block.
        self.ws.y[..l].fill(0.0);
        self.ws.h[..l * n].fill(0.0);
        self.ws.r[..l * l].fill(0.0);
        self.ws.blocks.clear();
        let mut row = 0;
        for (i, model) in models.iter_mut().enumerate() {
            let m = model.dim();
            reports[i] = UpdateReport::not_applicable(m);
            let mut hw = MatWriter::new(&mut self.ws.h[row..], m, n, l);
            let applies = model
                .measure(
                    ctx,
                    &self.state.x,
                    &mut self.ws.y[row..row + m],
                    &mut hw,
                    &mut MatWriter::new(&mut self.ws.r[row * l + row..], m, m, l),
                )
                .map_err(|e| Fail::Model(e).named(model.name()))?;
            let cols = hw.footprint().cols;
            if !applies {
                self.clear_rows(row, m);
                continue;
            }
            self.ws.blocks.push((i, row, m, cols));
            row += m;
        }
        // The blocks in order, each gated on its NIS given the blocks applied before it. A
        // block with a non-finite y, H or R is refused before P is touched (S or ỹ is then
        // non-finite) and its culprit named then.
        self.load_working();
        let mut applied = 0;
        for b in 0..self.ws.blocks.len() {
            let (i, r0, m, cols) = self.ws.blocks[b];
            let rep = &mut reports[i];
            rep.outcome = match self.apply_block(r0, m, l, models[i].chi2_gate(), cols) {
                BlockOut::Applied(nis) => {
                    rep.nis = nis;
                    UpdateOutcome::Applied
                }
                BlockOut::Gated(nis) => {
                    rep.nis = nis;
                    UpdateOutcome::Gated
                }
                refused => UpdateOutcome::Refused(
                    match non_finite_block(&self.ws.y, &self.ws.h, &self.ws.r, n, l, r0, m) {
                        Some(what) => Refusal::NonFiniteInput(what),
                        None if refused == BlockOut::NotPositiveDefinite => {
                            Refusal::NotPositiveDefinite
                        }
                        None => Refusal::NonFiniteState,
                    },
                ),
            };
            if rep.outcome == UpdateOutcome::Applied {
                self.ws.blocks[applied] = (i, r0, m, cols);
                applied += 1;
            }
        }
        self.ws.blocks.truncate(applied);
        if applied == 0 {
            return Ok(());
        }
        if let Err(fail) = self.commit_update() {
            let mut name = String::new();
            for &(i, ..) in &self.ws.blocks {
                reports[i].outcome = UpdateOutcome::Refused(Refusal::NonFiniteState);
                if !name.is_empty() {
                    name.push('+');
                }
                name.push_str(models[i].name());
            }
            return Err(fail.named(&name));
        }
        Ok(())
    }

    /// Zeroes the stacked rows `row..row + m` of y, H and R (leading dimension L).
    fn clear_rows(&mut self, row: usize, m: usize) {
        let l = self.max_rows;
        self.ws.y[row..row + m].fill(0.0);
        for j in 0..self.n {
            self.ws.h[j * l + row..j * l + row + m].fill(0.0);
        }
        for j in row..row + m {
            self.ws.r[j * l + row..j * l + row + m].fill(0.0);
        }
    }
}
