//! The control law, eqs (27), (30)–(32), with the boundary layer of Remark 1 and a
//! direction-preserving per-wheel traction limit and voltage limit.

use crate::scalar::{amax_of3, map3, mul3, norm_sq3, zip3, Real};
use nalgebra::{Matrix3, Vector3};

/// The smooth switch ϱ of eq (32) and `ϱ / det`, both finite for every `det`.
///
/// `ϱ = 1 − exp(−(det/w)²)`. `ϱ/det = −expm1(−(det/w)²)/det`, with the limit 0 at
/// `det = 0` (property P1), so the adaptive term never divides by the determinant.
#[inline]
pub fn switch<T: Real>(det: T, w: T) -> (T, T) {
    let z = det / w;
    let q = -(-(z * z)).exp_m1();
    let q_over_det = if det == T::zero() || !q.is_finite() {
        T::zero()
    } else {
        q / det
    };
    (q, q_over_det)
}

/// `ϱ·u_a` of eqs (27)/(31): `ϱ u_a = −(ϱ/det) adj(B̂) v` with `B̂ = Y_aᵀ ϑ̂_a` and
/// `v = k_s G s + ϑ̂_bᵀ Y_b + ψ`.
///
/// Written with the adjugate, `ϱ B̂⁻¹ = (ϱ/det) adj(B̂)`, so it is bounded by property
/// P2 and tends to 0 as `det → 0` (P1), with no division by `det`.
#[inline]
pub fn adaptive_share<T: Real>(b_hat: &Matrix3<T>, v: &Vector3<T>, q_over_det: T) -> Vector3<T> {
    map3(&mul3(&adjugate(b_hat), v), |x| -x * q_over_det)
}

/// The adjugate (transposed cofactor matrix) of a 3×3 matrix: `A adj(A) = det(A) I`.
#[inline]
pub fn adjugate<T: Real>(a: &Matrix3<T>) -> Matrix3<T> {
    let m = |r0: usize, r1: usize, c0: usize, c1: usize| {
        a[(r0, c0)] * a[(r1, c1)] - a[(r0, c1)] * a[(r1, c0)]
    };
    Matrix3::new(
        m(1, 2, 1, 2),
        -m(0, 2, 1, 2),
        m(0, 1, 1, 2),
        -m(1, 2, 0, 2),
        m(0, 2, 0, 2),
        -m(0, 1, 0, 2),
        m(1, 2, 0, 1),
        -m(0, 2, 0, 1),
        m(0, 1, 0, 1),
    )
}

/// The sliding-mode term `u_s` of eq (31), with Remark 1's boundary layer, written as
/// `u_s = −K H G⁻¹ s` with the scalar gain
///
/// ```text
/// K = (1/g_o) (k_s + |G⁻¹(ϑ̂_bᵀY_b + ψ)| / max(|s|, φ))
/// ```
///
/// `φ = boundary_layer`; with `φ = 0` this is the literal sign-function form of (31)
/// (`s/|s|`, taken as 0 at `s = 0`). `K` is then limited to `gain_cap` (the sampled-data
/// limit of `docs/derivation.md` §4; `+∞` leaves the paper's gain). Returns `u_s` and
/// whether the limit acted.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn sliding_term<T: Real>(
    h: &Matrix3<T>,
    g_inv: &Vector3<T>,
    s: &Vector3<T>,
    eta_hat_plus_psi: &Vector3<T>,
    k_s: T,
    g_o: T,
    boundary_layer: T,
    gain_cap: T,
) -> (Vector3<T>, bool) {
    // `sqrt(norm_squared)` is nalgebra's `norm()`, with the square root the core's kernel.
    let robust = crate::scalar::sqrt(norm_sq3(&zip3(g_inv, eta_hat_plus_psi, |g, x| g * x)));
    let ns = crate::scalar::sqrt(norm_sq3(s));
    let den = if ns > boundary_layer {
        ns
    } else {
        boundary_layer
    };
    let robust_gain = if den > T::zero() {
        robust / den
    } else {
        T::zero()
    };
    let mut k = (k_s + robust_gain) / g_o;
    let capped = k > gain_cap;
    if capped {
        k = gain_cap;
    }
    let u_s = map3(&mul3(h, &zip3(g_inv, s, |g, s| g * s)), |x| -x * k);
    (u_s, capped)
}

/// The sampled-data gain limit of the sliding-mode term (`docs/derivation.md` §4):
/// `K_max = 1 / (h · b_max · max_i G⁻¹_i²)`, so that one sampling interval `h` of
/// `ṡ = −K G⁻¹ B H G⁻¹ s` cannot overshoot `s = 0` when `½‖BH + HᵀBᵀ‖ ≤ b_max`.
/// `+∞` when `h = 0` (first step) or `b_max = +∞` (the paper's gain).
#[inline]
pub fn sampled_gain_cap<T: Real>(dt: T, b_max: T, g_inv: &Vector3<T>) -> T {
    let gmax = amax_of3(g_inv);
    let den = dt * b_max * gmax * gmax;
    if den > T::zero() && den.is_finite() {
        T::one() / den
    } else {
        T::one() / T::zero()
    }
}

/// Scales `u` uniformly so that no wheel voltage exceeds `u_max` (direction preserved).
/// Returns the limited voltage, the scale `κ ∈ (0, 1]` and whether the limit acted.
///
/// `peak · (u_max/peak)` can round one ulp above or below `u_max`, so the scaled
/// components are clamped to `[−u_max, u_max]` and the peak one is set to `±u_max`;
/// that changes them by at most one ulp.
#[inline]
pub fn saturate<T: Real>(u: &Vector3<T>, u_max: T) -> (Vector3<T>, T, bool) {
    let peak = amax_of3(u);
    if peak > u_max {
        let kappa = u_max / peak;
        let mut limited = map3(u, |x| (x * kappa).clamp(-u_max, u_max));
        // The peak wheel is at the limit exactly (not one ulp below), so that "the last
        // voltage was saturated" can be read off `|u| = u_max` (the recovery guard).
        let i = u.iamax();
        if let Some(x) = limited.get_mut(i) {
            *x = if u[i] < T::zero() { -u_max } else { u_max };
        }
        (limited, kappa, true)
    } else {
        (*u, T::one(), false)
    }
}

/// The per-wheel traction limit (`docs/derivation.md` §10). The rim force of wheel i under
/// the voltage `u_i` is, from (9)–(10) with ω_i of (5),
///
/// ```text
/// f_i = (a_i u_i − b_i ω_i) / r = k_i u_i − e_i,   k_i = a_i/r,   e_i = (b_i/r²) (H ξ̇)_i
/// ```
///
/// (`rim_gain` = k, `back_emf` = e, the back-EMF force at the sampled wheel speeds). If some
/// `|f_i| > f_max`, the force vector is scaled by `λ = f_max / max_i |f_i|` (its direction
/// kept, as the voltage limit keeps the voltage's) and the voltages that give it are
/// returned, `u_i' = (λ f_i + e_i) / k_i`. Returns the voltages, λ ∈ [0, 1] (0 only when
/// the commanded force is so large that `f_max / max |f_i|` underflows) and whether the
/// limit acted. With `f_max = +∞` it returns `u` itself, bit for bit, and λ = 1; a
/// non-finite force gives non-finite voltages, which the step rejects (`Overflow`).
#[inline]
pub fn traction_limit<T: Real>(
    u: &Vector3<T>,
    rim_gain: &Vector3<T>,
    back_emf: &Vector3<T>,
    f_max: T,
) -> (Vector3<T>, T, bool) {
    let f = Vector3::new(
        rim_gain[0] * u[0] - back_emf[0],
        rim_gain[1] * u[1] - back_emf[1],
        rim_gain[2] * u[2] - back_emf[2],
    );
    let (a, b, c) = (f[0].abs(), f[1].abs(), f[2].abs());
    let m = if a > b { a } else { b };
    let peak = if m > c { m } else { c };
    if peak > f_max {
        let lambda = f_max / peak;
        let v = Vector3::new(
            (f[0] * lambda + back_emf[0]) / rim_gain[0],
            (f[1] * lambda + back_emf[1]) / rim_gain[1],
            (f[2] * lambda + back_emf[2]) / rim_gain[2],
        );
        (v, lambda, true)
    } else {
        (*u, T::one(), false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn adjugate_gives_inverse_times_det() {
        let a = Matrix3::new(2.0, -1.0, 0.3, 0.5, 4.0, 1.0, -2.0, 0.1, 3.0);
        assert_relative_eq!(
            a * adjugate(&a),
            Matrix3::identity() * a.determinant(),
            epsilon = 1e-12
        );
    }

    #[test]
    fn switch_properties() {
        let w: f64 = 0.5;
        assert_eq!(switch(0.0, w), (0.0, 0.0));
        let (q, qd) = switch(1e-200f64, w);
        assert!(q >= 0.0 && qd.is_finite() && qd < 1e-100);
        let (q, qd) = switch(3.99, w);
        assert_relative_eq!(q, 1.0 - (-(3.99f64 / w).powi(2)).exp(), epsilon = 1e-15);
        assert_relative_eq!(qd, q / 3.99, epsilon = 1e-15);
        // P2: sup |ϱ/det| is finite (≈ 0.638/w at det ≈ 1.12 w).
        let sup = (1..20000)
            .map(|k| switch(k as f64 * 1e-4, w).1)
            .fold(0.0, f64::max);
        assert!(sup < 0.64 / w + 1e-3 && sup > 0.63 / w, "{sup}");
        assert!(switch(f64::MAX, w).0 == 1.0 && switch(f64::MAX, w).1.is_finite());
    }

    #[test]
    fn adaptive_share_vanishes_at_singularity() {
        let v = Vector3::new(3.0, -2.0, 1.0);
        let base = Matrix3::new(1.0, 0.2, 0.0, 0.0, 1.0, 0.3, 0.1, 0.0, 1.0);
        let sing = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0); // rank 2
        let mut last = f64::INFINITY;
        for k in 0..12 {
            let lam = 10f64.powi(-k);
            let b = sing * (1.0 - lam) + base * lam;
            let (_, qd) = switch(b.determinant(), 0.5);
            let n = adaptive_share(&b, &v, qd).norm();
            assert!(n.is_finite());
            if k > 2 {
                assert!(n < last, "k={k}: {n} !< {last}");
            }
            last = n;
        }
        assert!(last < 1e-9, "{last}");
        let (_, qd) = switch(sing.determinant(), 0.5);
        assert!(adaptive_share(&sing, &v, qd).iter().all(|x| x.is_finite()));
        assert_eq!(
            adaptive_share(&Matrix3::zeros(), &v, switch(0.0, 0.5).1),
            Vector3::zeros()
        );
    }

    #[test]
    fn saturation_preserves_direction() {
        let (u, k, on) = saturate(&Vector3::new(24.0, -6.0, 3.0), 12.0);
        assert!(on);
        assert_relative_eq!(k, 0.5);
        assert_relative_eq!(u, Vector3::new(12.0, -3.0, 1.5));
        let (u, _, on) = saturate(&Vector3::new(1.0, -2.0, 3.0), 12.0);
        assert!(!on && u == Vector3::new(1.0, -2.0, 3.0));
        let (_, _, on) = saturate(&Vector3::new(1e9, 0.0, 0.0), f64::INFINITY);
        assert!(!on);
        // The scale rounds: `peak · (u_max/peak)` lands one ulp above the limit for some
        // inputs (found by the fuzzer). The unclamped product must hit that here, or the
        // test proves nothing; the clamped result never may.
        let (mut over, mut raw_over) = (0, 0);
        let mut rng = crate::rng::SplitMix64::new(3);
        for _ in 0..100_000 {
            let u = Vector3::new(
                rng.uniform(-50.0, 50.0),
                rng.uniform(-50.0, 50.0),
                rng.uniform(-50.0, 50.0),
            );
            raw_over += ((u * (12.0 / u.amax())).amax() > 12.0) as usize;
            over += (saturate(&u, 12.0).0.amax() > 12.0) as usize;
            let u32 = u.cast::<f32>();
            over += (saturate(&u32, 12.0f32).0.amax() > 12.0) as usize;
        }
        assert!(raw_over > 0);
        // The peak wheel sits at the limit exactly.
        let (v, _, _) = saturate(&Vector3::new(-30.0, 7.0, 29.999), 12.0);
        assert_eq!(v[0], -12.0);
        assert_eq!(over, 0);
    }

    #[test]
    fn traction_limit_scales_the_force_and_keeps_its_direction() {
        let k = Vector3::new(4.0, 6.0, 8.0);
        let e = Vector3::new(1.0, -2.0, 0.5);
        let u = Vector3::new(12.0, -3.0, 1.0);
        let (v, lambda, on) = traction_limit(&u, &k, &e, 20.0);
        // f = (47, −16, 7.5): scaled by 20/47.
        assert!(on);
        assert_relative_eq!(lambda, 20.0 / 47.0, epsilon = 1e-15);
        let f = k.component_mul(&v) - e;
        assert_relative_eq!(f, Vector3::new(47.0, -16.0, 7.5) * lambda, epsilon = 1e-12);
        let (v, lambda, on) = traction_limit(&u, &k, &e, f64::INFINITY);
        assert!(!on && lambda == 1.0 && v == u);
        let (v, _, on) = traction_limit(&u, &k, &e, 50.0);
        assert!(!on && v == u);
    }
}
