//! The arithmetic of one update: the body-velocity Kalman filter (E2)–(E7), the pose
//! propagation (E8) and the delayed pose-fix fusion (E9)–(E10) of `docs/estimator.md`.
//! Small fixed-size arrays, written out; nothing here allocates or panics.

use crate::scalar::{sin_cos, Real};
use nalgebra::Matrix3;

/// A symmetric 4×4 matrix as a plain array (the velocity filter's covariance).
pub type Mat4<T> = [[T; 4]; 4];

/// The identity scaled by the squares of `d`.
pub fn diag4<T: Real>(d: [T; 4]) -> Mat4<T> {
    let mut m = [[T::zero(); 4]; 4];
    for i in 0..4 {
        m[i][i] = d[i] * d[i];
    }
    m
}

/// `P⁻ = F P Fᵀ + Q` with `F = [[F₃, 0], [0, 1]]` and `Q = diag(q)` (E4).
pub fn predict_cov<T: Real>(p: &Mat4<T>, f3: &Matrix3<T>, q: [T; 4]) -> Mat4<T> {
    let mut f = [[T::zero(); 4]; 4];
    for i in 0..3 {
        for j in 0..3 {
            f[i][j] = f3[(i, j)];
        }
    }
    f[3][3] = T::one();
    // fp = F P
    let mut fp = [[T::zero(); 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            let mut s = T::zero();
            for k in 0..4 {
                s += f[i][k] * p[k][j];
            }
            fp[i][j] = s;
        }
    }
    let mut out = [[T::zero(); 4]; 4];
    for i in 0..4 {
        for j in i..4 {
            let mut s = T::zero();
            for k in 0..4 {
                s += fp[i][k] * f[j][k];
            }
            if i == j {
                s += q[i];
            }
            out[i][j] = s;
            out[j][i] = s;
        }
    }
    out
}

/// `h x` for a 4-vector measurement row.
#[inline(always)]
pub fn dot4<T: Real>(h: &[T; 4], x: &[T; 4]) -> T {
    h[0] * x[0] + h[1] * x[1] + h[2] * x[2] + h[3] * x[3]
}

/// `(P hᵀ, h P hᵀ)`.
#[inline(always)]
pub fn ph<T: Real>(p: &Mat4<T>, h: &[T; 4]) -> ([T; 4], T) {
    let mut v = [T::zero(); 4];
    for i in 0..4 {
        v[i] = dot4(&p[i], h);
    }
    let s = dot4(h, &v);
    (v, s)
}

/// One scalar Kalman update of `x`, `P` with measurement row `h`, innovation `y` and
/// variance `r` (Joseph-free form, symmetrised): `K = P hᵀ / S`, `x += K y`, `P −= K h P`.
pub fn scalar_update<T: Real>(x: &mut [T; 4], p: &mut Mat4<T>, h: &[T; 4], y: T, r: T) {
    let (phv, hph) = ph(p, h);
    let s = hph + r;
    if !crate::params::check::gt_zero(s) {
        return;
    }
    let inv = T::one() / s;
    for i in 0..4 {
        x[i] += phv[i] * inv * y;
    }
    for i in 0..4 {
        for j in i..4 {
            let v = p[i][j] - phv[i] * phv[j] * inv;
            p[i][j] = v;
            p[j][i] = v;
        }
    }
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
    let (s, co) = sin_cos(theta);
    (co * x - s * y, s * x + co * y)
}
