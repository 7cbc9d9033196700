//! The samples a static-period initialisation may average, kept until the period is found.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// One sample's finite readings (each sensor optional: multi-rate input).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub(crate) struct Readings {
    pub(crate) t_s: f64,
    pub(crate) acc: Option<Vector3<f64>>,
    pub(crate) gyro: Option<Vector3<f64>>,
    pub(crate) mag: Option<Vector3<f64>>,
}

/// Means over the accepted readings, and how many readings were left out.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Means {
    pub(crate) t0_s: f64,
    pub(crate) acc: Vector3<f64>,
    pub(crate) n_acc: usize,
    pub(crate) gyro: Vector3<f64>,
    pub(crate) n_gyro: usize,
    pub(crate) mag: Option<Vector3<f64>>,
    pub(crate) rejected_acc: usize,
    pub(crate) rejected_mag: usize,
}

/// A ring of the newest readings since the gyroscope became quiet, sized at build time (no
/// allocation per sample); when full, the oldest reading leaves it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct RecentReadings {
    ring: Vec<Readings>,
    head: usize,
    len: usize,
}

impl RecentReadings {
    /// Room for `capacity` samples (at least 2).
    pub(crate) fn new(capacity: usize) -> Self {
        Self { ring: vec![Readings::default(); capacity.max(2)], head: 0, len: 0 }
    }

    /// Takes the readings of `saved` (same capacity, else the reason it does not fit).
    pub(crate) fn restore_from(&mut self, saved: &RecentReadings) -> Result<(), String> {
        let cap = self.ring.len();
        if saved.ring.len() != cap || saved.head >= cap || saved.len > cap {
            return Err(format!(
                "initialisation window of {} readings does not fit the filter's {cap}",
                saved.ring.len()
            ));
        }
        self.clone_from(saved);
        Ok(())
    }

    /// Forgets every reading.
    pub(crate) fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Adds the newest sample.
    pub(crate) fn push(&mut self, r: Readings) {
        let cap = self.ring.len();
        self.ring[self.head] = r;
        self.head = (self.head + 1) % cap;
        self.len = (self.len + 1).min(cap);
    }

    /// Means over the readings `keep_acc` / `keep_mag` accept; the others are counted.
    pub(crate) fn means(
        &self,
        keep_acc: impl Fn(&Vector3<f64>) -> bool,
        keep_mag: impl Fn(&Vector3<f64>) -> bool,
    ) -> Means {
        let cap = self.ring.len();
        let mut m = Means::default();
        let (mut mag, mut n_mag) = (Vector3::zeros(), 0usize);
        for k in 0..self.len {
            let r = &self.ring[(self.head + cap - self.len + k) % cap];
            if k == 0 {
                m.t0_s = r.t_s;
            }
            if let Some(a) = r.acc {
                if keep_acc(&a) {
                    m.acc += a;
                    m.n_acc += 1;
                } else {
                    m.rejected_acc += 1;
                }
            }
            if let Some(g) = r.gyro {
                m.gyro += g;
                m.n_gyro += 1;
            }
            if let Some(b) = r.mag {
                if keep_mag(&b) {
                    mag += b;
                    n_mag += 1;
                } else {
                    m.rejected_mag += 1;
                }
            }
        }
        if m.n_acc > 0 {
            m.acc /= m.n_acc as f64;
        }
        if m.n_gyro > 0 {
            m.gyro /= m.n_gyro as f64;
        }
        m.mag = (n_mag > 0).then(|| mag / n_mag as f64);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_oldest_leaves_a_full_ring_and_rejected_readings_are_counted() {
        let mut r = RecentReadings::new(3);
        for i in 0..5 {
            let v = Vector3::new(f64::from(i), 0.0, 0.0);
            r.push(Readings { t_s: f64::from(i), acc: Some(v), gyro: None, mag: Some(v) });
        }
        let m = r.means(|a| a.x < 4.0, |_| true);
        assert_eq!((m.t0_s, m.n_acc, m.rejected_acc, m.rejected_mag), (2.0, 2, 1, 0));
        assert_eq!(m.acc.x, 2.5);
        assert_eq!(m.mag.map(|b| b.x), Some(3.0));
        r.clear();
        assert_eq!(r.means(|_| true, |_| true), Means::default());
    }
}
