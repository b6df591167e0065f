//! Shared by the criterion benches (`benches/step.rs`) and the instruction-count binary
//! (`src/bin/step_icount.rs`): a closed-loop recorder that produces the steady-state
//! input sequence a controller really sees, and a replayer that feeds it back.
//!
//! The benchmarked step must see realistic data: the branches (funnel clamp, boundary
//! layer, gain cap, voltage limit) and the libm argument ranges depend on it. So the
//! inputs are recorded from the closed loop (Section 4's plant, eq 11, RK4 under a
//! zero-order hold) tracking the paper's circle at 1 kHz, after a warm-up that lets the
//! funnel settle. The controller state at the start of the recording is kept, so a replay
//! from it reproduces the recorded loop bit for bit, and it can be restarted
//! ([`Replay::step`] does so when it reaches the end) without `t` ever going backwards.

use nalgebra::{Matrix3, SMatrix, Vector3};
use omrctl_core::kinematics::h_matrix;
use omrctl_core::{
    Controller, FullGridFls, FuzzyBasis, Input, Output, PaperCase, PaperParams, Params, Real,
    State, PAPER_SEED,
};

/// Sampling interval of the recorded loop (s): 1 kHz.
pub const DT: f64 = 1e-3;

/// Section 4's robot, eq (11): `M ξ̈ = r⁻¹ Hᵀ I_a u + h(ζ, ζ̇) − r⁻² Hᵀ I_b H ξ̇`.
#[derive(Clone, Copy, Debug)]
pub struct Plant {
    /// Mass (kg).
    pub m: f64,
    /// Inertia (kg m²).
    pub j: f64,
    /// Wheel radius (m).
    pub r: f64,
    /// Wheel distance from the centre (m).
    pub l: f64,
    /// Motor input gains `I_a`.
    pub a: [f64; 3],
    /// Motor damping `I_b`.
    pub b: [f64; 3],
}

impl Default for Plant {
    fn default() -> Self {
        Plant {
            m: 10.0,
            j: 0.5,
            r: 0.05,
            l: 0.4,
            a: [0.2, 0.3, 0.4],
            b: [0.01, 0.015, 0.02],
        }
    }
}

/// Section 4's unknown nonlinearity `h(ζ, ζ̇)`.
fn h_paper(z: &Vector3<f64>, zd: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        z[1] * z[2] * (z[0] + zd[0] + zd[1] * z[2]).cos(),
        (z[0] + 2.0).sin() * z[1] + z[2] * (z[1] + zd[0]).cos() + zd[1] * z[2],
        z[0] * zd[1] * z[2] / (2.0 + (z[0] * zd[1] + z[2] + 2.0).sin()),
    )
}

impl Plant {
    fn accel(&self, xi: &Vector3<f64>, xi_dot: &Vector3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
        let h = h_matrix(xi[2], self.l);
        let ia = Matrix3::from_diagonal(&Vector3::from(self.a));
        let ib = Matrix3::from_diagonal(&Vector3::from(self.b));
        let f = h.transpose() * ia * u / self.r + h_paper(xi, xi_dot)
            - h.transpose() * ib * h * xi_dot / (self.r * self.r);
        Vector3::new(f[0] / self.m, f[1] / self.m, f[2] / self.j)
    }

    /// Advances `(ξ, ξ̇)` by `dt` with `u` held (one RK4 step).
    pub fn advance(&self, xi: &mut Vector3<f64>, xd: &mut Vector3<f64>, u: &Vector3<f64>, dt: f64) {
        let (x0, v0) = (*xi, *xd);
        let h = dt;
        let k1v = self.accel(&x0, &v0, u);
        let k2x = v0 + k1v * (h / 2.0);
        let k2v = self.accel(&(x0 + v0 * (h / 2.0)), &k2x, u);
        let k3x = v0 + k2v * (h / 2.0);
        let k3v = self.accel(&(x0 + k2x * (h / 2.0)), &k3x, u);
        let k4x = v0 + k3v * h;
        let k4v = self.accel(&(x0 + k3x * h), &k4x, u);
        *xi = x0 + (v0 + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
        *xd = v0 + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    }
}

/// The paper's circle `ζ_d = 0.5 [cos 0.4t, sin 0.4t, 0]` and its two derivatives.
pub fn circle(t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (s, c) = (0.4 * t).sin_cos();
    (
        Vector3::new(0.5 * c, 0.5 * s, 0.0),
        Vector3::new(-0.2 * s, 0.2 * c, 0.0),
        Vector3::new(-0.08 * c, -0.08 * s, 0.0),
    )
}

/// The full six-input grid FLS of ERRATA item 9 (b): 3375 rules.
pub type FullGridParams = Params<f64, FullGridFls<f64, 5, 3>, 3375>;

/// The 135-rule scaling point: the per-axis reading (a) with 9 pose and 5 velocity
/// memberships spread evenly over Section 4's region (47) (pose ±0.6, velocity ±0.5),
/// widths 1.5× their spacing as in (48).
pub fn per_axis_135_params() -> Params<f64, omrctl_core::PerAxisFls<f64, 9, 5>, 135> {
    use omrctl_core::{MembershipSet, PerAxisFls};
    let fls = PerAxisFls {
        position: MembershipSet::<f64, 9>::uniform(-0.6, 0.15, 0.225),
        velocity: MembershipSet::<f64, 5>::uniform(-0.5, 0.25, 0.375),
    };
    PaperParams::<f64>::paper(PaperCase::Case1)
        .with_fls(fls, nalgebra::SMatrix::zeros())
        .with_random_estimates(omrctl_core::PAPER_SEED, 0.0, 0.2)
}

/// Section 4 (Case 1) with the full 3375-rule grid instead of the per-axis FLS, initial
/// estimates drawn from `U[0, 0.2)` with the paper's seed as for the default controller.
pub fn full_grid_params() -> FullGridParams {
    PaperParams::<f64>::paper(PaperCase::Case1)
        .with_fls(FullGridFls::paper(), SMatrix::zeros())
        .with_random_estimates(PAPER_SEED, 0.0, 0.2)
}

/// How the recorded stretch of the loop looked (to check it is a steady state).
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
    /// Consecutive inputs, `t` increasing by [`DT`].
    pub inputs: Vec<Input<T>>,
    /// What the recorded stretch looked like.
    pub stats: TraceStats,
}

fn to_t<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(|x| nalgebra::convert::<f64, T>(x))
}

fn to_f64<T: Real>(x: T) -> f64 {
    nalgebra::try_convert::<T, f64>(x).expect("finite scalar")
}

/// Runs the closed loop from `ξ(0) = [0.1, 0.1, 0.1]`, `ξ̇(0) = 0` at 1 kHz for `warm_s`
/// seconds, then records the next `n` inputs. Panics if any step is rejected.
pub fn record<T: Real, F: FuzzyBasis<T, NB>, const NB: usize>(
    ctrl: &mut Controller<T, F, NB>,
    warm_s: f64,
    n: usize,
) -> Trace<T, NB> {
    ctrl.reset();
    let plant = Plant::default();
    let (mut xi, mut xd) = (Vector3::new(0.1, 0.1, 0.1), Vector3::zeros());
    let warm = (warm_s / DT).round() as usize;
    let mut inputs = Vec::with_capacity(n);
    let mut start = ctrl.snapshot();
    let mut st = TraceStats::default();
    for k in 0..warm + n {
        let t = k as f64 * DT;
        let (r, rd, rdd) = circle(t);
        let inp = Input {
            t: nalgebra::convert(t),
            xi: to_t(&xi),
            xi_dot: to_t(&xd),
            xi_d: to_t(&r),
            xi_d_dot: to_t(&rd),
            xi_d_ddot: to_t(&rdd),
        };
        if k == warm {
            start = ctrl.snapshot();
        }
        let out = ctrl.step(&inp).expect("closed-loop step rejected");
        if k >= warm {
            inputs.push(inp);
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
        plant.advance(&mut xi, &mut xd, &u, DT);
    }
    Trace {
        start,
        inputs,
        stats: st,
    }
}

/// A boxed controller replaying a [`Trace`] in a cycle.
pub struct Replay<T, F, const NB: usize> {
    /// The controller (boxed: the 3375-rule one is ~160 KB).
    pub ctrl: Box<Controller<T, F, NB>>,
    /// The recorded loop.
    pub trace: Trace<T, NB>,
    next: usize,
}

impl<T: Real, F: FuzzyBasis<T, NB>, const NB: usize> Replay<T, F, NB> {
    /// Builds the controller from `params`, records `n` steps after `warm_s` seconds of
    /// closed loop, and rewinds to the start of the recording.
    pub fn new(params: Params<T, F, NB>, warm_s: f64, n: usize) -> Self {
        let mut ctrl = Box::new(Controller::new(params).expect("valid parameters"));
        let trace = record(&mut ctrl, warm_s, n);
        ctrl.restore(trace.start).expect("finite state");
        Replay {
            ctrl,
            trace,
            next: 0,
        }
    }

    /// The next recorded step; at the end of the recording, rewinds the controller state
    /// to its start first (once every `n` steps).
    #[inline]
    pub fn step(&mut self) -> Output<T> {
        if self.next == self.trace.inputs.len() {
            self.rewind();
        }
        let out = self.ctrl.step(&self.trace.inputs[self.next]);
        self.next += 1;
        out.expect("replayed step rejected")
    }

    /// Back to the start of the recording.
    pub fn rewind(&mut self) {
        self.ctrl.restore(self.trace.start).expect("finite state");
        self.next = 0;
    }
}

/// Runs `inputs` through `ctrl` in order and returns the sum of the voltages (so nothing is
/// optimised away). Never inlined: `valgrind --tool=callgrind --toggle-collect=*step_many*`
/// counts exactly the instructions executed in here, i.e. the steps.
#[inline(never)]
pub fn step_many<T: Real, F: FuzzyBasis<T, NB>, const NB: usize>(
    ctrl: &mut Controller<T, F, NB>,
    inputs: &[Input<T>],
) -> T {
    let mut acc = T::zero();
    for inp in inputs {
        match ctrl.step(core::hint::black_box(inp)) {
            Ok(out) => acc += out.u[0] + out.u[1] + out.u[2],
            Err(_) => return T::zero() / T::zero(),
        }
    }
    acc
}
