//! Why a state could not be taken or restored.

/// A state that does not fit the filter (or part) it is restored into, or that is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// The filter cannot save or restore its state.
    #[error("filter `{filter}` cannot save or restore its state")]
    Unsupported {
        /// The filter's name.
        filter: String,
    },
    /// The state text is not a valid state (JSON syntax, a missing or unknown field, a type).
    #[error("state is not readable: {reason}")]
    Unreadable {
        /// The parser's message.
        reason: String,
    },
    /// The state was written in another format version.
    #[error("state format {found} is not supported (this build reads format {expected})")]
    Format {
        /// Version this build writes and reads.
        expected: u32,
        /// Version of the state.
        found: u32,
    },
    /// The state comes from another kind of filter.
    #[error("state of a `{found}` filter cannot be restored into a `{expected}` filter")]
    FilterKind {
        /// Kind of the filter restored into.
        expected: String,
        /// Kind recorded in the state.
        found: String,
    },
    /// The state was saved by a filter built from another config.
    #[error(
        "state was saved by another config (fingerprint {found}, this filter's is {expected}): \
         restore it into a filter built from the same config"
    )]
    Config {
        /// Fingerprint of the filter's config.
        expected: String,
        /// Fingerprint recorded in the state.
        found: String,
    },
    /// A part of the filter has memory the state does not hold.
    #[error("state has no entry for `{slot}`")]
    MissingPart {
        /// Where the part sits in the filter (`process`, `updates.1.heading_magnetic`, …).
        slot: String,
    },
    /// The state holds an entry no part of the filter takes.
    #[error("state has an entry `{slot}` this filter has no part with memory for")]
    UnexpectedPart {
        /// The entry's slot.
        slot: String,
    },
    /// An entry of the state belongs to another kind of part.
    #[error("`{slot}`: state of a `{found}` part cannot be restored into a `{expected}` part")]
    PartKind {
        /// Where the part sits.
        slot: String,
        /// Kind of the part.
        expected: String,
        /// Kind recorded in the state.
        found: String,
    },
    /// An entry's data does not fit its part (wrong version, fields, sizes or values).
    #[error("`{slot}`: {reason}")]
    Invalid {
        /// Where the part sits (or what, for the EKF state: `ekf.x`, `ekf.layout`).
        slot: String,
        /// What does not fit.
        reason: String,
    },
}

impl StateError {
    /// An [`StateError::Invalid`] at `slot`.
    pub fn invalid(slot: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid { slot: slot.into(), reason: reason.into() }
    }

    /// The error with its slot prefixed by `outer.` (a part inside a composite part).
    pub fn within(self, outer: &str) -> Self {
        let at = |slot: String| format!("{outer}.{slot}");
        match self {
            Self::MissingPart { slot } => Self::MissingPart { slot: at(slot) },
            Self::UnexpectedPart { slot } => Self::UnexpectedPart { slot: at(slot) },
            Self::PartKind { slot, expected, found } => {
                Self::PartKind { slot: at(slot), expected, found }
            }
            Self::Invalid { slot, reason } => Self::Invalid { slot: at(slot), reason },
            e => e,
        }
    }
}
