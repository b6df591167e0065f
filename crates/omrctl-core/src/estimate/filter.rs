//! The arithmetic of one update: the body-velocity Kalman filter (E2)–(E7), the pose
//! propagation (E8) and the delayed pose-fix fusion (E9)–(E10) of `docs/estimator.md`.
//! Small fixed-size arrays, written out; nothing here allocates or panics.
//!
//! Every function computes exactly what the textbook loop computes (the same products
//! and sums in the same order), so the bits are those of the plain form; what is left
//! out is only what cannot change a bit: a product by a structural one, a term
//! `0 · v` (v finite) added to a sum that began at `+0` (such a sum is never `−0`,
//! and adding `±0` to it changes nothing), the lower triangle of a matrix known to be
//! symmetric. The loops are written out because opt-level "s" keeps them (on a
//! Cortex-M4F the loop overhead was half of these instructions).

use crate::scalar::{sin_cos, Real};
use nalgebra::Matrix3;

/// A symmetric 4×4 matrix as a plain array (the velocity filter's covariance).
pub type Mat4<T> = [[T; 4]; 4];

/// A 3×3 matrix as a plain row-major array.
pub type Rows3<T> = [[T; 3]; 3];

/// The identity scaled by the squares of `d`.
pub fn diag4<T: Real>(d: [T; 4]) -> Mat4<T> {
    let mut m = [[T::zero(); 4]; 4];
    for i in 0..4 {
        m[i][i] = d[i] * d[i];
    }
    m
}

/// Row `i` of a [`Matrix3`] (zeros past the last).
#[inline(always)]
pub fn row3<T: Real>(m: &Matrix3<T>, i: usize) -> [T; 3] {
    let e = |j: usize| m.get((i, j)).copied().unwrap_or(T::zero());
    [e(0), e(1), e(2)]
}

/// `0 + a₀b₀ + a₁b₁ + a₂b₂`, summed left to right from `+0`.
#[inline(always)]
fn dot3z<T: Real>(a: &[T; 3], b0: T, b1: T, b2: T) -> T {
    T::zero() + a[0] * b0 + a[1] * b1 + a[2] * b2
}

/// `P⁻ = F P Fᵀ + Q` with `F = [[F₃, 0], [0, 1]]` and `Q = diag(q)` (E4), `P` finite.
///
/// The bits of the loop `(F P)ᵢⱼ = Σₖ Fᵢₖ Pₖⱼ`, `P⁻ᵢⱼ = Σₖ (F P)ᵢₖ Fⱼₖ (+ qᵢ)`, each sum
/// from `+0` over k = 0..3, the upper triangle mirrored. F's zeros drop out: `Fᵢ₃ = 0`
/// and `F₃ₖ = 0` (k < 3) give terms `0 · v` after a sum from `+0`, and `F₃₃ = 1` makes
/// row 3 of `F P` `+0 + P₃ⱼ` and column 3 of `P⁻` that row (a sum from `+0` is never
/// `−0`, so `+0 +` it again is itself). (A non-finite `F P` makes a diagonal of `P⁻`
/// non-finite either way, which the update refuses.)
pub fn predict_cov<T: Real>(p: &Mat4<T>, f: &Rows3<T>, q: &[T; 4]) -> Mat4<T> {
    let z = T::zero();
    let [p0, p1, p2, p3] = p;
    let fp = |fi: &[T; 3]| {
        [
            dot3z(fi, p0[0], p1[0], p2[0]),
            dot3z(fi, p0[1], p1[1], p2[1]),
            dot3z(fi, p0[2], p1[2], p2[2]),
            dot3z(fi, p0[3], p1[3], p2[3]),
        ]
    };
    let a = fp(&f[0]);
    let b = fp(&f[1]);
    let c = fp(&f[2]);
    let d33 = z + p3[3];
    let e = |r: &[T; 4], fj: &[T; 3]| dot3z(fj, r[0], r[1], r[2]);
    let m00 = e(&a, &f[0]) + q[0];
    let m01 = e(&a, &f[1]);
    let m02 = e(&a, &f[2]);
    let m11 = e(&b, &f[1]) + q[1];
    let m12 = e(&b, &f[2]);
    let m22 = e(&c, &f[2]) + q[2];
    let (m03, m13, m23) = (a[3], b[3], c[3]);
    let m33 = d33 + q[3];
    [
        [m00, m01, m02, m03],
        [m01, m11, m12, m13],
        [m02, m12, m22, m23],
        [m03, m13, m23, m33],
    ]
}

/// `h x` for a 4-vector measurement row.
#[inline(always)]
pub fn dot4<T: Real>(h: &[T; 4], x: &[T; 4]) -> T {
    h[0] * x[0] + h[1] * x[1] + h[2] * x[2] + h[3] * x[3]
}

/// `(P hᵀ, h P hᵀ)`. Inlined where `h` is a constant, its products by one fold away
/// (those by zero stay: their sign can matter).
#[inline(always)]
pub fn ph<T: Real>(p: &Mat4<T>, h: &[T; 4]) -> ([T; 4], T) {
    let v = [
        dot4(&p[0], h),
        dot4(&p[1], h),
        dot4(&p[2], h),
        dot4(&p[3], h),
    ];
    let s = dot4(h, &v);
    (v, s)
}

/// One scalar Kalman update of `x` and a symmetric `P`, given `P hᵀ` and `h P hᵀ` of its
/// measurement row ([`ph`]), innovation `y` and variance `r` (Joseph-free form,
/// symmetrised): `K = P hᵀ / S`, `x += K y`, `P −= K h P`. The upper triangle is
/// computed and mirrored, as the loop over `j ≥ i` did.
#[inline(always)]
pub fn scalar_update<T: Real>(x: &mut [T; 4], p: &mut Mat4<T>, phv: &[T; 4], hph: T, y: T, r: T) {
    let s = hph + r;
    if !crate::params::check::gt_zero(s) {
        return;
    }
    let inv = T::one() / s;
    let [v0, v1, v2, v3] = *phv;
    x[0] += v0 * inv * y;
    x[1] += v1 * inv * y;
    x[2] += v2 * inv * y;
    x[3] += v3 * inv * y;
    let [r0, r1, r2, r3] = p;
    let m00 = r0[0] - v0 * v0 * inv;
    let m01 = r0[1] - v0 * v1 * inv;
    let m02 = r0[2] - v0 * v2 * inv;
    let m03 = r0[3] - v0 * v3 * inv;
    let m11 = r1[1] - v1 * v1 * inv;
    let m12 = r1[2] - v1 * v2 * inv;
    let m13 = r1[3] - v1 * v3 * inv;
    let m22 = r2[2] - v2 * v2 * inv;
    let m23 = r2[3] - v2 * v3 * inv;
    let m33 = r3[3] - v3 * v3 * inv;
    *p = [
        [m00, m01, m02, m03],
        [m01, m11, m12, m13],
        [m02, m12, m22, m23],
        [m03, m13, m23, m33],
    ];
}

/// Wraps an angle difference into `(−π, π]`.
pub fn wrap_pi<T: Real>(a: T) -> T {
    let two_pi = T::two_pi();
    let k = ((a + T::pi()) / two_pi).floor();
    let w = a - k * two_pi;
    if w > T::pi() {
        w - two_pi
    } else if w <= -T::pi() {
        w + two_pi
    } else {
        w
    }
}

/// The pose covariance as six numbers `[xx, xy, xθ, yy, yθ, θθ]`.
pub fn pack<T: Real>(p: &Matrix3<T>) -> [T; 6] {
    [
        p[(0, 0)],
        p[(0, 1)],
        p[(0, 2)],
        p[(1, 1)],
        p[(1, 2)],
        p[(2, 2)],
    ]
}

/// The inverse of [`pack`].
pub fn unpack<T: Real>(v: &[T; 6]) -> Matrix3<T> {
    Matrix3::new(v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5])
}

/// `R(θ) v` for the planar rotation of the first two components.
#[inline(always)]
pub fn rotate<T: Real>(theta: T, x: T, y: T) -> (T, T) {
    rotate_sc(sin_cos_of(theta), x, y)
}

/// `(sin θ, cos θ)`, out of line: the update takes it at three places, and one copy of
/// `sin_cos_f32` in the flash is ≈ 220 bytes on a Cortex-M4F.
#[inline(never)]
pub fn sin_cos_of<T: Real>(theta: T) -> (T, T) {
    sin_cos(theta)
}

/// [`rotate`] with `(sin θ, cos θ)` given.
#[inline(always)]
pub fn rotate_sc<T: Real>((s, co): (T, T), x: T, y: T) -> (T, T) {
    (co * x - s * y, s * x + co * y)
}
