//! The two fast paths every shipped filter runs (engine-internal); everything else goes
//! through the textbook [`crate::reference`], which is also the oracle of their tests.
//!
//! * [`update`]: the Joseph update of one block of up to [`update::MAX_ROWS`] = 3 rows in a
//!   state of up to [`MAX_N4`] = 12, B, K and W held in registers as groups of four lanes
//!   ([`lanes`]), P written on and above its diagonal 4 × 4 tiles and mirrored below them.
//! * [`predict`]: P ← F P Fᵀ + Q for a state of up to 12 whose rows of F from the fifth on
//!   are diagonal (the attitude block first, then constant or Gauss–Markov states).
//!
//! Both are compiled for AVX2/FMA where the CPU has it (pulp's run-time dispatch, the SIMD
//! layer faer itself uses) and for plain `f64` arithmetic elsewhere; the two give the same
//! algebra, the first with fused multiply-adds.

pub(crate) mod lanes;
pub(crate) mod predict;
pub(crate) mod update;

/// Lanes of one group: four f64, one AVX2 register. P, F and Q are stored with their leading
/// dimension padded to a multiple of `W`.
pub(crate) const W: usize = 4;

/// Largest padded state (n rounded up to [`W`]) the kernels handle: three groups. Beyond it
/// B, K and W of the update spill from the 16 vector registers.
pub(crate) const MAX_N4: usize = 3 * W;

/// a b + c, one rounding when `fused` (a constant in every caller, so the branch vanishes).
#[inline(always)]
pub(crate) fn madd(fused: bool, a: f64, b: f64, c: f64) -> f64 {
    if fused { a.mul_add(b, c) } else { a * b + c }
}
