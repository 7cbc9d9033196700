//! Seeded random streams: one independent ChaCha8 stream per purpose, so changing one sensor's
//! parameters does not change the noise of another.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Stream ids (ChaCha stream numbers) of the simulator's random sources.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Gyroscope errors.
    Gyro = 1,
    /// Accelerometer errors.
    Accel = 2,
    /// Magnetometer errors.
    Mag = 3,
    /// Hand sway and tremor phases and frequencies.
    Hand = 4,
    /// Magnetic sources' jitter.
    Field = 5,
    /// Free use by analyses (for example the Eq 20 model of reproduction 1).
    Analysis = 6,
}

/// Offset of the [`Normal::secondary`] streams (beyond every [`Stream`]).
const SECONDARY_STREAMS: u64 = 1 << 32;

/// A seeded normal-deviate generator on one stream.
#[derive(Debug, Clone)]
pub struct Normal {
    rng: ChaCha8Rng,
}

impl Normal {
    /// The generator of `stream` under `seed`.
    pub fn new(seed: u64, stream: Stream) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream as u64);
        Self { rng }
    }

    /// A second generator of `stream` under `seed`, independent of [`Self::new`]'s (for the
    /// bias-instability bank: its own draws leave the stream's other realisations unchanged).
    pub fn secondary(seed: u64, stream: Stream) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(SECONDARY_STREAMS + stream as u64);
        Self { rng }
    }

    /// One N(0, 1) deviate.
    pub fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    /// One uniform deviate in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u: f64 = rand_distr::StandardUniform.sample(&mut self.rng);
        lo + (hi - lo) * u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_seeded_and_independent() {
        let mut a = Normal::new(7, Stream::Gyro);
        let mut b = Normal::new(7, Stream::Gyro);
        let mut c = Normal::new(7, Stream::Accel);
        let (x, y, z) = (a.normal(), b.normal(), c.normal());
        assert_eq!(x, y);
        assert_ne!(x, z);
        let u = a.uniform(2.0, 3.0);
        assert!((2.0..3.0).contains(&u));
    }
}
