//! What a process or measurement model may read at one epoch.

use nalgebra::Vector3;

use crate::ImuSample;
use crate::propagation::Propagation;
use crate::since_reading::SinceReading;

/// Output of a quasi-static field detector at one epoch (paper §5, Eqs 33–34).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct FieldState {
    /// The field is quasi-static at this epoch (inside a period).
    pub in_period: bool,
    /// The field was quasi-static at the previous epoch, in the same period.
    pub in_period_prev: bool,
    /// Reference field of the period in the navigation frame (Eqs 35–36), once known.
    pub reference_nav: Option<Vector3<f64>>,
    /// The reference is the Earth's field ("first case", paper §6.1), so it also fixes heading.
    pub earth_reference: bool,
    /// Counter of periods opened so far; changes when a new period starts.
    pub period_id: u64,
}

/// The context handed to every model at one epoch.
///
/// The pipeline fills it in this order: samples; the [`Propagation`] record the process model
/// returned after its step (`propagation`); the detector states; the chains since the last
/// magnetometer and accelerometer readings (`mag_since`, `acc_since`); then the updates run.
/// The pipeline reuses one record from epoch to epoch ([`Epoch::start_next`]): until the
/// chains are advanced (after the propagation), `mag_since` and `acc_since` still hold the
/// previous epoch's; process models read only the index, time step and samples.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Epoch {
    /// Index of the sample in the input, from 0.
    pub index: u64,
    /// Time since the previous epoch, seconds (0 at the first epoch).
    pub dt_s: f64,
    /// The sample of this epoch.
    pub sample: ImuSample,
    /// The sample of the previous epoch, if any.
    pub previous: Option<ImuSample>,
    /// What the propagation t_{k−1} → t_k did (math §6), as the process model returned it;
    /// None before it ran.
    pub propagation: Option<Propagation>,
    /// Magnetic field detector state (Eqs 33–34 on ‖y_m‖).
    pub mag: FieldState,
    /// Acceleration field detector state (Eqs 33–34 on ‖y_a − b̂_a‖).
    pub acc: FieldState,
    /// The last magnetometer reading before this epoch and the propagation since (MARU,
    /// Eqs 40–42 across multi-rate gaps); None when there is none, or it is too old.
    pub mag_since: Option<SinceReading>,
    /// The same for the accelerometer (AGU, Eqs 44–46).
    pub acc_since: Option<SinceReading>,
}

impl Epoch {
    /// Makes this record the next epoch's, in place: its index, time step and samples; the
    /// propagation record and the detector states cleared as in a fresh `Epoch`; the chains
    /// `mag_since` and `acc_since` kept, for the pipeline to advance (a fresh record per epoch
    /// copied them, some 600 B, at every sample).
    pub fn start_next(
        &mut self,
        index: u64,
        dt_s: f64,
        sample: ImuSample,
        previous: Option<ImuSample>,
    ) {
        // every field named (no `..`): a new field has to be placed here
        let Epoch {
            index: epoch_index,
            dt_s: epoch_dt_s,
            sample: epoch_sample,
            previous: epoch_previous,
            propagation,
            mag,
            acc,
            mag_since: _,
            acc_since: _,
        } = self;
        (*epoch_index, *epoch_dt_s, *epoch_sample, *epoch_previous) =
            (index, dt_s, sample, previous);
        *propagation = None;
        (*mag, *acc) = (FieldState::default(), FieldState::default());
    }
}
