//! [`Coverage`]: how much of the sphere of directions a set of vectors visits.
//!
//! The sphere is cut into [`BINS`] cells of nearly equal area around the points of a Fibonacci
//! lattice (z_i = 1 − (2i + 1)/N, longitude i · golden angle); each direction counts in the cell
//! of the nearest lattice point. A cell is visited when it holds at least [`MIN_PER_BIN`]
//! directions. One rotation plane (a single circle of directions) visits under 30 % of the
//! cells (at most 27 % over 200 random axes; a flat turn in a field of 60° inclination 13 %).

use nalgebra::Vector3;
use serde::Serialize;

/// Cells on the sphere.
pub const BINS: usize = 100;
/// Directions a cell needs to count as visited.
pub const MIN_PER_BIN: usize = 3;

/// The coverage of a set of directions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coverage {
    /// Cells in all.
    pub bins: usize,
    /// Cells with at least `min_per_bin` directions.
    pub visited: usize,
    /// `visited / bins`.
    pub fraction: f64,
    /// Directions a cell needs.
    pub min_per_bin: usize,
    /// Largest angle from a cell centre to the nearest visited centre, degrees: the angular
    /// radius of the largest unvisited region (180 when nothing is visited).
    pub largest_gap_deg: f64,
}

/// The Fibonacci lattice of [`BINS`] unit vectors.
pub fn bin_centres() -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..BINS)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / BINS as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = i as f64 * golden;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// The coverage of `vectors` (zero and non-finite vectors are ignored).
pub fn coverage(vectors: impl IntoIterator<Item = Vector3<f64>>) -> Coverage {
    let centres = bin_centres();
    let mut counts = vec![0usize; BINS];
    for v in vectors {
        let norm = v.norm();
        if !(norm.is_finite() && norm > 0.0) {
            continue;
        }
        let u = v / norm;
        let mut best = (0, f64::NEG_INFINITY);
        for (k, c) in centres.iter().enumerate() {
            let d = c.dot(&u);
            if d > best.1 {
                best = (k, d);
            }
        }
        counts[best.0] += 1;
    }
    let visited: Vec<bool> = counts.iter().map(|&c| c >= MIN_PER_BIN).collect();
    let n_visited = visited.iter().filter(|&&v| v).count();
    let largest_gap_deg = if n_visited == 0 {
        180.0
    } else {
        centres
            .iter()
            .map(|c| {
                let nearest = centres
                    .iter()
                    .zip(&visited)
                    .filter(|(_, v)| **v)
                    .map(|(o, _)| c.dot(o).clamp(-1.0, 1.0))
                    .fold(-1.0f64, f64::max);
                nearest.acos().to_degrees()
            })
            .fold(0.0, f64::max)
    };
    Coverage {
        bins: BINS,
        visited: n_visited,
        fraction: n_visited as f64 / BINS as f64,
        min_per_bin: MIN_PER_BIN,
        largest_gap_deg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(axis: Vector3<f64>, n: usize) -> Vec<Vector3<f64>> {
        let a = axis.normalize();
        let u = a.cross(&Vector3::new(0.3, -0.5, 0.8)).normalize();
        let w = a.cross(&u);
        (0..n)
            .map(|k| {
                let t = k as f64 / n as f64 * std::f64::consts::TAU;
                u * t.cos() + w * t.sin()
            })
            .collect()
    }

    #[test]
    fn the_cells_have_nearly_equal_area() {
        // 10^5 uniform directions (a finer Fibonacci lattice): every cell within ±35 % of the mean
        let n = 100_000;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let pts = (0..n).map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).sqrt();
            Vector3::new(r * (i as f64 * golden).cos(), r * (i as f64 * golden).sin(), z)
        });
        let centres = bin_centres();
        let mut counts = vec![0usize; BINS];
        for p in pts {
            let k = (0..BINS)
                .max_by(|&a, &b| centres[a].dot(&p).total_cmp(&centres[b].dot(&p)))
                .unwrap();
            counts[k] += 1;
        }
        let mean = n as f64 / BINS as f64;
        for c in counts {
            assert!((c as f64 / mean - 1.0).abs() < 0.35, "{c} against {mean}");
        }
        let full = coverage((0..n).map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).sqrt();
            Vector3::new(r * (i as f64 * golden).cos(), r * (i as f64 * golden).sin(), z)
        }));
        assert!(full.visited == BINS && full.largest_gap_deg < 1e-3, "{full:?}");
    }

    #[test]
    fn one_rotation_plane_covers_under_30_percent_two_cover_more() {
        // great circles about 200 axes, and small circles (a flat turn at 60° inclination)
        let mut rng = crate::test_rng::Rng::new(17);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let c = coverage(circle(rng.direction(), 3000));
            worst = worst.max(c.fraction);
            assert!(c.largest_gap_deg > 60.0, "{c:?}");
        }
        assert!(worst < 0.3, "a single great circle covers {worst}");
        let small =
            coverage(circle(Vector3::z(), 3000).iter().map(|u| u * 0.5 + Vector3::z() * 0.866));
        assert!(small.fraction < 0.2, "{small:?}");
        let mut two = circle(Vector3::z(), 3000);
        two.extend(circle(Vector3::x(), 3000));
        let c = coverage(two);
        assert!(c.fraction > 0.3, "{c:?}");
    }

    #[test]
    fn nothing_and_non_finite_visit_nothing() {
        let c = coverage([Vector3::zeros(), Vector3::new(f64::NAN, 0.0, 1.0)]);
        assert_eq!((c.visited, c.largest_gap_deg), (0, 180.0));
    }
}
