//! Named per-sample diagnostics: a schema of column names fixed when the filter is built, the
//! values after the last step, and typed handles ([`Slot`], [`Slots`]) that the filter writes
//! through, so no code computes a column index by hand.
//!
//! A filter declares its columns once with a [`DiagnosticsBuilder`], keeps the handles it got,
//! and writes `diag.set(slot, v)`; readers find a column by name once
//! ([`DiagnosticsSchema::slot`]) and read it at every sample.

use magyq_sensors::FieldState;
use magyq_state::StateError;

/// Handle of one diagnostic column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot(usize);

impl Slot {
    /// The column's position in [`Diagnostics::values`] (for readers holding the values as a
    /// slice, e.g. a run's sink).
    pub fn index(self) -> usize {
        self.0
    }
}

/// Handle of consecutive diagnostic columns (a state vector, a covariance diagonal).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slots {
    start: usize,
    len: usize,
}

impl Slots {
    /// Number of columns.
    pub fn len(self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(self) -> bool {
        self.len == 0
    }
}

/// The names of a filter's diagnostics, in output order.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DiagnosticsSchema {
    names: Vec<String>,
}

impl DiagnosticsSchema {
    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The column called `name`.
    pub fn slot(&self, name: &str) -> Option<Slot> {
        self.names.iter().position(|n| n == name).map(Slot)
    }
}

/// Declares the columns of a filter, in output order, each with its value before the first
/// step.
#[derive(Debug, Clone, Default)]
pub struct DiagnosticsBuilder {
    names: Vec<String>,
    initial: Vec<f64>,
}

impl DiagnosticsBuilder {
    /// An empty schema.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the column `name`, holding `initial` until written.
    pub fn slot(&mut self, name: impl Into<String>, initial: f64) -> Slot {
        self.names.push(name.into());
        self.initial.push(initial);
        Slot(self.names.len() - 1)
    }

    /// Adds consecutive columns, each a name and its value until written.
    pub fn slots<S: Into<String>>(&mut self, columns: impl IntoIterator<Item = (S, f64)>) -> Slots {
        let start = self.names.len();
        for (name, initial) in columns {
            self.slot(name, initial);
        }
        Slots { start, len: self.names.len() - start }
    }

    /// The diagnostics, at their initial values.
    pub fn build(self) -> Diagnostics {
        Diagnostics { schema: DiagnosticsSchema { names: self.names }, values: self.initial }
    }
}

/// A filter's diagnostics: the schema and the values after the last step (NaN where not
/// defined).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diagnostics {
    schema: DiagnosticsSchema,
    values: Vec<f64>,
}

impl Diagnostics {
    /// The schema.
    pub fn schema(&self) -> &DiagnosticsSchema {
        &self.schema
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        self.schema.names()
    }

    /// The values, one per name.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The value of column `slot`.
    pub fn get(&self, slot: Slot) -> f64 {
        self.values[slot.0]
    }

    /// The value of the column called `name`.
    pub fn by_name(&self, name: &str) -> Option<f64> {
        self.schema.slot(name).map(|s| self.get(s))
    }

    /// Sets column `slot`.
    pub fn set(&mut self, slot: Slot, v: f64) {
        self.values[slot.0] = v;
    }

    /// Sets a 0/1 flag column.
    pub fn set_flag(&mut self, slot: Slot, on: bool) {
        self.set(slot, f64::from(u8::from(on)));
    }

    /// The values of the columns `slots`, to write.
    pub fn slice_mut(&mut self, slots: Slots) -> &mut [f64] {
        &mut self.values[slots.start..slots.start + slots.len]
    }

    /// The values of the columns `slots`.
    pub fn slice(&self, slots: Slots) -> &[f64] {
        &self.values[slots.start..slots.start + slots.len]
    }

    /// Takes back values saved from [`Self::values`] of the same schema (a state restore);
    /// `slot` names the state entry in the error for another length.
    pub fn restore(&mut self, slot: &str, values: &[f64]) -> Result<(), StateError> {
        if values.len() != self.values.len() {
            return Err(StateError::invalid(slot, "diagnostics of another length"));
        }
        self.values.copy_from_slice(values);
        Ok(())
    }
}

/// The columns of one field detector (`det.<field>.in_period`, `det.<field>.earth_reference`,
/// and with `period_id` `det.<field>.period_id`), and how a [`FieldState`] fills them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DetectorSlots {
    in_period: Slot,
    earth_reference: Slot,
    period_id: Option<Slot>,
}

impl DetectorSlots {
    /// Declares the columns of detector `field` (`mag`, `acc`), NaN until written.
    pub(crate) fn declare(b: &mut DiagnosticsBuilder, field: &str, period_id: bool) -> Self {
        Self {
            in_period: b.slot(format!("det.{field}.in_period"), f64::NAN),
            earth_reference: b.slot(format!("det.{field}.earth_reference"), f64::NAN),
            period_id: period_id.then(|| b.slot(format!("det.{field}.period_id"), f64::NAN)),
        }
    }

    /// Writes the detector's state: in a period, in one with an Earth reference, its id.
    pub(crate) fn write(&self, d: &mut Diagnostics, state: &FieldState) {
        d.set_flag(self.in_period, state.in_period);
        d.set_flag(self.earth_reference, state.in_period && state.earth_reference);
        if let Some(s) = self.period_id {
            d.set(s, state.period_id as f64);
        }
    }

    /// Sets every column to `v`.
    pub(crate) fn fill(&self, d: &mut Diagnostics, v: f64) {
        for s in
            [Some(self.in_period), Some(self.earth_reference), self.period_id].into_iter().flatten()
        {
            d.set(s, v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_keep_their_declared_order_names_and_initial_values() {
        let mut b = DiagnosticsBuilder::new();
        let init = b.slot("initialised", 0.0);
        let x = b.slots([("x.a", f64::NAN), ("x.b", f64::NAN)]);
        let det = DetectorSlots::declare(&mut b, "mag", true);
        let mut d = b.build();
        let names = ["initialised", "x.a", "x.b", "det.mag.in_period"];
        assert_eq!(&d.names()[..4], names.map(String::from).as_slice());
        assert_eq!(d.names()[5], "det.mag.period_id");
        assert_eq!(d.values()[0], 0.0);
        assert!(d.values()[1..].iter().all(|v| v.is_nan()));
        d.set_flag(init, true);
        d.slice_mut(x).copy_from_slice(&[2.0, 3.0]);
        let state = FieldState {
            in_period: true,
            earth_reference: false,
            period_id: 7,
            ..FieldState::default()
        };
        det.write(&mut d, &state);
        assert_eq!(d.values(), &[1.0, 2.0, 3.0, 1.0, 0.0, 7.0]);
        assert_eq!(d.by_name("x.b"), Some(3.0));
        assert_eq!(d.schema().slot("det.mag.period_id").map(Slot::index), Some(5));
        assert_eq!(d.by_name("nope"), None);
        assert_eq!(d.slice(x), &[2.0, 3.0]);
        det.fill(&mut d, f64::NAN);
        assert!(d.values()[3..].iter().all(|v| v.is_nan()));
    }

    #[test]
    fn restore_checks_the_length() {
        let mut b = DiagnosticsBuilder::new();
        b.slots([("a", 0.0), ("b", 0.0)]);
        let mut d = b.build();
        assert!(d.restore("filter", &[1.0]).is_err());
        assert_eq!(d.values(), &[0.0, 0.0], "left as it was");
        d.restore("filter", &[1.0, f64::INFINITY]).unwrap();
        assert_eq!(d.values(), &[1.0, f64::INFINITY]);
    }
}
