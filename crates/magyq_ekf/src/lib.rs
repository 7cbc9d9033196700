//! Generic allocation-free EKF engine for attitude and heading estimation.
//!
//! A [`StateLayout`] of named blocks sizes the nominal state x and the error state δx
//! (P is dx_dim × dx_dim). Process and measurement models write F, Q, H and R through
//! [`MatWriter`]; the [`Ekf`] propagates P ← F P Fᵀ + Q and applies Joseph-form updates with
//! NIS and chi-square gating, then retracts x ⊕ δx per block. P is symmetrised after every
//! step, and a step that would make x or P non-finite is refused (x and P unchanged).
//!
//! After [`Ekf::new`] / [`Ekf::with_capacity`], `predict`, `update` and `update_stacked`
//! perform no heap allocation (only error values allocate). faer is used internally only; no
//! faer type appears in the public API.
//!
//! A block of up to three rows (n ≤ 12) is updated at once in Joseph form,
//! P⁺ = P + K Wᵀ − B Kᵀ with B = P Hᵀ, S = H B + R, K = B S⁻¹, W = K S − B (equal to
//! (I − K H) P (I − K H)ᵀ + K R Kᵀ for any K), gated on ỹᵀ S⁻¹ ỹ before P is touched; P⁺
//! is computed on and above the diagonal 4 × 4 tiles and mirrored below them (register
//! transposes), so the update averages only the diagonal tiles. Larger blocks are applied as
//! scalar rows (R decorrelated by its Cholesky factor when not diagonal),
//! each P⁺ = P − k bᵀ − b kᵀ + s k kᵀ (b = P h, s = hᵀ P h + r), with the block NIS the sum of
//! the rows' ỹ² / s, and P is then symmetrised in full. Only the columns of H the model wrote
//! are touched ([`MatWriter`] records what it wrote). [`Ekf::update_stacked`] applies several
//! measurement models at one linearisation point with per-block gating. An update may keep
//! some states out of its correction (Schmidt–Kalman consider states,
//! [`MeasurementModel::consider_mask`]). Propagation skips
//! the products for diagonal rows of F (constant and Gauss–Markov states): when n ≤ 12 and
//! only the first four rows of F can be general (every shipped attitude filter), a register
//! kernel forms T = F_G P and U = T F_Gᵀ in four-lane groups; other structures use faer's
//! products. P, F and Q are stored with the leading dimension padded to a multiple of four.
//!
//! Two propagation options: a variance ceiling on a 3-dimensional block
//! ([`Ekf::set_variance_ceiling`], a congruence applied inside the propagation), and deferred
//! propagation ([`Ekf::predict_deferred`]: the mean at every step, P once before the next
//! update that applies, with the transition and noise the process model accumulated).

mod block_kernel;
mod ceiling;
mod consider;
mod deferred;
mod dense;
mod engine;
mod error;
mod lanes;
mod layout;
mod lead_kernel;
mod model;
pub mod numdiff;
mod propagate;
mod report;
mod retract;
mod row_kernel;
mod scalar;
mod stacked;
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
