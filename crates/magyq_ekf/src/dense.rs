//! Small dense helpers on column-major slices (engine-internal).

use faer::{MatMut, MatRef};

/// Read view of the first `r·c` entries of `s` as an r × c column-major matrix.
#[inline]
pub(crate) fn view(s: &[f64], r: usize, c: usize) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(&s[..r * c], r, c)
}

/// Write view of the first `r·c` entries of `s` as an r × c column-major matrix.
#[inline]
pub(crate) fn view_mut(s: &mut [f64], r: usize, c: usize) -> MatMut<'_, f64> {
    MatMut::from_column_major_slice_mut(&mut s[..r * c], r, c)
}

const EXP: u64 = 0x7ff0_0000_0000_0000;
const EXP_ONE: u64 = 0x0010_0000_0000_0000;

/// Accumulates a finiteness flag: bit 63 of the result gets set iff `v` is NaN or ±Inf.
#[inline(always)]
fn nonfinite_bit(v: f64) -> u64 {
    (v.to_bits() & EXP) + EXP_ONE
}

/// True when every entry is finite (branch-free OR-reduction, vectorisable).
#[inline]
pub(crate) fn all_finite(s: &[f64]) -> bool {
    s.iter().fold(0u64, |acc, &v| acc | nonfinite_bit(v)) >> 63 == 0
}

/// Which entries a symmetrisation averages with their mirror.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Pairs {
    /// Every pair.
    All,
    /// Only the pairs inside the diagonal 4 × 4 tiles (the rest is already exactly symmetric).
    DiagonalTiles,
}

impl Pairs {
    /// Width of the diagonal blocks whose pairs are averaged.
    #[inline(always)]
    fn width(self, n: usize) -> usize {
        match self {
            Pairs::All => n,
            Pairs::DiagonalTiles => 4,
        }
    }
}

/// [`symmetrize`] compiled for the CPU's vector instructions, `arch` being the engine's
/// run-time dispatch (for callers not already inside it).
pub(crate) fn symmetrize_dispatched(
    arch: pulp::Arch,
    a: &mut [f64],
    n: usize,
    ld: usize,
    pairs: Pairs,
) -> bool {
    arch.dispatch(Symmetrize { a, n, ld, pairs })
}

struct Symmetrize<'a> {
    a: &'a mut [f64],
    n: usize,
    ld: usize,
    pairs: Pairs,
}

impl pulp::WithSimd for Symmetrize<'_> {
    type Output = bool;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> bool {
        // Each arm compiles the loop for its constant `pairs`.
        match self.pairs {
            Pairs::All => symmetrize_pairs(self.a, self.n, self.ld, Pairs::All),
            Pairs::DiagonalTiles => symmetrize_pairs(self.a, self.n, self.ld, Pairs::DiagonalTiles),
        }
    }
}

/// `a ← ½(a + aᵀ)` for n × n column-major `a` with leading dimension `ld` (exactly
/// symmetric result); returns whether it is finite.
#[inline(always)]
pub(crate) fn symmetrize(a: &mut [f64], n: usize, ld: usize) -> bool {
    symmetrize_pairs(a, n, ld, Pairs::All)
}

/// [`symmetrize`] over `pairs` (the other pairs must already be exactly symmetric). The sizes
/// of the small filters (n ≤ 12 with the padded `ld`) are compiled with n fixed (unrolled, no
/// bounds checks).
#[inline(always)]
pub(crate) fn symmetrize_pairs(a: &mut [f64], n: usize, ld: usize, pairs: Pairs) -> bool {
    macro_rules! fixed {
        ($(($n:literal, $ld:literal)),*) => {
            match (n, ld) {
                $(($n, $ld) => symmetrize_loop(&mut a[..$ld * $n], $n, $ld, pairs),)*
                _ => symmetrize_loop(a, n, ld, pairs),
            }
        };
    }
    #[rustfmt::skip]
    fixed!((1, 4), (2, 4), (3, 4), (4, 4), (5, 8), (6, 8), (7, 8), (8, 8), (9, 12), (10, 12),
        (11, 12), (12, 12));
    all_finite(&a[..ld * n])
}

/// The entry-by-entry `a ← ½(a + aᵀ)` over `pairs`.
#[inline(always)]
fn symmetrize_loop(a: &mut [f64], n: usize, ld: usize, pairs: Pairs) {
    let a = &mut a[..ld * n];
    let width = pairs.width(n);
    for j in 0..n {
        for i in j + 1..n.min((j / width + 1) * width) {
            let (lower, upper) = (j * ld + i, i * ld + j);
            let v = 0.5 * (a[lower] + a[upper]);
            a[lower] = v;
            a[upper] = v;
        }
    }
}

/// Q ← ½(Q + Qᵀ) on the rows `rows` (bit i for row i; every row when n > 64) and their
/// mirrors: a matrix written off the diagonal only in those rows is then exactly symmetric.
#[inline(always)]
pub(crate) fn symmetrize_rows(q: &mut [f64], n: usize, ld: usize, rows: u64) {
    if n > 64 {
        symmetrize_loop(q, n, ld, Pairs::All);
        return;
    }
    let mut left = rows & if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    while left != 0 {
        let i = left.trailing_zeros() as usize;
        left &= left - 1;
        // Pairs with a row before i that is also marked were averaged with that row.
        for j in (0..n).filter(|&j| j != i && (j > i || rows >> j & 1 == 0)) {
            let (a, b) = (j * ld + i, i * ld + j);
            let v = 0.5 * (q[a] + q[b]);
            q[a] = v;
            q[b] = v;
        }
    }
}

/// Read view of an r × c column-major matrix with column stride `ld` (≥ r) at the start of `s`.
#[inline]
pub(crate) fn view_ld(s: &[f64], r: usize, c: usize, ld: usize) -> MatRef<'_, f64> {
    let len = if c == 0 { 0 } else { (c - 1) * ld + r };
    MatRef::from_column_major_slice_with_stride(&s[..len], r, c, ld)
}

/// Write view of an r × c column-major matrix with column stride `ld` (≥ r) at the start of `s`.
#[inline]
pub(crate) fn view_mut_ld(s: &mut [f64], r: usize, c: usize, ld: usize) -> MatMut<'_, f64> {
    let len = if c == 0 { 0 } else { (c - 1) * ld + r };
    MatMut::from_column_major_slice_with_stride_mut(&mut s[..len], r, c, ld)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every size (fixed or not) gives ½(a + aᵀ) with untouched padding; a NaN is reported.
    #[test]
    fn symmetrize_every_size() {
        let mut rnd = crate::test_rng::uniform(3);
        for n in 1..=14usize {
            for ld in [n, n.next_multiple_of(4)] {
                let mut a = vec![0.0; ld * n];
                for j in 0..n {
                    for i in 0..n {
                        a[j * ld + i] = rnd();
                    }
                }
                let mut s = a.clone();
                assert!(symmetrize(&mut s, n, ld), "n {n} ld {ld}");
                for j in 0..n {
                    for i in 0..n {
                        let want = 0.5 * (a[j * ld + i] + a[i * ld + j]);
                        assert_eq!(s[j * ld + i], want, "n {n} ld {ld} ({i}, {j})");
                    }
                    assert!(s[j * ld + n..(j + 1) * ld].iter().all(|&v| v == 0.0), "n {n}");
                }
                s[(n - 1) * ld] = f64::NAN;
                assert!(!symmetrize(&mut s, n, ld), "n {n} ld {ld}");
                // Only the pairs inside the diagonal 4 × 4 tiles.
                let mut t = a.clone();
                assert!(symmetrize_pairs(&mut t, n, ld, Pairs::DiagonalTiles), "n {n} ld {ld}");
                for j in 0..n {
                    for i in 0..n {
                        let (e, m) = (j * ld + i, i * ld + j);
                        let want = if i / 4 == j / 4 { 0.5 * (a[e] + a[m]) } else { a[e] };
                        assert_eq!(t[e], want, "tiles: n {n} ld {ld} ({i}, {j})");
                    }
                }
                t[(n - 1) * ld] = f64::INFINITY;
                assert!(!symmetrize_pairs(&mut t, n, ld, Pairs::DiagonalTiles), "n {n} ld {ld}");
            }
        }
    }
}
