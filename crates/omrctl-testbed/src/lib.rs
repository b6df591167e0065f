//! The Rust test bed of omrctl: one plant of eq (11), the paper's reference, a closed-loop
//! driver and a trace recorder. The core's tests, the benches, the soak and the firmware's
//! host tool all use these, so the plant and the loop are written once on the Rust side
//! (the Python side has its own, `omrctl.world.plant` and `omrctl.loop`).
//!
//! Everything here is `f64` and uses `std`; the controller under test may be `f32` or `f64`.
#![allow(clippy::type_complexity)]

use nalgebra::{Matrix3, Vector3};
use omrctl_core::kinematics::h_matrix;
use omrctl_core::{Controller, FuzzyBasis, Input, Output, Params, Real, RobotModel, State};

/// The unknown nonlinearity `h(ζ, ζ̇)` of (11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Unknown {
    /// `h = 0`: the nominal model.
    None,
    /// Section 4's `h`, times a factor (1 is the paper's).
    Paper(f64),
}

/// Section 4's unknown nonlinearity `h(ζ, ζ̇)`.
pub fn h_paper(z: &Vector3<f64>, zd: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        z[1] * z[2] * (z[0] + zd[0] + zd[1] * z[2]).cos(),
        (z[0] + 2.0).sin() * z[1] + z[2] * (z[1] + zd[0]).cos() + zd[1] * z[2],
        z[0] * zd[1] * z[2] / (2.0 + (z[0] * zd[1] + z[2] + 2.0).sin()),
    )
}

/// The plant (11): `M ξ̈ = r⁻¹ Hᵀ I_a u + h(ξ, ξ̇) − r⁻² Hᵀ I_b H ξ̇ + d`, integrated by
/// classical RK4 with steps of at most `max_step` under a zero-order hold on `u` and `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant {
    /// The robot.
    pub model: RobotModel<f64>,
    /// Its unknown nonlinearity.
    pub h: Unknown,
    /// Longest RK4 step (s). Default 1 ms.
    pub max_step: f64,
}

impl Default for Plant {
    /// Section 4's robot with Section 4's `h`.
    fn default() -> Self {
        Plant {
            model: RobotModel::paper(),
            h: Unknown::Paper(1.0),
            max_step: 1e-3,
        }
    }
}

impl Plant {
    /// A robot 20–30 % off Section 4's model, with ten times the paper's h: m × 1.25,
    /// J × 0.8, a × (0.8, 1.2, 1.1), b × (1.3, 0.7, 1.2). What the recommended preset's
    /// tests and `docs/derivation.md` §9 run against a controller given the paper's model.
    pub fn off_model() -> Self {
        let m = RobotModel::<f64>::paper();
        Plant {
            model: RobotModel {
                m: m.m * 1.25,
                j: m.j * 0.8,
                a: m.a.component_mul(&Vector3::new(0.8, 1.2, 1.1)),
                b: m.b.component_mul(&Vector3::new(1.3, 0.7, 1.2)),
                ..m
            },
            h: Unknown::Paper(10.0),
            max_step: 1e-3,
        }
    }

    /// `ξ̈` from eq (11) with an external world-frame force/torque `d`.
    pub fn accel(
        &self,
        xi: &Vector3<f64>,
        xi_dot: &Vector3<f64>,
        u: &Vector3<f64>,
        d: &Vector3<f64>,
    ) -> Vector3<f64> {
        let m = &self.model;
        let h = h_matrix(xi[2], m.l);
        let ia = Matrix3::from_diagonal(&m.a);
        let ib = Matrix3::from_diagonal(&m.b);
        let unknown = match self.h {
            Unknown::None => Vector3::zeros(),
            Unknown::Paper(k) => h_paper(xi, xi_dot) * k,
        };
        let f = d + h.transpose() * ia * u / m.r + unknown
            - h.transpose() * ib * h * xi_dot / (m.r * m.r);
        f.component_mul(&m.inv_mass())
    }

    /// The true unknown dynamics (24) at a state, `η = M⁻¹(h − r⁻² Hᵀ I_b H ξ̇)`: what the
    /// controller's `eta_hat` estimates.
    pub fn eta(&self, xi: &Vector3<f64>, xi_dot: &Vector3<f64>) -> Vector3<f64> {
        self.accel(xi, xi_dot, &Vector3::zeros(), &Vector3::zeros())
    }

    /// Advances `(ξ, ξ̇)` by `dt` with `u` and `d` held.
    pub fn advance(
        &self,
        xi: &mut Vector3<f64>,
        xd: &mut Vector3<f64>,
        u: &Vector3<f64>,
        d: &Vector3<f64>,
        dt: f64,
    ) {
        let n = (dt / self.max_step).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let (x0, v0) = (*xi, *xd);
            let k1x = v0;
            let k1v = self.accel(&x0, &v0, u, d);
            let k2x = v0 + k1v * (h / 2.0);
            let k2v = self.accel(&(x0 + k1x * (h / 2.0)), &k2x, u, d);
            let k3x = v0 + k2v * (h / 2.0);
            let k3v = self.accel(&(x0 + k2x * (h / 2.0)), &k3x, u, d);
            let k4x = v0 + k3v * h;
            let k4v = self.accel(&(x0 + k3x * h), &k4x, u, d);
            *xi = x0 + (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
            *xd = v0 + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
    }
}

/// A reference: pose, velocity and acceleration at time `t`.
pub type Reference = fn(f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>);

/// The paper's circle `ζ_d = 0.5 [cos 0.4t, sin 0.4t, 0]` and its two derivatives.
pub fn circle(t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (s, c) = (0.4 * t).sin_cos();
    (
        Vector3::new(0.5 * c, 0.5 * s, 0.0),
        Vector3::new(-0.2 * s, 0.2 * c, 0.0),
        Vector3::new(-0.08 * c, -0.08 * s, 0.0),
    )
}

/// The paper's start pose `ξ(0) = [0.1, 0.1, 0.1]`, strictly inside the funnel
/// (`docs/derivation.md` §8; errata item 8).
pub const PAPER_XI0: [f64; 3] = [0.1, 0.1, 0.1];

/// `f64` to the controller's scalar.
pub fn to_t<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(|x| nalgebra::convert::<f64, T>(x))
}

/// The controller's scalar to `f64` (exact for f32 and f64).
pub fn to_f64<T: Real>(x: T) -> f64 {
    nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN)
}

/// The controller's input for a sample at time `t` taken `dt` after the previous one.
pub fn input<T: Real>(
    dt: f64,
    xi: &Vector3<f64>,
    xi_dot: &Vector3<f64>,
    reference: &(Vector3<f64>, Vector3<f64>, Vector3<f64>),
) -> Input<T> {
    Input {
        dt: nalgebra::convert(dt),
        xi: to_t(xi),
        xi_dot: to_t(xi_dot),
        xi_d: to_t(&reference.0),
        xi_d_dot: to_t(&reference.1),
        xi_d_ddot: to_t(&reference.2),
    }
}

/// What a closed-loop run measured.
#[derive(Clone, Debug)]
pub struct Run {
    /// Control steps taken.
    pub steps: usize,
    /// max over samples and axes of `|e_i| / ρ_i`.
    pub max_ratio: f64,
    /// max `|e_i|` over the last 5 s.
    pub tail_max_e: f64,
    /// max `|u_i|`.
    pub max_u: f64,
    /// Share of samples with ϱ > 0.5.
    pub switch_share: f64,
    /// Share of samples where the voltage limit acted.
    pub saturated_share: f64,
    /// Every voltage and plant state finite, and no step rejected.
    pub all_finite: bool,
    /// Samples flagged on or outside the funnel wall.
    pub funnel_flags: usize,
    /// Rejected steps.
    pub errors: usize,
    /// `det(Y_aᵀ ϑ̂_a)` of the last step.
    pub final_det: f64,
    /// The smallest `ρ_∞` of the parameters.
    pub min_rho_inf: f64,
    /// ∫ |e_i| dt summed over the axes, by the trapezoidal rule over the samples, as
    /// `omrctl.loop.metrics` integrates it ([`Integrals`]).
    pub iae: f64,
    /// ∫ |u|² dt, the control energy (V² s), by the left Riemann sum over the samples
    /// (each held voltage over the interval after it), as `omrctl.loop.metrics`.
    pub energy: f64,
}

/// The integrals of a sampled run, with the conventions of `omrctl.loop.metrics`: sample k at
/// `t_k`, `dt_k = t_k − t_{k−1}` the interval before it. The error is integrated by the
/// trapezoidal rule, the held voltage by the left Riemann sum; each sum runs in sample
/// order with the same operations as the Python accumulator, so equal samples give equal
/// bits in both languages.
#[derive(Clone, Copy, Debug, Default)]
pub struct Integrals {
    /// `|e|` and `u` of the previous sample.
    prev: Option<(Vector3<f64>, Vector3<f64>)>,
    /// ∫ Σ_i |e_i| dt.
    pub iae: f64,
    /// ∫ |u|² dt.
    pub energy: f64,
}

impl Integrals {
    /// Adds sample k: its error `e`, its voltage `u`, and `dt_k` (ignored for the first).
    pub fn add(&mut self, e: &Vector3<f64>, u: &Vector3<f64>, dt: f64) {
        let abs_e = e.abs();
        if let Some((pe, pu)) = self.prev {
            let trap = abs_e + pe;
            self.iae += (trap[0] + trap[1] + trap[2]) * (0.5 * dt);
            self.energy += (pu[0] * pu[0] + pu[1] * pu[1] + pu[2] * pu[2]) * dt;
        }
        self.prev = Some((abs_e, *u));
    }
}

/// One accepted step as the loop saw it: the time, the true plant state and the output.
pub struct Sample<'a, T> {
    /// Time of the sample (s).
    pub t: f64,
    /// The plant's pose.
    pub xi: Vector3<f64>,
    /// The plant's velocity.
    pub xi_dot: Vector3<f64>,
    /// The controller's output.
    pub out: &'a Output<T>,
}

/// A closed-loop experiment: the plant, the reference, the start and the disturbances.
#[derive(Clone, Copy)]
pub struct Scenario {
    /// The plant.
    pub plant: Plant,
    /// The reference.
    pub reference: Reference,
    /// `ξ(0)`; `ξ̇(0) = 0`.
    pub xi0: Vector3<f64>,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Each interval is drawn from `(1 ± jitter)/rate_hz` (0: none).
    pub jitter: f64,
    /// Seed of the jitter.
    pub seed: u64,
    /// External force `d(t)` on the plant.
    pub force: fn(f64) -> Vector3<f64>,
}

fn no_force(_: f64) -> Vector3<f64> {
    Vector3::zeros()
}

impl Scenario {
    /// The paper's Section 4 run: its plant, the circle, `ξ(0) = [0.1, 0.1, 0.1]`.
    pub fn paper(rate_hz: f64, duration: f64) -> Self {
        Scenario {
            plant: Plant::default(),
            reference: circle,
            xi0: Vector3::from(PAPER_XI0),
            rate_hz,
            duration,
            jitter: 0.0,
            seed: 0,
            force: no_force,
        }
    }

    /// Runs the loop with `params`; `each` sees every accepted step.
    pub fn run_with<T: Real, F: FuzzyBasis<T, NB>, const NB: usize>(
        &self,
        params: Params<T, F, NB>,
        mut each: impl FnMut(&Sample<'_, T>),
    ) -> Run {
        let mut rng = omrctl_core::SplitMix64::new(self.seed);
        let min_rho_inf = params
            .funnel
            .rho_inf
            .iter()
            .map(|x| to_f64(*x))
            .fold(f64::INFINITY, f64::min);
        let mut ctrl = Controller::new(params).expect("valid params");
        let (mut xi, mut xd) = (self.xi0, Vector3::zeros());
        let period = 1.0 / self.rate_hz;
        let n = (self.duration * self.rate_hz).round() as usize;
        let mut run = Run {
            steps: n,
            max_ratio: 0.0,
            tail_max_e: 0.0,
            max_u: 0.0,
            switch_share: 0.0,
            saturated_share: 0.0,
            all_finite: true,
            funnel_flags: 0,
            errors: 0,
            final_det: 0.0,
            min_rho_inf,
            iae: 0.0,
            energy: 0.0,
        };
        let mut integrals = Integrals::default();
        let (mut t, mut dt) = (0.0, 0.0);
        for _ in 0..n {
            let r = (self.reference)(t);
            let u = match ctrl.step(&input::<T>(dt, &xi, &xd, &r)) {
                Ok(out) => {
                    let u = out.u.map(to_f64);
                    for i in 0..3 {
                        let e = (xi[i] - r.0[i]).abs();
                        run.max_ratio = run.max_ratio.max(e / to_f64(out.rho[i]));
                        if t >= self.duration - 5.0 {
                            run.tail_max_e = run.tail_max_e.max(e);
                        }
                    }
                    run.max_u = run.max_u.max(u.amax());
                    run.switch_share += (to_f64(out.switch) > 0.5) as u8 as f64 / n as f64;
                    run.saturated_share += out.saturated as u8 as f64 / n as f64;
                    run.funnel_flags += out.funnel_violated as usize;
                    run.final_det = to_f64(out.det);
                    run.all_finite &= u.iter().all(|x| x.is_finite());
                    each(&Sample {
                        t,
                        xi,
                        xi_dot: xd,
                        out: &out,
                    });
                    u
                }
                Err(_) => {
                    run.errors += 1;
                    run.all_finite = false;
                    ctrl.last_u().map(to_f64)
                }
            };
            integrals.add(&(xi - r.0), &u, dt);
            dt = period * (1.0 + self.jitter * rng.uniform(-1.0, 1.0));
            self.plant
                .advance(&mut xi, &mut xd, &u, &(self.force)(t), dt);
            t += dt;
            if !xi.iter().chain(xd.iter()).all(|x| x.is_finite()) {
                run.all_finite = false;
                break;
            }
        }
        run.iae = integrals.iae;
        run.energy = integrals.energy;
        run
    }

    /// Runs the loop with `params`.
    pub fn run<T: Real, F: FuzzyBasis<T, NB>, const NB: usize>(
        &self,
        params: Params<T, F, NB>,
    ) -> Run {
        self.run_with(params, |_| {})
    }
}

/// How a recorded stretch of the loop looked (to check it is a steady state).
#[derive(Clone, Copy, Debug, Default)]
pub struct TraceStats {
    /// max over the recording of `|e_i| / ρ_i`.
    pub max_ratio: f64,
    /// max `|e_i|` (m, m, rad) over the recording.
    pub max_e: f64,
    /// Mean smooth switch ϱ.
    pub mean_switch: f64,
    /// Mean `det(Y_aᵀ ϑ̂_a)`.
    pub mean_det: f64,
    /// Share of steps where the voltage limit acted.
    pub saturated_share: f64,
    /// Steps flagged outside the funnel.
    pub funnel_flags: usize,
}

/// A recorded closed-loop input sequence and the controller state it starts from.
pub struct Trace<T, const NB: usize> {
    /// The controller state just before `inputs[0]`.
    pub start: State<T, NB>,
    /// Consecutive inputs, `dt` = the sampling period.
    pub inputs: Vec<Input<T>>,
    /// The outputs the controller gave for them.
    pub outputs: Vec<Output<T>>,
    /// What the recorded stretch looked like.
    pub stats: TraceStats,
}

/// Runs the paper's loop (Section 4 plant, the circle, `ξ(0) = [0.1, 0.1, 0.1]`,
/// `ξ̇(0) = 0`) at `rate_hz` for `warm_s` seconds, then records the next `n` inputs and
/// outputs. Panics if any step is rejected.
pub fn record<T: Real, F: FuzzyBasis<T, NB>, const NB: usize>(
    ctrl: &mut Controller<T, F, NB>,
    rate_hz: f64,
    warm_s: f64,
    n: usize,
) -> Trace<T, NB> {
    ctrl.reset();
    let plant = Plant::default();
    let (mut xi, mut xd) = (Vector3::from(PAPER_XI0), Vector3::zeros());
    let period = 1.0 / rate_hz;
    let warm = (warm_s * rate_hz).round() as usize;
    let mut inputs = Vec::with_capacity(n);
    let mut outputs = Vec::with_capacity(n);
    let mut start = ctrl.snapshot();
    let mut st = TraceStats::default();
    for k in 0..warm + n {
        let t = k as f64 * period;
        let inp = input::<T>(period, &xi, &xd, &circle(t));
        if k == warm {
            start = ctrl.snapshot();
        }
        let out = ctrl.step(&inp).expect("closed-loop step rejected");
        if k >= warm {
            inputs.push(inp);
            outputs.push(out);
            for i in 0..3 {
                let e = to_f64(out.e[i]).abs();
                st.max_e = st.max_e.max(e);
                st.max_ratio = st.max_ratio.max(e / to_f64(out.rho[i]));
            }
            st.mean_switch += to_f64(out.switch) / n as f64;
            st.mean_det += to_f64(out.det) / n as f64;
            st.saturated_share += out.saturated as u8 as f64 / n as f64;
            st.funnel_flags += out.funnel_violated as usize;
        }
        let u = out.u.map(to_f64);
        plant.advance(&mut xi, &mut xd, &u, &Vector3::zeros(), period);
    }
    Trace {
        start,
        inputs,
        outputs,
        stats: st,
    }
}
