//! Fuzz target: `Controller::step` (and `restore`/`reset`, `TickClock`) driven by a
//! byte-decoded sequence of operations, on the paper's controller in `f32` and `f64`,
//! from either preset (`Params::paper`, `Params::recommended` on a perturbed robot), with
//! any field of the core's parameter table edited (the editor is generated from
//! `for_each_param!`, so a new field is fuzzed as soon as it is declared).
//!
//! Layout of the input (every read past the end yields zero bytes, so any input decodes):
//!
//! ```text
//! byte 0      bit0 f32, bit1 Case2, bit2 recommended preset, bit3 parameter edits follow,
//!             bit4 time from a TickClock (else dt directly), bit5 perturbed robot model,
//!             bit6 random ϑ̂(0), bit7 ForwardEuler
//! then        the model (bit5), the seed and range (bit6), the edits (bit3), the tick
//!             period (bit4), then operations until the input is used up:
//!   op % 8 = 0..=3  step with a decoded Input (dt: 0, negative, huge, NaN, dt_max and its
//!                   neighbours, …; or a tick advance: none, backwards, across the wrap, …)
//!            4      restore from a decoded snapshot (base + field edits)
//!            5      reset
//!            6      closed-loop burst: up to 64 steps against the test bed's plant (11)
//!            7      determinism: step, restore the snapshot, step again, compare bits
//! ```
//!
//! Invariants (any violation panics, which libFuzzer reports as a crash):
//! - no panic anywhere in the core (validation, step, restore, the clock);
//! - `Ok(out)`: every field of `out` finite, `|u_i| ≤ u_max`, `switch ∈ [0, 1]`, `ρ > 0`,
//!   `e = ξ − ξ_d`, `out.dt` the interval (0 on a first step), the new state finite, one
//!   more step, `u_prev = u`, ϑ̂_a inside its projection box when one is set, and the
//!   funnel clock advanced by exactly `dt` unless ρ is already ρ_∞ to the last bit;
//! - `Err(e)`: the snapshot is bitwise the one before the call, and the error is the one
//!   the inputs call for (`NonFinite` naming the first non-finite field, `dt` included,
//!   else `IntervalNotPositive`/`IntervalTooLong`, else `Overflow`);
//! - the clock: 0 at its first reading, `TimeNotIncreasing` exactly for a counter that
//!   did not move or moved back (more than 2³¹ ticks), else `ticks · period`;
//! - `restore` accepts exactly the all-finite states with `elapsed ≥ 0` and ϑ̂_a in the
//!   projection box; `reset` gives the
//!   initial state; restoring a snapshot gives a bitwise-equal continuation.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::{SMatrix, Vector3};
use omrctl_core::{
    Controller, Input, Leak, Output, PaperCase, PaperController, PaperParams, Real, Realisation,
    RobotModel, State, StepError, TickClock,
};
use omrctl_testbed::{circle, Plant, Unknown};

/// Upper bound on decoded operations, so one input stays fast.
const MAX_OPS: usize = 256;
/// Length of the paper's basis vector `Y_b`.
const NB: usize = 45;
/// Scalars in a `State` besides `steps`: ϑ̂_a 18, ϑ̂_b 135, ŝ 3, u_prev 3, q_u_a_prev 3,
/// elapsed.
const STATE_SCALARS: usize = 18 + NB * 3 + 3 + 3 + 3 + 1;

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
    fn to64(self) -> f64;
    fn up(self) -> Self;
    fn down(self) -> Self;
    /// The parameters in this scalar: f64 as they are, f32 rounded (as Python and C do).
    fn params(p: PaperParams<f64>) -> PaperParams<Self>;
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
        9007199254740992.0, // 2^53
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
    fn to64(self) -> f64 {
        self
    }
    fn up(self) -> Self {
        self.next_up()
    }
    fn down(self) -> Self {
        self.next_down()
    }
    fn params(p: PaperParams<f64>) -> PaperParams<Self> {
        p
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
        16777216.0, // 2^24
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
    fn to64(self) -> f64 {
        self as f64
    }
    fn up(self) -> Self {
        self.next_up()
    }
    fn down(self) -> Self {
        self.next_down()
    }
    fn params(p: PaperParams<f64>) -> PaperParams<Self> {
        p.cast::<f32>()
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

/// A new value for a parameter now at `x`: mostly near it (×2^±4, sign flipped, the
/// neighbouring floats), sometimes anything [`scalar`] gives.
fn nearby<T: Fuzzable>(b: &mut Bytes, x: T) -> T {
    match b.u8() % 8 {
        0..=3 => x * T::of(2f64.powf(4.0 * b.unit())),
        4 => -x,
        5 => x.up(),
        6 => x.down(),
        _ => scalar(b, 1.0),
    }
}

/// An interval since the previous sample.
fn interval<T: Fuzzable>(b: &mut Bytes, dt_max: T) -> T {
    match b.u8() % 16 {
        0..=8 => T::of(b.unit_pos() * [1e-4, 1e-3, 1e-2, 1e-1][b.u8() as usize % 4]),
        9 => T::zero(),
        10 => -T::of(b.unit_pos() * [1e-3, 1.0, 1e6][b.u8() as usize % 3]),
        11 => [dt_max, dt_max.up(), dt_max.down(), T::SPECIALS[12]][b.u8() as usize % 4],
        12 => T::raw(b),
        13 => T::SPECIALS[b.u8() as usize % T::SPECIALS.len()],
        14 => T::of(10f64.powi((b.u8() % 64) as i32 * 5)),
        _ => T::of(b.unit() * 100.0),
    }
}

/// A counter reading relative to the last one.
fn tick_advance(b: &mut Bytes, last: u32) -> u32 {
    match b.u8() % 16 {
        0..=8 => last.wrapping_add(1 + (b.u16() as u32)),
        9 => last,
        10 => last.wrapping_sub(1 + (b.u16() as u32)),
        11 => last.wrapping_add(u32::MAX / 2 + (b.u8() as u32 % 3)), // 2^31 - 1, 2^31, 2^31 + 1
        12 => u32::MAX - (b.u8() as u32), // just before the wrap
        13 => b.u32(),
        14 => last.wrapping_add(1 << (b.u8() % 32)),
        _ => last.wrapping_add(1),
    }
}

// ---------------------------------------------------------------------------------------
// Controller construction: presets, then edits of any field of the table
// ---------------------------------------------------------------------------------------

/// Writes a fuzzed value into one field of a kind of the core's table.
trait Edit<T: Fuzzable> {
    fn edit(&mut self, b: &mut Bytes);
}

impl<T: Fuzzable> Edit<T> for T {
    fn edit(&mut self, b: &mut Bytes) {
        *self = nearby(b, *self);
    }
}

impl<T: Fuzzable> Edit<T> for bool {
    fn edit(&mut self, _: &mut Bytes) {
        *self = !*self;
    }
}

impl<T: Fuzzable> Edit<T> for Realisation {
    fn edit(&mut self, _: &mut Bytes) {
        *self = match self {
            Realisation::Implicit => Realisation::ForwardEuler,
            Realisation::ForwardEuler => Realisation::Implicit,
        };
    }
}

impl<T: Fuzzable> Edit<T> for Leak {
    fn edit(&mut self, _: &mut Bytes) {
        *self = match self {
            Leak::Zero => Leak::Prior,
            Leak::Prior => Leak::Zero,
        };
    }
}

impl<T: Fuzzable, const R: usize> Edit<T> for SMatrix<T, R, 1> {
    fn edit(&mut self, b: &mut Bytes) {
        edit_slice(self.as_mut_slice(), b);
    }
}

impl<T: Fuzzable, const R: usize> Edit<T> for SMatrix<T, R, 3> {
    fn edit(&mut self, b: &mut Bytes) {
        edit_slice(self.as_mut_slice(), b);
    }
}

impl<T: Fuzzable, const K: usize> Edit<T> for [T; K] {
    fn edit(&mut self, b: &mut Bytes) {
        edit_slice(self, b);
    }
}

/// One entry, or all of them by the same factor, or all set to one value.
fn edit_slice<T: Fuzzable>(s: &mut [T], b: &mut Bytes) {
    if s.is_empty() {
        return;
    }
    match b.u8() % 4 {
        0 | 1 => {
            let i = b.u8() as usize % s.len();
            s[i] = nearby(b, s[i]);
        }
        2 => {
            let k = T::of(2f64.powf(4.0 * b.unit()));
            s.iter_mut().for_each(|x| *x *= k);
        }
        _ => {
            let v = nearby(b, s[0]);
            s.iter_mut().for_each(|x| *x = v);
        }
    }
}

macro_rules! editor {
    (groups { $($group:ident : $gty:ident { $($field:ident : $kind:ident = $doc:literal),* $(,)? }),* $(,)? }
     fls { $($fname:ident => $f0:ident . $f1:ident : $fkind:ident = $fdoc:literal),* $(,)? }) => {
        /// Fields of the table.
        const FIELDS: usize = [$($(stringify!($field),)*)* $(stringify!($fname),)*].len();

        /// Edits field `k` of the table (in its order).
        fn edit_field<T: Fuzzable>(p: &mut PaperParams<T>, k: usize, b: &mut Bytes) {
            let mut i = 0;
            $($(
                if i == k {
                    Edit::<T>::edit(&mut p.$group.$field, b);
                    return;
                }
                i += 1;
            )*)*
            $(
                if i == k {
                    Edit::<T>::edit(&mut p.fls.$f0.$f1, b);
                    return;
                }
                i += 1;
            )*
            let _ = i;
        }
    };
}
omrctl_core::for_each_param!(editor);

/// Section 4's robot with every constant off by up to ±50 % (`b` may reach 0).
fn model(b: &mut Bytes) -> RobotModel<f64> {
    let mut m = RobotModel::<f64>::paper();
    let mut f = |x: &mut f64| *x *= 1.0 + 0.5 * b.unit();
    f(&mut m.m);
    f(&mut m.j);
    f(&mut m.r);
    f(&mut m.l);
    m.a.iter_mut().for_each(&mut f);
    m.b.iter_mut().for_each(&mut f);
    f(&mut m.mu);
    m
}

/// The controller the header asks for, or `None` if the edited parameters are invalid
/// (which validation must say without panicking, naming a field).
fn controller<T: Fuzzable>(config: u8, b: &mut Bytes) -> Option<PaperController<T>> {
    let case = if config & 2 != 0 { PaperCase::Case2 } else { PaperCase::Case1 };
    let robot = if config & 32 != 0 { model(b) } else { RobotModel::paper() };
    let mut p = if config & 4 != 0 {
        // A robot the preset cannot serve is refused by name, never a panic.
        T::params(PaperParams::<f64>::recommended(case, &robot).ok()?)
    } else {
        T::params(PaperParams::<f64>::paper(case))
    };
    if config & 64 != 0 {
        let seed = b.u64();
        let (lo, hi) = [(0.0, 0.2), (-0.2, 0.2), (-1.0, 1.0), (0.0, 0.0)][b.u8() as usize % 4];
        p = p.with_random_estimates(seed, lo, hi);
    }
    if config & 128 != 0 {
        p.adapt.realisation = Realisation::ForwardEuler;
    }
    if config & 8 != 0 {
        for _ in 0..1 + b.u8() % 8 {
            let k = b.u8() as usize % FIELDS;
            edit_field(&mut p, k, b);
        }
    }
    match Controller::new(p) {
        Ok(c) => Some(c),
        Err(e) => {
            assert!(!e.field.is_empty() && !e.reason.is_empty(), "unnamed ParamError {e:?}");
            None
        }
    }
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
        .chain([s.elapsed])
}

fn same_state<T: Fuzzable>(a: &State<T, NB>, b: &State<T, NB>) -> bool {
    a.steps == b.steps && state_scalars(a).zip(state_scalars(b)).all(|(x, y)| x.bits() == y.bits())
}

fn state_ok<T: Fuzzable>(s: &State<T, NB>) -> bool {
    state_scalars(s).all(|x| x.is_finite()) && s.elapsed >= T::zero()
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

/// The error `step` must return for `i` before computing anything (`Ok(())` if none):
/// the measurements and reference first, then (not on a first step) the interval.
fn expected_rejection<T: Fuzzable>(i: &Input<T>, first: bool, dt_max: T) -> Result<(), StepError> {
    let vecs = [&i.xi, &i.xi_dot, &i.xi_d, &i.xi_d_dot, &i.xi_d_ddot];
    for (v, names) in vecs.iter().zip(INPUT_FIELDS.iter()) {
        for k in 0..3 {
            if !v[k].is_finite() {
                return Err(StepError::NonFinite { field: names[k] });
            }
        }
    }
    if first {
        Ok(())
    } else if !i.dt.is_finite() {
        Err(StepError::NonFinite { field: "dt" })
    } else if i.dt <= T::zero() {
        Err(StepError::IntervalNotPositive)
    } else if i.dt > dt_max {
        Err(StepError::IntervalTooLong)
    } else {
        Ok(())
    }
}

fn check_output<T: Fuzzable>(o: &Output<T>, input: &Input<T>, u_max: T) {
    let fin = |v: &Vector3<T>| v.iter().all(|x| x.is_finite());
    for (ok, what) in [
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
        (o.dt.is_finite() && o.dt >= T::zero(), "dt"),
        (o.force_scale >= T::zero() && o.force_scale <= T::one(), "force_scale"),
    ] {
        assert!(ok, "{what} not finite: {o:?}");
    }
    for k in 0..3 {
        assert!(o.u[k].abs() <= u_max, "|u[{k}]| = {:?} > u_max = {u_max:?}: {o:?}", o.u[k].abs());
        assert!(o.rho[k] > T::zero(), "rho[{k}] <= 0: {o:?}");
    }
    assert!(o.switch >= T::zero() && o.switch <= T::one(), "switch outside [0, 1]: {o:?}");
    assert_eq!(bits3(&o.e), bits3(&(input.xi - input.xi_d)), "e != xi - xi_d: {o:?}");
    if !o.traction_limited {
        assert!(o.force_scale == T::one(), "force_scale != 1 without the traction limit: {o:?}");
    }
    if !o.saturated && !o.traction_limited {
        assert_eq!(bits3(&o.u), bits3(&(o.u_a + o.u_s)), "unlimited u != u_a + u_s: {o:?}");
    }
}

/// `ctrl.step(input)` with every invariant checked.
fn step<T: Fuzzable>(ctrl: &mut PaperController<T>, input: &Input<T>) -> Result<Output<T>, StepError> {
    let before = ctrl.snapshot();
    let p = *ctrl.params();
    let r = ctrl.step(input);
    let after = ctrl.snapshot();
    let first = before.steps == 0;
    let expected = expected_rejection(input, first, p.guard.dt_max);
    match &r {
        Ok(out) => {
            assert_eq!(expected, Ok(()), "accepted {input:?} after {before:?}");
            check_output(out, input, p.law.u_max);
            assert!(state_ok(&after), "bad state committed: {after:?}");
            assert_eq!(after.steps, before.steps.saturating_add(1));
            assert_eq!(bits3(&after.u_prev), bits3(&out.u));
            // The projection keeps ϑ̂_a in its box (validation and restore admit no state
            // outside it, so it holds on every step).
            assert!(in_box(&p, &after), "theta_a_hat left its projection box: {:?}", after.est.theta_a_hat);
            if first {
                assert_eq!(out.dt.bits(), T::zero().bits());
                assert_eq!(after.elapsed.bits(), T::zero().bits());
            } else {
                assert_eq!(out.dt.bits(), input.dt.bits());
                // The funnel clock advances by dt, or is held where ρ is ρ_∞ to the bit.
                let t = before.elapsed + input.dt;
                if after.elapsed.bits() != t.bits() {
                    assert!(after.elapsed < t, "clock jumped: {before:?} + {:?} -> {after:?}", input.dt);
                    assert_eq!(bits3(&out.rho), bits3(&p.funnel.rho_inf), "clock held before rho = rho_inf: {out:?}");
                }
            }
        }
        Err(e) => {
            assert!(same_state(&before, &after), "state changed on {e:?}:\nbefore {before:?}\nafter {after:?}");
            match *e {
                StepError::Overflow { .. } => {
                    assert_eq!(expected, Ok(()), "Overflow for a rejectable input {input:?}")
                }
                StepError::TimeNotIncreasing => panic!("step itself never reads a clock: {e:?}"),
                _ => assert_eq!(expected, Err(*e), "wrong error for {input:?} (first: {first})"),
            }
        }
    }
    r
}

/// ϑ̂_a of `s` inside the projection box of `p`.
fn in_box<T: Fuzzable>(p: &PaperParams<T>, s: &State<T, NB>) -> bool {
    let (lo, hi) = (&p.prior.theta_a_min, &p.prior.theta_a_max);
    s.est.theta_a_hat.iter().zip(lo.iter().zip(hi.iter())).all(|(x, (l, h))| l <= x && x <= h)
}

/// What `Controller::check_state` asks beyond finiteness and the box: every ϑ̂_b entry
/// below half the largest finite value (the bound every step keeps), and the held voltage
/// within the saturation, `|u_prev_i| <= u_max`.
fn restorable<T: Fuzzable>(p: &PaperParams<T>, s: &State<T, NB>) -> bool {
    let half = if core::mem::size_of::<T>() == 4 { f64::from(f32::MAX) / 2.0 } else { f64::MAX / 2.0 };
    s.est.theta_b_hat.iter().all(|x| x.to64().abs() < half)
        && s.u_prev.iter().all(|x| x.to64().abs() <= p.law.u_max.to64())
}

/// `ctrl.restore(state)` with its invariants checked.
fn restore<T: Fuzzable>(ctrl: &mut PaperController<T>, state: State<T, NB>) {
    let before = ctrl.snapshot();
    let r = ctrl.restore(state);
    let after = ctrl.snapshot();
    if state_ok(&state) && in_box(ctrl.params(), &state) && restorable(ctrl.params(), &state) {
        assert!(r.is_ok(), "valid state rejected: {r:?} {state:?}");
        assert!(same_state(&after, &state), "restore did not install the state");
    } else {
        assert!(r.is_err(), "bad state accepted: {state:?}");
        assert!(same_state(&after, &before), "rejected restore changed the state");
    }
}

/// The interval the clock gives for `now`, with its invariants checked.
fn tick<T: Fuzzable>(clock: &mut TickClock<T>, last: Option<u32>, now: u32) -> Result<T, StepError> {
    let r = clock.interval(now);
    match last {
        None => assert_eq!(r.map(|x| x.bits()), Ok(T::zero().bits()), "first reading"),
        Some(prev) => {
            let d = now.wrapping_sub(prev);
            if d == 0 || d > u32::MAX / 2 {
                assert_eq!(r, Err(StepError::TimeNotIncreasing), "{prev} -> {now}");
            } else {
                let want = T::of(d as f64) * clock.period;
                assert_eq!(r.map(|x| x.bits()), Ok(want.bits()), "{prev} -> {now}: {d} ticks");
            }
        }
    }
    r
}

// ---------------------------------------------------------------------------------------
// Operations
// ---------------------------------------------------------------------------------------

/// The time source: `dt` decoded directly, or read from a `TickClock` on a counter.
enum Time<T> {
    Dt,
    Ticks { clock: TickClock<T>, last: Option<u32> },
}

impl<T: Fuzzable> Time<T> {
    /// The next sample's interval, or `None` when the clock rejected the reading (the
    /// firmware would then hold the last u and not call `step`).
    fn next(&mut self, b: &mut Bytes, dt_max: T) -> Option<T> {
        match self {
            Time::Dt => Some(interval(b, dt_max)),
            Time::Ticks { clock, last } => {
                let now = tick_advance(b, last.unwrap_or(u32::MAX - 3));
                let r = tick(clock, *last, now);
                *last = Some(now);
                r.ok()
            }
        }
    }

    /// Forget the reference, as after a reset or a reboot.
    fn reset(&mut self) {
        if let Time::Ticks { clock, last } = self {
            clock.reset();
            *last = None;
        }
    }
}

fn decode_input<T: Fuzzable>(b: &mut Bytes, dt: T) -> Input<T> {
    let flags = b.u8();
    let xi_d = vec3(b, 1.0);
    // Mostly the pose as reference + error (inside or near the funnel), so the
    // closed-loop paths run; sometimes an absolute pose.
    let xi = if flags & 1 == 0 { xi_d + vec3(b, 0.6) } else { vec3(b, 2.0) };
    Input { dt, xi, xi_dot: vec3(b, 1.0), xi_d, xi_d_dot: vec3(b, 1.0), xi_d_ddot: vec3(b, 2.0) }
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
        _ => &mut s.elapsed,
    }
}

fn decode_state<T: Fuzzable>(b: &mut Bytes, ctrl: &PaperController<T>, saved: &State<T, NB>) -> State<T, NB> {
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

/// Up to 64 steps in closed loop with the test bed's plant (11) on a perturbed robot,
/// tracking the paper's circle from a perturbed start, so the adaptation runs over many
/// consecutive accepted steps.
fn burst<T: Fuzzable>(b: &mut Bytes, ctrl: &mut PaperController<T>, time: &mut Time<T>) {
    let n = 1 + (b.u8() % 64) as usize;
    let period = [1e-3, 5e-3, 1e-2, 5e-2][b.u8() as usize % 4];
    let plant = Plant { model: model(b), h: Unknown::Paper(2.0 * b.unit_pos()), max_step: 5e-3 };
    let mut xi = Vector3::new(0.5, 0.0, 0.0) + Vector3::new(b.unit(), b.unit(), b.unit()) * 0.3;
    let mut xi_dot = Vector3::zeros();
    let mut t = 0.0;
    for _ in 0..n {
        let dt = match time {
            Time::Dt => T::of(period),
            Time::Ticks { clock, last } => {
                let ticks = ((period / clock.period.to64()).round().max(1.0)).min(u32::MAX as f64 / 4.0) as u32;
                let now = last.unwrap_or(u32::MAX - 3).wrapping_add(ticks);
                let r = tick(clock, *last, now);
                *last = Some(now);
                match r {
                    Ok(dt) => dt,
                    Err(_) => return,
                }
            }
        };
        let mut input = omrctl_testbed::input::<T>(period, &xi, &xi_dot, &circle(t));
        input.dt = dt;
        let Ok(out) = step(ctrl, &input) else {
            return;
        };
        plant.advance(&mut xi, &mut xi_dot, &out.u.map(T::to64), &Vector3::zeros(), period);
        t += period;
        if !xi.iter().chain(xi_dot.iter()).all(|x| x.is_finite() && x.abs() < 1e6) {
            return;
        }
    }
}

fn run<T: Fuzzable>(config: u8, b: &mut Bytes) {
    let Some(mut ctrl) = controller::<T>(config, b) else {
        return;
    };
    let mut time = if config & 16 != 0 {
        let period = T::of([1e-6, 1e-4, 1.25e-3, 0.25][b.u8() as usize % 4]);
        Time::Ticks { clock: TickClock::new(period), last: None }
    } else {
        Time::Dt
    };
    let dt_max = ctrl.params().guard.dt_max;
    let initial = ctrl.snapshot();
    let mut saved = initial;
    for _ in 0..MAX_OPS {
        if b.is_empty() {
            break;
        }
        match b.u8() % 8 {
            0..=3 => {
                if let Some(dt) = time.next(b, dt_max) {
                    let input = decode_input(b, dt);
                    let _ = step(&mut ctrl, &input);
                }
            }
            4 => {
                let s = decode_state(b, &ctrl, &saved);
                restore(&mut ctrl, s);
                if b.u8() & 1 != 0 {
                    time.reset(); // a reboot: the counter restarted
                }
            }
            5 => {
                saved = ctrl.snapshot();
                ctrl.reset();
                time.reset();
                assert!(same_state(&ctrl.snapshot(), &initial), "reset != initial");
            }
            6 => burst(b, &mut ctrl, &mut time),
            _ => {
                let snap = ctrl.snapshot();
                let dt = interval(b, dt_max);
                let input = decode_input(b, dt);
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
