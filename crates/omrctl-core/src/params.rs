//! Validated, immutable controller parameters, named after the paper's symbols, with the
//! two simulation cases of Section 4 as presets.

use crate::adapt::Realisation;
use crate::error::ParamError;
use crate::fls::{FuzzyBasis, PerAxisFls};
use crate::rng::SplitMix64;
use crate::scalar::{c, Real};
use nalgebra::{SMatrix, Vector3};

/// Section 4's two simulation cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PaperCase {
    /// Case 1: `ρ_∞ = 0.05`, `α₀ = 0.5` (Figures 3–6).
    Case1,
    /// Case 2: `ρ_∞ = 0.02`, `α₀ = 1.0` (Figures 7–8).
    Case2,
}

/// The seed [`Params::paper`] uses for its random initial estimates.
pub const PAPER_SEED: u64 = 2023;

/// Every gain and constant of the controller.
///
/// `T` is the scalar (`f32` or `f64`), `F` the fuzzy basis, and `NB` the length of the
/// basis vector `Y_b` (45 for the paper's per-axis FLS). Build with [`Params::paper`] and
/// override fields; [`crate::Controller::new`] validates them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params<T, F, const NB: usize> {
    /// λ_s > 0, slope of the sliding variable `s = ε̇ + λ_s ε` (eq 20). Paper: 1.0.
    pub lambda_s: T,
    /// k_s > 0, feedback gain of (27) and (31). Paper: 1.0.
    pub k_s: T,
    /// γ₁ > 0, adaptation gain of (37). Paper: 1.0.
    pub gamma_1: T,
    /// γ₂ ≥ 0, weight of the composite (prediction-error) terms of (37); 0 gives the plain
    /// Lyapunov update. Paper: 1.0.
    pub gamma_2: T,
    /// σ₁ ≥ 0, σ-modification leakage of (37). Paper: 0.1.
    pub sigma_1: T,
    /// g_o > 0, the lower bound of (29) that scales the sliding-mode term (31). Paper: 0.1.
    pub g_o: T,
    /// b_max > 0, an upper bound on the input gain, `½‖B H + Hᵀ Bᵀ‖ ≤ b_max` with
    /// `B = r⁻¹M⁻¹HᵀI_a` (the counterpart of g_o's lower bound in (29)). It limits the
    /// sliding-mode gain so that one sampling interval cannot overshoot (a documented
    /// deviation, `docs/derivation.md` §4); `+∞` gives the paper's gain. Section 4's robot
    /// has 6.16; default 8.
    pub b_max: T,
    /// w > 0, width of the smooth switch (32). The paper never gives it; its `δ = 0.5` is
    /// read as `w` (ERRATA item 7). Default 0.5.
    pub w: T,
    /// β > 1/2, gain of the serial-parallel model (35) (Theorem 1). Not given by the
    /// paper; default 1.0.
    pub beta: T,
    /// ρ_{0,i} (m, m, rad), eq (15). Paper: 0.5.
    pub rho_0: Vector3<T>,
    /// ρ_{∞,i}, `0 < ρ_∞ < ρ_0`, eq (15). Paper: 0.05 (Case 1), 0.02 (Case 2).
    pub rho_inf: Vector3<T>,
    /// α_{0,i} > 0 (1/s), eq (15). Paper: 0.5 (Case 1), 1.0 (Case 2).
    pub alpha_0: Vector3<T>,
    /// l > 0 (m), distance from the centre to each wheel, eq (6). Paper: 0.4.
    pub l: T,
    /// φ ≥ 0, boundary layer on `|s|` replacing `s/|s|` in (31) by `s/max(|s|, φ)`
    /// (Remark 1). 0 gives the literal sign function. Default 0.05.
    pub boundary_layer: T,
    /// u_max > 0 (V), wheel-voltage limit, applied by uniform scaling so that the direction
    /// of `u` is kept; `+∞` disables it. The paper has none (a documented deviation).
    /// Default 12.
    pub u_max: T,
    /// x_max ∈ (0, 1): the ratio `|e_i|/ρ_i` is clamped to it before eq (18), so the
    /// transform stays finite on or outside the funnel wall. Default 0.999.
    pub x_max: T,
    /// Discrete-time realisation of (35) and (37). Default [`Realisation::Implicit`].
    pub realisation: Realisation,
    /// `true` (default): the error transformation (16)–(20) enforces the funnel (14).
    /// `false`: the ablation with a plain sliding surface `s = ė + λ_s e` (`G = I`),
    /// for comparisons only.
    pub prescribed_performance: bool,
    /// `true` (default): the smooth switch (30)–(32) blends in the sliding-mode term.
    /// `false`: the ablation `u = u_a` alone (ϱ ≡ 1), which divides by det(Y_aᵀϑ̂_a) and
    /// returns [`crate::StepError::Overflow`] at the singularity; for comparisons only.
    pub smooth_switch: bool,
    /// `true` (default): guard the law near and outside the funnel wall, where
    /// `G⁻¹ = 1/(ρ g)` explodes (`docs/derivation.md` §3, D8):
    /// - the adaptation is frozen while some `|e_i|/ρ_i ≥ x_freeze` (its terms scale with
    ///   `G⁻¹`; measured: a push drove ϑ̂_a from 0.8 to 3·10² within the last millisecond
    ///   before the wall), and while the last voltage was at `u_max` (a saturated input
    ///   would otherwise be fitted into the estimates);
    /// - while some `|e_i| ≥ x_max ρ_i` the step recovers: plain surface `s = ė + λ_s e`
    ///   and the sliding-mode term alone (ϱ = 0), whatever the estimates say.
    ///
    /// `false`: the clamped law throughout, which never recovered from a push out of the
    /// funnel (the robot was driven tens of metres away).
    pub recovery: bool,
    /// x_freeze ∈ (0, 1]: with `recovery`, the adaptation is frozen while some
    /// `|e_i|/ρ_i ≥ x_freeze`. Default 0.9 (the paper's runs stay below 0.82).
    pub x_freeze: T,
    /// The fuzzy basis `Y_b`.
    pub fls: F,
    /// ϑ̂_a(0), 6×3. Paper: "randomly generated within [0, 0.2]".
    pub theta_a_hat_0: SMatrix<T, 6, 3>,
    /// ϑ̂_b(0), NB×3. Paper: "randomly generated within [0, 0.2]".
    pub theta_b_hat_0: SMatrix<T, NB, 3>,
}

/// Parameters of the paper's default controller (per-axis FLS, 45 rules).
pub type PaperParams<T> = Params<T, PerAxisFls<T, 5, 3>, 45>;

impl<T: Real> PaperParams<T> {
    /// Section 4's values for `case`, with the initial estimates drawn from `U[0, 0.2)`
    /// with seed [`PAPER_SEED`], and the defaults above where the paper is silent.
    pub fn paper(case: PaperCase) -> Self {
        let (rho_inf, alpha_0) = match case {
            PaperCase::Case1 => (0.05, 0.5),
            PaperCase::Case2 => (0.02, 1.0),
        };
        let v = |x: f64| Vector3::repeat(c::<T>(x));
        Params {
            lambda_s: c(1.0),
            k_s: c(1.0),
            gamma_1: c(1.0),
            gamma_2: c(1.0),
            sigma_1: c(0.1),
            g_o: c(0.1),
            b_max: c(8.0),
            w: c(0.5),
            beta: c(1.0),
            rho_0: v(0.5),
            rho_inf: v(rho_inf),
            alpha_0: v(alpha_0),
            l: c(0.4),
            boundary_layer: c(0.05),
            u_max: c(12.0),
            x_max: c(0.999),
            realisation: Realisation::Implicit,
            prescribed_performance: true,
            smooth_switch: true,
            recovery: true,
            x_freeze: c(0.9),
            fls: PerAxisFls::paper(),
            theta_a_hat_0: SMatrix::zeros(),
            theta_b_hat_0: SMatrix::zeros(),
        }
        .with_random_estimates(PAPER_SEED, 0.0, 0.2)
    }
}

impl<T: Real, F, const NB: usize> Params<T, F, NB> {
    /// The same gains with another fuzzy basis `fls` of length `NB2` and its initial
    /// weights, e.g. `FullGridFls::paper()` with `NB2 = 3375`.
    pub fn with_fls<G, const NB2: usize>(
        self,
        fls: G,
        theta_b_hat_0: SMatrix<T, NB2, 3>,
    ) -> Params<T, G, NB2> {
        Params {
            lambda_s: self.lambda_s,
            k_s: self.k_s,
            gamma_1: self.gamma_1,
            gamma_2: self.gamma_2,
            sigma_1: self.sigma_1,
            g_o: self.g_o,
            b_max: self.b_max,
            w: self.w,
            beta: self.beta,
            rho_0: self.rho_0,
            rho_inf: self.rho_inf,
            alpha_0: self.alpha_0,
            l: self.l,
            boundary_layer: self.boundary_layer,
            u_max: self.u_max,
            x_max: self.x_max,
            realisation: self.realisation,
            prescribed_performance: self.prescribed_performance,
            smooth_switch: self.smooth_switch,
            recovery: self.recovery,
            x_freeze: self.x_freeze,
            fls,
            theta_a_hat_0: self.theta_a_hat_0,
            theta_b_hat_0,
        }
    }

    /// Replaces ϑ̂_a(0) and ϑ̂_b(0) by independent draws from `U[lo, hi)` (SplitMix64 with
    /// `seed`; ϑ̂_a first, then ϑ̂_b, each in column-major order).
    pub fn with_random_estimates(mut self, seed: u64, lo: f64, hi: f64) -> Self {
        let mut rng = SplitMix64::new(seed);
        for x in self.theta_a_hat_0.iter_mut() {
            *x = c(rng.uniform(lo, hi));
        }
        for x in self.theta_b_hat_0.iter_mut() {
            *x = c(rng.uniform(lo, hi));
        }
        self
    }
}

/// Field names per axis: `[rho_0[i], rho_inf[i], alpha_0[i]]`.
const AXES: [[&str; 3]; 3] = [
    ["rho_0[0]", "rho_inf[0]", "alpha_0[0]"],
    ["rho_0[1]", "rho_inf[1]", "alpha_0[1]"],
    ["rho_0[2]", "rho_inf[2]", "alpha_0[2]"],
];

/// The largest magnitude accepted for a gain, constant or initial estimate, and the
/// reciprocal of the smallest accepted for a positive one. Beyond it a finite parameter
/// can make every step overflow (in f32 first: `1e6² · 1e6² ≈ 1e24 < 3·10³⁸`), so it
/// is rejected by name instead. Far outside any physical robot's range.
pub const PARAM_LIMIT: f64 = 1e6;

/// `x > 0`, false for NaN; `+∞` passes.
fn gt_zero<T: Real>(x: T) -> bool {
    matches!(
        x.partial_cmp(&T::zero()),
        Some(core::cmp::Ordering::Greater)
    )
}

fn bounded<T: Real>(x: T, field: &'static str) -> Result<(), ParamError> {
    if !x.is_finite() {
        Err(ParamError::new(field, "must be finite"))
    } else if x.abs() > c(PARAM_LIMIT) {
        Err(ParamError::new(field, "must be at most 1e6 in magnitude"))
    } else {
        Ok(())
    }
}

fn positive<T: Real>(x: T, field: &'static str) -> Result<(), ParamError> {
    bounded(x, field)?;
    if x <= T::zero() {
        Err(ParamError::new(field, "must be > 0"))
    } else if x < c(1.0 / PARAM_LIMIT) {
        Err(ParamError::new(field, "must be at least 1e-6"))
    } else {
        Ok(())
    }
}

fn non_negative<T: Real>(x: T, field: &'static str) -> Result<(), ParamError> {
    bounded(x, field)?;
    if x < T::zero() {
        Err(ParamError::new(field, "must be >= 0"))
    } else {
        Ok(())
    }
}

impl<T: Real, F: FuzzyBasis<T, NB>, const NB: usize> Params<T, F, NB> {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive(self.lambda_s, "lambda_s")?;
        positive(self.k_s, "k_s")?;
        positive(self.gamma_1, "gamma_1")?;
        non_negative(self.gamma_2, "gamma_2")?;
        non_negative(self.sigma_1, "sigma_1")?;
        positive(self.g_o, "g_o")?;
        positive(self.w, "w")?;
        if !gt_zero(self.b_max) {
            return Err(ParamError::new(
                "b_max",
                "must be > 0 (or +inf for the paper's gain)",
            ));
        }
        bounded(self.beta, "beta")?;
        if self.beta <= c(0.5) {
            return Err(ParamError::new("beta", "must be > 1/2 (Theorem 1)"));
        }
        for (i, [f_rho_0, f_rho_inf, f_alpha_0]) in AXES.into_iter().enumerate() {
            positive(self.rho_0[i], f_rho_0)?;
            positive(self.rho_inf[i], f_rho_inf)?;
            positive(self.alpha_0[i], f_alpha_0)?;
            if self.rho_inf[i] >= self.rho_0[i] {
                return Err(ParamError::new(f_rho_inf, "must be < rho_0 (eq 15)"));
            }
        }
        positive(self.l, "l")?;
        non_negative(self.boundary_layer, "boundary_layer")?;
        if !gt_zero(self.u_max) {
            return Err(ParamError::new(
                "u_max",
                "must be > 0 (or +inf for no limit)",
            ));
        }
        if !self.x_max.is_finite() || self.x_max <= T::zero() || self.x_max >= T::one() {
            return Err(ParamError::new("x_max", "must lie in (0, 1)"));
        }
        if !self.x_freeze.is_finite() || self.x_freeze <= T::zero() || self.x_freeze > T::one() {
            return Err(ParamError::new("x_freeze", "must lie in (0, 1]"));
        }
        for &x in self.theta_a_hat_0.iter() {
            bounded(x, "theta_a_hat_0")?;
        }
        for &x in self.theta_b_hat_0.iter() {
            bounded(x, "theta_b_hat_0")?;
        }
        self.fls.validate()
    }
}
