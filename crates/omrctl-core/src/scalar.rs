//! The scalar bound shared by every module: `f32` and `f64` both satisfy it.

use nalgebra::{ComplexField, RealField};

/// A real scalar the controller can run on: `f32` or `f64`.
///
/// All transcendental functions go through [`RealField`]; under `no_std` nalgebra's
/// `libm` feature provides them. The one exception is `sin_cos` in `f32`, which the
/// controller takes from `sin_cos_f32`: `libm`'s `sincosf` works in `f64`, which a
/// Cortex-M4F has to emulate in software (about 2 300 instructions per call there).
///
/// Implemented for `f32` and `f64` only (the trait is sealed).
pub trait Real: RealField + Copy + sealed::Kernels {}

impl Real for f32 {}
impl Real for f64 {}

pub(crate) mod sealed {
    /// The per-type kernels behind [`super::Real`]. Not nameable outside the crate.
    pub trait Kernels: Sized {
        /// Half the largest finite value: a sum of two products each below it is finite.
        const HALF_MAX: Self;
        /// `(sin x, cos x)`.
        fn sin_cos_kernel(self) -> (Self, Self);
        /// `√x`, correctly rounded.
        fn sqrt_kernel(self) -> Self;
    }
}

impl sealed::Kernels for f32 {
    const HALF_MAX: f32 = f32::MAX * 0.5;
    #[inline]
    fn sin_cos_kernel(self) -> (f32, f32) {
        sin_cos_f32(self)
    }
    #[inline]
    fn sqrt_kernel(self) -> f32 {
        // IEEE 754 square roots are correctly rounded, libm's and the FPU's alike: the
        // same bits either way.
        #[cfg(all(feature = "hw-sqrt", target_arch = "arm"))]
        return core::f32::math::sqrt(self);
        #[cfg(not(all(feature = "hw-sqrt", target_arch = "arm")))]
        return <f32 as ComplexField>::sqrt(self);
    }
}

impl sealed::Kernels for f64 {
    const HALF_MAX: f64 = f64::MAX * 0.5;
    #[inline]
    fn sin_cos_kernel(self) -> (f64, f64) {
        <f64 as ComplexField>::sin_cos(self)
    }
    #[inline]
    fn sqrt_kernel(self) -> f64 {
        <f64 as ComplexField>::sqrt(self)
    }
}

/// `(sin x, cos x)` for the controller's use: [`sin_cos_f32`] in `f32`, the `RealField`
/// (`std` or `libm`) one in `f64`.
#[inline(always)]
pub(crate) fn sin_cos<T: Real>(x: T) -> (T, T) {
    sealed::Kernels::sin_cos_kernel(x)
}

/// `√x`: the `RealField` one, or with the `hw-sqrt` feature on an Arm target the FPU's
/// `VSQRT.F32` in `f32` (libm's software `sqrtf` costs about 165 instructions a call on a
/// Cortex-M4F). Both are correctly rounded, so the bits are the same.
#[inline(always)]
pub(crate) fn sqrt<T: Real>(x: T) -> T {
    sealed::Kernels::sqrt_kernel(x)
}

/// `M v` for a 3×3 `M`, written out: nine products in a fixed order. nalgebra's generic
/// product is a loop that opt-level "s" keeps (≈ 200 instructions on a Cortex-M4F, this
/// ≈ 25).
#[inline(always)]
pub(crate) fn mul3<T: Real>(
    m: &nalgebra::Matrix3<T>,
    v: &nalgebra::Vector3<T>,
) -> nalgebra::Vector3<T> {
    nalgebra::Vector3::new(
        m[(0, 0)] * v[0] + m[(0, 1)] * v[1] + m[(0, 2)] * v[2],
        m[(1, 0)] * v[0] + m[(1, 1)] * v[1] + m[(1, 2)] * v[2],
        m[(2, 0)] * v[0] + m[(2, 1)] * v[1] + m[(2, 2)] * v[2],
    )
}

/// `Mᵀ v` for a 3×3 `M`, written out as [`mul3`].
#[inline(always)]
pub(crate) fn tr_mul3<T: Real>(
    m: &nalgebra::Matrix3<T>,
    v: &nalgebra::Vector3<T>,
) -> nalgebra::Vector3<T> {
    nalgebra::Vector3::new(
        m[(0, 0)] * v[0] + m[(1, 0)] * v[1] + m[(2, 0)] * v[2],
        m[(0, 1)] * v[0] + m[(1, 1)] * v[1] + m[(2, 1)] * v[2],
        m[(0, 2)] * v[0] + m[(1, 2)] * v[1] + m[(2, 2)] * v[2],
    )
}

/// `[f(a₀, b₀), f(a₁, b₁), f(a₂, b₂)]`: an element-wise operation on two 3-vectors,
/// written out. nalgebra's element-wise operators (`+`, `-`, `* scalar`, `component_mul`,
/// `map`) are loops over its matrix iterators that opt-level "s" keeps (≈ 40 instructions
/// each on a Cortex-M4F); the same operation per component gives the same bits.
#[inline(always)]
pub(crate) fn zip3<T: Real>(
    a: &nalgebra::Vector3<T>,
    b: &nalgebra::Vector3<T>,
    f: impl Fn(T, T) -> T,
) -> nalgebra::Vector3<T> {
    nalgebra::Vector3::new(f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]))
}

/// `[f(a₀), f(a₁), f(a₂)]`, written out as [`zip3`].
#[inline(always)]
pub(crate) fn map3<T: Real>(a: &nalgebra::Vector3<T>, f: impl Fn(T) -> T) -> nalgebra::Vector3<T> {
    nalgebra::Vector3::new(f(a[0]), f(a[1]), f(a[2]))
}

/// nalgebra's `amax` of a 3-vector, written out: the same fold from `|v₀|` with
/// `m.simd_max(|vᵢ|)` (`if m >= x { m } else { x }`), so the same result for every input,
/// NaN included.
#[inline(always)]
pub(crate) fn amax_of3<T: Real>(v: &nalgebra::Vector3<T>) -> T {
    use nalgebra::SimdPartialOrd;
    v[0].abs().simd_max(v[1].abs()).simd_max(v[2].abs())
}

/// nalgebra's `norm_squared` of a 3-vector, written out: `0 + (v₀² + v₁² + v₂²)`, its
/// order of operations.
#[inline(always)]
pub(crate) fn norm_sq3<T: Real>(v: &nalgebra::Vector3<T>) -> T {
    T::zero() + (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
}

/// Half the largest finite value of `T`.
#[inline(always)]
pub(crate) fn half_max<T: Real>() -> T {
    <T as sealed::Kernels>::HALF_MAX
}

/// Converts an `f64` literal into `T`.
#[inline(always)]
pub(crate) fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Up to this `|x|` [`sin_cos_f32`] reduces by Cody–Waite (the three-part split below is
/// exact only while `k · P2` is, i.e. `|k| < 2¹²`); beyond it, by [`reduce_large`].
const SIN_COS_F32_LIMIT: f32 = 6000.0;

/// `(sin x, cos x)` in `f32` arithmetic only (no `f64`, which a Cortex-M4F would emulate).
///
/// `x = k·π/2 + r` with `k` the nearest integer to `2x/π`, then minimax polynomials in
/// `r²` on `|r| ≤ π/4` (approximation error below 4·10⁻⁹ relative, fitted by Lawson's
/// algorithm) and the quadrant's sign and swap. Up to `|x| = 6000`, `r` comes from a
/// three-part Cody–Waite split of π/2 (`P1 + P2 + P3`, 8, 12 and 24 significant bits, so
/// `k·P1` and `k·P2` are exact); beyond, from 64 bits of `2/π` ([`reduce_large`]).
///
/// Error, measured against `f64` over every `f32` step of 2⁻¹⁷ in `[−2π, 2π]`, a sweep to
/// ±6000 and 2·10⁵ values up to `f32::MAX` (test `sin_cos_f32_error_bound`): 1.13·10⁻⁷
/// absolute at worst for both (the test bounds it at 1.2·10⁻⁷, one ulp of 1). Non-finite
/// `x` gives NaN for both.
#[inline]
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    let ax = x.abs();
    if ax > SIN_COS_F32_LIMIT {
        return sin_cos_f32_large(x);
    }
    if x.is_nan() {
        return (x, x);
    }
    const FRAC_2_PI: f32 = 0.636_619_75;
    // π/2 = P1 + P2 + P3 (+ 1.7e-15).
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.837_513e-4;
    const P3: f32 = 7.549_79e-8;
    // 1.5·2²³: adding and subtracting it rounds to the nearest integer (|x·2/π| < 2²²).
    const ROUND: f32 = 12_582_912.0;
    let kf = (x * FRAC_2_PI + ROUND) - ROUND;
    let r = ((x - kf * P1) - kf * P2) - kf * P3;
    quadrant(kf as i32, r)
}

/// `sin_cos_f32` beyond the Cody–Waite range, out of line (rare: a heading of 955 turns).
#[inline(never)]
fn sin_cos_f32_large(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    let (k, r) = reduce_large(x.abs());
    let (s, co) = quadrant(k, r);
    (if x < 0.0 { -s } else { s }, co)
}

/// `(sin, cos)` of `k·π/2 + r` for `|r| ≤ π/4` (a little more is harmless).
#[inline(always)]
fn quadrant(k: i32, r: f32) -> (f32, f32) {
    let z = r * r;
    let s = r + r * z * (-0.166_666_55 + z * (0.008_332_16 + z * -0.000_195_152_16));
    let co = 1.0 - 0.5 * z + z * z * (0.041_666_646 + z * (-0.001_388_731_6 + z * 2.443_308e-5));
    // k mod 4 (two's complement: also right for negative k).
    match k & 3 {
        0 => (s, co),
        1 => (co, -s),
        2 => (-s, -co),
        _ => (-co, s),
    }
}

/// Bits 1 to 192 of `2/π` after the binary point, behind 32 zero bits (a window may
/// start before the point).
const TWO_OVER_PI: [u32; 7] = [
    0,
    0xa2f9_836e,
    0x4e44_1529,
    0xfc27_57d1,
    0xf534_ddc0,
    0xdb62_9599,
    0x3c43_9041,
];

/// `(k mod 4, r)` with `x = k·π/2 + r`, `|r| ≤ π/4`, for a finite `x ≥ 2¹²` (Payne–Hanek
/// with integers only). `x = m·2ᵉ` with `m` a 24-bit integer; `x·2/π mod 4` needs only
/// bits `e − 1` to `e + 62` of `2/π` (the earlier ones add multiples of 4, the later ones
/// less than 2⁻³⁹), so with those 64 bits as `W`, `m·W mod 2⁶⁴ = (x·2/π mod 4)·2⁶²`. `r`
/// keeps 32 bits of the quadrant fraction (3.7·10⁻¹⁰ rad).
fn reduce_large(x: f32) -> (i32, f32) {
    let bits = x.to_bits();
    let m = u64::from((bits & 0x007f_ffff) | 0x0080_0000);
    // x = m·2^e, e = biased exponent − 127 − 23; e ≥ −11 for x ≥ 2¹².
    let e = ((bits >> 23) & 0xff) as usize;
    // Bit i of 2/π (1-based) is bit i + 31 of the table (0-based from its top); the
    // window starts at i = e − 1, i.e. at 0-based position (biased − 150) − 1 + 31.
    let pos = e.saturating_sub(120);
    let (w, sh) = (pos / 32, pos % 32);
    let word = |k: usize| u64::from(TWO_OVER_PI.get(k).copied().unwrap_or(0));
    let top32 = |k: usize| (((word(k) << 32) | word(k + 1)) << sh) >> 32;
    let (hi, lo) = (top32(w), top32(w + 1));
    let y = ((m * hi) << 32).wrapping_add(m * lo);
    // The nearest quadrant: add half of one, the top two bits are k, the rest the
    // signed fraction in [−1/2, 1/2).
    let t = y.wrapping_add(1 << 61);
    let k = (t >> 62) as i32;
    let frac = ((t << 2).wrapping_sub(1 << 63) as i64 >> 32) as i32;
    // π/2 · 2⁻³².
    const PIO2_2M32: f32 = 3.657_295_2e-10;
    (k, frac as f32 * PIO2_2M32)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound stated on [`sin_cos_f32`], against `f64` sin/cos of the same `f32` input.
    #[test]
    fn sin_cos_f32_error_bound() {
        let mut worst = (0.0f64, 0.0f32);
        let mut check = |x: f32| {
            let (s, c) = sin_cos_f32(x);
            let (s64, c64) = (x as f64).sin_cos();
            let e = ((s as f64) - s64).abs().max(((c as f64) - c64).abs());
            if e > worst.0 {
                worst = (e, x);
            }
        };
        let two_pi = 2.0 * core::f32::consts::PI;
        let mut x = -two_pi;
        while x <= two_pi {
            check(x);
            x += 1.0 / 131_072.0;
        }
        for k in 0..=600_000 {
            let x = -6000.0 + 0.02 * k as f32;
            check(x);
            check(x + 1.234_567e-3);
        }
        // Near the multiples of π/2 the reduction matters most.
        for k in -3800..3800 {
            let m = k as f64 * core::f64::consts::FRAC_PI_2;
            let x = m as f32;
            check(x);
            check(f32::from_bits(x.to_bits() + 1));
            check(f32::from_bits(x.to_bits().wrapping_sub(1)));
        }
        // Beyond the Cody-Waite range, to f32::MAX, both signs.
        let mut rng = crate::rng::SplitMix64::new(11);
        for _ in 0..100_000 {
            let x = rng.uniform(12.0, 128.0).exp2() as f32;
            check(x);
            check(-x);
        }
        for x in [6000.0f32, 6000.001, 8192.0, 1e20, f32::MAX] {
            check(x);
            check(-x);
        }
        assert!(
            worst.0 <= 1.2e-7,
            "max error {} at x = {}",
            worst.0,
            worst.1
        );
        // Exactly representable cases.
        assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
        assert!(sin_cos_f32(-0.0).0 == 0.0);
        let (s, c) = sin_cos_f32(f32::NAN);
        assert!(s.is_nan() && c.is_nan());
        for inf in [f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = sin_cos_f32(inf);
            assert!(s.is_nan() && c.is_nan());
        }
    }
}
