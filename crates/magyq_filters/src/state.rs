//! `FilterState`: everything a filter must keep to resume a run exactly, saved by
//! [`Filter::state`](crate::Filter::state) and taken back by
//! [`Filter::restore`](crate::Filter::restore).
//!
//! It holds the EKF state (layout, x, P) of an EKF filter and the memory of every part with
//! memory, each under its slot (`clock`, `init`, `process`, `detectors.mag`,
//! `updates.1.heading_magnetic`, …) as its own typed struct ([`PartState`]). A state names the
//! filter kind and a fingerprint of the config that built the filter: it restores only into a
//! filter built from the same config. Scratch is never saved.

use std::collections::BTreeMap;

use magyq_ekf::EkfState;
use magyq_geometry::Frame;
use magyq_state::{PartState, StateError};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Format version of [`FilterState`] this build writes and reads.
pub const STATE_FORMAT: u32 = 1;

/// The saved state of a filter (serde; [`FilterState::to_json`], [`FilterState::from_json`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterState {
    /// [`STATE_FORMAT`] of the writer.
    pub format: u32,
    /// The filter kind (`ekf`, `madgwick`, …).
    pub kind: String,
    /// Fingerprint of the config (filter spec and frame) that built the filter.
    pub config: String,
    /// The EKF state of an EKF filter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ekf: Option<EkfState>,
    /// The memory of every part that has some, by slot.
    pub parts: BTreeMap<String, PartState>,
}

impl FilterState {
    /// An empty state of a filter of `kind` built from the config with this fingerprint.
    pub fn new(kind: &str, config: &str) -> Self {
        Self {
            format: STATE_FORMAT,
            kind: kind.to_owned(),
            config: config.to_owned(),
            ekf: None,
            parts: BTreeMap::new(),
        }
    }

    /// Adds the memory of the part at `slot` (nothing for a part without memory).
    pub fn put(&mut self, slot: &str, part: Option<PartState>) {
        if let Some(p) = part {
            self.parts.insert(slot.to_owned(), p);
        }
    }

    /// The state as JSON text (every f64 exactly).
    pub fn to_json(&self) -> Result<String, StateError> {
        serde_json::to_string(self).map_err(|e| StateError::Unreadable { reason: e.to_string() })
    }

    /// A state from JSON text written by [`Self::to_json`], checked for its format version.
    pub fn from_json(text: &str) -> Result<Self, StateError> {
        let s: Self = serde_json::from_str(text)
            .map_err(|e| StateError::Unreadable { reason: e.to_string() })?;
        if s.format != STATE_FORMAT {
            return Err(StateError::Format { expected: STATE_FORMAT, found: s.format });
        }
        Ok(s)
    }

    /// Checks that the state was saved by a filter of `kind` built from the config `config`.
    pub fn check(&self, kind: &str, config: &str) -> Result<(), StateError> {
        if self.format != STATE_FORMAT {
            return Err(StateError::Format { expected: STATE_FORMAT, found: self.format });
        }
        if self.kind != kind {
            return Err(StateError::FilterKind {
                expected: kind.to_owned(),
                found: self.kind.clone(),
            });
        }
        if self.config != config {
            return Err(StateError::Config {
                expected: config.to_owned(),
                found: self.config.clone(),
            });
        }
        Ok(())
    }

    /// A reader of the parts that checks every entry is taken.
    pub fn reader(&self) -> PartsReader<'_> {
        PartsReader { parts: &self.parts, taken: Vec::with_capacity(self.parts.len()) }
    }
}

/// Hands out a state's part entries by slot; [`Self::finish`] refuses entries no part took.
#[derive(Debug)]
pub struct PartsReader<'a> {
    parts: &'a BTreeMap<String, PartState>,
    taken: Vec<&'a str>,
}

impl<'a> PartsReader<'a> {
    /// The entry at `slot`, if the state has one.
    pub fn take(&mut self, slot: &str) -> Option<&'a PartState> {
        let (key, part) = self.parts.get_key_value(slot)?;
        self.taken.push(key);
        Some(part)
    }

    /// An error for the first entry that no part took.
    pub fn finish(self) -> Result<(), StateError> {
        match self.parts.keys().find(|k| !self.taken.contains(&k.as_str())) {
            Some(slot) => Err(StateError::UnexpectedPart { slot: slot.clone() }),
            None => Ok(()),
        }
    }
}

/// Fingerprint of a filter's config: FNV-1a (64 bit) of the kind, the frame and the spec's
/// JSON form, in hex.
pub fn config_fingerprint<T: Serialize + ?Sized>(kind: &str, frame: Frame, spec: &T) -> String {
    let text = serde_json::to_string(spec).unwrap_or_default();
    let frame = frame.to_string();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in [kind, frame.as_str(), &text].iter().flat_map(|s| s.bytes().chain([0])) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// One part entry saved from two memory structs side by side (every field of both at the top
/// level): `shared`, of a building block several filters use, and the filter's `own`. The
/// format is that of a single struct holding both sets of fields.
pub(crate) fn merged_part<A: Serialize, B: Serialize>(
    kind: &str,
    shared: &A,
    own: &B,
) -> Result<PartState, StateError> {
    let mut data = json_object(kind, shared)?;
    data.extend(json_object(kind, own)?);
    PartState::new(kind, 1, &data)
}

/// Splits an entry written by [`merged_part`]: the fields named in `shared_fields` make `A`,
/// the others `B` (each struct refusing fields it does not know).
pub(crate) fn split_part<A: DeserializeOwned, B: DeserializeOwned>(
    slot: &str,
    part: Option<&PartState>,
    kind: &str,
    shared_fields: &[&str],
) -> Result<(A, B), StateError> {
    let mut own: serde_json::Map<String, serde_json::Value> =
        magyq_state::load(slot, part, kind, 1)?;
    let mut shared = serde_json::Map::new();
    for key in shared_fields {
        if let Some((k, v)) = own.remove_entry(*key) {
            shared.insert(k, v);
        }
    }
    let invalid = |e: serde_json::Error| StateError::invalid(slot, e.to_string());
    let a = serde_json::from_value(shared.into()).map_err(invalid)?;
    let b = serde_json::from_value(own.into()).map_err(invalid)?;
    Ok((a, b))
}

/// `value` as a JSON object (every memory struct is one).
fn json_object<T: Serialize>(
    kind: &str,
    value: &T,
) -> Result<serde_json::Map<String, serde_json::Value>, StateError> {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::Object(m)) => Ok(m),
        Ok(other) => Err(StateError::invalid(kind, format!("memory is not a struct: {other}"))),
        Err(e) => Err(StateError::invalid(kind, format!("cannot save: {e}"))),
    }
}

/// Restores with `apply`, and on an error puts back the state `before` (taken by the caller
/// before applying), so that a failed restore leaves the filter as it was.
pub(crate) fn restore_or_roll_back<F: ?Sized>(
    filter: &mut F,
    state: &FilterState,
    before: FilterState,
    apply: impl Fn(&mut F, &FilterState) -> Result<(), StateError>,
) -> Result<(), StateError> {
    apply(filter, state).inspect_err(|_| {
        // the filter's own state always fits it
        let _ = apply(filter, &before);
    })
}
