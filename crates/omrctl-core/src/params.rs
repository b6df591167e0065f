//! Validated, immutable controller parameters, grouped by role and named after the
//! paper's symbols, with Section 4's two cases ([`Params::paper`]) and the recommended
//! configuration ([`Params::recommended`]) as presets.
//!
//! Every field is declared once, in [`for_each_param!`]: the Python bindings, their stubs'
//! test and the C interface are generated from (or checked against) that table.

use crate::adapt::Realisation;
use crate::error::ParamError;
use crate::fls::{FullGridFls, FuzzyBasis, MembershipSet, PerAxisFls};
use crate::model::RobotModel;
use crate::rng::SplitMix64;
use crate::scalar::{c, Real};
use nalgebra::{Matrix3, SMatrix, Vector3};
use simba::scalar::SupersetOf;

/// Section 4's two simulation cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PaperCase {
    /// Case 1: `ρ_∞ = 0.05`, `α₀ = 0.5` (Figures 3–6).
    Case1,
    /// Case 2: `ρ_∞ = 0.02`, `α₀ = 1.0` (Figures 7–8).
    Case2,
}

impl PaperCase {
    /// `(ρ_∞, α₀)` of the case, the same on every axis.
    fn funnel(self) -> (f64, f64) {
        match self {
            PaperCase::Case1 => (0.05, 0.5),
            PaperCase::Case2 => (0.02, 1.0),
        }
    }
}

/// The seed [`Params::paper`] uses for its random initial estimates.
pub const PAPER_SEED: u64 = 2023;

/// Where the σ-modification of the ϑ̂_a law (37) pulls the estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Leak {
    /// `−σ₁ ϑ̂_a`, toward zero: the paper's law (37).
    Zero,
    /// `−σ₁ (ϑ̂_a − ϑ_a,prior)`, toward the prior (deviation D9, `docs/derivation.md`).
    Prior,
}

/// Prescribed performance, eqs (14)–(21).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FunnelParams<T> {
    /// ρ_{0,i} (m, m, rad), the bound at the first step, eq (15). Paper: 0.5.
    pub rho_0: Vector3<T>,
    /// ρ_{∞,i}, `0 < ρ_∞ < ρ_0`, eq (15). Paper: 0.05 (Case 1), 0.02 (Case 2).
    pub rho_inf: Vector3<T>,
    /// α_{0,i} > 0 (1/s), eq (15). Paper: 0.5 (Case 1), 1.0 (Case 2).
    pub alpha_0: Vector3<T>,
    /// x_max ∈ (0, 1): `|e_i|/ρ_i` is clamped to it before eq (18), so the transform stays
    /// finite on or outside the funnel wall (D1). Default 0.999.
    pub x_max: T,
    /// `true` (default): the error transformation (16)–(20) enforces the funnel (14).
    /// `false`: the ablation with a plain sliding surface `s = ė + λ_s e` (`G = I`).
    pub prescribed_performance: bool,
}

/// The control law, eqs (20), (27), (30)–(32), with the sampled-data, voltage and
/// boundary-layer deviations D3–D5.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawParams<T> {
    /// λ_s > 0 (1/s), slope of the sliding variable `s = ε̇ + λ_s ε` (eq 20). Paper: 1.0.
    pub lambda_s: T,
    /// k_s > 0 (1/s), feedback gain of (27) and (31). Paper: 1.0.
    pub k_s: T,
    /// g_o > 0, the lower bound of (29) that scales the sliding-mode term (31). Paper: 0.1.
    pub g_o: T,
    /// b_max > 0, an upper bound `½‖B H + Hᵀ Bᵀ‖ ≤ b_max` with `B = r⁻¹M⁻¹HᵀI_a`; it
    /// limits the sliding-mode gain so that one sampling interval cannot overshoot (D4);
    /// `+∞` gives the paper's gain. Section 4's robot has 6.16; default 8.
    pub b_max: T,
    /// w > 0, width of the smooth switch (32). The paper's `δ = 0.5` is read as `w`
    /// (errata item 7). Default 0.5.
    pub w: T,
    /// φ ≥ 0, boundary layer replacing `s/|s|` in (31) by `s/max(|s|, φ)` (Remark 1, D3).
    /// 0 gives the literal sign function. Default 0.05.
    pub boundary_layer: T,
    /// u_max > 0 (V), wheel-voltage limit applied by uniform scaling (D5); `+∞` disables
    /// it. Default 12.
    pub u_max: T,
    /// f_max > 0 (N per wheel), the traction limit (D10): the commanded rim forces
    /// `f_i = k_i u_i − e_i` are scaled, direction kept, so that every `|f_i| ≤ f_max`,
    /// before the voltage limit. `+∞` disables it. Paper: `+∞`; recommended: the model's
    /// grip with a margin ([`RECOMMENDED_GRIP_MARGIN`]).
    pub f_max: T,
    /// k_i = a_i/r > 0 (N/V), the rim force per volt of each motor, (9)–(10)
    /// ([`RobotModel::rim_gain`]): the traction limit's motor model. Default: Section 4's
    /// robot, (4, 6, 8).
    pub rim_gain: Vector3<T>,
    /// b_i/r² ≥ 0 (N s/m), the back-EMF force per rim speed of each motor
    /// ([`RobotModel::rim_damping`]): the traction limit's motor model. Default: Section
    /// 4's robot, (4, 6, 8).
    pub rim_damping: Vector3<T>,
    /// l > 0 (m), the centre-to-wheel distance in `H` (6) and `Y_a` (23). Paper: 0.4.
    pub l: T,
    /// `true` (default): the smooth switch (30)–(32) blends in the sliding-mode term.
    /// `false`: the ablation `u = u_a` alone (ϱ ≡ 1), which divides by det(Y_aᵀϑ̂_a).
    pub smooth_switch: bool,
}

/// The adaptation, eqs (35)–(37), and its discrete realisation (D7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptParams<T> {
    /// γ₁ > 0, adaptation gain of (37). Paper: 1.0.
    pub gamma_1: T,
    /// γ₂ ≥ 0, weight of the composite (prediction-error) terms of (37); 0 gives the plain
    /// Lyapunov update. Paper: 1.0.
    pub gamma_2: T,
    /// σ₁ ≥ 0, σ-modification leakage of (37). Paper: 0.1.
    pub sigma_1: T,
    /// β > 1/2, gain of the serial-parallel model (35) (Theorem 1). Default 1.0.
    pub beta: T,
    /// Discrete-time realisation of (35) and (37). Default [`Realisation::Implicit`].
    pub realisation: Realisation,
    /// Where the σ-modification of ϑ̂_a pulls. Paper: [`Leak::Zero`].
    pub leak: Leak,
}

/// The guards of the step: near or outside the funnel wall (D8), and on the interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardParams<T> {
    /// `true` (default): freeze the adaptation while some `|e_i|/ρ_i ≥ x_freeze` or the last
    /// voltage was at `u_max`, and recover (plain surface, sliding-mode term alone) while
    /// some `|e_i| ≥ x_max ρ_i` (D8). `false`: the clamped law throughout.
    pub recovery: bool,
    /// x_freeze ∈ (0, 1]: with `recovery`, the adaptation is frozen while some
    /// `|e_i|/ρ_i ≥ x_freeze`. Default 0.9.
    pub x_freeze: T,
    /// dt_max > 0 (s): a step whose interval exceeds it is rejected (a stalled loop, a
    /// clock jump), and the controller keeps its state. Default 1 s.
    pub dt_max: T,
}

/// What is known of the robot before it moves (deviation D9): a prior for ϑ_a with a
/// projection set, and the known part of η. Zeros and an unbounded set give the paper's law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorParams<T> {
    /// ϑ_a,prior (6×3), the nominal input-gain parameters ([`RobotModel::theta_a`]); the
    /// centre of the σ-modification when `leak` is [`Leak::Prior`]. Paper: zero (unused).
    pub theta_a_prior: SMatrix<T, 6, 3>,
    /// Lower corner of the projection box of ϑ̂_a (6×3): after every update each entry is
    /// clamped into `[theta_a_min, theta_a_max]`. Paper: −∞ (no projection).
    pub theta_a_min: SMatrix<T, 6, 3>,
    /// Upper corner of the projection box of ϑ̂_a. Paper: +∞.
    pub theta_a_max: SMatrix<T, 6, 3>,
    /// `diag(M⁻¹)` of the known damping term `η_b = −M⁻¹ Hᵀ diag(d) H ξ̇` of (24), from
    /// [`RobotModel::inv_mass`]. Paper: zero (no known term; the FLS learns all of η).
    pub eta_inv_mass: Vector3<T>,
    /// `d = b_i/r²` (N s/m) of that term, from [`RobotModel::rim_damping`]. Paper: zero.
    pub eta_rim_damping: Vector3<T>,
}

/// The initial estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitParams<T, const NB: usize> {
    /// ϑ̂_a(0), 6×3. Paper: "randomly generated within [0, 0.2]".
    pub theta_a_hat_0: SMatrix<T, 6, 3>,
    /// ϑ̂_b(0), NB×3. Paper: "randomly generated within [0, 0.2]".
    pub theta_b_hat_0: SMatrix<T, NB, 3>,
}

/// Every gain and constant of the controller, grouped by role.
///
/// `T` is the scalar (`f32` or `f64`), `F` the fuzzy basis, and `NB` the length of the
/// basis vector `Y_b` (45 for the paper's per-axis FLS). Build with [`Params::paper`] or
/// [`Params::recommended`] and override fields; [`crate::Controller::new`] validates them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params<T, F, const NB: usize> {
    /// Prescribed performance (14)–(21).
    pub funnel: FunnelParams<T>,
    /// The control law (20), (27), (30)–(32).
    pub law: LawParams<T>,
    /// The adaptation (35)–(37).
    pub adapt: AdaptParams<T>,
    /// The guards (D8) and the interval limit.
    pub guard: GuardParams<T>,
    /// The model prior (D9).
    pub prior: PriorParams<T>,
    /// The fuzzy basis `Y_b`.
    pub fls: F,
    /// The initial estimates.
    pub init: InitParams<T, NB>,
}

/// Parameters of the paper's default controller (per-axis FLS, 45 rules).
pub type PaperParams<T> = Params<T, PerAxisFls<T, 5, 3>, 45>;

/// The table of every parameter field: the one declaration the bindings and the C
/// interface are generated from. It calls `$cb! { ... }` with the groups of [`Params`]
/// (group, its type, then `field: kind = "doc"` for each field) followed by the fuzzy
/// basis of [`PaperParams`] (`name => path: kind = "doc"`). Kinds: `scalar`, `vec3`,
/// `flag`, `realisation`, `leak`, `mat6x3`, `mat_nb`, `arr5`, `arr3`.
#[macro_export]
macro_rules! for_each_param {
    ($cb:ident) => {
        $cb! {
            groups {
                funnel: FunnelParams {
                    rho_0: vec3 = "ρ_0 (m, m, rad) > 0, the bound at the first step, eq (15).",
                    rho_inf: vec3 = "ρ_∞, 0 < ρ_∞ < ρ_0, the steady-state bound, eq (15).",
                    alpha_0: vec3 = "α_0 > 0 (1/s), the decay rate of the bound, eq (15).",
                    x_max: scalar = "x_max in (0, 1), clamp of |e|/ρ before eq (18) (D1).",
                    prescribed_performance: flag = "True: the error transformation (16)-(20) enforces the funnel; False: the ablation s = ė + λ_s e.",
                },
                law: LawParams {
                    lambda_s: scalar = "λ_s > 0 (1/s), slope of the sliding variable s = ε̇ + λ_s ε (eq 20).",
                    k_s: scalar = "k_s > 0 (1/s), feedback gain of (27) and (31).",
                    g_o: scalar = "g_o > 0, lower bound of (29) scaling the sliding-mode term (31).",
                    b_max: scalar = "b_max > 0 (or inf), upper bound on the input gain limiting the sliding-mode gain (D4).",
                    w: scalar = "w > 0, width of the smooth switch (32).",
                    boundary_layer: scalar = "φ >= 0, boundary layer of the sign function in (31) (D3).",
                    u_max: scalar = "u_max > 0 (V, or inf), wheel-voltage limit (D5).",
                    f_max: scalar = "f_max > 0 (N per wheel, or inf), traction limit: the rim forces are scaled so that every |f_i| <= f_max, before the voltage limit (D10).",
                    rim_gain: vec3 = "a_i/r > 0 (N/V), rim force per volt of each motor: the traction limit's motor model (D10).",
                    rim_damping: vec3 = "b_i/r^2 >= 0 (N s/m), back-EMF force per rim speed of each motor: the traction limit's motor model (D10).",
                    l: scalar = "l > 0 (m), centre-to-wheel distance in H (6) and Y_a (23).",
                    smooth_switch: flag = "True: the smooth switch (30)-(32); False: the ablation u = u_a alone.",
                },
                adapt: AdaptParams {
                    gamma_1: scalar = "γ_1 > 0, adaptation gain of (37).",
                    gamma_2: scalar = "γ_2 >= 0, weight of the composite terms of (37).",
                    sigma_1: scalar = "σ_1 >= 0, σ-modification leakage of (37).",
                    beta: scalar = "β > 1/2, gain of the serial-parallel model (35).",
                    realisation: realisation = "Discrete realisation of (35) and (37): \"implicit\" or \"forward_euler\" (D7).",
                    leak: leak = "Where the σ-modification of ϑ_a pulls: \"zero\" (paper) or \"prior\" (D9).",
                },
                guard: GuardParams {
                    recovery: flag = "True: freeze the adaptation near the wall and when saturated, recover outside it (D8).",
                    x_freeze: scalar = "x_freeze in (0, 1]: with recovery, adaptation is frozen while some |e|/ρ >= x_freeze.",
                    dt_max: scalar = "dt_max > 0 (s): a step whose interval exceeds it is rejected.",
                },
                prior: PriorParams {
                    theta_a_prior: mat6x3 = "ϑ_a,prior (6x3), the nominal input-gain parameters; the σ-modification centre with leak=\"prior\" (D9).",
                    theta_a_min: mat6x3 = "Lower corner of the projection box of ϑ_a (6x3; -inf: none) (D9).",
                    theta_a_max: mat6x3 = "Upper corner of the projection box of ϑ_a (6x3; inf: none) (D9).",
                    eta_inv_mass: vec3 = "diag(M^-1) of the known damping term of η (24) (D9; zero: none).",
                    eta_rim_damping: vec3 = "b_i/r^2 (N s/m) of the known damping term of η (24) (D9; zero: none).",
                },
                init: InitParams {
                    theta_a_hat_0: mat6x3 = "ϑ_a(0), shape (6, 3).",
                    theta_b_hat_0: mat_nb = "ϑ_b(0), shape (NB, 3).",
                },
            }
            fls {
                fls_position_centres => position.centres: arr5 = "Centres of the five pose memberships (48).",
                fls_position_widths => position.widths: arr5 = "Widths of the five pose memberships (48).",
                fls_velocity_centres => velocity.centres: arr3 = "Centres of the three velocity memberships (48).",
                fls_velocity_widths => velocity.widths: arr3 = "Widths of the three velocity memberships (48).",
            }
        }
    };
}

/// Every field is in the table: destructuring a [`PaperParams`] with exactly the table's
/// fields compiles only if the two agree (a field added to a group and not to the table,
/// or the reverse, is a compile error).
macro_rules! check_table_is_complete {
    (groups { $($group:ident : $gty:ident { $($field:ident : $kind:ident = $doc:literal),* $(,)? }),* $(,)? }
     fls { $($fname:ident => $f0:ident . $f1:ident : $fkind:ident = $fdoc:literal),* $(,)? }) => {
        #[allow(dead_code, clippy::unused_unit)]
        fn _every_field_is_in_the_table<T: Real>(p: PaperParams<T>) {
            let Params {
                $($group: $gty { $($field: _),* },)*
                fls: PerAxisFls { position: MembershipSet { centres: _, widths: _ }, velocity: MembershipSet { centres: _, widths: _ } },
            } = p;
        }
    };
}
for_each_param!(check_table_is_complete);

/// Field-level checks, shared by [`Params::validate`] and [`RobotModel::validate`].
pub(crate) mod check {
    use super::PARAM_LIMIT;
    use crate::error::ParamError;
    use crate::scalar::{c, Real};

    /// `x > 0`, false for NaN; `+∞` passes.
    pub fn gt_zero<T: Real>(x: T) -> bool {
        matches!(
            x.partial_cmp(&T::zero()),
            Some(core::cmp::Ordering::Greater)
        )
    }

    /// Finite and at most [`PARAM_LIMIT`] in magnitude.
    pub fn bounded<T: Real>(x: T, field: &'static str) -> Result<(), ParamError> {
        if !x.is_finite() {
            Err(ParamError::new(field, "must be finite"))
        } else if x.abs() > c(PARAM_LIMIT) {
            Err(ParamError::new(field, "must be at most 1e6 in magnitude"))
        } else {
            Ok(())
        }
    }

    /// `+∞`, or [`positive`] (NaN and `−∞` are refused).
    pub fn positive_or_inf<T: Real>(x: T, field: &'static str) -> Result<(), ParamError> {
        if x > T::zero() && !x.is_finite() {
            Ok(())
        } else {
            positive(x, field)
        }
    }

    /// Bounded, and in `[1/PARAM_LIMIT, PARAM_LIMIT]`.
    pub fn positive<T: Real>(x: T, field: &'static str) -> Result<(), ParamError> {
        bounded(x, field)?;
        if x <= T::zero() {
            Err(ParamError::new(field, "must be > 0"))
        } else if x < c(1.0 / PARAM_LIMIT) {
            Err(ParamError::new(field, "must be at least 1e-6"))
        } else {
            Ok(())
        }
    }

    /// Bounded and `≥ 0`.
    pub fn non_negative<T: Real>(x: T, field: &'static str) -> Result<(), ParamError> {
        bounded(x, field)?;
        if x < T::zero() {
            Err(ParamError::new(field, "must be >= 0"))
        } else {
            Ok(())
        }
    }
}

/// The largest magnitude accepted for a gain, constant or initial estimate, and the
/// reciprocal of the smallest accepted for a positive one. Beyond it a finite parameter
/// can make every step overflow (in f32 first: `1e6² · 1e6² ≈ 1e24 < 3·10³⁸`), so it
/// is rejected by name instead. Far outside any physical robot's range. The error texts
/// say "1e6": a test keeps them in step with this value.
pub const PARAM_LIMIT: f64 = 1e6;

impl<T: Real> PaperParams<T> {
    /// Section 4's values for `case`, with the initial estimates drawn from `U[0, 0.2)`
    /// with seed [`PAPER_SEED`], and the defaults of `docs/derivation.md` §8 where the
    /// paper is silent. The paper's law: no prior, no projection, σ-leak toward zero.
    pub fn paper(case: PaperCase) -> Self {
        let (rho_inf, alpha_0) = case.funnel();
        let v = |x: f64| Vector3::repeat(c::<T>(x));
        Params {
            funnel: FunnelParams {
                rho_0: v(0.5),
                rho_inf: v(rho_inf),
                alpha_0: v(alpha_0),
                x_max: c(0.999),
                prescribed_performance: true,
            },
            law: LawParams {
                lambda_s: c(1.0),
                k_s: c(1.0),
                g_o: c(0.1),
                b_max: c(8.0),
                w: c(0.5),
                boundary_layer: c(0.05),
                u_max: c(12.0),
                f_max: c(f64::INFINITY),
                rim_gain: RobotModel::<f64>::paper().rim_gain().map(c::<T>),
                rim_damping: RobotModel::<f64>::paper().rim_damping().map(c::<T>),
                l: c(0.4),
                smooth_switch: true,
            },
            adapt: AdaptParams {
                gamma_1: c(1.0),
                gamma_2: c(1.0),
                sigma_1: c(0.1),
                beta: c(1.0),
                realisation: Realisation::Implicit,
                leak: Leak::Zero,
            },
            guard: GuardParams {
                recovery: true,
                x_freeze: c(0.9),
                dt_max: c(1.0),
            },
            prior: PriorParams {
                theta_a_prior: SMatrix::zeros(),
                theta_a_min: SMatrix::repeat(c(f64::NEG_INFINITY)),
                theta_a_max: SMatrix::repeat(c(f64::INFINITY)),
                eta_inv_mass: Vector3::zeros(),
                eta_rim_damping: Vector3::zeros(),
            },
            fls: PerAxisFls::paper(),
            init: InitParams {
                theta_a_hat_0: SMatrix::zeros(),
                theta_b_hat_0: SMatrix::zeros(),
            },
        }
        .with_random_estimates(PAPER_SEED, 0.0, 0.2)
    }

    /// The recommended configuration for `case` on the robot `model` (deviation D9,
    /// `docs/derivation.md` §9): the paper's law and funnel, with
    ///
    /// - ϑ̂_a(0) = ϑ_a,prior = `model.theta_a()`, the σ-modification centred on it, and a
    ///   projection box `[RECOMMENDED_BOX.0, RECOMMENDED_BOX.1] · ϑ_a,prior` on its six
    ///   structural entries (the others held at 0), so that det(Y_aᵀϑ̂_a) stays positive;
    /// - the known damping term of η from the model, the FLS learning the rest (ϑ̂_b(0) = 0);
    /// - w = det(B_prior)/4, so the switch hands over to the sliding-mode term only if the
    ///   estimate's determinant falls toward the box's floor;
    /// - g_o and b_max from [`input_gain_bounds`] (halved and ×1.3), which hold for every
    ///   robot whose input gain is invertible (§4);
    /// - the traction limit f_max = [`RECOMMENDED_GRIP_MARGIN`] × the smallest wheel grip
    ///   `μ N_i` of the model, with the model's motor constants (D10);
    /// - λ_s = k_s = [`RECOMMENDED_BANDWIDTH`], tuned as the PID baseline is.
    ///
    /// A model that fails [`RobotModel::validate`] is refused with its error, and one whose
    /// derived gains fall outside the accepted range ([`PARAM_LIMIT`]) by an error naming
    /// the robot property responsible, never a controller gain.
    pub fn recommended(case: PaperCase, model: &RobotModel<T>) -> Result<Self, ParamError> {
        model.validate()?;
        let mut p = Self::paper(case);
        let prior = model.theta_a();
        let (lo, hi) = RECOMMENDED_BOX;
        let box_of = |f: f64| prior.map(|x| x * c::<T>(f));
        let (g_lo, g_hi) = input_gain_bounds(model);
        let w = model.det_input_gain() * c::<T>(0.25);
        let grip = model.grip_force().min() * c::<T>(RECOMMENDED_GRIP_MARGIN);
        let in_range = |x: T| x.is_finite() && x >= c(1.0 / PARAM_LIMIT) && x <= c(PARAM_LIMIT);
        if !(in_range(g_lo * c::<T>(0.5)) && in_range(g_hi * c::<T>(1.3)) && in_range(w)) {
            return Err(ParamError::new(
                "model.a",
                "the motors' input gain r⁻¹M⁻¹HᵀI_a is outside what the controller accepts \
                 (its bounds g_o, b_max or det/4 leave [1e-6, 1e6]): the motors are too weak \
                 or too strong for this mass, inertia and wheel",
            ));
        }
        // An infinite grip (the non-slip condition of (10)) leaves the limit off.
        let no_limit = grip > T::zero() && !grip.is_finite();
        if !no_limit && !in_range(grip) {
            return Err(ParamError::new(
                "model.mu",
                "the wheels' grip μ N_i leaves [1e-6, 1e6] N: no traction limit can be set",
            ));
        }
        p.law.lambda_s = c(RECOMMENDED_BANDWIDTH);
        p.law.k_s = c(RECOMMENDED_BANDWIDTH);
        p.law.l = model.l;
        p.law.g_o = g_lo * c::<T>(0.5);
        p.law.b_max = g_hi * c::<T>(1.3);
        p.law.w = w;
        p.law.f_max = grip;
        p.law.rim_gain = model.rim_gain();
        p.law.rim_damping = model.rim_damping();
        p.adapt.leak = Leak::Prior;
        p.prior = PriorParams {
            theta_a_prior: prior,
            theta_a_min: box_of(lo),
            theta_a_max: box_of(hi),
            eta_inv_mass: model.inv_mass(),
            eta_rim_damping: model.rim_damping(),
        };
        p.init = InitParams {
            theta_a_hat_0: prior,
            theta_b_hat_0: SMatrix::zeros(),
        };
        p.validate().map_err(|_| {
            ParamError::new(
                "model",
                "the preset derived from this robot does not validate",
            )
        })?;
        Ok(p)
    }
}

/// λ_s = k_s of [`Params::recommended`] (1/s): chosen by the PID baseline's tuning rule on
/// the same grid and run (`omrctl evaluate`, `docs/derivation.md` §9): the 17th of 25
/// points `0.5 · 256^(k/24)`, the smallest whose IAE on the nominal Case 1 circle is
/// within 5 % of the grid's best among runs saturated at most 5 % of the time.
pub const RECOMMENDED_BANDWIDTH: f64 = 20.158736798317964;

/// The projection box of [`Params::recommended`], as factors of ϑ_a,prior: it holds every
/// robot within ±30 % of the model in m, J and a_i (`a/m` within [0.54, 1.86]).
pub const RECOMMENDED_BOX: (f64, f64) = (0.4, 2.5);

/// The traction limit of [`Params::recommended`] as a share of the model's smallest wheel
/// grip `μ N_i` (D10): the rest covers the load moved between the wheels by acceleration
/// and a model grip up to 25 % above the floor's (`docs/derivation.md` §10). 0.7 left the
/// funnel on the 2.5 kg robot of the size axis in Case 2 (max |e|/ρ 1.007); 0.8 holds it
/// on every robot of the axis.
pub const RECOMMENDED_GRIP_MARGIN: f64 = 0.8;

/// `(g, b)`: the lower bound g_o of (29) and the upper bound b_max of D4 for `model`, valid
/// for every robot whose input gain `B = r⁻¹M⁻¹HᵀI_a` is invertible (every a_i > 0):
///
/// - `g = λ_min(HᵀI_aH) / (r · max(m, J))`: with `V = ½ sᵀ M s`, the sliding-mode term
///   gives `sᵀ M G⁻¹ B H G⁻¹ s = r⁻¹ zᵀ (HᵀI_aH) z ≥ g · max(m, J) |z|²`, `z = G⁻¹s`,
///   because `HᵀI_aH` is symmetric positive definite (`docs/derivation.md` §4);
/// - `b = λ_max(B H)`: `BH = r⁻¹M⁻¹(HᵀI_aH)` is similar to the symmetric positive definite
///   `r⁻¹M^{-½}HᵀI_aH M^{-½}`, so its eigenvalues are real and positive, and one interval
///   of `ṡ = −K G⁻¹BHG⁻¹ s` with `h K b max G⁻¹² ≤ 1` cannot overshoot.
///
/// The smallest eigenvalue of `½(BH + HᵀBᵀ)`, used before, goes negative for unequal motors
/// with a large m or a small J. Neither bound depends on θ (`H(θ)` is `H(0)` with its
/// first two columns rotated, and `M` commutes with that rotation).
pub fn input_gain_bounds<T: Real>(model: &RobotModel<T>) -> (T, T) {
    let h = crate::kinematics::h_matrix(T::zero(), model.l);
    let s: Matrix3<T> = h.transpose() * Matrix3::from_diagonal(&model.a) * h;
    let s = (s + s.transpose()) * c::<T>(0.5);
    let lo = s.symmetric_eigenvalues().min() / (model.r * model.m.max(model.j));
    let d = model.inv_mass().map(|x| x.sqrt() / model.r.sqrt());
    let dsd = Matrix3::from_diagonal(&d) * s * Matrix3::from_diagonal(&d);
    let dsd = (dsd + dsd.transpose()) * c::<T>(0.5);
    (lo, dsd.symmetric_eigenvalues().max())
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
            funnel: self.funnel,
            law: self.law,
            adapt: self.adapt,
            guard: self.guard,
            prior: self.prior,
            fls,
            init: InitParams {
                theta_a_hat_0: self.init.theta_a_hat_0,
                theta_b_hat_0,
            },
        }
    }

    /// Replaces ϑ̂_a(0) and ϑ̂_b(0) by independent draws from `U[lo, hi)` (SplitMix64 with
    /// `seed`; ϑ̂_a first, then ϑ̂_b, each in column-major order).
    pub fn with_random_estimates(mut self, seed: u64, lo: f64, hi: f64) -> Self {
        let mut rng = SplitMix64::new(seed);
        for x in self.init.theta_a_hat_0.iter_mut() {
            *x = c(rng.uniform(lo, hi));
        }
        for x in self.init.theta_b_hat_0.iter_mut() {
            *x = c(rng.uniform(lo, hi));
        }
        self
    }

    /// The same parameters in another scalar type (e.g. the `f32` the firmware runs), each
    /// value rounded to nearest.
    pub fn cast<U: Real + SupersetOf<T>>(&self) -> Params<U, F::Output, NB>
    where
        F: CastFls<U>,
    {
        let s = |x: T| -> U { nalgebra::convert_ref(&x) };
        Params {
            funnel: FunnelParams {
                rho_0: self.funnel.rho_0.cast(),
                rho_inf: self.funnel.rho_inf.cast(),
                alpha_0: self.funnel.alpha_0.cast(),
                x_max: s(self.funnel.x_max),
                prescribed_performance: self.funnel.prescribed_performance,
            },
            law: LawParams {
                lambda_s: s(self.law.lambda_s),
                k_s: s(self.law.k_s),
                g_o: s(self.law.g_o),
                b_max: s(self.law.b_max),
                w: s(self.law.w),
                boundary_layer: s(self.law.boundary_layer),
                u_max: s(self.law.u_max),
                f_max: s(self.law.f_max),
                rim_gain: self.law.rim_gain.cast(),
                rim_damping: self.law.rim_damping.cast(),
                l: s(self.law.l),
                smooth_switch: self.law.smooth_switch,
            },
            adapt: AdaptParams {
                gamma_1: s(self.adapt.gamma_1),
                gamma_2: s(self.adapt.gamma_2),
                sigma_1: s(self.adapt.sigma_1),
                beta: s(self.adapt.beta),
                realisation: self.adapt.realisation,
                leak: self.adapt.leak,
            },
            guard: GuardParams {
                recovery: self.guard.recovery,
                x_freeze: s(self.guard.x_freeze),
                dt_max: s(self.guard.dt_max),
            },
            prior: PriorParams {
                theta_a_prior: self.prior.theta_a_prior.cast(),
                theta_a_min: self.prior.theta_a_min.cast(),
                theta_a_max: self.prior.theta_a_max.cast(),
                eta_inv_mass: self.prior.eta_inv_mass.cast(),
                eta_rim_damping: self.prior.eta_rim_damping.cast(),
            },
            fls: self.fls.cast_fls(),
            init: InitParams {
                theta_a_hat_0: self.init.theta_a_hat_0.cast(),
                theta_b_hat_0: self.init.theta_b_hat_0.cast(),
            },
        }
    }
}

/// A fuzzy basis whose data can be rounded to another scalar (see [`Params::cast`]).
pub trait CastFls<U> {
    /// The basis in `U`.
    type Output;
    /// Each membership centre and width rounded to `U`.
    fn cast_fls(&self) -> Self::Output;
}

fn cast_set<T: Real, U: Real + SupersetOf<T>, const K: usize>(
    m: &MembershipSet<T, K>,
) -> MembershipSet<U, K> {
    MembershipSet {
        centres: m.centres.map(|x| nalgebra::convert_ref(&x)),
        widths: m.widths.map(|x| nalgebra::convert_ref(&x)),
    }
}

impl<T: Real, U: Real + SupersetOf<T>, const P: usize, const V: usize> CastFls<U>
    for PerAxisFls<T, P, V>
{
    type Output = PerAxisFls<U, P, V>;
    fn cast_fls(&self) -> Self::Output {
        PerAxisFls {
            position: cast_set(&self.position),
            velocity: cast_set(&self.velocity),
        }
    }
}

impl<T: Real, U: Real + SupersetOf<T>, const P: usize, const V: usize> CastFls<U>
    for FullGridFls<T, P, V>
{
    type Output = FullGridFls<U, P, V>;
    fn cast_fls(&self) -> Self::Output {
        FullGridFls {
            position: cast_set(&self.position),
            velocity: cast_set(&self.velocity),
        }
    }
}

/// Field names per axis: `[rho_0[i], rho_inf[i], alpha_0[i]]`.
const AXES: [[&str; 3]; 3] = [
    ["rho_0[0]", "rho_inf[0]", "alpha_0[0]"],
    ["rho_0[1]", "rho_inf[1]", "alpha_0[1]"],
    ["rho_0[2]", "rho_inf[2]", "alpha_0[2]"],
];

impl<T: Real, F: FuzzyBasis<T, NB>, const NB: usize> Params<T, F, NB> {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.validate_funnel()?;
        self.validate_law()?;
        self.validate_adapt()?;
        self.validate_guard()?;
        self.validate_prior()?;
        for &x in self.init.theta_a_hat_0.iter() {
            check::bounded(x, "theta_a_hat_0")?;
        }
        for &x in self.init.theta_b_hat_0.iter() {
            check::bounded(x, "theta_b_hat_0")?;
        }
        let inside = self
            .init
            .theta_a_hat_0
            .iter()
            .zip(
                self.prior
                    .theta_a_min
                    .iter()
                    .zip(self.prior.theta_a_max.iter()),
            )
            .all(|(x, (lo, hi))| lo <= x && x <= hi);
        if !inside {
            return Err(ParamError::new(
                "theta_a_hat_0",
                "must lie within [theta_a_min, theta_a_max]",
            ));
        }
        self.fls.validate()
    }

    fn validate_funnel(&self) -> Result<(), ParamError> {
        let f = &self.funnel;
        for (i, [f_rho_0, f_rho_inf, f_alpha_0]) in AXES.into_iter().enumerate() {
            check::positive(f.rho_0[i], f_rho_0)?;
            check::positive(f.rho_inf[i], f_rho_inf)?;
            check::positive(f.alpha_0[i], f_alpha_0)?;
            if f.rho_inf[i] >= f.rho_0[i] {
                return Err(ParamError::new(f_rho_inf, "must be < rho_0 (eq 15)"));
            }
        }
        if !f.x_max.is_finite() || f.x_max <= T::zero() || f.x_max >= T::one() {
            return Err(ParamError::new("x_max", "must lie in (0, 1)"));
        }
        Ok(())
    }

    fn validate_law(&self) -> Result<(), ParamError> {
        let l = &self.law;
        check::positive(l.lambda_s, "lambda_s")?;
        check::positive(l.k_s, "k_s")?;
        check::positive(l.g_o, "g_o")?;
        check::positive(l.w, "w")?;
        if !check::gt_zero(l.b_max) {
            return Err(ParamError::new(
                "b_max",
                "must be > 0 (or +inf for the paper's gain)",
            ));
        }
        check::non_negative(l.boundary_layer, "boundary_layer")?;
        if !check::gt_zero(l.u_max) {
            return Err(ParamError::new(
                "u_max",
                "must be > 0 (or +inf for no limit)",
            ));
        }
        if !check::gt_zero(l.f_max) {
            return Err(ParamError::new(
                "f_max",
                "must be > 0 (or +inf for no limit)",
            ));
        }
        for i in 0..3 {
            check::positive(l.rim_gain[i], "rim_gain")?;
            check::non_negative(l.rim_damping[i], "rim_damping")?;
        }
        check::positive(l.l, "l")
    }

    fn validate_adapt(&self) -> Result<(), ParamError> {
        let a = &self.adapt;
        check::positive(a.gamma_1, "gamma_1")?;
        check::non_negative(a.gamma_2, "gamma_2")?;
        check::non_negative(a.sigma_1, "sigma_1")?;
        check::bounded(a.beta, "beta")?;
        if a.beta <= c(0.5) {
            return Err(ParamError::new("beta", "must be > 1/2 (Theorem 1)"));
        }
        Ok(())
    }

    fn validate_guard(&self) -> Result<(), ParamError> {
        let g = &self.guard;
        if !g.x_freeze.is_finite() || g.x_freeze <= T::zero() || g.x_freeze > T::one() {
            return Err(ParamError::new("x_freeze", "must lie in (0, 1]"));
        }
        check::positive(g.dt_max, "dt_max")
    }

    fn validate_prior(&self) -> Result<(), ParamError> {
        let p = &self.prior;
        for &x in p.theta_a_prior.iter() {
            check::bounded(x, "theta_a_prior")?;
        }
        for (&lo, &hi) in p.theta_a_min.iter().zip(p.theta_a_max.iter()) {
            // ±∞ allowed (no projection on that entry); NaN and lo > hi are not.
            if lo.partial_cmp(&lo).is_none() {
                return Err(ParamError::new("theta_a_min", "must not be NaN"));
            }
            if hi.partial_cmp(&hi).is_none() {
                return Err(ParamError::new("theta_a_max", "must not be NaN"));
            }
            for (x, field) in [(lo, "theta_a_min"), (hi, "theta_a_max")] {
                if x.is_finite() && x.abs() > c(PARAM_LIMIT) {
                    return Err(ParamError::new(
                        field,
                        "must be infinite or at most 1e6 in magnitude",
                    ));
                }
            }
            if lo > hi {
                return Err(ParamError::new("theta_a_max", "must be >= theta_a_min"));
            }
        }
        for i in 0..3 {
            check::non_negative(p.eta_inv_mass[i], "eta_inv_mass")?;
            check::non_negative(p.eta_rim_damping[i], "eta_rim_damping")?;
        }
        Ok(())
    }
}
