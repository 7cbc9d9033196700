//! Saved filter memory: what a part (process model, measurement model, detector, filter stage)
//! must keep for a run to be resumed exactly.
//!
//! A part with memory returns a [`PartState`]: its kind, a format version and a typed serde
//! struct of its own, held as JSON data. Restoring checks the kind and version and
//! deserialises the struct; every mismatch is a [`StateError`], never a panic. A part without
//! memory returns nothing and needs no code ([`no_memory`] is the default restore).
//! Scratch buffers are never part of a state.

#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

mod error;
pub mod float;
mod part;

pub use error::StateError;
pub use part::{PartState, load, no_memory};
