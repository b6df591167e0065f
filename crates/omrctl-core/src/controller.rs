//! The controller: validated [`Params`] kept apart from the runtime [`State`], and the
//! control step of Algorithm 1 (lines 6–9).

use crate::adapt::{self, AdaptGains, Estimates, Signals};
use crate::error::{ParamError, StepError};
use crate::fls::FuzzyBasis;
use crate::funnel::{self, Funnel};
use crate::kinematics::{h_from, y_a_transpose_from, WheelAngles};
use crate::law;
use crate::params::Params;
use crate::scalar::Real;
use nalgebra::{SVector, Vector3};

/// One step's measurements and reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input<T> {
    /// Time of the sample (s). Must increase strictly from step to step; the interval
    /// between consecutive steps is the adaptation's `dt`, so timing jitter is handled.
    pub t: T,
    /// Pose `ξ = [x_p, y_p, θ]` (m, m, rad).
    pub xi: Vector3<T>,
    /// Velocity `ξ̇` (m/s, m/s, rad/s).
    pub xi_dot: Vector3<T>,
    /// Reference pose `ξ_d`.
    pub xi_d: Vector3<T>,
    /// Reference velocity `ξ̇_d`.
    pub xi_d_dot: Vector3<T>,
    /// Reference acceleration `ξ̈_d`.
    pub xi_d_ddot: Vector3<T>,
}

/// What one step computed: the voltage and every part of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<T> {
    /// Wheel voltages to apply (V), eq (30) after the voltage limit.
    pub u: Vector3<T>,
    /// The adaptive share `ϱ u_a` of eq (30), before the limit (finite even at
    /// `det = 0`; the raw `u_a` is not, so it is never formed).
    pub u_a: Vector3<T>,
    /// The sliding-mode share `(1 − ϱ) u_s` of eq (30), before the limit.
    pub u_s: Vector3<T>,
    /// The smooth switch ϱ ∈ [0, 1], eq (32).
    pub switch: T,
    /// The sliding variable `s`, eq (20).
    pub s: Vector3<T>,
    /// The transformed error `ε`, eq (18).
    pub eps: Vector3<T>,
    /// The tracking error `e = ξ − ξ_d`, eq (13).
    pub e: Vector3<T>,
    /// The performance bound `ρ(t)`, eq (15).
    pub rho: Vector3<T>,
    /// `det(Y_aᵀ ϑ̂_a)`, the quantity the switch watches.
    pub det: T,
    /// The serial-parallel model state `ŝ`, eq (35).
    pub s_hat: Vector3<T>,
    /// The FLS estimate `η̂ = ϑ̂_bᵀ Y_b` of the unknown dynamics (24).
    pub eta_hat: Vector3<T>,
    /// Interval since the previous step (0 on the first step, when nothing is adapted).
    pub dt: T,
    /// `true` when the voltage limit scaled `u` down.
    pub saturated: bool,
    /// `true` when some `|e_i| ≥ x_max ρ_i`: the error is on or outside the funnel wall
    /// and the transform was clamped.
    pub funnel_violated: bool,
}

/// The controller's runtime state: a plain `Copy` value that can be read, stored and
/// restored (warm start after a reboot; restoring gives a bitwise-equal continuation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<T, const NB: usize> {
    /// The adapted estimates ϑ̂_a, ϑ̂_b and the SPM state ŝ.
    pub est: Estimates<T, NB>,
    /// The voltage applied since the last step (held until the next).
    pub u_prev: Vector3<T>,
    /// Its adaptive share `κ ϱ u_a` (κ the voltage-limit scale).
    pub q_u_a_prev: Vector3<T>,
    /// Time of the last accepted step.
    pub t_prev: T,
    /// Time of the first step: ρ is evaluated at `t − t_0`.
    pub t_0: T,
    /// Accepted steps since construction or reset.
    pub steps: u64,
}

impl<T: Real, const NB: usize> State<T, NB> {
    fn initial<F>(p: &Params<T, F, NB>) -> Self {
        State {
            est: Estimates {
                theta_a_hat: p.theta_a_hat_0,
                theta_b_hat: p.theta_b_hat_0,
                s_hat: Vector3::zeros(),
            },
            u_prev: Vector3::zeros(),
            q_u_a_prev: Vector3::zeros(),
            t_prev: T::zero(),
            t_0: T::zero(),
            steps: 0,
        }
    }

    /// Every value finite. Folds without stopping early, so the compiler can vectorise
    /// it (the short-circuiting form cost 15 % of a step).
    fn is_finite(&self) -> bool {
        let all = |s: &[T]| s.iter().fold(true, |ok, x| ok & x.is_finite());
        all(self.est.theta_a_hat.as_slice())
            & all(self.est.theta_b_hat.as_slice())
            & all(self.est.s_hat.as_slice())
            & all(self.u_prev.as_slice())
            & all(self.q_u_a_prev.as_slice())
            & self.t_prev.is_finite()
            & self.t_0.is_finite()
    }
}

/// The adaptive fuzzy sliding-mode controller with prescribed performance.
///
/// `T` is the scalar (`f32`/`f64`), `F` the fuzzy basis and `NB` the basis length.
#[derive(Clone, Debug)]
pub struct Controller<T, F, const NB: usize> {
    params: Params<T, F, NB>,
    state: State<T, NB>,
}

/// The paper's controller: per-axis FLS with 45 rules.
pub type PaperController<T> = Controller<T, crate::fls::PerAxisFls<T, 5, 3>, 45>;

const INPUT_FIELDS: [[&str; 3]; 5] = [
    ["xi[0]", "xi[1]", "xi[2]"],
    ["xi_dot[0]", "xi_dot[1]", "xi_dot[2]"],
    ["xi_d[0]", "xi_d[1]", "xi_d[2]"],
    ["xi_d_dot[0]", "xi_d_dot[1]", "xi_d_dot[2]"],
    ["xi_d_ddot[0]", "xi_d_ddot[1]", "xi_d_ddot[2]"],
];

impl<T: Real, F: FuzzyBasis<T, NB>, const NB: usize> Controller<T, F, NB> {
    /// A controller with validated parameters, in its initial state.
    pub fn new(params: Params<T, F, NB>) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            state: State::initial(&params),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params<T, F, NB> {
        &self.params
    }

    /// The current state.
    pub fn state(&self) -> &State<T, NB> {
        &self.state
    }

    /// A copy of the current state.
    pub fn snapshot(&self) -> State<T, NB> {
        self.state
    }

    /// Replaces the state by `state` (e.g. a snapshot). Rejects a state with non-finite
    /// values, leaving the current one in place.
    pub fn restore(&mut self, state: State<T, NB>) -> Result<(), ParamError> {
        if !state.is_finite() {
            return Err(ParamError::new("state", "must be finite"));
        }
        self.state = state;
        Ok(())
    }

    /// Back to the initial state (initial estimates, no history).
    pub fn reset(&mut self) {
        self.state = State::initial(&self.params);
    }

    /// One control step.
    ///
    /// On error nothing changes: the state is exactly what it was before the call.
    pub fn step(&mut self, input: &Input<T>) -> Result<Output<T>, StepError> {
        let p = &self.params;
        if !input.t.is_finite() {
            return Err(StepError::NonFinite { field: "t" });
        }
        let vecs = [
            &input.xi,
            &input.xi_dot,
            &input.xi_d,
            &input.xi_d_dot,
            &input.xi_d_ddot,
        ];
        for (v, names) in vecs.iter().zip(INPUT_FIELDS.iter()) {
            for i in 0..3 {
                if !v[i].is_finite() {
                    return Err(StepError::NonFinite { field: names[i] });
                }
            }
        }
        let first = self.state.steps == 0;
        if !first && input.t <= self.state.t_prev {
            return Err(StepError::TimeNotIncreasing);
        }
        let t_0 = if first { input.t } else { self.state.t_0 };
        let dt = if first {
            T::zero()
        } else {
            input.t - self.state.t_prev
        };

        // Algorithm 1 lines 6–7: transformed error (18), (19) and s (20).
        let funnel = Funnel {
            rho_0: p.rho_0,
            rho_inf: p.rho_inf,
            alpha_0: p.alpha_0,
        };
        let bound = funnel.at(input.t - t_0);
        let e = input.xi - input.xi_d;
        let e_dot = input.xi_dot - input.xi_d_dot;
        let funnel_tr =
            funnel::transform(&bound, &e, &e_dot, &input.xi_d_ddot, p.lambda_s, p.x_max);
        // Near the wall (with `recovery`): adaptation frozen. On or outside it: the plain
        // surface and the sliding-mode term alone (D8).
        let guarded = p.recovery && p.prescribed_performance;
        let recovering = guarded && funnel_tr.violated;
        let frozen = recovering
            || (guarded
                && (funnel_tr.x.amax() >= p.x_freeze || self.state.u_prev.amax() >= p.u_max));
        let tr = if p.prescribed_performance && !recovering {
            funnel_tr
        } else {
            funnel::transform_plain(&bound, &e, &e_dot, &input.xi_d_ddot, p.lambda_s)
        };
        let g_inv = tr.big_g.map(|g| T::one() / g);

        // Regressors: Y_aᵀ(θ) (23) and the fuzzy basis Y_b (25).
        let angles = WheelAngles::new(input.xi[2]);
        let y_a_t = y_a_transpose_from(&angles, p.l);
        let mut y_b = SVector::<T, NB>::zeros();
        p.fls.basis_into(&input.xi, &input.xi_dot, &mut y_b);

        // Algorithm 1 line 9: adapt over the interval just ended, (35) and (37). The new
        // state is built in a copy and committed only if everything is finite.
        let mut next = self.state;
        if first || frozen {
            // ŝ(0) = s(0): the prediction error starts at zero. While frozen, the
            // estimates keep their values and ŝ follows the (clamped) funnel s, so that
            // the composite terms restart from a zero prediction error.
            next.est.s_hat = funnel_tr.s;
        } else {
            let gains = AdaptGains {
                gamma_1: p.gamma_1,
                gamma_2: p.gamma_2,
                sigma_1: p.sigma_1,
                beta: p.beta,
            };
            let sig = Signals {
                dt,
                g_inv,
                s: tr.s,
                psi: tr.psi,
                y_a_t: &y_a_t,
                y_b: &y_b,
                u: self.state.u_prev,
                q_u_a: self.state.q_u_a_prev,
            };
            adapt::update(p.realisation, &gains, &mut next.est, &sig);
        }
        let est = &next.est;

        // Algorithm 1 line 8: the control (30)–(32) with the updated estimates.
        let b_hat = y_a_t * est.theta_a_hat;
        let det = b_hat.determinant();
        let (q, q_over_det) = if recovering {
            (T::zero(), T::zero())
        } else if p.smooth_switch {
            law::switch(det, p.w)
        } else {
            (T::one(), T::one() / det)
        };
        let eta_hat = est.theta_b_hat.tr_mul(&y_b);
        let eta_psi = eta_hat + tr.psi;
        let v = tr.big_g.component_mul(&tr.s) * p.k_s + eta_psi;
        let u_a = law::adaptive_share(&b_hat, &v, q_over_det);
        let h = h_from(&angles, p.l);
        let cap = law::sampled_gain_cap(dt, p.b_max, &g_inv);
        let u_s = law::sliding_term(
            &h,
            &g_inv,
            &tr.s,
            &eta_psi,
            p.k_s,
            p.g_o,
            p.boundary_layer,
            cap,
        );
        let u_s = u_s * (T::one() - q);
        let (u, kappa, saturated) = law::saturate(&(u_a + u_s), p.u_max);

        let out = Output {
            u,
            u_a,
            u_s,
            switch: q,
            s: tr.s,
            eps: tr.eps,
            e,
            rho: bound.rho,
            det,
            s_hat: est.s_hat,
            eta_hat,
            dt,
            saturated,
            funnel_violated: funnel_tr.violated,
        };
        next.u_prev = u;
        next.q_u_a_prev = u_a * kappa;
        next.t_prev = input.t;
        next.t_0 = t_0;
        next.steps = self.state.steps.saturating_add(1);
        if let Some(field) = first_non_finite(&out) {
            return Err(StepError::Overflow { field });
        }
        if !next.is_finite() {
            return Err(StepError::Overflow { field: "estimates" });
        }
        self.state = next;
        Ok(out)
    }
}

fn first_non_finite<T: Real>(o: &Output<T>) -> Option<&'static str> {
    let fin = |v: &Vector3<T>| v.iter().all(|x| x.is_finite());
    let checks: [(bool, &'static str); 11] = [
        (fin(&o.u), "u"),
        (fin(&o.u_a), "u_a"),
        (fin(&o.u_s), "u_s"),
        (o.switch.is_finite(), "switch"),
        (fin(&o.s), "s"),
        (fin(&o.eps), "eps"),
        (fin(&o.e), "e"),
        (fin(&o.rho), "rho"),
        (o.det.is_finite(), "det"),
        (fin(&o.s_hat), "s_hat"),
        (fin(&o.eta_hat), "eta_hat"),
    ];
    checks.iter().find(|(ok, _)| !ok).map(|(_, f)| *f)
}
