//! Model traits: what a process or measurement model gives the engine.

use magyq_state::{PartState, StateError};

use crate::error::ModelError;
use crate::writer::MatWriter;

/// Propagates the nominal state and writes the error-state transition F and the discrete process noise Q.
pub trait ProcessModel<C: ?Sized>: Send {
    /// Model name, used in errors (should not allocate).
    fn name(&self) -> &str;
    /// `x`: nominal state (x_dim), propagated in place. `f`, `q`: dx_dim × dx_dim, zeroed by the engine before the call.
    fn predict(
        &mut self,
        ctx: &C,
        x: &mut [f64],
        f: &mut MatWriter<'_>,
        q: &mut MatWriter<'_>,
    ) -> Result<(), ModelError>;
    /// Whether the model can defer its covariance propagation ([`Self::accumulate`]). False
    /// by default.
    fn accumulates(&self) -> bool {
        false
    }
    /// Deferred covariance propagation (`Ekf::predict_deferred`): propagates `x` as
    /// [`Self::predict`] does and folds this step's transition and noise into the model's own
    /// accumulator instead of writing F and Q. Only called when [`Self::accumulates`].
    fn accumulate(&mut self, ctx: &C, x: &mut [f64]) -> Result<(), ModelError> {
        let _ = (ctx, x);
        Err(ModelError::new("this process model cannot defer its covariance propagation"))
    }
    /// Writes the transition Φ and the noise Q accumulated since the last call into `f` and
    /// `q` (zeroed by the engine, dx × dx) and empties the accumulator. Called by the engine
    /// before P is next used.
    fn take_accumulated(&mut self, f: &mut MatWriter<'_>, q: &mut MatWriter<'_>) {
        let _ = (f, q);
    }
    /// The model's own memory (last readings, accumulators, learned references), to resume a
    /// run exactly; `None` (the default) for a model without memory. Never its scratch.
    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        Ok(None)
    }
    /// Takes the memory [`Self::part_state`] saved; `slot` names the model in errors. The
    /// default accepts only `None`.
    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        magyq_state::no_memory(slot, state)
    }
}

/// One measurement update: innovation y = z − h(x̂), its Jacobian H w.r.t. the error state, and R.
pub trait MeasurementModel<C: ?Sized>: Send {
    /// Model name, used in errors (should not allocate).
    fn name(&self) -> &str;
    /// Number of rows m (1 ≤ m ≤ the engine's max_meas_dim).
    fn dim(&self) -> usize;
    /// Reject the update when NIS = yᵀS⁻¹y exceeds this.
    fn chi2_gate(&self) -> Option<f64> {
        None
    }
    /// Counters of the model's own policies (e.g. rejected readings), for the run summary;
    /// called once per run, never per sample. None by default.
    fn counters(&self) -> Vec<(&'static str, u64)> {
        Vec::new()
    }
    /// Error-state components this update leaves unchanged, with their covariance block
    /// (Schmidt–Kalman consider states): bit j = component j of δx. The other components are
    /// corrected as by the optimal update. Not supported by stacked updates. None by default.
    fn consider_mask(&self) -> u64 {
        0
    }
    /// The fraction β ∈ [0, 1] of their optimal correction the consider states receive: 0 is
    /// the Schmidt–Kalman consider update, 1 the optimal update, between a partial update
    /// (Brink 2017, "Partial-update Schmidt–Kalman filter", JGCD 40(9)); P is the Joseph form
    /// of that gain in every case. 0 by default.
    fn consider_gain(&self) -> f64 {
        0.0
    }
    /// A direction of δx this update must not change either (a consider direction, e.g. the
    /// heading direction of the attitude error for a tilt-only update), written into `u`
    /// (dx_dim, zeroed by the engine; any length). Called after `measure` returned true, with
    /// the same x. The other directions are corrected as by the optimal update. Models that
    /// return true must say so in [`Self::has_consider_direction`]. False (none) by default.
    fn consider_direction(&self, x: &[f64], u: &mut [f64]) -> bool {
        let _ = (x, u);
        false
    }
    /// Whether [`Self::consider_direction`] gives directions (stacked updates refuse them).
    fn has_consider_direction(&self) -> bool {
        false
    }
    /// The model's own memory (last readings, accumulators, learned references), to resume a
    /// run exactly; `None` (the default) for a model without memory. Never its scratch.
    fn part_state(&self) -> Result<Option<PartState>, StateError> {
        Ok(None)
    }
    /// Takes the memory [`Self::part_state`] saved; `slot` names the model in errors. The
    /// default accepts only `None`.
    fn restore_part_state(
        &mut self,
        slot: &str,
        state: Option<&PartState>,
    ) -> Result<(), StateError> {
        magyq_state::no_memory(slot, state)
    }
    /// Returns `Ok(false)` when the update does not apply at this epoch (then nothing is changed).
    /// `y`: m, `h`: m × dx_dim, `r`: m × m; all zeroed by the engine before the call.
    fn measure(
        &mut self,
        ctx: &C,
        x: &[f64],
        y: &mut [f64],
        h: &mut MatWriter<'_>,
        r: &mut MatWriter<'_>,
    ) -> Result<bool, ModelError>;
}
