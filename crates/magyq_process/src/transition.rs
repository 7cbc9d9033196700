//! One propagation step of a process model as plain nalgebra values, so that tests can
//! finite-difference exactly what `predict` writes.

use magyq_geometry::Quat;
use nalgebra::{SMatrix, SVector};

/// The result of one step t_{k−1} → t_k: x⁺, the error-state transition F, the discrete
/// process noise Q, and the one-step body rotation q̂_ω = exp((ω − b̂)·Ts) (`Propagation::increment`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition<const NX: usize, const NDX: usize> {
    /// Nominal state after the step (x_dim).
    pub x_next: SVector<f64, NX>,
    /// Error-state transition F (dx_dim × dx_dim).
    pub f: SMatrix<f64, NDX, NDX>,
    /// Discrete process noise Q (dx_dim × dx_dim).
    pub q: SMatrix<f64, NDX, NDX>,
    /// One-step rotation q̂_ω (unit, scalar first).
    pub increment: Quat,
}
