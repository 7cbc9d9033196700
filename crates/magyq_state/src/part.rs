//! The saved memory of one part: kind, version and typed data.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::StateError;

/// The memory of one part, as its own serde struct held as JSON data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartState {
    kind: String,
    version: u32,
    data: serde_json::Value,
}

impl PartState {
    /// The memory `data` of a part of `kind`, in the part's format `version`.
    pub fn new<T: Serialize>(kind: &str, version: u32, data: &T) -> Result<Self, StateError> {
        let data = serde_json::to_value(data)
            .map_err(|e| StateError::invalid(kind, format!("cannot save: {e}")))?;
        Ok(Self { kind: kind.to_owned(), version, data })
    }

    /// The part kind that saved it.
    pub fn kind(&self) -> &str {
        &self.kind
    }

    /// The part's format version.
    pub fn version(&self) -> u32 {
        self.version
    }

    /// The typed memory, checked against the restoring part's `kind` and `version`; `slot`
    /// names the part in errors.
    pub fn load<T: DeserializeOwned>(
        &self,
        slot: &str,
        kind: &str,
        version: u32,
    ) -> Result<T, StateError> {
        if self.kind != kind {
            return Err(StateError::PartKind {
                slot: slot.to_owned(),
                expected: kind.to_owned(),
                found: self.kind.clone(),
            });
        }
        if self.version != version {
            let reason = format!("state version {} (this build reads {version})", self.version);
            return Err(StateError::invalid(slot, reason));
        }
        T::deserialize(&self.data).map_err(|e| StateError::invalid(slot, e.to_string()))
    }
}

/// The typed memory of the part at `slot` from its entry, which must be there.
pub fn load<T: DeserializeOwned>(
    slot: &str,
    state: Option<&PartState>,
    kind: &str,
    version: u32,
) -> Result<T, StateError> {
    state
        .ok_or_else(|| StateError::MissingPart { slot: slot.to_owned() })?
        .load(slot, kind, version)
}

/// The restore of a part without memory: nothing to restore, and a state for it is an error.
pub fn no_memory(slot: &str, state: Option<&PartState>) -> Result<(), StateError> {
    match state {
        None => Ok(()),
        Some(_) => Err(StateError::UnexpectedPart { slot: slot.to_owned() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Memory {
        count: u64,
        #[serde(with = "crate::float")]
        last: f64,
    }

    #[test]
    fn round_trip_keeps_every_bit_and_checks_kind_and_version() {
        let odd_nan = f64::from_bits(0xfff8_0000_0000_0001);
        let m = Memory { count: 3, last: odd_nan };
        let s = PartState::new("lp", 1, &m).unwrap();
        let text = serde_json::to_string(&s).unwrap();
        let back: PartState = serde_json::from_str(&text).unwrap();
        let got: Memory = back.load("slot", "lp", 1).unwrap();
        assert_eq!(got.count, 3);
        assert_eq!(got.last.to_bits(), odd_nan.to_bits());
        assert!(matches!(
            back.load::<Memory>("slot", "other", 1),
            Err(StateError::PartKind { .. })
        ));
        assert!(matches!(back.load::<Memory>("slot", "lp", 2), Err(StateError::Invalid { .. })));
        assert!(no_memory("slot", Some(&back)).is_err());
        assert!(no_memory("slot", None).is_ok());
    }
}
