//! Seeded uniform deviates (ChaCha8), one stream per purpose, independent of rand's algorithms
//! for ranges and shuffles so fold assignments stay fixed across dependency updates.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// The random streams of a tuning run.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Stream {
    /// Fold assignment.
    Folds = 1,
    /// Sensitivity draws.
    Sensitivity = 2,
}

/// A seeded uniform generator.
pub(crate) struct Uniform {
    rng: ChaCha8Rng,
}

impl Uniform {
    pub(crate) fn new(seed: u64, stream: Stream) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream as u64);
        Self { rng }
    }

    /// A deviate in [0, 1) with 53 random bits.
    pub(crate) fn unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// An index in 0..n (n ≥ 1).
    pub(crate) fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n.saturating_sub(1))
    }
}
