//! Overlapping Allan deviation of a rate signal and the noise parameters read from it
//! (MAGYQ paper §3.2: Allan variance → white noise and random walk of Table 2; IEEE Std 952).
//!
//! - [`StreamingAllan`]: σ(τ) on a log-spaced grid of cluster sizes, one sample at a time, with
//!   memory bounded by the largest cluster (not by the record length).
//! - [`reference::overlapping_adev`]: the direct formula on a whole series, the oracle of the
//!   streaming accumulator.
//! - [`fit::NoiseFit`]: angle/velocity random walk N (slope −½, read at τ = 1 s), rate random
//!   walk K (slope +½, read at τ = 3 s) and bias instability B (flat minimum / 0.664).
//!
//! With θ_j = τ₀ Σ_{i<j} y_i and τ = m τ₀ (IEEE Std 952, Eq. C.1 in its overlapping form):
//!
//! ```text
//! σ²(τ) = Σ_{j=0}^{N−2m} (θ_{j+2m} − 2 θ_{j+m} + θ_j)² / (2 τ² (N − 2m + 1))
//! ```
//!
//! over N + 1 values θ_0 … θ_N of N samples.

pub mod fit;
pub mod grid;
pub mod reference;
mod streaming;

pub use fit::NoiseFit;
pub use grid::cluster_sizes;
pub use streaming::{AllanPoint, StreamingAllan};
