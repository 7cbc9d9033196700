//! The τ grid: cluster sizes m spaced evenly in log τ.

/// Distinct cluster sizes 1 ≤ m ≤ `m_max`, `per_decade` per decade of m (rounded, so small m
/// repeat less often than asked), ascending.
pub fn cluster_sizes(m_max: usize, per_decade: usize) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    if m_max == 0 || per_decade == 0 {
        return out;
    }
    let steps = ((m_max as f64).log10() * per_decade as f64).ceil() as usize;
    for k in 0..=steps {
        let m = (10f64.powf(k as f64 / per_decade as f64).round() as usize).clamp(1, m_max);
        if out.last() != Some(&m) {
            out.push(m);
        }
    }
    if out.last() != Some(&m_max) {
        out.push(m_max);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_distinct_ascending_and_end_at_the_maximum() {
        let m = cluster_sizes(1000, 10);
        assert_eq!(m.first(), Some(&1));
        assert_eq!(m.last(), Some(&1000));
        assert!(m.windows(2).all(|w| w[0] < w[1]));
        assert!(m.len() > 25 && m.len() <= 31, "{m:?}");
        assert_eq!(cluster_sizes(7, 10).last(), Some(&7));
        assert!(cluster_sizes(0, 10).is_empty());
    }
}
