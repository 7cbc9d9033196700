//! Shared helpers of the engine's integration tests.
#![allow(dead_code)] // each test file uses part of it

use nalgebra::DMatrix;

/// A seeded linear congruential generator: reproducible test matrices without a dependency.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [−1, 1).
    pub fn sym(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        2.0 * ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) - 1.0
    }

    /// An r × c matrix of [`Lcg::sym`] entries.
    pub fn mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.sym())
    }

    /// L Lᵀ + 0.1 I: symmetric positive definite, n × n.
    pub fn spd(&mut self, n: usize) -> DMatrix<f64> {
        let l = self.mat(n, n);
        &l * l.transpose() + DMatrix::identity(n, n) * 0.1
    }
}
