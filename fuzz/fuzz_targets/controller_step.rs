//! Fuzz target: `Controller::step` (and `restore`/`reset`) driven by a byte-decoded
//! sequence of operations, on the paper's controller in `f32` and `f64`, both paper cases,
//! both `Realisation`s and a few parameter variants.
//!
//! Layout of the input (every read past the end yields zero bytes, so any input decodes):
//!
//! ```text
//! byte 0      controller: bit0 f32, bit1 Case2, bit2 ForwardEuler, bit3 boundary_layer = 0,
//!             bit4 b_max = +inf, bit5 u_max variant, bit6 gamma_2 = 0, bit7 random ϑ̂(0)
//! then        the variant's extra bytes, then operations until the input is used up:
//!   op % 8 = 0..=3  step with a decoded Input
//!            4      restore from a decoded snapshot (base + field edits)
//!            5      reset
//!            6      closed-loop burst: up to 64 steps against a crude plant
//!            7      determinism: step, restore the snapshot, step again, compare bits
//! ```
//!
//! Scalars mix plausible scaled values (most tags) with raw bit patterns, a table of
//! special values (NaN, ±inf, MAX, subnormals, …), huge and tiny magnitudes. Times can go
//! forward, stay, go backwards, advance by one ulp or jump.
//!
//! Invariants (any violation panics, which libFuzzer reports as a crash):
//! - no panic anywhere in the core;
//! - `Ok(out)`: every field of `out` finite, `|u_i| ≤ u_max`, `switch ∈ [0, 1]`, `ρ > 0`,
//!   `e = ξ − ξ_d`, `dt` the interval, the new state finite with `t_prev = t`;
//! - `Err(e)`: the snapshot is bitwise the one before the call, and the error is the one
//!   the inputs call for (`NonFinite` naming the first non-finite field, else
//!   `TimeNotIncreasing`, else `Overflow`);
//! - `restore` accepts exactly the all-finite states and leaves the state alone otherwise;
//! - `reset` gives the initial state; restoring a snapshot gives a bitwise-equal
//!   continuation.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::{Matrix3, Vector3};
use omrctl_core::kinematics::h_matrix;
use omrctl_core::{
    Controller, Input, Output, PaperCase, PaperController, PaperParams, Real, Realisation,
    State, StepError,
};

/// Upper bound on decoded operations, so one input stays fast.
const MAX_OPS: usize = 256;
/// Length of the paper's basis vector `Y_b`.
const NB: usize = 45;
/// Scalars in a `State` besides `steps`: ϑ̂_a 18, ϑ̂_b 135, ŝ 3, u_prev 3, q_u_a_prev 3,
/// t_prev, t_0.
const STATE_SCALARS: usize = 18 + NB * 3 + 3 + 3 + 3 + 2;

// ---------------------------------------------------------------------------------------
// Bytes
// ---------------------------------------------------------------------------------------

struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }
    fn is_empty(&self) -> bool {
        self.pos >= self.data.len()
    }
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos = self.pos.saturating_add(1);
        b
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn u64(&mut self) -> u64 {
        (self.u32() as u64) | ((self.u32() as u64) << 32)
    }
    /// A value in `[-1, 1)`.
    fn unit(&mut self) -> f64 {
        (self.u16() as i16) as f64 / 32768.0
    }
    /// A value in `(0, 1]`.
    fn unit_pos(&mut self) -> f64 {
        (self.u16() as f64 + 1.0) / 65536.0
    }
}

// ---------------------------------------------------------------------------------------
// Scalars
// ---------------------------------------------------------------------------------------

trait Fuzzable: Real + core::fmt::Debug {
    const SPECIALS: &'static [Self];
    fn raw(b: &mut Bytes) -> Self;
    fn bits(self) -> u64;
    fn of(x: f64) -> Self;
    fn up(self) -> Self;
}

impl Fuzzable for f64 {
    const SPECIALS: &'static [f64] = &[
        0.0,
        -0.0,
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        f64::EPSILON,
        1e300,
        -1e300,
        1.4e154, // squares overflow
        -1.4e154,
        1e-160, // squares underflow
        1.0,
        -1.0,
        0.5,
        0.999,
        core::f64::consts::PI,
        -core::f64::consts::PI,
        9007199254740992.0, // 2^53: t + small rounds away
        1e16,
        1e9,
        -1e9,
    ];
    fn raw(b: &mut Bytes) -> Self {
        f64::from_bits(b.u64())
    }
    fn bits(self) -> u64 {
        self.to_bits()
    }
    fn of(x: f64) -> Self {
        x
    }
    fn up(self) -> Self {
        self.next_up()
    }
}

impl Fuzzable for f32 {
    const SPECIALS: &'static [f32] = &[
        0.0,
        -0.0,
        f32::NAN,
        -f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::MAX,
        f32::MIN,
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        1e-45,
        -1e-45,
        f32::EPSILON,
        1e38,
        -1e38,
        1.9e19, // squares overflow
        -1.9e19,
        1e-20, // squares underflow
        1.0,
        -1.0,
        0.5,
        0.999,
        core::f32::consts::PI,
        -core::f32::consts::PI,
        16777216.0, // 2^24: t + small rounds away
        1e7,
        1e5,
        -1e5,
    ];
    fn raw(b: &mut Bytes) -> Self {
        f32::from_bits(b.u32())
    }
    fn bits(self) -> u64 {
        self.to_bits() as u64
    }
    fn of(x: f64) -> Self {
        x as f32
    }
    fn up(self) -> Self {
        self.next_up()
    }
}

/// One scalar of typical magnitude `scale`: mostly plausible, sometimes pathological.
fn scalar<T: Fuzzable>(b: &mut Bytes, scale: f64) -> T {
    match b.u8() % 16 {
        0..=8 => T::of(b.unit() * scale),
        9 => T::of(b.unit() * scale * 100.0),
        10 | 11 => T::raw(b),
        12 => T::SPECIALS[b.u8() as usize % T::SPECIALS.len()],
        13 => T::of(b.unit() * 10f64.powi((b.u8() % 64) as i32 * 5)),
        14 => T::of(b.unit() * 10f64.powi(-((b.u8() % 64) as i32) * 5)),
        _ => T::zero(),
    }
}

fn vec3<T: Fuzzable>(b: &mut Bytes, scale: f64) -> Vector3<T> {
    Vector3::new(scalar(b, scale), scalar(b, scale), scalar(b, scale))
}

/// A sample time relative to the last accepted one.
fn time<T: Fuzzable>(b: &mut Bytes, t_prev: T) -> T {
    match b.u8() % 16 {
        0..=8 => {
            // Sampling periods from 0.1 ms to 100 ms.
            let period = [1e-4, 1e-3, 1e-2, 1e-1][b.u8() as usize % 4];
            t_prev + T::of(b.unit_pos() * period)
        }
        9 => t_prev,
        10 => t_prev - T::of(b.unit_pos() * [1e-3, 1.0, 1e6][b.u8() as usize % 3]),
        11 => t_prev.up(),
        12 => T::raw(b),
        13 => T::SPECIALS[b.u8() as usize % T::SPECIALS.len()],
        14 => t_prev + T::of(10f64.powi((b.u8() % 64) as i32 * 5)),
        _ => T::of(b.unit() * 100.0),
    }
}

// ---------------------------------------------------------------------------------------
// Controller construction
// ---------------------------------------------------------------------------------------

fn controller<T: Fuzzable>(config: u8, b: &mut Bytes) -> PaperController<T> {
    let case = if config & 2 != 0 {
        PaperCase::Case2
    } else {
        PaperCase::Case1
    };
    let mut p = PaperParams::<T>::paper(case);
    if config & 4 != 0 {
        p.realisation = Realisation::ForwardEuler;
    }
    if config & 8 != 0 {
        p.boundary_layer = T::zero();
    }
    if config & 16 != 0 {
        p.b_max = T::one() / T::zero();
    }
    if config & 32 != 0 {
        let sel = b.u8();
        p.u_max = match sel % 4 {
            0 => T::one() / T::zero(),
            1 => T::of(1e-3),
            2 => T::of(b.unit_pos() * 24.0),
            _ => T::of(0.1 + 0.1 * (sel >> 2) as f64),
        };
    }
    if config & 64 != 0 {
        p.gamma_2 = T::zero();
    }
    if config & 128 != 0 {
        let seed = b.u64();
        let (lo, hi) = [(0.0, 0.2), (-0.2, 0.2), (-1.0, 1.0), (0.0, 0.0)][b.u8() as usize % 4];
        p = p.with_random_estimates(seed, lo, hi);
    }
    Controller::new(p).expect("every variant is a valid parameter set")
}

// ---------------------------------------------------------------------------------------
// Invariants
// ---------------------------------------------------------------------------------------

fn bits3<T: Fuzzable>(v: &Vector3<T>) -> [u64; 3] {
    [v[0].bits(), v[1].bits(), v[2].bits()]
}

fn state_scalars<T: Fuzzable>(s: &State<T, NB>) -> impl Iterator<Item = T> + '_ {
    s.est
        .theta_a_hat
        .iter()
        .chain(s.est.theta_b_hat.iter())
        .chain(s.est.s_hat.iter())
        .chain(s.u_prev.iter())
        .chain(s.q_u_a_prev.iter())
        .copied()
        .chain([s.t_prev, s.t_0])
}

fn same_state<T: Fuzzable>(a: &State<T, NB>, b: &State<T, NB>) -> bool {
    a.steps == b.steps
        && state_scalars(a)
            .zip(state_scalars(b))
            .all(|(x, y)| x.bits() == y.bits())
}

fn state_finite<T: Fuzzable>(s: &State<T, NB>) -> bool {
    state_scalars(s).all(|x| x.is_finite())
}

fn same_output<T: Fuzzable>(a: &Output<T>, b: &Output<T>) -> bool {
    let v = |x: &Vector3<T>, y: &Vector3<T>| bits3(x) == bits3(y);
    v(&a.u, &b.u)
        && v(&a.u_a, &b.u_a)
        && v(&a.u_s, &b.u_s)
        && a.switch.bits() == b.switch.bits()
        && v(&a.s, &b.s)
        && v(&a.eps, &b.eps)
        && v(&a.e, &b.e)
        && v(&a.rho, &b.rho)
        && a.det.bits() == b.det.bits()
        && v(&a.s_hat, &b.s_hat)
        && v(&a.eta_hat, &b.eta_hat)
        && a.dt.bits() == b.dt.bits()
        && a.saturated == b.saturated
        && a.funnel_violated == b.funnel_violated
}

const INPUT_FIELDS: [[&str; 3]; 5] = [
    ["xi[0]", "xi[1]", "xi[2]"],
    ["xi_dot[0]", "xi_dot[1]", "xi_dot[2]"],
    ["xi_d[0]", "xi_d[1]", "xi_d[2]"],
    ["xi_d_dot[0]", "xi_d_dot[1]", "xi_d_dot[2]"],
    ["xi_d_ddot[0]", "xi_d_ddot[1]", "xi_d_ddot[2]"],
];

/// The first non-finite input field, in the order `step` documents.
fn first_non_finite_input<T: Fuzzable>(i: &Input<T>) -> Option<&'static str> {
    if !i.t.is_finite() {
        return Some("t");
    }
    let vecs = [&i.xi, &i.xi_dot, &i.xi_d, &i.xi_d_dot, &i.xi_d_ddot];
    for (v, names) in vecs.iter().zip(INPUT_FIELDS.iter()) {
        for k in 0..3 {
            if !v[k].is_finite() {
                return Some(names[k]);
            }
        }
    }
    None
}

fn check_output<T: Fuzzable>(o: &Output<T>, input: &Input<T>, u_max: T) {
    let fin = |v: &Vector3<T>| v.iter().all(|x| x.is_finite());
    assert!(fin(&o.u), "u not finite: {o:?}");
    assert!(fin(&o.u_a), "u_a not finite: {o:?}");
    assert!(fin(&o.u_s), "u_s not finite: {o:?}");
    assert!(o.switch.is_finite(), "switch not finite: {o:?}");
    assert!(fin(&o.s), "s not finite: {o:?}");
    assert!(fin(&o.eps), "eps not finite: {o:?}");
    assert!(fin(&o.e), "e not finite: {o:?}");
    assert!(fin(&o.rho), "rho not finite: {o:?}");
    assert!(o.det.is_finite(), "det not finite: {o:?}");
    assert!(fin(&o.s_hat), "s_hat not finite: {o:?}");
    assert!(fin(&o.eta_hat), "eta_hat not finite: {o:?}");
    assert!(o.dt.is_finite() && o.dt >= T::zero(), "dt: {o:?}");
    for k in 0..3 {
        assert!(
            o.u[k].abs() <= u_max,
            "|u[{k}]| = {:?} > u_max = {:?}: {o:?}",
            o.u[k].abs(),
            u_max
        );
        assert!(o.rho[k] > T::zero(), "rho[{k}] <= 0: {o:?}");
    }
    assert!(
        o.switch >= T::zero() && o.switch <= T::one(),
        "switch outside [0, 1]: {o:?}"
    );
    assert_eq!(
        bits3(&o.e),
        bits3(&(input.xi - input.xi_d)),
        "e != xi - xi_d: {o:?}"
    );
    if !o.saturated {
        assert_eq!(
            bits3(&o.u),
            bits3(&(o.u_a + o.u_s)),
            "unsaturated u != u_a + u_s: {o:?}"
        );
    }
}

/// `ctrl.step(input)` with every invariant checked.
fn step<T: Fuzzable>(
    ctrl: &mut PaperController<T>,
    input: &Input<T>,
) -> Result<Output<T>, StepError> {
    let before = ctrl.snapshot();
    let r = ctrl.step(input);
    let after = ctrl.snapshot();
    let non_finite = first_non_finite_input(input);
    let first = before.steps == 0;
    let time_ok = first || input.t > before.t_prev;
    match &r {
        Ok(out) => {
            assert!(non_finite.is_none(), "accepted non-finite input {input:?}");
            assert!(time_ok, "accepted t <= t_prev: {input:?} after {before:?}");
            check_output(out, input, ctrl.params().u_max);
            assert!(state_finite(&after), "non-finite state committed: {after:?}");
            assert_eq!(after.t_prev.bits(), input.t.bits());
            assert_eq!(after.steps, before.steps.saturating_add(1));
            assert_eq!(bits3(&after.u_prev), bits3(&out.u));
            if first {
                assert_eq!(out.dt.bits(), T::zero().bits());
                assert_eq!(after.t_0.bits(), input.t.bits());
            } else {
                assert_eq!(out.dt.bits(), (input.t - before.t_prev).bits());
                assert_eq!(after.t_0.bits(), before.t_0.bits());
            }
        }
        Err(e) => {
            assert!(
                same_state(&before, &after),
                "state changed on {e:?}:\nbefore {before:?}\nafter {after:?}"
            );
            match *e {
                StepError::NonFinite { field } => {
                    assert_eq!(non_finite, Some(field), "wrong NonFinite for {input:?}")
                }
                StepError::TimeNotIncreasing => {
                    assert!(non_finite.is_none() && !time_ok, "spurious {e:?}: {input:?}")
                }
                StepError::Overflow { .. } => {
                    assert!(non_finite.is_none() && time_ok, "spurious {e:?}: {input:?}")
                }
            }
        }
    }
    r
}

/// `ctrl.restore(state)` with its invariants checked.
fn restore<T: Fuzzable>(ctrl: &mut PaperController<T>, state: State<T, NB>) {
    let before = ctrl.snapshot();
    let r = ctrl.restore(state);
    let after = ctrl.snapshot();
    if state_finite(&state) {
        assert!(r.is_ok(), "finite state rejected: {r:?} {state:?}");
        assert!(same_state(&after, &state), "restore did not install the state");
    } else {
        assert!(r.is_err(), "non-finite state accepted: {state:?}");
        assert!(same_state(&after, &before), "rejected restore changed the state");
    }
}

// ---------------------------------------------------------------------------------------
// Operations
// ---------------------------------------------------------------------------------------

fn decode_input<T: Fuzzable>(b: &mut Bytes, t_prev: T) -> Input<T> {
    let flags = b.u8();
    let t = time(b, t_prev);
    let xi_d = vec3(b, 1.0);
    // Mostly the pose as reference + error (inside or near the funnel), so the
    // closed-loop paths run; sometimes an absolute pose.
    let xi = if flags & 1 == 0 {
        xi_d + vec3(b, 0.6)
    } else {
        vec3(b, 2.0)
    };
    Input {
        t,
        xi,
        xi_dot: vec3(b, 1.0),
        xi_d,
        xi_d_dot: vec3(b, 1.0),
        xi_d_ddot: vec3(b, 2.0),
    }
}

fn state_slot<T: Fuzzable>(s: &mut State<T, NB>, idx: usize) -> &mut T {
    let ta = s.est.theta_a_hat.len();
    let tb = s.est.theta_b_hat.len();
    match idx {
        i if i < ta => &mut s.est.theta_a_hat.as_mut_slice()[i],
        i if i < ta + tb => &mut s.est.theta_b_hat.as_mut_slice()[i - ta],
        i if i < ta + tb + 3 => &mut s.est.s_hat[i - ta - tb],
        i if i < ta + tb + 6 => &mut s.u_prev[i - ta - tb - 3],
        i if i < ta + tb + 9 => &mut s.q_u_a_prev[i - ta - tb - 6],
        i if i == ta + tb + 9 => &mut s.t_prev,
        _ => &mut s.t_0,
    }
}

fn decode_state<T: Fuzzable>(
    b: &mut Bytes,
    ctrl: &PaperController<T>,
    saved: &State<T, NB>,
) -> State<T, NB> {
    let head = b.u8();
    let mut s = match head % 4 {
        0 => ctrl.snapshot(),
        1 => {
            let mut c = ctrl.clone();
            c.reset();
            c.snapshot()
        }
        2 => *saved,
        _ => {
            let mut z = ctrl.snapshot();
            for i in 0..STATE_SCALARS {
                *state_slot(&mut z, i) = T::zero();
            }
            z
        }
    };
    // Field edits: any scalar, or the step counter.
    let edits = b.u8() % 16;
    for _ in 0..edits {
        let sel = b.u8();
        if sel == 255 {
            s.steps = match b.u8() % 4 {
                0 => 0,
                1 => 1,
                2 => u64::MAX,
                _ => b.u64(),
            };
        } else {
            let idx = (sel as usize) % STATE_SCALARS;
            *state_slot(&mut s, idx) = scalar(b, 0.5);
        }
    }
    // Optionally scale the whole estimate block (large but finite adapted weights).
    if head & 4 != 0 {
        let k: T = scalar(b, 10.0);
        s.est.theta_a_hat *= k;
        s.est.theta_b_hat *= k;
    }
    s
}

/// Up to 64 steps against a crude plant `ξ̈ = k Hᵀ(θ) u − d ξ̇` tracking a circle, so the
/// adaptation runs over many consecutive accepted steps.
fn burst<T: Fuzzable>(b: &mut Bytes, ctrl: &mut PaperController<T>) {
    let n = 1 + (b.u8() % 64) as usize;
    let period = T::of([1e-3, 5e-3, 1e-2, 5e-2][b.u8() as usize % 4]);
    let gain = T::of(0.2 + 6.0 * b.unit_pos());
    let damp = T::of(2.0 * b.unit_pos());
    let radius = T::of(b.unit());
    let omega = T::of(2.0 * b.unit());
    let mut xi: Vector3<T> = vec3(b, 0.3);
    let mut xi_dot: Vector3<T> = Vector3::zeros();
    let l = ctrl.params().l;
    let st = ctrl.snapshot();
    let mut t = if st.steps == 0 { T::zero() } else { st.t_prev };
    for _ in 0..n {
        t += period;
        let (s, c) = (omega * t).sin_cos();
        let xi_d = Vector3::new(radius * c, radius * s, omega * t * T::of(0.1));
        let xi_d_dot = Vector3::new(-radius * omega * s, radius * omega * c, omega * T::of(0.1));
        let xi_d_ddot = Vector3::new(
            -radius * omega * omega * c,
            -radius * omega * omega * s,
            T::zero(),
        );
        let input = Input {
            t,
            xi,
            xi_dot,
            xi_d,
            xi_d_dot,
            xi_d_ddot,
        };
        let Ok(out) = step(ctrl, &input) else {
            return;
        };
        let h: Matrix3<T> = h_matrix(xi[2], l);
        let acc = h.transpose() * out.u * gain - xi_dot * damp;
        xi_dot += acc * period;
        xi += xi_dot * period;
        if !xi.iter().chain(xi_dot.iter()).all(|x| x.is_finite()) {
            return;
        }
    }
}

fn run<T: Fuzzable>(config: u8, b: &mut Bytes) {
    let mut ctrl = controller::<T>(config, b);
    let initial = ctrl.snapshot();
    let mut saved = initial;
    for _ in 0..MAX_OPS {
        if b.is_empty() {
            break;
        }
        match b.u8() % 8 {
            0..=3 => {
                let input = decode_input(b, ctrl.state().t_prev);
                let _ = step(&mut ctrl, &input);
            }
            4 => {
                let s = decode_state(b, &ctrl, &saved);
                restore(&mut ctrl, s);
            }
            5 => {
                saved = ctrl.snapshot();
                ctrl.reset();
                assert!(same_state(&ctrl.snapshot(), &initial), "reset != initial");
            }
            6 => burst(b, &mut ctrl),
            _ => {
                let snap = ctrl.snapshot();
                let input = decode_input(b, snap.t_prev);
                let r1 = step(&mut ctrl, &input);
                let s1 = ctrl.snapshot();
                restore(&mut ctrl, snap);
                let r2 = step(&mut ctrl, &input);
                let s2 = ctrl.snapshot();
                match (&r1, &r2) {
                    (Ok(a), Ok(b)) => assert!(same_output(a, b), "replay differs"),
                    (Err(a), Err(b)) => assert_eq!(a, b, "replay error differs"),
                    _ => panic!("replay outcome differs: {r1:?} vs {r2:?}"),
                }
                assert!(same_state(&s1, &s2), "replay state differs");
                saved = snap;
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let config = b.u8();
    if config & 1 != 0 {
        run::<f32>(config, &mut b);
    } else {
        run::<f64>(config, &mut b);
    }
});
