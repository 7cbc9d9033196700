//! Groups of four f64 lanes for the block update kernel (engine-internal): the CPU's vectors
//! where the run-time dispatch gives four f64 lanes (AVX2 + FMA), plain arrays otherwise.
//! The kernel is written once on [`Lanes`]; spelling the vectors out keeps the compiler from
//! re-vectorising the array code differently with every change around it.

use pulp::Simd;

use super::{W, madd};

/// `[f(0), f(1), …]`, always inlined (`std::array::from_fn` is not, in every variant of the
/// kernel, and a call per small array costs more than the array).
#[inline(always)]
pub(crate) fn array_of<T: Copy, const N: usize>(init: T, mut f: impl FnMut(usize) -> T) -> [T; N] {
    let mut a = [init; N];
    for (i, v) in a.iter_mut().enumerate() {
        *v = f(i);
    }
    a
}

/// Four-lane arithmetic; both implementations give the same values for the same `FUSED`.
pub(crate) trait Lanes: Copy {
    /// One group.
    type V: Copy;
    /// Whether `madd` (and the kernel's scalar multiply-adds) are fused.
    const FUSED: bool;
    /// Every lane `x`.
    fn splat(self, x: f64) -> Self::V;
    /// A group from memory.
    fn load(self, a: &[f64; W]) -> Self::V;
    /// A group as an array.
    fn array(self, v: Self::V) -> [f64; W];
    /// −v.
    fn neg(self, v: Self::V) -> Self::V;
    /// a b + c, lane by lane.
    fn madd(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// The 4 × 4 transpose: lane j of result i is lane i of `t[j]`.
    fn transpose(self, t: [Self::V; W]) -> [Self::V; W];

    /// Scalar a b + c, fused when [`Lanes::FUSED`].
    #[inline(always)]
    fn madd1(self, a: f64, b: f64, c: f64) -> f64 {
        madd(Self::FUSED, a, b, c)
    }
}

/// Plain arrays, fused multiply-adds when `FMA`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Arrays<const FMA: bool>;

impl<const FMA: bool> Lanes for Arrays<FMA> {
    type V = [f64; W];
    const FUSED: bool = FMA;

    #[inline(always)]
    fn splat(self, x: f64) -> [f64; W] {
        [x; W]
    }

    #[inline(always)]
    fn load(self, a: &[f64; W]) -> [f64; W] {
        *a
    }

    #[inline(always)]
    fn array(self, v: [f64; W]) -> [f64; W] {
        v
    }

    #[inline(always)]
    fn neg(self, v: [f64; W]) -> [f64; W] {
        v.map(|x| -x)
    }

    #[inline(always)]
    fn madd(self, a: [f64; W], b: [f64; W], c: [f64; W]) -> [f64; W] {
        array_of(0.0, |t| self.madd1(a[t], b[t], c[t]))
    }

    #[inline(always)]
    fn transpose(self, t: [[f64; W]; W]) -> [[f64; W]; W] {
        array_of([0.0; W], |i| array_of(0.0, |j| t[j][i]))
    }
}

/// The vectors of a dispatch with four f64 lanes (fused multiply-adds).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Vectors<S>(S);

impl<S: Simd> Vectors<S> {
    /// Some when `simd` has four f64 lanes.
    #[inline(always)]
    pub(crate) fn new(simd: S) -> Option<Self> {
        (S::F64_LANES == W).then_some(Self(simd))
    }
}

impl<S: Simd> Lanes for Vectors<S> {
    type V = S::f64s;
    const FUSED: bool = true;

    #[inline(always)]
    fn splat(self, x: f64) -> S::f64s {
        self.0.splat_f64s(x)
    }

    #[inline(always)]
    fn load(self, a: &[f64; W]) -> S::f64s {
        // Same size: `new` admits four-lane dispatches only.
        pulp::bytemuck::cast(*a)
    }

    #[inline(always)]
    fn array(self, v: S::f64s) -> [f64; W] {
        pulp::bytemuck::cast(v)
    }

    #[inline(always)]
    fn neg(self, v: S::f64s) -> S::f64s {
        self.0.neg_f64s(v)
    }

    #[inline(always)]
    fn madd(self, a: S::f64s, b: S::f64s, c: S::f64s) -> S::f64s {
        self.0.mul_add_f64s(a, b, c)
    }

    #[inline(always)]
    fn transpose(self, t: [S::f64s; W]) -> [S::f64s; W] {
        self.0.deinterleave_shfl_f64s(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operation of the vectors equals the arrays' (fused) on this CPU's dispatch.
    #[test]
    fn vectors_match_arrays() {
        struct Check;
        impl pulp::WithSimd for Check {
            type Output = bool;
            fn with_simd<S: Simd>(self, simd: S) -> bool {
                let Some(v) = Vectors::new(simd) else { return false };
                let a = Arrays::<true>;
                let mut rnd = crate::test_rng::uniform(5);
                let g: [[f64; W]; W] = std::array::from_fn(|_| std::array::from_fn(|_| rnd()));
                let vs = g.map(|x| v.load(&x));
                assert_eq!(v.array(v.splat(0.3)), a.splat(0.3));
                assert_eq!(v.array(v.neg(vs[0])), a.neg(g[0]));
                assert_eq!(v.array(v.madd(vs[0], vs[1], vs[2])), a.madd(g[0], g[1], g[2]));
                assert_eq!(v.transpose(vs).map(|x| v.array(x)), a.transpose(g));
                assert_eq!(a.transpose(g)[1][2], g[2][1]);
                true
            }
        }
        let checked = pulp::Arch::new().dispatch(Check);
        // Four-lane dispatches are the AVX2 ones; elsewhere there is nothing to compare.
        #[cfg(target_arch = "x86_64")]
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            assert!(checked, "an AVX2 + FMA CPU dispatches four f64 lanes");
        }
        let _ = checked;
    }
}
