//! The EKF pipeline's diagnostics: `initialised`, per field detector its period flags and id,
//! per update its status code and NIS, the state x and diag(P) (named by the layout).

use magyq_ekf::{Ekf, StateLayout, UpdateOutcome, UpdateReport};
use magyq_sensors::FieldState;

use super::UpdateCounts;
use crate::diagnostics::{DetectorSlots, Diagnostics, DiagnosticsBuilder, Slot, Slots};

/// Handles of the pipeline's diagnostics.
#[derive(Debug, Clone)]
pub(super) struct EkfSlots {
    initialised: Slot,
    /// Magnetic and acceleration detectors, when configured.
    detectors: [Option<DetectorSlots>; 2],
    updates: Vec<UpdateSlots>,
    x: Slots,
    p: Slots,
}

/// `upd.<i>.<name>.status` and `.nis` of one update.
#[derive(Debug, Clone, Copy)]
struct UpdateSlots {
    status: Slot,
    nis: Slot,
}

impl EkfSlots {
    /// Declares the columns, every one NaN until written: `initialised`,
    /// `det.{mag,acc}.{in_period,earth_reference,period_id}` of the configured detectors,
    /// `upd.<i>.<name>.{status,nis}`, `x.<name>`, `P.<name>`.
    pub(super) fn declare<'a>(
        detectors: [bool; 2],
        updates: impl Iterator<Item = &'a str>,
        layout: &StateLayout,
    ) -> (Self, Diagnostics) {
        let mut b = DiagnosticsBuilder::new();
        let initialised = b.slot("initialised", f64::NAN);
        let [mag, acc] = detectors;
        let detectors = [(mag, "mag"), (acc, "acc")]
            .map(|(on, field)| on.then(|| DetectorSlots::declare(&mut b, field, true)));
        let updates = updates
            .enumerate()
            .map(|(i, name)| UpdateSlots {
                status: b.slot(format!("upd.{i}.{name}.status"), f64::NAN),
                nis: b.slot(format!("upd.{i}.{name}.nis"), f64::NAN),
            })
            .collect();
        let x = b.slots(layout.x_names().into_iter().map(|n| (format!("x.{n}"), f64::NAN)));
        let p = b.slots(layout.dx_names().into_iter().map(|n| (format!("P.{n}"), f64::NAN)));
        (Self { initialised, detectors, updates, x, p }, b.build())
    }

    /// Counts each update's outcome and writes its status code and NIS (NaN when refused).
    pub(super) fn write_updates(
        &self,
        d: &mut Diagnostics,
        counts: &mut [UpdateCounts],
        reports: &[UpdateReport],
    ) {
        for ((c, r), s) in counts.iter_mut().zip(reports).zip(&self.updates) {
            d.set(s.status, c.record(r.outcome));
            let refused = matches!(r.outcome, UpdateOutcome::Refused(_));
            d.set(s.nis, if refused { f64::NAN } else { r.nis });
        }
    }

    /// Writes `initialised`, the detectors' states and, once initialised, x and diag(P).
    pub(super) fn write_state(
        &self,
        d: &mut Diagnostics,
        initialised: bool,
        fields: [&FieldState; 2],
        ekf: &Ekf,
    ) {
        d.set_flag(self.initialised, initialised);
        for (slots, state) in self.detectors.iter().zip(fields) {
            if let Some(s) = slots {
                s.write(d, state);
            }
        }
        if initialised {
            d.slice_mut(self.x).copy_from_slice(ekf.x());
            ekf.p_diagonal_into(d.slice_mut(self.p));
        }
    }
}
