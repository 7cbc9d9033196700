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
//! Updates are applied as scalar rows (R decorrelated by its Cholesky factor when not
//! diagonal), each in Joseph form P⁺ = P − k bᵀ − b kᵀ + s k kᵀ (b = P h, s = hᵀ P h + r), which
//! equals (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ for any gain k; P is symmetrised once per update
//! and the block NIS is the sum of the rows' ỹ² / s. Only the non-zero columns of each row of
//! H are touched. [`Ekf::update_stacked`] applies several measurement models at one
//! linearisation point with per-block gating. Propagation (faer products) skips the products
//! for diagonal rows of F (constant and Gauss–Markov states).

mod block_kernel;
mod dense;
mod engine;
mod error;
mod layout;
mod model;
pub mod numdiff;
mod propagate;
mod report;
mod retract;
mod row_kernel;
mod scalar;
mod stacked;
mod writer;

pub use engine::Ekf;
pub use error::{EkfError, ModelError};
pub use layout::{Block, BlockKind, StateLayout};
pub use model::{MeasurementModel, ProcessModel};
pub use report::{Refusal, UpdateOutcome, UpdateReport};
pub use writer::MatWriter;

/// faer runs single-threaded: the matrices are far too small for threads.
const SEQ: faer::Par = faer::Par::Seq;
