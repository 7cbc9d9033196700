//! The search box: each parameter mapped to [0, 1], linearly or in log space.

use serde::Serialize;

/// One searched parameter's range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Range {
    /// Lower bound (in the key's unit).
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Searched in log space (u = (ln x − ln lo) / (ln hi − ln lo)).
    pub log: bool,
}

impl Range {
    /// u ∈ [0, 1] of a value (not clamped).
    pub fn to_unit(&self, x: f64) -> f64 {
        if self.log {
            (x.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (x - self.lo) / (self.hi - self.lo)
        }
    }

    /// The value of u (u is clamped to [0, 1] first, so the value is within the bounds).
    pub fn from_unit(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        let x = if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        };
        x.clamp(self.lo, self.hi)
    }
}

/// Clamps u to the unit box; returns the clamped point and Σ (distance outside)².
pub fn clamp_unit(u: &[f64]) -> (Vec<f64>, f64) {
    let mut excess = 0.0;
    let c = u
        .iter()
        .map(|&x| {
            // NaN maps to the box centre with a unit penalty (never evaluated as NaN)
            if x.is_nan() {
                excess += 1.0;
                return 0.5;
            }
            let y = x.clamp(0.0, 1.0);
            excess += (x - y) * (x - y);
            y
        })
        .collect();
    (c, excess)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_maps_round_trip_and_clamp() {
        let lin = Range { lo: 1.0, hi: 3.0, log: false };
        let log = Range { lo: 1e-4, hi: 1e-2, log: true };
        assert!((lin.to_unit(2.0) - 0.5).abs() < 1e-12);
        assert!((log.to_unit(1e-3) - 0.5).abs() < 1e-12);
        assert!((log.from_unit(0.5) - 1e-3).abs() < 1e-15);
        assert_eq!(log.from_unit(1.7), 1e-2);
        assert_eq!(lin.from_unit(-2.0), 1.0);
        let (c, e) = clamp_unit(&[0.5, 1.5, -0.25]);
        assert_eq!(c, [0.5, 1.0, 0.0]);
        assert!((e - 0.3125).abs() < 1e-12);
    }
}
