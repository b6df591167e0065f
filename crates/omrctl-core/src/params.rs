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

/// The table of every parameter field: the one declaration of its type, doc, range and
/// paper value. The group structs ([`FunnelParams`] … [`InitParams`]), [`Params::paper`],
/// [`Params::cast`] and [`Params::validate`] are generated from it in this module, and
/// [`for_each_param!`] hands it (name, kind and doc of each field) to the bindings and
/// the C interface.
///
/// A row is `field: kind = "doc", range r, paper value;`: `kind` gives the field's type
/// (`scalar` T, `vec3`, `flag` bool, `realisation`, `leak`, `mat6x3`, `mat_nb` NB×3),
/// `r` a function of [`range`] checked by [`Params::validate`], and `value` the field's
/// value in [`Params::paper`] (an expression in `case`, the [`PaperCase`]; ϑ̂(0) are then
/// drawn at random). Cross-field conditions (ρ_∞ < ρ_0, the projection box) are checked
/// after every row, in `check_cross_fields`.
#[doc(hidden)]
#[macro_export]
macro_rules! __param_table {
    ([$($m:tt)*] $args:tt) => {
        $($m)*! {
            $args
            paper(case)
            groups {
                /// Prescribed performance, eqs (14)–(21).
                funnel: FunnelParams {
                    rho_0: vec3 = "ρ_0 > 0 (m, m, rad), the bound at the first step, eq (15). Paper: 0.5.",
                        range axes_positive, paper v(0.5);
                    rho_inf: vec3 = "ρ_∞, 0 < ρ_∞ < ρ_0, the steady-state bound, eq (15). Paper: 0.05 (Case 1), 0.02 (Case 2).",
                        range axes_positive, paper v(case.funnel().0);
                    alpha_0: vec3 = "α_0 > 0 (1/s), the decay rate of the bound, eq (15). Paper: 0.5 (Case 1), 1.0 (Case 2).",
                        range axes_positive, paper v(case.funnel().1);
                    x_max: scalar = "x_max in (0, 1): |e_i|/ρ_i is clamped to it before eq (18), so the transform stays finite on or outside the funnel wall (D1). Default 0.999.",
                        range open_unit, paper c(0.999);
                    prescribed_performance: flag = "True (default): the error transformation (16)-(20) enforces the funnel (14); False: the ablation with a plain sliding surface s = ė + λ_s e (G = I).",
                        range any, paper true;
                }
                /// The control law, eqs (20), (27), (30)–(32), with the sampled-data, voltage,
                /// boundary-layer and traction deviations D3–D5 and D10.
                law: LawParams {
                    lambda_s: scalar = "λ_s > 0 (1/s), slope of the sliding variable s = ε̇ + λ_s ε (eq 20). Paper: 1.",
                        range positive, paper c(1.0);
                    k_s: scalar = "k_s > 0 (1/s), feedback gain of (27) and (31). Paper: 1.",
                        range positive, paper c(1.0);
                    g_o: scalar = "g_o > 0, the lower bound of (29) that scales the sliding-mode term (31). Paper: 0.1.",
                        range positive, paper c(0.1);
                    b_max: scalar = "b_max > 0 (or inf), an upper bound ½‖BH + HᵀBᵀ‖ <= b_max, B = r⁻¹M⁻¹HᵀI_a, that limits the sliding-mode gain so that one sampling interval cannot overshoot (D4); inf gives the paper's gain. Section 4's robot has 6.16; default 8.",
                        range positive_or_paper_gain, paper c(8.0);
                    w: scalar = "w > 0, width of the smooth switch (32); the paper's δ = 0.5 is read as w (errata item 7). Default 0.5.",
                        range positive, paper c(0.5);
                    boundary_layer: scalar = "φ >= 0, boundary layer replacing s/|s| in (31) by s/max(|s|, φ) (Remark 1, D3); 0 gives the literal sign function. Default 0.05.",
                        range non_negative, paper c(0.05);
                    u_max: scalar = "u_max > 0 (V, or inf), wheel-voltage limit applied by uniform scaling (D5); inf disables it. Default 12.",
                        range positive_or_no_limit, paper c(12.0);
                    f_max: scalar = "f_max > 0 (N per wheel, or inf), the traction limit (D10): the commanded rim forces f_i = k_i u_i - e_i are scaled, direction kept, so that every |f_i| <= f_max, before the voltage limit; inf disables it. Paper: inf; recommended: the model's grip with a margin (RECOMMENDED_GRIP_MARGIN).",
                        range positive_or_no_limit, paper c(f64::INFINITY);
                    rim_gain: vec3 = "k_i = a_i/r > 0 (N/V), the rim force per volt of each motor, (9)-(10) (RobotModel.rim_gain): the traction limit's motor model (D10). Default: Section 4's robot, (4, 6, 8).",
                        range each_positive, paper RobotModel::<f64>::paper().rim_gain().map(c::<T>);
                    rim_damping: vec3 = "b_i/r² >= 0 (N s/m), the back-EMF force per rim speed of each motor (RobotModel.rim_damping): the traction limit's motor model (D10). Default: Section 4's robot, (4, 6, 8).",
                        range each_non_negative, paper RobotModel::<f64>::paper().rim_damping().map(c::<T>);
                    l: scalar = "l > 0 (m), the centre-to-wheel distance in H (6) and Y_a (23). Paper: 0.4.",
                        range positive, paper c(0.4);
                    smooth_switch: flag = "True (default): the smooth switch (30)-(32) blends in the sliding-mode term; False: the ablation u = u_a alone (ϱ ≡ 1), which divides by det(Y_aᵀϑ̂_a).",
                        range any, paper true;
                }
                /// The adaptation, eqs (35)–(37), and its discrete realisation (D7).
                adapt: AdaptParams {
                    gamma_1: scalar = "γ_1 > 0, adaptation gain of (37). Paper: 1.",
                        range positive, paper c(1.0);
                    gamma_2: scalar = "γ_2 >= 0, weight of the composite (prediction-error) terms of (37); 0 gives the plain Lyapunov update. Paper: 1.",
                        range non_negative, paper c(1.0);
                    sigma_1: scalar = "σ_1 >= 0, σ-modification leakage of (37). Paper: 0.1.",
                        range non_negative, paper c(0.1);
                    beta: scalar = "β > 1/2, gain of the serial-parallel model (35) (Theorem 1). Default 1.",
                        range above_half, paper c(1.0);
                    realisation: realisation = "Discrete realisation of (35) and (37) (D7): \"implicit\" (default) or \"forward_euler\".",
                        range any, paper Realisation::Implicit;
                    leak: leak = "Where the σ-modification of ϑ̂_a pulls: \"zero\" (the paper's law) or \"prior\" (D9).",
                        range any, paper Leak::Zero;
                }
                /// The guards of the step: near or outside the funnel wall (D8), and on the
                /// interval.
                guard: GuardParams {
                    recovery: flag = "True (default): freeze the adaptation while some |e_i|/ρ_i >= x_freeze or the last voltage was at u_max, adapt on the prediction error alone while the last voltage was held at the traction limit f_max (D10), and recover (plain surface, sliding-mode term alone) while some |e_i| >= x_max ρ_i (D8); False: the clamped law throughout.",
                        range any, paper true;
                    x_freeze: scalar = "x_freeze in (0, 1]: with recovery, the adaptation is frozen while some |e_i|/ρ_i >= x_freeze. Default 0.9.",
                        range half_open_unit, paper c(0.9);
                    dt_max: scalar = "dt_max > 0 (s): a step whose interval exceeds it is rejected (a stalled loop, a clock jump), and the controller keeps its state. Default 1.",
                        range positive, paper c(1.0);
                }
                /// What is known of the robot before it moves (deviation D9): a prior for ϑ_a
                /// with a projection set, and the known part of η. Zeros and an unbounded set
                /// give the paper's law.
                prior: PriorParams {
                    theta_a_prior: mat6x3 = "ϑ_a,prior (6x3), the nominal input-gain parameters (RobotModel.theta_a); the centre of the σ-modification with leak=\"prior\" (D9). Paper: zero (unused).",
                        range each_bounded, paper SMatrix::zeros();
                    theta_a_min: mat6x3 = "Lower corner of the projection box of ϑ̂_a (6x3; -inf: none): after every update each entry is clamped into [theta_a_min, theta_a_max] (D9). Paper: -inf.",
                        range each_bounded_or_inf, paper SMatrix::repeat(c(f64::NEG_INFINITY));
                    theta_a_max: mat6x3 = "Upper corner of the projection box of ϑ̂_a (6x3; inf: none) (D9). Paper: inf.",
                        range each_bounded_or_inf, paper SMatrix::repeat(c(f64::INFINITY));
                    eta_inv_mass: vec3 = "diag(M⁻¹) of the known damping term η_b = -M⁻¹Hᵀdiag(d)Hξ̇ of η (24), from RobotModel.inv_mass (D9). Paper: zero (no known term; the FLS learns all of η).",
                        range each_non_negative, paper Vector3::zeros();
                    eta_rim_damping: vec3 = "d = b_i/r² (N s/m) of the known damping term of η (24), from RobotModel.rim_damping (D9). Paper: zero.",
                        range each_non_negative, paper Vector3::zeros();
                }
                /// The initial estimates.
                init: InitParams [NB] {
                    theta_a_hat_0: mat6x3 = "ϑ̂_a(0), shape (6, 3). Paper: randomly generated within [0, 0.2].",
                        range each_bounded, paper SMatrix::zeros();
                    theta_b_hat_0: mat_nb = "ϑ̂_b(0), shape (NB, 3). Paper: randomly generated within [0, 0.2].",
                        range each_bounded, paper SMatrix::zeros();
                }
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

/// The table of every parameter field, for the bindings and the C interface: it calls
/// `$cb! { ... }` with the groups of [`Params`] (group, its type, then `field: kind =
/// "doc"` for each field) followed by the fuzzy basis of [`PaperParams`] (`name => path:
/// kind = "doc"`). Kinds: `scalar`, `vec3`, `flag`, `realisation`, `leak`, `mat6x3`,
/// `mat_nb`, `arr5`, `arr3`. The rows, with their ranges and paper values, are declared
/// once, in the module `params`.
#[macro_export]
macro_rules! for_each_param {
    ($cb:ident) => {
        $crate::__param_table! { [$crate::__param_rows] [$cb] }
    };
}

/// The rows of the parameter table without their ranges and paper values, handed to
/// the callback of [`for_each_param!`].
#[doc(hidden)]
#[macro_export]
macro_rules! __param_rows {
    ([$cb:ident] paper($case:ident)
     groups { $( $(#[$gdoc:meta])* $group:ident : $gty:ident $([$nb:ident])? {
         $( $field:ident : $kind:ident = $doc:literal, range $range:ident, paper $paper:expr; )*
     } )* }
     fls { $($fls:tt)* }) => {
        $cb! {
            groups { $( $group: $gty { $( $field: $kind = $doc, )* }, )* }
            fls { $($fls)* }
        }
    };
}

/// The group structs, the paper's values, `cast` and the per-field checks, from the table.
macro_rules! define_params {
    ([] paper($case:ident)
     groups { $( $(#[$gdoc:meta])* $group:ident : $gty:ident $([$nb:ident])? {
         $( $field:ident : $kind:ident = $doc:literal, range $range:ident, paper $paper:expr; )*
     } )* }
     fls { $($fls:tt)* }) => {
        $(
            $(#[$gdoc])*
            pub struct $gty<T $(, const $nb: usize)?> {
                $(
                    #[doc = $doc]
                    pub $field: kind_type!($kind),
                )*
            }

            plain_data_impls!($gty [$($nb)?] { $($field),* });
        )*

        impl<T: Real> PaperParams<T> {
            /// Every field at its paper value (the table's `paper` column).
            fn paper_values($case: PaperCase) -> Self {
                Params {
                    $( $group: $gty { $( $field: $paper, )* }, )*
                    fls: PerAxisFls::paper(),
                }
            }
        }

        impl<T: Real, F, const NB: usize> Params<T, F, NB> {
            /// The same parameters in another scalar type (e.g. the `f32` the firmware
            /// runs), each value rounded to nearest.
            pub fn cast<U: Real + SupersetOf<T>>(&self) -> Params<U, F::Output, NB>
            where
                F: CastFls<U>,
            {
                let s = |x: T| -> U { nalgebra::convert_ref(&x) };
                Params {
                    $( $group: $gty { $( $field: param_cast!($kind, s, self.$group.$field), )* }, )*
                    fls: self.fls.cast_fls(),
                }
            }

            /// Every field's range (the table's `range` column), in the table's order.
            fn check_fields(&self) -> Result<(), ParamError> {
                $( $(
                    range::$range(
                        &self.$group.$field,
                        &range::Name {
                            field: stringify!($field),
                            axes: [
                                concat!(stringify!($field), "[0]"),
                                concat!(stringify!($field), "[1]"),
                                concat!(stringify!($field), "[2]"),
                            ],
                        },
                    )?;
                )* )*
                Ok(())
            }
        }
    };
}
__param_table! { [define_params] [] }

/// Every field is in the table: destructuring a [`PaperParams`] with exactly the table's
/// fields compiles only if the two agree (the fuzzy basis, declared in its own module, is
/// checked here; the groups are generated from the table).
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

/// The ranges of the table's `range` column: each checks one field and names it (or the
/// offending axis) in its error.
pub(crate) mod range {
    use super::check;
    use crate::error::ParamError;
    use crate::scalar::{c, Real};
    use nalgebra::{SMatrix, Vector3};

    /// A field's name and the names of its axes (`rho_0[1]`).
    pub struct Name {
        /// The field.
        pub field: &'static str,
        /// `field[0]`, `field[1]`, `field[2]`.
        pub axes: [&'static str; 3],
    }

    /// Every value (a flag, a choice).
    pub fn any<V>(_: &V, _: &Name) -> Result<(), ParamError> {
        Ok(())
    }

    /// In `[1e-6, 1e6]`.
    pub fn positive<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        check::positive(*x, n.field)
    }

    /// In `[0, 1e6]`.
    pub fn non_negative<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        check::non_negative(*x, n.field)
    }

    /// `> 0`, `+∞` giving the paper's gain.
    pub fn positive_or_paper_gain<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        if check::gt_zero(*x) {
            Ok(())
        } else {
            Err(ParamError::new(
                n.field,
                "must be > 0 (or +inf for the paper's gain)",
            ))
        }
    }

    /// `> 0`, `+∞` for no limit.
    pub fn positive_or_no_limit<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        if check::gt_zero(*x) {
            Ok(())
        } else {
            Err(ParamError::new(
                n.field,
                "must be > 0 (or +inf for no limit)",
            ))
        }
    }

    /// In `(0, 1)`.
    pub fn open_unit<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        if !x.is_finite() || *x <= T::zero() || *x >= T::one() {
            Err(ParamError::new(n.field, "must lie in (0, 1)"))
        } else {
            Ok(())
        }
    }

    /// In `(0, 1]`.
    pub fn half_open_unit<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        if !x.is_finite() || *x <= T::zero() || *x > T::one() {
            Err(ParamError::new(n.field, "must lie in (0, 1]"))
        } else {
            Ok(())
        }
    }

    /// Bounded and `> 1/2` (Theorem 1).
    pub fn above_half<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        check::bounded(*x, n.field)?;
        if *x <= c(0.5) {
            Err(ParamError::new(n.field, "must be > 1/2 (Theorem 1)"))
        } else {
            Ok(())
        }
    }

    /// Every axis [`positive`], the error naming the axis.
    pub fn axes_positive<T: Real>(v: &Vector3<T>, n: &Name) -> Result<(), ParamError> {
        for (&x, axis) in v.iter().zip(n.axes) {
            check::positive(x, axis)?;
        }
        Ok(())
    }

    /// Every axis finite and at most 1e6 in magnitude, the error naming the axis.
    pub fn axes_bounded<T: Real>(v: &Vector3<T>, n: &Name) -> Result<(), ParamError> {
        for (&x, axis) in v.iter().zip(n.axes) {
            check::bounded(x, axis)?;
        }
        Ok(())
    }

    /// Every axis [`non_negative`], the error naming the axis.
    pub fn axes_non_negative<T: Real>(v: &Vector3<T>, n: &Name) -> Result<(), ParamError> {
        for (&x, axis) in v.iter().zip(n.axes) {
            check::non_negative(x, axis)?;
        }
        Ok(())
    }

    /// [`positive`] and a whole number `>= 1`.
    pub fn whole_at_least_one<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        check::positive(*x, n.field)?;
        if *x < T::one() || x.fract() != T::zero() {
            return Err(ParamError::new(n.field, "must be a whole number >= 1"));
        }
        Ok(())
    }

    /// [`non_negative`] and a whole number.
    pub fn whole_non_negative<T: Real>(x: &T, n: &Name) -> Result<(), ParamError> {
        check::non_negative(*x, n.field)?;
        if x.fract() != T::zero() {
            return Err(ParamError::new(n.field, "must be a whole number"));
        }
        Ok(())
    }

    /// Every entry [`positive`].
    pub fn each_positive<T: Real, const R: usize, const C: usize>(
        m: &SMatrix<T, R, C>,
        n: &Name,
    ) -> Result<(), ParamError> {
        m.iter().try_for_each(|&x| check::positive(x, n.field))
    }

    /// Every entry [`non_negative`].
    pub fn each_non_negative<T: Real, const R: usize, const C: usize>(
        m: &SMatrix<T, R, C>,
        n: &Name,
    ) -> Result<(), ParamError> {
        m.iter().try_for_each(|&x| check::non_negative(x, n.field))
    }

    /// Every entry finite and at most 1e6 in magnitude.
    pub fn each_bounded<T: Real, const R: usize, const C: usize>(
        m: &SMatrix<T, R, C>,
        n: &Name,
    ) -> Result<(), ParamError> {
        m.iter().try_for_each(|&x| check::bounded(x, n.field))
    }

    /// Every entry infinite (no bound on that entry) or at most 1e6 in magnitude; not NaN.
    pub fn each_bounded_or_inf<T: Real, const R: usize, const C: usize>(
        m: &SMatrix<T, R, C>,
        n: &Name,
    ) -> Result<(), ParamError> {
        for &x in m.iter() {
            if x.partial_cmp(&x).is_none() {
                return Err(ParamError::new(n.field, "must not be NaN"));
            }
            if x.is_finite() && x.abs() > c(super::PARAM_LIMIT) {
                return Err(ParamError::new(
                    n.field,
                    "must be infinite or at most 1e6 in magnitude",
                ));
            }
        }
        Ok(())
    }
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
        Self::paper_values(case).with_random_estimates(PAPER_SEED, 0.0, 0.2)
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

/// ρ_∞'s names per axis, for the cross-field check ρ_∞ < ρ_0.
const RHO_INF_AXES: [&str; 3] = ["rho_inf[0]", "rho_inf[1]", "rho_inf[2]"];

/// A 3-vector with every entry `x`.
fn v<T: Real>(x: f64) -> Vector3<T> {
    Vector3::repeat(c::<T>(x))
}

impl<T: Real, F: FuzzyBasis<T, NB>, const NB: usize> Params<T, F, NB> {
    /// Checks every field; the error names the first offending one: every field's range
    /// in the table's order, then the conditions between fields, then the fuzzy basis.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_fields()?;
        self.check_cross_fields()?;
        self.fls.validate()
    }

    /// ρ_∞ < ρ_0 (15), `theta_a_min <= theta_a_max`, and ϑ̂_a(0) inside that box.
    fn check_cross_fields(&self) -> Result<(), ParamError> {
        let f = &self.funnel;
        for (i, name) in RHO_INF_AXES.into_iter().enumerate() {
            if f.rho_inf[i] >= f.rho_0[i] {
                return Err(ParamError::new(name, "must be < rho_0 (eq 15)"));
            }
        }
        let p = &self.prior;
        if p.theta_a_min
            .iter()
            .zip(p.theta_a_max.iter())
            .any(|(lo, hi)| lo > hi)
        {
            return Err(ParamError::new("theta_a_max", "must be >= theta_a_min"));
        }
        let inside = self
            .init
            .theta_a_hat_0
            .iter()
            .zip(p.theta_a_min.iter().zip(p.theta_a_max.iter()))
            .all(|(x, (lo, hi))| lo <= x && x <= hi);
        if !inside {
            return Err(ParamError::new(
                "theta_a_hat_0",
                "must lie within [theta_a_min, theta_a_max]",
            ));
        }
        Ok(())
    }
}
