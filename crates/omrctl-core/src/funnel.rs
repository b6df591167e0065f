//! Prescribed performance, eqs (14)–(21): the performance function ρ (15), the error
//! transformation ε = atanh(e/ρ) (16)–(18), its derivative (19), the sliding variable
//! `s = ε̇ + λ_s ε` (20), and the corrected s-dynamics of docs/errata.md item 3:
//!
//! ```text
//! ṡ_i = (ρ_i g_i)⁻¹ (ξ̈_i + ψ_i),        G = diag(ρ_i g_i),  g_i = 1 − x_i²,
//! ψ_i = −ξ̈_d,i + ρ_i (2 x_i ẋ_i² / g_i + λ_s ẋ_i) − 2 ẋ_i ρ̇_i − x_i ρ̈_i,
//! x_i = e_i/ρ_i,  ẋ_i = ė_i/ρ_i − e_i ρ̇_i/ρ_i².
//! ```
//!
//! (This ψ is docs/errata.md item 3's expression with `ė = ρẋ + xρ̇` substituted; the two are
//! algebraically equal, see `docs/derivation.md`.)

use crate::scalar::{c, Real};
use nalgebra::Vector3;

/// Performance function parameters of eq (15), per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Funnel<T> {
    /// `ρ_{0,i}`: the bound at `t = 0`.
    pub rho_0: Vector3<T>,
    /// `ρ_{∞,i}`: the steady-state bound (`0 < ρ_∞ < ρ_0`).
    pub rho_inf: Vector3<T>,
    /// `α_{0,i}`: the decay rate (1/s).
    pub alpha_0: Vector3<T>,
}

/// `ρ(t)` and its first two time derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound<T> {
    /// `ρ_i(t)`, eq (15).
    pub rho: Vector3<T>,
    /// `ρ̇_i(t) = −α_0 (ρ_0 − ρ_∞) e^{−α_0 t}`.
    pub rho_dot: Vector3<T>,
    /// `ρ̈_i(t) = α_0² (ρ_0 − ρ_∞) e^{−α_0 t}`.
    pub rho_ddot: Vector3<T>,
}

impl<T: Real> Funnel<T> {
    /// Eq (15) and its derivatives at time `t` (seconds since the funnel started).
    #[inline]
    pub fn at(&self, t: T) -> Bound<T> {
        let mut b = Bound {
            rho: self.rho_inf,
            rho_dot: Vector3::zeros(),
            rho_ddot: Vector3::zeros(),
        };
        let mut decay = T::zero();
        for i in 0..3 {
            // One exponential when the axes share α₀ (Section 4's do).
            if i == 0 || self.alpha_0[i] != self.alpha_0[i - 1] {
                decay = (-self.alpha_0[i] * t).exp();
            }
            let d = (self.rho_0[i] - self.rho_inf[i]) * decay;
            b.rho[i] += d;
            b.rho_dot[i] = -self.alpha_0[i] * d;
            b.rho_ddot[i] = self.alpha_0[i] * self.alpha_0[i] * d;
        }
        b
    }
}

/// The transformed error and everything the control law needs from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transformed<T> {
    /// `x_i = e_i/ρ_i`, clamped to `[−x_max, x_max]` (see [`transform`]).
    pub x: Vector3<T>,
    /// `ẋ_i = ė_i/ρ_i − e_i ρ̇_i/ρ_i²` (from the unclamped `e`).
    pub x_dot: Vector3<T>,
    /// `ε_i = atanh(x_i)`, eq (18).
    pub eps: Vector3<T>,
    /// `ε̇_i = ẋ_i / g_i`, eq (19).
    pub eps_dot: Vector3<T>,
    /// `s = ε̇ + λ_s ε`, eq (20).
    pub s: Vector3<T>,
    /// Diagonal of `G = diag(ρ_i g_i)` (docs/errata.md item 3).
    pub big_g: Vector3<T>,
    /// `ψ` of docs/errata.md item 3 (the corrected eq 23).
    pub psi: Vector3<T>,
    /// `true` when some `|e_i| ≥ x_max ρ_i`, i.e. the error reached or left the funnel
    /// wall and the clamp was applied.
    pub violated: bool,
}

/// The error transformation (16)–(20) and the s-dynamics terms of docs/errata.md item 3.
///
/// `e = ξ − ξ_d`, `e_dot = ξ̇ − ξ̇_d`, `xi_d_ddot = ξ̈_d`. When `|e_i|/ρ_i ≥ x_max`
/// (a push, a collision, a bad start) eq (18) is undefined or ill-conditioned: the ratio
/// is clamped to `±x_max` (keeping its sign), `violated` is set, and every quantity stays
/// finite. The rate `ẋ` keeps its true value, so the law keeps pushing the error back and
/// the transform recovers by itself once the error is inside again.
#[inline]
pub fn transform<T: Real>(
    bound: &Bound<T>,
    e: &Vector3<T>,
    e_dot: &Vector3<T>,
    xi_d_ddot: &Vector3<T>,
    lambda_s: T,
    x_max: T,
) -> Transformed<T> {
    let mut out = Transformed::zeros();
    transform_into(bound, e, e_dot, xi_d_ddot, lambda_s, x_max, &mut out);
    out
}

impl<T: Real> Transformed<T> {
    /// All zeros, `violated = false` (what [`transform_into`] overwrites).
    pub fn zeros() -> Self {
        Transformed {
            x: Vector3::zeros(),
            x_dot: Vector3::zeros(),
            eps: Vector3::zeros(),
            eps_dot: Vector3::zeros(),
            s: Vector3::zeros(),
            big_g: Vector3::zeros(),
            psi: Vector3::zeros(),
            violated: false,
        }
    }
}

/// [`transform`] written into `out` (every field of it), for a caller that keeps one
/// instead of having the result copied into place.
#[inline]
pub fn transform_into<T: Real>(
    bound: &Bound<T>,
    e: &Vector3<T>,
    e_dot: &Vector3<T>,
    xi_d_ddot: &Vector3<T>,
    lambda_s: T,
    x_max: T,
    out: &mut Transformed<T>,
) {
    let one = T::one();
    let two = c::<T>(2.0);
    let half = c::<T>(0.5);
    out.violated = false;
    for i in 0..3 {
        let rho = bound.rho[i];
        let rho_dot = bound.rho_dot[i];
        // Two divisions per axis: 1/ρ and 1/g.
        let inv_rho = one / rho;
        let mut x = e[i] * inv_rho;
        if x.abs() >= x_max {
            out.violated = true;
            x = if x > T::zero() { x_max } else { -x_max };
        }
        // ẋ = ė/ρ − e ρ̇/ρ².
        let x_dot = (e_dot[i] - e[i] * rho_dot * inv_rho) * inv_rho;
        // g = 1 − x² as (1 − |x|)(1 + |x|): no cancellation near the wall |x| → 1.
        let ax = x.abs();
        let one_plus = one + ax;
        let g = (one - ax) * one_plus;
        let inv_g = one / g;
        // atanh |x| = ½ log1p(2|x|/(1 − |x|)) = ½ log1p(2|x|(1 + |x|)/g): one log1p and
        // no division of its own; odd in x (log1p near −1 would lose the digits).
        let atanh_ax = half * (two * ax * one_plus * inv_g).ln_1p();
        let eps = if x < T::zero() { -atanh_ax } else { atanh_ax };
        let eps_dot = x_dot * inv_g;
        out.x[i] = x;
        out.x_dot[i] = x_dot;
        out.eps[i] = eps;
        out.eps_dot[i] = eps_dot;
        out.s[i] = eps_dot + lambda_s * eps;
        out.big_g[i] = rho * g;
        // 2xẋ²/g = 2xẋ ε̇.
        out.psi[i] = -xi_d_ddot[i] + rho * (two * x * x_dot * eps_dot + lambda_s * x_dot)
            - two * x_dot * rho_dot
            - x * bound.rho_ddot[i];
    }
}

/// The ablation without prescribed performance: a plain sliding surface on the error,
/// `s = ė + λ_s e`, so `ṡ = ξ̈ + ψ` with `G = I` and `ψ = −ξ̈_d + λ_s ė`.
///
/// The fields keep their meaning with `ε = x = e` and `ε̇ = ẋ = ė`. `violated` still
/// reports `|e_i| ≥ ρ_i`, though nothing here enforces the bound.
#[inline]
pub fn transform_plain<T: Real>(
    bound: &Bound<T>,
    e: &Vector3<T>,
    e_dot: &Vector3<T>,
    xi_d_ddot: &Vector3<T>,
    lambda_s: T,
) -> Transformed<T> {
    let violated = (0..3).any(|i| e[i].abs() >= bound.rho[i]);
    Transformed {
        x: *e,
        x_dot: *e_dot,
        eps: *e,
        eps_dot: *e_dot,
        s: e_dot + e * lambda_s,
        big_g: Vector3::repeat(T::one()),
        psi: e_dot * lambda_s - xi_d_ddot,
        violated,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn funnel() -> Funnel<f64> {
        Funnel {
            rho_0: Vector3::new(0.5, 0.4, 0.6),
            rho_inf: Vector3::new(0.05, 0.02, 0.1),
            alpha_0: Vector3::new(0.5, 1.0, 2.0),
        }
    }

    #[test]
    fn rho_derivatives_match_finite_differences() {
        let f = funnel();
        let h = 1e-5;
        for &t in &[0.0, 0.3, 2.0, 7.0] {
            let b = f.at(t);
            let (bp, bm) = (f.at(t + h), f.at(t - h));
            assert_relative_eq!(b.rho_dot, (bp.rho - bm.rho) / (2.0 * h), epsilon = 1e-8);
            assert_relative_eq!(
                b.rho_ddot,
                (bp.rho_dot - bm.rho_dot) / (2.0 * h),
                epsilon = 1e-8
            );
        }
        assert_relative_eq!(f.at(0.0).rho, f.rho_0, epsilon = 1e-15);
        assert_relative_eq!(f.at(1e3).rho, f.rho_inf, epsilon = 1e-15);
    }

    /// `transform` against eqs (16)–(20) and ERRATA item 3 written out term by term in f64
    /// (divisions as printed), over the inside of the funnel up to the wall, in f64 and in
    /// f32. First `x`, `ẋ` against the printed divisions; then everything after them,
    /// from the path's own `x`, `ẋ` (an ulp of `x` becomes `ulp/g` in `g` near the wall in
    /// any implementation). The f32 results stay within a few ulps even at |x| = 0.998,
    /// where `1 − x²` would lose 9 bits (g is formed as `(1 − x)(1 + x)`).
    #[test]
    fn transform_matches_the_printed_formulas() {
        let after_x = |x: f64, x_dot: f64, rho: f64, rd: f64, rdd: f64, xdd: f64, ls: f64| {
            let g = 1.0 - x * x;
            // (std's atanh is ½ log1p(2x/(1 − x)), imprecise near x = −1; use its oddness.)
            let eps = x.abs().atanh().copysign(x);
            let eps_dot = x_dot / g;
            let psi = -xdd + rho * (2.0 * x * x_dot * x_dot / g + ls * x_dot)
                - 2.0 * x_dot * rd
                - x * rdd;
            [eps, eps_dot, eps_dot + ls * eps, rho * g, psi]
        };
        // Relative, or absolute below 1 (ẋ and ψ can cancel to 0).
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1.0);
        let f = funnel();
        let (mut worst64, mut worst32) = (0.0f64, 0.0f64);
        for &t in &[0.0, 0.7, 3.0, 20.0] {
            let b = f.at(t);
            let b32 = Bound {
                rho: b.rho.cast::<f32>(),
                rho_dot: b.rho_dot.cast::<f32>(),
                rho_ddot: b.rho_ddot.cast::<f32>(),
            };
            for k in -998..=998 {
                let ratio = k as f64 * 1e-3;
                let e = Vector3::from_fn(|i, _| ratio * b.rho[i]);
                let ed = Vector3::new(0.3, -0.05 * ratio, 1.2 * ratio);
                let xdd = Vector3::new(-0.08, 0.02, 0.5);
                let o = transform(&b, &e, &ed, &xdd, 1.3, 0.999);
                let (e32, ed32, xdd32) = (e.cast::<f32>(), ed.cast::<f32>(), xdd.cast::<f32>());
                let o32 = transform(&b32, &e32, &ed32, &xdd32, 1.3f32, 0.999f32);
                assert!(!o.violated && !o32.violated);
                for i in 0..3 {
                    let (rho, rd, rdd) = (b.rho[i], b.rho_dot[i], b.rho_ddot[i]);
                    worst64 = worst64.max(rel(o.x[i], e[i] / rho));
                    worst64 = worst64.max(rel(o.x_dot[i], ed[i] / rho - e[i] * rd / (rho * rho)));
                    let want = after_x(o.x[i], o.x_dot[i], rho, rd, rdd, xdd[i], 1.3);
                    let got = [o.eps[i], o.eps_dot[i], o.s[i], o.big_g[i], o.psi[i]];
                    for q in 0..5 {
                        worst64 = worst64.max(rel(got[q], want[q]));
                    }
                    let w = |v: f32| v as f64;
                    let (rho, rd, rdd) = (w(b32.rho[i]), w(b32.rho_dot[i]), w(b32.rho_ddot[i]));
                    let (ei, edi) = (w(e32[i]), w(ed32[i]));
                    worst32 = worst32.max(rel(w(o32.x[i]), ei / rho));
                    worst32 = worst32.max(rel(w(o32.x_dot[i]), edi / rho - ei * rd / (rho * rho)));
                    let want = after_x(
                        w(o32.x[i]),
                        w(o32.x_dot[i]),
                        rho,
                        rd,
                        rdd,
                        w(xdd32[i]),
                        w(1.3f32),
                    );
                    let got = [
                        o32.eps[i],
                        o32.eps_dot[i],
                        o32.s[i],
                        o32.big_g[i],
                        o32.psi[i],
                    ];
                    for q in 0..5 {
                        worst32 = worst32.max(rel(w(got[q]), want[q]));
                    }
                }
            }
        }
        // Measured: 7.4e-15 and 3.9e-7 (the rounding of ψ's largest term, |2ρxẋε̇| up to
        // ~10² near the wall, relative to a ψ of order 1).
        assert!(worst64 < 2e-14, "f64: {worst64}");
        assert!(worst32 < 1e-6, "f32: {worst32}");
    }

    #[test]
    fn clamps_outside_the_funnel_and_recovers() {
        let f = funnel();
        let b = f.at(0.0);
        let z = Vector3::zeros();
        let out = transform(&b, &Vector3::new(0.7, -0.4, 0.0), &z, &z, 1.0, 0.999);
        assert!(out.violated);
        assert_eq!(out.x[0], 0.999);
        assert_eq!(out.x[1], -0.999);
        assert!(out
            .s
            .iter()
            .chain(out.psi.iter())
            .chain(out.big_g.iter())
            .all(|v| v.is_finite()));
        let back = transform(&b, &Vector3::new(0.2, -0.1, 0.0), &z, &z, 1.0, 0.999);
        assert!(!back.violated);
        assert_relative_eq!(back.eps[0], (0.2f64 / 0.5).atanh(), epsilon = 1e-15);
    }
}
