//! Generic allocation-free EKF engine for attitude and heading estimation.
//!
//! A [`StateLayout`] of named blocks sizes the nominal state x and the error state δx
//! (P is dx_dim × dx_dim). Process and measurement models write F, Q, H and R through
//! [`MatWriter`]; the [`Ekf`] propagates P ← F P Fᵀ + Q and applies Joseph-form updates with
//! NIS and chi-square gating, then retracts x ⊕ δx per block. P is symmetrised after every
//! step, and a step that would make x or P non-finite is refused (x and P unchanged).
//!
//! Reading order: the update is in `update.rs` (from `Ekf::update` to the commit), the
//! propagation in `predict.rs`; the textbook version of both, on faer, in `reference.rs`,
//! which every case outside the two fast kernels of `kernels/` runs through:
//!
//! * `kernels/update.rs`: a block of up to three rows in a state of up to 12 (every update of
//!   the shipped filters) at once, P⁺ = P + K Wᵀ − B Kᵀ with B = P Hᵀ, S = H B + R,
//!   K = B S⁻¹, W = K S − B (the Joseph form for any K), B, K and W in AVX2 registers, P⁺
//!   computed on and above the diagonal 4 × 4 tiles and mirrored below them;
//! * `kernels/predict.rs`: n ≤ 12 with only the first four rows of F general (every shipped
//!   attitude filter): T = F_G P and U = T F_Gᵀ in four-lane groups, the diagonal rows of F
//!   (constant and Gauss–Markov states) as scalings.
//!
//! Both read only what the models wrote ([`MatWriter`] records the columns of H and the rows
//! of F and Q written off the diagonal). P, F and Q are stored with the leading dimension
//! padded to a multiple of four. Around them: [`Ekf::update_stacked`] (`stacked.rs`) applies
//! several measurement models at one linearisation point with per-block gating; an update may
//! keep some states out of its correction (Schmidt–Kalman consider states and directions,
//! `consider.rs`); a variance ceiling on a 3-dimensional block ([`Ekf::set_variance_ceiling`],
//! `ceiling.rs`, a congruence applied inside the propagation); deferred propagation
//! ([`Ekf::predict_deferred`], `deferred.rs`: the mean at every step, P once before the next
//! update that applies, with the transition and noise the process model accumulated).
//!
//! After [`Ekf::new`] / [`Ekf::with_capacity`], `predict`, `update` and `update_stacked`
//! perform no heap allocation (only error values allocate). faer is used internally only; no
//! faer type appears in the public API.

// The two steps, their textbook form and their fast kernels.
mod kernels;
mod predict;
mod reference;
mod update;

// Around the steps.
mod ceiling;
mod consider;
mod deferred;
mod retract;
mod stacked;

// The engine, its state and scratch, the model interface.
mod dense;
mod engine;
mod error;
mod layout;
mod model;
pub mod numdiff;
mod report;
mod state;
#[cfg(test)]
mod test_rng;
mod workspace;
mod writer;

pub use engine::Ekf;
pub use error::{EkfError, ModelError};
pub use layout::{Block, BlockKind, StateLayout};
pub use model::{MeasurementModel, ProcessModel};
pub use report::{Refusal, UpdateOutcome, UpdateReport};
pub use state::EkfState;
pub use workspace::WorkspaceReq;
pub use writer::MatWriter;

/// faer runs single-threaded: the matrices are far too small for threads.
const SEQ: faer::Par = faer::Par::Seq;
