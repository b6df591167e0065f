//! The controller: validated [`Params`] kept apart from the runtime [`State`], and the
//! control step of Algorithm 1 (lines 6–9).

use crate::adapt::{self, AdaptGains, RankOne, Signals};
use crate::error::{ParamError, StepError};
use crate::fls::{FuzzyBasis, Grid};
use crate::funnel::{self, Funnel, Transformed};
use crate::kinematics::{h_from, WheelAngles, YaT};
use crate::law;
use crate::params::{Leak, Params};
use crate::scalar::{c, half_max, map3, mul3, tr_mul3, zip3, Real};
pub use crate::state::{Estimates, State};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// One step's measurements and reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input<T> {
    /// Interval since the previous sample (s), `0 < dt ≤ dt_max`: the adaptation's time
    /// step and the funnel clock's increment, so timing jitter is handled. Ignored on the
    /// first step after construction or reset. A counter-based clock is in [`TickClock`].
    pub dt: T,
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
    /// The estimate of the unknown dynamics (24) the law uses: the FLS output `ϑ̂_bᵀ Y_b`
    /// (25) plus the prior's known damping term (zero without a prior).
    pub eta_hat: Vector3<T>,
    /// Interval since the previous step (0 on the first step, when nothing is adapted).
    pub dt: T,
    /// The traction limit's force scale λ ∈ [0, 1] (1 when it did not act).
    pub force_scale: T,
    /// `true` when the voltage limit scaled `u` down.
    pub saturated: bool,
    /// `true` when the traction limit `f_max` (D10) scaled the rim forces down.
    pub traction_limited: bool,
    /// `true` when some `|e_i| ≥ x_max ρ_i`: the error is on or outside the funnel wall
    /// and the transform was clamped.
    pub funnel_violated: bool,
    /// `true` when the sampled-data cap `b_max` (D4) limited the sliding-mode gain of (31),
    /// so that its robust part `|G⁻¹(η̂ + ψ)|/|s|` did not reach `u_s`.
    pub gain_capped: bool,
}

impl<T: Real> Output<T> {
    /// An output of zeros and `false` flags (what [`Controller::step_into`] overwrites).
    pub fn zeros() -> Self {
        let z = T::zero();
        let v = Vector3::zeros();
        Output {
            u: v,
            u_a: v,
            u_s: v,
            switch: z,
            s: v,
            eps: v,
            e: v,
            rho: v,
            det: z,
            s_hat: v,
            eta_hat: v,
            dt: z,
            force_scale: z,
            saturated: false,
            traction_limited: false,
            funnel_violated: false,
            gain_capped: false,
        }
    }
}

/// The table of every [`Output`] field: `name: kind = "doc"` with kinds `vec3`, `scalar`
/// and `flag`. The bindings and the C interface are generated from it, as for the
/// parameters ([`crate::for_each_param!`]).
#[macro_export]
macro_rules! for_each_output {
    ($cb:ident) => {
        $cb! {
            u: vec3 = "Wheel voltages to apply (V), eq (30) after the voltage limit.",
            u_a: vec3 = "The adaptive share ϱ u_a of (30), before the limit.",
            u_s: vec3 = "The sliding-mode share (1 − ϱ) u_s of (30), before the limit.",
            switch: scalar = "The smooth switch ϱ in [0, 1], eq (32).",
            s: vec3 = "The sliding variable s, eq (20).",
            eps: vec3 = "The transformed error ε, eq (18).",
            e: vec3 = "The tracking error e = ξ − ξ_d, eq (13).",
            rho: vec3 = "The performance bound ρ(t), eq (15).",
            det: scalar = "det(Y_aᵀ ϑ̂_a), which the switch watches.",
            s_hat: vec3 = "The serial-parallel model state ŝ, eq (35).",
            eta_hat: vec3 = "The estimate η̂ of the unknown dynamics (24): the FLS output ϑ̂_bᵀ Y_b plus the prior's known damping term.",
            dt: scalar = "Interval since the previous step (0 on the first step).",
            force_scale: scalar = "The traction limit's force scale λ in [0, 1] (1 when it did not act) (D10).",
            saturated: flag = "True when the voltage limit scaled u down.",
            traction_limited: flag = "True when the traction limit f_max scaled the rim forces down (D10).",
            funnel_violated: flag = "True when some |e_i| ≥ x_max ρ_i (on or outside the funnel wall).",
            gain_capped: flag = "True when the sampled-data cap b_max limited the sliding-mode gain (D4).",
        }
    };
}

/// The output table has every [`Output`] field, and `first_non_finite` checks each
/// number of it.
macro_rules! output_checks {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        #[allow(dead_code)]
        fn _every_output_is_in_the_table<T>(o: Output<T>) {
            let Output { $($field: _),* } = o;
        }

        /// `0` when every number of the output is finite, NaN otherwise (the sum of
        /// `x · 0`, which is 0 for a finite `x` and NaN for ±∞ and NaN): one
        /// multiply-add per number, no branch.
        #[inline(always)]
        fn non_finite_sum<T: Real>(o: &Output<T>) -> T {
            let mut acc = T::zero();
            $( zero_sum::$kind(&o.$field, &mut acc); )*
            acc
        }

        /// The first output field that is not finite.
        fn first_non_finite<T: Real>(o: &Output<T>) -> Option<&'static str> {
            $(
                if !finite::$kind(&o.$field) {
                    return Some(stringify!($field));
                }
            )*
            None
        }
    };
}
for_each_output!(output_checks);

/// Every number of an output field is finite (a flag always is), by kind.
mod finite {
    use crate::scalar::Real;
    use nalgebra::Vector3;
    pub fn vec3<T: Real>(v: &Vector3<T>) -> bool {
        v.iter().all(|x| x.is_finite())
    }
    pub fn scalar<T: Real>(x: &T) -> bool {
        x.is_finite()
    }
    pub fn flag(_: &bool) -> bool {
        true
    }
}

/// Each adds `x · 0` of an output field's numbers to `acc` (a flag adds nothing).
mod zero_sum {
    use crate::scalar::Real;
    use nalgebra::Vector3;
    #[inline(always)]
    pub fn vec3<T: Real>(v: &Vector3<T>, acc: &mut T) {
        let z = T::zero();
        *acc += v[0] * z + v[1] * z + v[2] * z;
    }
    #[inline(always)]
    pub fn scalar<T: Real>(x: &T, acc: &mut T) {
        *acc += *x * T::zero();
    }
    #[inline(always)]
    pub fn flag<T>(_: &bool, _: &mut T) {}
}

impl<T: Real, const NB: usize> State<T, NB> {
    fn initial<F>(p: &Params<T, F, NB>) -> Self {
        State {
            est: Estimates {
                theta_a_hat: p.init.theta_a_hat_0,
                theta_b_hat: p.init.theta_b_hat_0,
                s_hat: Vector3::zeros(),
            },
            u_prev: Vector3::zeros(),
            q_u_a_prev: Vector3::zeros(),
            elapsed: T::zero(),
            steps: 0,
        }
    }
}

/// A wrap-safe interval from a free-running `u32` tick counter (a hardware timer): the
/// time input for firmware. `interval(now)` returns `(now − last) · period`, with
/// wrap-around handled by modular arithmetic, so the counter may run for ever.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickClock<T> {
    /// Seconds per tick.
    pub period: T,
    last: Option<u32>,
}

impl<T: Real> TickClock<T> {
    /// A clock of `period` seconds per tick that has seen no tick yet.
    pub fn new(period: T) -> Self {
        Self { period, last: None }
    }

    /// The interval since the previous call: 0 on the first call. A counter that did not
    /// move is [`StepError::TimeNotIncreasing`], and so is one that moved back (a
    /// difference of more than half the counter's range, 2³¹ ticks, is read as
    /// backwards). Every call, accepted or not, becomes the reference for the next one.
    pub fn interval(&mut self, now: u32) -> Result<T, StepError> {
        let last = self.last.replace(now);
        match last {
            None => Ok(T::zero()),
            Some(prev) => match now.wrapping_sub(prev) {
                0 => Err(StepError::TimeNotIncreasing),
                d if d > u32::MAX / 2 => Err(StepError::TimeNotIncreasing),
                d => Ok(c::<T>(f64::from(d)) * self.period),
            },
        }
    }

    /// Forget the last tick (after a reset of the controller or of the counter).
    pub fn reset(&mut self) {
        self.last = None;
    }
}

/// Constants derived once from the parameters (they never change during a run).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived<T> {
    /// The funnel clock stops here: `e^{−α_i t}` is below `2⁻¹²⁰` on every axis, so ρ is
    /// ρ_∞ to machine precision in f32 and f64 (the ratio `(ρ_0−ρ_∞)/ρ_∞ ≤ 10¹²` of the
    /// parameter bounds is ≈ 2⁴⁰).
    t_saturated: T,
    /// The σ-modification of ϑ̂_a pulls toward the prior.
    leak_to_prior: bool,
    /// Some bound of the projection box is finite.
    project: bool,
    /// The prior has a known damping term.
    eta_prior: bool,
    /// The fuzzy basis' grid constants ([`FuzzyBasis::grids`]).
    grids: [Grid<T>; 2],
    /// The traction limit is on (`f_max` finite).
    traction: bool,
    /// `f_max (1 − TRACTION_HELD)`: the guard reads the last step as traction-limited when
    /// the held voltage's force at the new sample's wheel speeds reaches it.
    f_held: T,
}

/// The relative margin by which the held voltage's rim force, re-evaluated at the next
/// sample's wheel speeds, may fall below `f_max` and still count as a traction-limited
/// step for the guard (D8, D10). The wheel speeds move by `a·dt` in one interval (a few
/// mm/s at the grip-limited acceleration and 1 kHz), which moves the force by far less than
/// 1 % of the grip.
pub const TRACTION_HELD: f64 = 0.01;

impl<T: Real> Derived<T> {
    fn of<F: FuzzyBasis<T, NB>, const NB: usize>(p: &Params<T, F, NB>) -> Self {
        let alpha_min = p.funnel.alpha_0.min();
        let lo = &p.prior.theta_a_min;
        let hi = &p.prior.theta_a_max;
        let finite = |m: &SMatrix<T, 6, 3>| m.iter().any(|x| x.is_finite());
        Self {
            t_saturated: c::<T>(120.0 * core::f64::consts::LN_2) / alpha_min,
            leak_to_prior: p.adapt.leak == Leak::Prior,
            project: finite(lo) || finite(hi),
            eta_prior: p.prior.eta_inv_mass.iter().any(|x| *x != T::zero())
                && p.prior.eta_rim_damping.iter().any(|x| *x != T::zero()),
            grids: p.fls.grids(),
            traction: p.law.f_max.is_finite(),
            f_held: p.law.f_max * c::<T>(1.0 - TRACTION_HELD),
        }
    }
}

/// The adaptive fuzzy sliding-mode controller with prescribed performance.
///
/// `T` is the scalar (`f32`/`f64`), `F` the fuzzy basis and `NB` the basis length.
#[derive(Clone, Debug)]
pub struct Controller<T, F, const NB: usize> {
    params: Params<T, F, NB>,
    derived: Derived<T>,
    state: State<T, NB>,
    /// An upper bound on `max |ϑ̂_b|` of `state`, carried from step to step
    /// ([`adapt::RankOne::bound`]) so that an accepted update is known to be finite
    /// before it is written, without a pass over ϑ̂_b. Exact after construction, reset
    /// and restore, and recomputed when it grows past [`BOUND_RECOMPUTE`].
    theta_b_bound: T,
    /// The fuzzy basis `Y_b` of the current step: scratch, not state (every step
    /// overwrites all of it before reading it), kept here so that the step neither
    /// zero-fills nor copies an NB-vector on its stack.
    y_b: SVector<T, NB>,
    /// The funnel transform of the current step: scratch like `y_b` (written whole by
    /// every step before it is read), so that it is not copied into place.
    funnel_tr: Transformed<T>,
}

/// The fraction of the largest finite value above which the carried bound on `max |ϑ̂_b|`
/// is replaced by the exact maximum: `2⁻¹⁶`, far above any weight a run produces, so the
/// recomputation (one pass over ϑ̂_b) does not happen in a normal run.
const BOUND_RECOMPUTE: f64 = 1.0 / 65536.0;

/// The paper's controller: per-axis FLS with 45 rules.
pub type PaperController<T> = Controller<T, crate::fls::PerAxisFls<T, 5, 3>, 45>;

const INPUT_FIELDS: [[&str; 3]; 5] = [
    ["xi[0]", "xi[1]", "xi[2]"],
    ["xi_dot[0]", "xi_dot[1]", "xi_dot[2]"],
    ["xi_d[0]", "xi_d[1]", "xi_d[2]"],
    ["xi_d_dot[0]", "xi_d_dot[1]", "xi_d_dot[2]"],
    ["xi_d_ddot[0]", "xi_d_ddot[1]", "xi_d_ddot[2]"],
];

/// `max_i |v_i|`, written out (nalgebra's `amax` is a loop at opt-level "s").
#[inline(always)]
fn amax3<T: Real>(v: &Vector3<T>) -> T {
    let (a, b, c) = (v[0].abs(), v[1].abs(), v[2].abs());
    let m = if a > b { a } else { b };
    if m > c {
        m
    } else {
        c
    }
}

/// Which law the step runs (D8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// The law as designed, adapting.
    Nominal,
    /// Near the wall or after a saturated step: the law, with the adaptation frozen.
    Frozen,
    /// After a traction-limited step (D10): the law, adapting on the prediction error
    /// alone (no tracking-error terms).
    Limited,
    /// On or outside the wall: plain surface, sliding-mode term alone, no adaptation.
    Recovering,
}

/// The regressors of one sample.
struct Regressors<T> {
    /// `Y_aᵀ(θ)`, eq (23), as its non-zero entries.
    y_a_t: YaT<T>,
    /// `H(θ)`, eq (6).
    h: Matrix3<T>,
    /// The prior's known part of η (24), `−M⁻¹ Hᵀ diag(d) H ξ̇` (zero without a prior).
    eta_known: Vector3<T>,
    /// The back-EMF force of each wheel, `e_i = (b_i/r²)(H ξ̇)_i` (N), of the traction
    /// limit (D10); zero when the limit is off.
    back_emf: Vector3<T>,
}

impl<T: Real, F: FuzzyBasis<T, NB>, const NB: usize> Controller<T, F, NB> {
    /// A controller with validated parameters, in its initial state.
    pub fn new(params: Params<T, F, NB>) -> Result<Self, ParamError> {
        params.validate()?;
        let state = State::initial(&params);
        Ok(Self {
            theta_b_bound: adapt::amax(&state.est.theta_b_hat),
            y_b: SVector::zeros(),
            funnel_tr: Transformed::zeros(),
            state,
            derived: Derived::of(&params),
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

    /// The voltage of the last accepted step: what firmware keeps applying (zero-order
    /// hold) when a sample is rejected. Zero before the first step.
    pub fn last_u(&self) -> Vector3<T> {
        self.state.u_prev
    }

    /// Replaces the state by `state` (e.g. a snapshot) after [`Self::check_state`],
    /// leaving the current one in place when it is refused.
    pub fn restore(&mut self, state: State<T, NB>) -> Result<(), ParamError> {
        self.check_state(&state)?;
        self.state = state;
        self.theta_b_bound = adapt::amax(&self.state.est.theta_b_hat);
        Ok(())
    }

    /// Whether this controller can be in `state`, checked against its parameters: every
    /// value finite, the funnel clock `elapsed ≥ 0`, ϑ̂_a inside its projection box, every
    /// |ϑ̂_b| below half the largest finite value (the bound every accepted step keeps,
    /// so that the next update is known to be finite), and every held voltage
    /// |u_prev_i| ≤ u_max (what the saturation (D5) lets through). A state outside these
    /// could not have been produced by steps, and some (ϑ̂_a outside the box, ϑ̂_b at the
    /// bound) would make every later step fail or keep an impossible output.
    pub fn check_state(&self, state: &State<T, NB>) -> Result<(), ParamError> {
        if !state.is_finite() {
            return Err(ParamError::new("state", "must be finite"));
        }
        if state.elapsed < T::zero() {
            return Err(ParamError::new("state.elapsed", "must be >= 0"));
        }
        let p = &self.params.prior;
        let inside = state
            .est
            .theta_a_hat
            .iter()
            .zip(p.theta_a_min.iter().zip(p.theta_a_max.iter()))
            .all(|(x, (lo, hi))| lo <= x && x <= hi);
        if !inside {
            return Err(ParamError::new(
                "state.theta_a_hat",
                "must lie within [theta_a_min, theta_a_max]",
            ));
        }
        if adapt::amax(&state.est.theta_b_hat) >= half_max::<T>() {
            return Err(ParamError::new(
                "state.theta_b_hat",
                "must be below half the largest finite value in magnitude",
            ));
        }
        if amax3(&state.u_prev) > self.params.law.u_max {
            return Err(ParamError::new(
                "state.u_prev",
                "must lie within [-u_max, u_max] (the saturation, D5)",
            ));
        }
        Ok(())
    }

    /// Back to the initial state (initial estimates, no history, funnel clock at 0).
    pub fn reset(&mut self) {
        self.state = State::initial(&self.params);
        self.theta_b_bound = adapt::amax(&self.state.est.theta_b_hat);
    }

    /// One control step.
    ///
    /// On error nothing changes: the state is exactly what it was before the call.
    pub fn step(&mut self, input: &Input<T>) -> Result<Output<T>, StepError> {
        let mut out = Output::zeros();
        self.step_into(input, &mut out)?;
        Ok(out)
    }

    /// One control step written into `out` (firmware keeps one [`Output`] and has it
    /// filled in place instead of copied out of a result): the same step as
    /// [`Self::step`]. On error the state is exactly what it was before the call and
    /// `out` holds no meaningful value.
    pub fn step_into(&mut self, input: &Input<T>, out: &mut Output<T>) -> Result<(), StepError> {
        let first = self.state.steps == 0;
        let dt = self.checked_interval(input, first)?;
        let p = &self.params;
        let elapsed = if first {
            T::zero()
        } else {
            let t = self.state.elapsed + dt;
            if t < self.derived.t_saturated {
                t
            } else {
                self.derived.t_saturated
            }
        };

        // Algorithm 1 lines 6–7: transformed error (18), (19) and s (20), and the mode.
        let funnel = Funnel {
            rho_0: p.funnel.rho_0,
            rho_inf: p.funnel.rho_inf,
            alpha_0: p.funnel.alpha_0,
        };
        let bound = funnel.at(elapsed);
        let e = zip3(&input.xi, &input.xi_d, |a, b| a - b);
        let e_dot = zip3(&input.xi_dot, &input.xi_d_dot, |a, b| a - b);
        let lambda_s = p.law.lambda_s;
        funnel::transform_into(
            &bound,
            &e,
            &e_dot,
            &input.xi_d_ddot,
            lambda_s,
            p.funnel.x_max,
            &mut self.funnel_tr,
        );
        let funnel_tr = &self.funnel_tr;
        let reg = self.regressors(input);
        let mode = self.mode(funnel_tr, &reg);
        let plain;
        let tr = if p.funnel.prescribed_performance && mode != Mode::Recovering {
            funnel_tr
        } else {
            plain = funnel::transform_plain(&bound, &e, &e_dot, &input.xi_d_ddot, lambda_s);
            &plain
        };
        let g_inv = map3(&tr.big_g, |g| T::one() / g);
        p.fls
            .basis_with(&self.derived.grids, &input.xi, &input.xi_dot, &mut self.y_b);

        // Algorithm 1 line 9: adapt over the interval just ended, (35) and (37). The small
        // estimates (ϑ̂_a, ŝ) are updated in copies; ϑ̂_b, the largest part of the state, is
        // read once here and written once, in place, when the step is accepted.
        // ϑ̂_a is updated in place and put back from this copy if the step is rejected (one
        // copy an accepted step, not one in and one out).
        let (fls_old, y_b_sq) = adapt::fls_output(&self.state.est.theta_b_hat, &self.y_b);
        let theta_a_before = self.state.est.theta_a_hat;
        let mut s_hat = self.state.est.s_hat;
        let rank_one = if first || !matches!(mode, Mode::Nominal | Mode::Limited) {
            // ŝ(0) = s(0): the prediction error starts at zero. While frozen, the
            // estimates keep their values and ŝ follows the (clamped) funnel s, so that
            // the composite terms restart from a zero prediction error.
            s_hat = funnel_tr.s;
            None
        } else {
            let sig = (fls_old, y_b_sq);
            Some(Self::adapt(
                &self.params,
                &self.derived,
                &mut self.state,
                &mut s_hat,
                sig,
                dt,
                &g_inv,
                tr,
                &reg,
                mode,
            ))
        };
        let theta_a_hat = &self.state.est.theta_a_hat;
        let fls = match &rank_one {
            Some(b) => b.fls_output(&fls_old, y_b_sq),
            None => fls_old,
        };

        // Algorithm 1 line 8: the control (30)–(32) with the updated estimates.
        let kappa = self.control(theta_a_hat, &s_hat, &fls, &reg, tr, &g_inv, dt, mode, out);
        out.e = e;
        out.rho = bound.rho;
        out.funnel_violated = funnel_tr.violated;
        // Every output and ϑ̂_a⁺ finite, in one branch-free sum; the scan that names the
        // field runs only when it is not.
        let zero = T::zero();
        let sum = theta_a_hat
            .as_slice()
            .iter()
            .fold(non_finite_sum(out), |acc, &x| acc + x * zero);
        if sum != zero {
            self.state.est.theta_a_hat = theta_a_before;
            if let Some(field) = first_non_finite(out) {
                return Err(StepError::Overflow { field });
            }
            return Err(StepError::Overflow { field: "estimates" });
        }
        // The state's other parts are finite by now: ŝ, u and u_a are outputs, κ ∈ (0, 1]
        // and the clock is a sum of checked intervals; every entry of ϑ̂_b⁺ is finite
        // when its bound is below half the largest finite value.
        let b_bound = match &rank_one {
            Some(b) => b.bound(self.theta_b_bound, crate::scalar::sqrt(y_b_sq)),
            None => self.theta_b_bound,
        };
        if b_bound.partial_cmp(&half_max::<T>()) != Some(core::cmp::Ordering::Less) {
            self.state.est.theta_a_hat = theta_a_before;
            return Err(StepError::Overflow { field: "estimates" });
        }

        // Commit: nothing above changed the state but ϑ̂_a, updated in place.
        let state = &mut self.state;
        if let Some(b) = &rank_one {
            b.apply(&mut state.est.theta_b_hat, &self.y_b);
            self.theta_b_bound = if b_bound < half_max::<T>() * c(BOUND_RECOMPUTE) {
                b_bound
            } else {
                adapt::amax(&state.est.theta_b_hat)
            };
        }
        state.est.s_hat = s_hat;
        state.u_prev = out.u;
        state.q_u_a_prev = map3(&out.u_a, |x| x * kappa);
        state.elapsed = elapsed;
        state.steps = state.steps.saturating_add(1);
        Ok(())
    }

    /// Phase 1: every input finite, and the interval in `(0, dt_max]` (not checked on the
    /// first step, where it is not used).
    fn checked_interval(&self, input: &Input<T>, first: bool) -> Result<T, StepError> {
        let vecs = [
            &input.xi,
            &input.xi_dot,
            &input.xi_d,
            &input.xi_d_dot,
            &input.xi_d_ddot,
        ];
        // One branch-free sum of x·0 (NaN iff some input is not finite); the scan that
        // names the field runs only then.
        let zero = T::zero();
        let sum = vecs
            .iter()
            .fold(zero, |acc, v| acc + v[0] * zero + v[1] * zero + v[2] * zero);
        if sum != zero {
            for (v, names) in vecs.iter().zip(INPUT_FIELDS.iter()) {
                for i in 0..3 {
                    if !v[i].is_finite() {
                        return Err(StepError::NonFinite { field: names[i] });
                    }
                }
            }
        }
        if first {
            return Ok(T::zero());
        }
        let dt = input.dt;
        if !dt.is_finite() {
            Err(StepError::NonFinite { field: "dt" })
        } else if dt <= T::zero() {
            Err(StepError::IntervalNotPositive)
        } else if dt > self.params.guard.dt_max {
            Err(StepError::IntervalTooLong)
        } else {
            Ok(dt)
        }
    }

    /// Phase 2: the guard's mode (D8) from the funnel transform (16)–(23).
    #[inline(always)]
    fn mode(&self, funnel_tr: &Transformed<T>, reg: &Regressors<T>) -> Mode {
        let p = &self.params;
        // Near the wall (with `recovery`): adaptation frozen. On or outside it: the plain
        // surface and the sliding-mode term alone (D8).
        let guarded = p.guard.recovery && p.funnel.prescribed_performance;
        if guarded && funnel_tr.violated {
            Mode::Recovering
        } else if guarded
            && (amax3(&funnel_tr.x) >= p.guard.x_freeze || amax3(&self.state.u_prev) >= p.law.u_max)
        {
            Mode::Frozen
        } else if guarded && self.held_at_traction_limit(reg) {
            // The prediction error is only as good as ŝ: after a step of the
            // sliding-mode term alone (the recovery's law, no adaptive share), ŝ was set
            // to that step's surface, so it freezes instead and restarts from there.
            if self.state.q_u_a_prev == Vector3::zeros() {
                Mode::Frozen
            } else {
                Mode::Limited
            }
        } else {
            Mode::Nominal
        }
    }

    /// The held voltage `u_prev` was traction-limited (D10): its rim force at this
    /// sample's wheel speeds reaches `f_max (1 − TRACTION_HELD)` on some wheel. Never with
    /// the limit off.
    #[inline(always)]
    fn held_at_traction_limit(&self, reg: &Regressors<T>) -> bool {
        if !self.derived.traction {
            return false;
        }
        let f = zip3(&self.state.u_prev, &self.params.law.rim_gain, |u, k| u * k);
        let f = zip3(&f, &reg.back_emf, |f, e| f - e);
        amax3(&f) >= self.derived.f_held
    }

    /// Phase 3: `Y_aᵀ(θ)` (23), `H(θ)` (6) and the prior's known part of η (the basis
    /// `Y_b` (25) is written into `self.y_b`).
    #[inline(always)]
    fn regressors(&self, input: &Input<T>) -> Regressors<T> {
        let p = &self.params;
        let angles = WheelAngles::new(input.xi[2]);
        let h = h_from(&angles, p.law.l);
        let need_speed = self.derived.eta_prior || self.derived.traction;
        let rim_speed = if need_speed {
            mul3(&h, &input.xi_dot)
        } else {
            Vector3::zeros()
        };
        let eta_known = if self.derived.eta_prior {
            let damped = zip3(&rim_speed, &p.prior.eta_rim_damping, |v, d| v * d);
            let known = zip3(&tr_mul3(&h, &damped), &p.prior.eta_inv_mass, |f, m| f * m);
            map3(&known, |x| -x)
        } else {
            Vector3::zeros()
        };
        let back_emf = if self.derived.traction {
            zip3(&rim_speed, &p.law.rim_damping, |v, d| v * d)
        } else {
            Vector3::zeros()
        };
        Regressors {
            y_a_t: YaT::new(&angles, p.law.l),
            h,
            eta_known,
            back_emf,
        }
    }

    /// Phase 4: the adaptation (35), (37) over the interval `dt`: ϑ̂_a (in `state`) and ŝ
    /// in place, and the update of ϑ̂_b returned. `fls` is `ϑ̂_bᵀY_b` at the old weights.
    #[allow(clippy::too_many_arguments)]
    fn adapt(
        p: &Params<T, F, NB>,
        derived: &Derived<T>,
        state: &mut State<T, NB>,
        s_hat: &mut Vector3<T>,
        (fls, y_b_sq): (Vector3<T>, T),
        dt: T,
        g_inv: &Vector3<T>,
        tr: &Transformed<T>,
        reg: &Regressors<T>,
        mode: Mode,
    ) -> RankOne<T> {
        let gains = AdaptGains {
            tracking: mode != Mode::Limited,
            gamma_1: p.adapt.gamma_1,
            gamma_2: p.adapt.gamma_2,
            sigma_1: p.adapt.sigma_1,
            beta: p.adapt.beta,
            centre: derived.leak_to_prior.then_some(&p.prior.theta_a_prior),
            bounds: derived
                .project
                .then_some((&p.prior.theta_a_min, &p.prior.theta_a_max)),
        };
        // The known part of η enters the serial-parallel model (35) as ψ does.
        let psi = if derived.eta_prior {
            zip3(&tr.psi, &reg.eta_known, |a, b| a + b)
        } else {
            tr.psi
        };
        let sig = Signals {
            dt,
            g_inv: *g_inv,
            s: tr.s,
            psi,
            y_a_t: reg.y_a_t,
            fls,
            y_b_sq,
            u: state.u_prev,
            q_u_a: state.q_u_a_prev,
        };
        adapt::update(
            p.adapt.realisation,
            &gains,
            &mut state.est.theta_a_hat,
            s_hat,
            &sig,
        )
    }

    /// Phase 5: the control (30)–(32) with the updated estimates (`fls` is the FLS output
    /// `ϑ̂_bᵀY_b` at the updated weights), then the traction limit (D10) and the voltage
    /// limit, written into `out`, and the product κλ of their scales. `e`, `rho` and
    /// `funnel_violated` are filled in by the caller.
    #[allow(clippy::too_many_arguments)]
    fn control(
        &self,
        theta_a_hat: &SMatrix<T, 6, 3>,
        s_hat: &Vector3<T>,
        fls: &Vector3<T>,
        reg: &Regressors<T>,
        tr: &Transformed<T>,
        g_inv: &Vector3<T>,
        dt: T,
        mode: Mode,
        out: &mut Output<T>,
    ) -> T {
        let p = &self.params;
        let b_hat = reg.y_a_t.mul_mat(theta_a_hat);
        let det = b_hat.determinant();
        let (q, q_over_det) = if mode == Mode::Recovering {
            (T::zero(), T::zero())
        } else if p.law.smooth_switch {
            law::switch(det, p.law.w)
        } else {
            (T::one(), T::one() / det)
        };
        // η̂, η̂ + ψ and v = k_s G s + η̂ + ψ axis by axis (one loop, not one per vector
        // operation).
        let (mut eta_hat, mut eta_psi, mut v) = (*fls, *fls, *fls);
        for i in 0..3 {
            if self.derived.eta_prior {
                eta_hat[i] = fls[i] + reg.eta_known[i];
            }
            eta_psi[i] = eta_hat[i] + tr.psi[i];
            v[i] = tr.big_g[i] * tr.s[i] * p.law.k_s + eta_psi[i];
        }
        let u_a = law::adaptive_share(&b_hat, &v, q_over_det);
        let cap = law::sampled_gain_cap(dt, p.law.b_max, g_inv);
        let (u_s, gain_capped) = law::sliding_term(
            &reg.h,
            g_inv,
            &tr.s,
            &eta_psi,
            p.law.k_s,
            p.law.g_o,
            p.law.boundary_layer,
            cap,
        );
        let one_q = T::one() - q;
        let u_s = map3(&u_s, |x| x * one_q);
        let u_sum = zip3(&u_a, &u_s, |a, s| a + s);
        let (u_f, lambda, traction_limited) = if self.derived.traction {
            law::traction_limit(&u_sum, &p.law.rim_gain, &reg.back_emf, p.law.f_max)
        } else {
            (u_sum, T::one(), false)
        };
        let (u, kappa, saturated) = law::saturate(&u_f, p.law.u_max);
        *out = Output {
            u,
            u_a,
            u_s,
            switch: q,
            s: tr.s,
            eps: tr.eps,
            e: Vector3::zeros(),
            rho: Vector3::zeros(),
            det,
            s_hat: *s_hat,
            eta_hat,
            dt,
            saturated,
            traction_limited,
            force_scale: lambda,
            funnel_violated: false,
            gain_capped,
        };
        kappa * lambda
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::PaperCase;
    use crate::PaperParams;

    /// A run of accepted steps, some with a rough measurement: after each, the carried
    /// bound covers max |ϑ̂_b| (an accepted step is finite because of it), and it stays
    /// below the recomputation threshold (a normal run never takes the slow path).
    #[test]
    fn carried_bound_covers_the_fls_weights() {
        let model = crate::RobotModel::paper();
        for p in [
            PaperParams::<f64>::paper(PaperCase::Case1),
            PaperParams::<f64>::recommended(PaperCase::Case2, &model).unwrap(),
        ] {
            let mut c = Controller::new(p).unwrap();
            let mut rng = crate::rng::SplitMix64::new(5);
            let mut adapted = 0;
            for k in 0..20_000 {
                let t = k as f64 * 1e-3;
                let (s, co) = (t * 0.4).sin_cos();
                let xi_d = Vector3::new(co, s, 0.0);
                let noise = if k % 100 == 0 { 0.02 } else { 1e-4 };
                let input = Input {
                    dt: 1e-3,
                    xi: xi_d + Vector3::from_fn(|_, _| rng.uniform(-noise, noise)),
                    xi_dot: Vector3::new(-0.4 * s, 0.4 * co, 0.0)
                        + Vector3::from_fn(|_, _| rng.uniform(-noise, noise)),
                    xi_d,
                    xi_d_dot: Vector3::new(-0.4 * s, 0.4 * co, 0.0),
                    xi_d_ddot: Vector3::new(-0.16 * co, -0.16 * s, 0.0),
                };
                let before = c.state.est.theta_b_hat;
                c.step(&input).unwrap();
                adapted += usize::from(c.state.est.theta_b_hat != before);
                let exact = adapt::amax(&c.state.est.theta_b_hat);
                assert!(
                    exact <= c.theta_b_bound,
                    "step {k}: {exact} > {}",
                    c.theta_b_bound
                );
                assert!(c.theta_b_bound < half_max::<f64>() * BOUND_RECOMPUTE);
            }
            // Measured: 19 998 and 5 313 of 20 000 steps adapt (the recommended preset
            // freezes while the rough samples saturate u).
            assert!(adapted > 4_000, "only {adapted} adapting steps");
        }
    }

    /// A restored state whose FLS weights are near the largest finite value: a step whose
    /// update the bound cannot show to be finite is rejected, with the state unchanged;
    /// with weights large enough to pass the recomputation threshold but far from
    /// overflow, the step is accepted and the bound is the exact maximum again.
    #[test]
    fn an_update_not_shown_finite_is_rejected() {
        let mut c = Controller::new(PaperParams::<f64>::paper(PaperCase::Case1)).unwrap();
        let input = |dt: f64, v: f64| Input {
            dt,
            xi: Vector3::new(0.01, 0.0, 0.0),
            xi_dot: Vector3::new(v, 0.0, 0.0),
            xi_d: Vector3::zeros(),
            xi_d_dot: Vector3::zeros(),
            xi_d_ddot: Vector3::zeros(),
        };
        c.step(&input(0.0, 0.0)).unwrap();
        let mut s = c.snapshot();
        s.elapsed = 100.0;
        // A weight at 0.6 · MAX where the basis is ~0: the FLS output stays finite.
        let far = 44; // the rule of the largest pose and velocity terms of the third axis
        s.est.theta_b_hat[(far, 0)] = 0.6 * f64::MAX;
        // No step produces such a weight, so `restore` refuses it (`check_state`); the
        // state is set directly to exercise the step's own guard.
        assert_eq!(c.restore(s).map_err(|e| e.field), Err("state.theta_b_hat"));
        c.state = s;
        c.theta_b_bound = adapt::amax(&c.state.est.theta_b_hat);
        assert_eq!(c.theta_b_bound, 0.6 * f64::MAX);
        // A step that adapts: the bound's sum exceeds half the largest value.
        let before = c.snapshot();
        let r = c.step(&input(1e-3, 0.0));
        assert_eq!(r, Err(StepError::Overflow { field: "estimates" }));
        assert_eq!(c.snapshot(), before);

        let mut s = before;
        s.est.theta_b_hat[(far, 0)] = 1e-3 * f64::MAX;
        c.restore(s).unwrap();
        c.step(&input(1e-3, 0.0)).unwrap();
        assert_ne!(
            c.snapshot().est.theta_b_hat,
            s.est.theta_b_hat,
            "the step adapted"
        );
        assert_eq!(c.theta_b_bound, adapt::amax(&c.state.est.theta_b_hat));
    }
}
