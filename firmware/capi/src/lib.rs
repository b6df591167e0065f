//! C interface to the paper controller (`PaperController<f32>`: per-axis FLS, 45 rules)
//! for firmware written in C. Built as `libomrctl_c.a`; the header `include/omrctl.h` is
//! generated from these sources by cbindgen (the `generated_sources_are_up_to_date` test
//! keeps the two in sync).
//!
//! The crate denies `unsafe_code`. It is allowed in two places only: `ffi.rs`, the
//! `extern "C"` functions, which turn the caller's raw pointers into references after
//! NULL and alignment checks; and `Slot::timed{,_mut}`, which read the controller out of
//! its `MaybeUninit` once the initialisation marker says it was written. Everything else
//! is safe Rust on plain `#[repr(C)]` values.
//!
//! The controller lives in caller-provided storage ([`omrctl_controller`], a fixed-size,
//! 8-byte aligned blob: C firmware has no heap). Nothing is global, so any number of
//! controllers can run side by side, and the library never allocates.
//!
//! [`omrctl_params`] holds every field of the core's parameter table
//! (`omrctl_core::for_each_param!`): `params.rs` is generated from the table, and the
//! conversions both ways below are generated from it too, with an exhaustive
//! destructuring of the C struct, so a field missing on either side does not compile.
#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code)]
#![allow(non_camel_case_types)]

mod estimator;
mod estimator_gen;
mod ffi;
mod params;
#[cfg(test)]
mod sources;
mod state;

pub use estimator::*;
pub use ffi::*;
pub use params::omrctl_params;
pub use state::omrctl_state;

use core::mem::{align_of, size_of, MaybeUninit};
use nalgebra::Vector3;
use omrctl_core::{
    Estimates, Input, Output, PaperCase, PaperParams, Params, RobotModel, StepError, TickClock,
};
use omrctl_fw_ctl::codec::{kinds, Bad};
use omrctl_fw_ctl::{Ctrl, CtrlState};

/// A function's result: `OMRCTL_OK` (0) or one of the `OMRCTL_ERR_*` codes.
pub type omrctl_status = i32;

/// Success.
pub const OMRCTL_OK: omrctl_status = 0;
/// A pointer argument is NULL or not aligned for its type. Nothing was changed.
pub const OMRCTL_ERR_NULL: omrctl_status = 1;
/// The controller storage was never initialised by `omrctl_init`/`omrctl_init_params`, or
/// its last initialisation failed.
pub const OMRCTL_ERR_UNINITIALISED: omrctl_status = 2;
/// The paper case is neither `OMRCTL_CASE_1` nor `OMRCTL_CASE_2`.
pub const OMRCTL_ERR_CASE: omrctl_status = 3;
/// A parameter failed validation; `omrctl_error_field`/`omrctl_error_reason` say which
/// and why. The controller is left uninitialised. (From `omrctl_params_random_estimates`:
/// `lo`/`hi` not finite or `lo > hi`.)
pub const OMRCTL_ERR_PARAM: omrctl_status = 4;
/// An input value is NaN or infinite; `omrctl_error_index` gives its index in
/// `omrctl_input` viewed as 16 words (0 = `ticks`, 1–3 = `xi`, …, 13–15 = `xi_d_ddot`),
/// `omrctl_error_field` its name (e.g. `"xi_dot[2]"`). The state is unchanged.
pub const OMRCTL_ERR_NON_FINITE: omrctl_status = 5;
/// `ticks` did not advance since the previous sample (the same value, or one that moved
/// back: a difference of more than 2^31 ticks reads as backwards). The state is
/// unchanged; the sample's `ticks` becomes the clock's reference.
pub const OMRCTL_ERR_TIME_NOT_INCREASING: omrctl_status = 6;
/// The inputs were finite but so large that a computed quantity overflowed
/// (`omrctl_error_field` names the first one). The state is unchanged.
pub const OMRCTL_ERR_OVERFLOW: omrctl_status = 7;
/// `omrctl_restore` was given a snapshot with a non-finite value or a negative
/// `elapsed`. The state is unchanged.
pub const OMRCTL_ERR_STATE: omrctl_status = 8;
/// `omrctl_abi_check`: the header the caller was compiled with does not match the
/// library.
pub const OMRCTL_ERR_ABI: omrctl_status = 9;
/// The interval `dt = (ticks − reference) · tick_period_s` is not in `(0, dt_max]`: a
/// stalled loop or a counter jump (`omrctl_error_reason` says which bound). The state is
/// unchanged; the sample's `ticks` becomes the clock's reference, so the next sample is
/// measured from it.
pub const OMRCTL_ERR_INTERVAL: omrctl_status = 10;
/// `omrctl_params_recommended`: a constant of the robot model is invalid;
/// `omrctl_model_error_index` says which.
pub const OMRCTL_ERR_MODEL: omrctl_status = 11;

/// Section 4's Case 1: `rho_inf = 0.05`, `alpha_0 = 0.5`.
pub const OMRCTL_CASE_1: u32 = 1;
/// Section 4's Case 2: `rho_inf = 0.02`, `alpha_0 = 1.0`.
pub const OMRCTL_CASE_2: u32 = 2;

/// `omrctl_params.realisation`: backward (implicit) Euler adaptation, the default.
pub const OMRCTL_REALISATION_IMPLICIT: u32 = 0;
/// `omrctl_params.realisation`: forward Euler, the literal transcription (diverges at
/// realistic rates; for comparisons only).
pub const OMRCTL_REALISATION_FORWARD_EULER: u32 = 1;
/// `omrctl_params.leak`: the σ-modification pulls ϑ̂_a toward zero (the paper's law 37).
pub const OMRCTL_LEAK_ZERO: u32 = 0;
/// `omrctl_params.leak`: the σ-modification pulls ϑ̂_a toward `theta_a_prior` (D9).
pub const OMRCTL_LEAK_PRIOR: u32 = 1;

/// Bumped whenever a type or a function's meaning changes; see `OMRCTL_ABI_CHECK()`.
/// 2: every parameter, the tick counter input, `switch_`, the robot model.
/// 3: `omrctl_controller` is 288 words (the step's scratch basis and grid constants).
pub const OMRCTL_ABI_VERSION: u32 = 4;
/// Size of `omrctl_controller` in 64-bit words.
pub const OMRCTL_CONTROLLER_WORDS: usize = 288;
/// Number of fuzzy rules (length of the basis `Y_b`).
pub const OMRCTL_RULES: usize = 45;
/// Elements of a 6×3 matrix (ϑ̂_a and its prior and bounds).
pub const OMRCTL_THETA_A_LEN: usize = 18;
/// Elements of ϑ̂_b (45×3).
pub const OMRCTL_THETA_B_LEN: usize = 135;

// The codes the C constants name are the ones the conversions use.
const _: () = assert!(OMRCTL_REALISATION_IMPLICIT == kinds::realisation::IMPLICIT);
const _: () = assert!(OMRCTL_REALISATION_FORWARD_EULER == kinds::realisation::FORWARD_EULER);
const _: () = assert!(OMRCTL_LEAK_ZERO == kinds::leak::ZERO);
const _: () = assert!(OMRCTL_LEAK_PRIOR == kinds::leak::PRIOR);
const _: () = assert!(OMRCTL_THETA_B_LEN == OMRCTL_RULES * 3 && OMRCTL_RULES == omrctl_fw_ctl::NB);

/// Storage for one controller, provided by the caller (static, stack or a struct of its
/// own). Opaque: only the functions below may read or write it. Initialise it with
/// `omrctl_init` or `omrctl_init_params` before any other use. It holds no pointers, so
/// it may be copied with `memcpy`, but `omrctl_snapshot` is the portable way to save a
/// controller's state.
#[repr(C)]
pub struct omrctl_controller {
    _opaque: [u64; OMRCTL_CONTROLLER_WORDS],
}

/// One step's measurements and reference (SI units: m, rad, s).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct omrctl_input {
    /// A free-running counter read at the sample (e.g. a hardware timer), in units of
    /// `omrctl_params.tick_period_s`. It may wrap around 2^32: the interval since the
    /// previous sample is `(ticks − previous) mod 2^32` ticks, so it never runs out.
    pub ticks: u32,
    /// Pose `[x, y, theta]` (m, m, rad).
    pub xi: [f32; 3],
    /// Velocity (m/s, m/s, rad/s).
    pub xi_dot: [f32; 3],
    /// Reference pose.
    pub xi_d: [f32; 3],
    /// Reference velocity.
    pub xi_d_dot: [f32; 3],
    /// Reference acceleration.
    pub xi_d_ddot: [f32; 3],
}

/// What one step computed: the wheel voltages `u` and every part of them.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct omrctl_output {
    /// Wheel voltages to apply (V), eq (30) after the voltage limit.
    pub u: [f32; 3],
    /// The adaptive share `switch_ * u_a` of eq (30), before the limit.
    pub u_a: [f32; 3],
    /// The sliding-mode share `(1 - switch_) * u_s` of eq (30), before the limit.
    pub u_s: [f32; 3],
    /// The smooth switch ϱ ∈ [0, 1] of eq (32), named `switch` in Rust and Python:
    /// `switch` is a C keyword, hence the trailing underscore.
    pub switch_: f32,
    /// The sliding variable `s`, eq (20).
    pub s: [f32; 3],
    /// The transformed error `eps`, eq (18).
    pub eps: [f32; 3],
    /// The tracking error `e = xi - xi_d`, eq (13).
    pub e: [f32; 3],
    /// The performance bound `rho(t)`, eq (15).
    pub rho: [f32; 3],
    /// `det(Y_a^T theta_a_hat)`, the quantity the switch watches.
    pub det: f32,
    /// The serial-parallel model state `s_hat`, eq (35).
    pub s_hat: [f32; 3],
    /// The estimate `eta_hat` of the unknown dynamics (24): the FLS output plus the
    /// prior's known damping term (zero without a prior).
    pub eta_hat: [f32; 3],
    /// Interval since the previous step (s; 0 on the first step, when nothing is adapted).
    pub dt: f32,
    /// The traction limit's force scale λ ∈ [0, 1] (1 when it did not act; deviation D10).
    pub force_scale: f32,
    /// The voltage limit scaled `u` down.
    pub saturated: bool,
    /// The traction limit `f_max` scaled the rim forces down (deviation D10).
    pub traction_limited: bool,
    /// Some `|e_i| >= x_max * rho_i`: the error is on or outside the funnel wall.
    pub funnel_violated: bool,
    /// The sampled-data cap `b_max` limited the sliding-mode gain of (31) (deviation D4).
    pub gain_capped: bool,
}

/// The robot's physical constants (eqs 9–12), for `omrctl_params_recommended`. Doubles,
/// as the core computes the recommended parameters in double precision before rounding
/// them to float (so that C, Rust and Python agree on every bit). Each must be finite,
/// at most `OMRCTL_PARAM_LIMIT` in magnitude, and > 0 (`b` ≥ 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct omrctl_model {
    /// Mass m (kg). Paper: 10.
    pub m: f64,
    /// Moment of inertia J about the vertical axis (kg m²). Paper: 0.5.
    pub j: f64,
    /// Wheel radius r (m). Paper: 0.05.
    pub r: f64,
    /// Centre-to-wheel distance l (m), eq (6). Paper: 0.4.
    pub l: f64,
    /// Motor torque constants a_i (N m / V) of (9). Paper: 0.2, 0.3, 0.4.
    pub a: [f64; 3],
    /// Motor damping constants b_i (N m s / rad) of (9). Paper: 0.01, 0.015, 0.02.
    pub b: [f64; 3],
    /// Tyre–floor friction coefficient μ > 0, or INFINITY for wheels that never slip;
    /// Section 4's robot (`omrctl_model_paper`): INFINITY, the non-slip condition of (10).
    pub mu: f64,
    /// Each wheel's share of the weight m g, in (0, 1], summing to at most 1. Default 1/3.
    pub load_share: [f64; 3],
}

/// The largest magnitude a parameter, model constant or initial estimate may have (and
/// the reciprocal of the smallest a positive one may have): the core's `PARAM_LIMIT`.
pub const OMRCTL_PARAM_LIMIT: f64 = 1e6;
const _: () = assert!(OMRCTL_PARAM_LIMIT == omrctl_core::PARAM_LIMIT);

// ---------------------------------------------------------------------------------------
// The parameters: conversions generated from the core's table.

macro_rules! c_params {
    (groups { $($group:ident : $gty:ident { $($field:ident : $kind:ident = $doc:literal),* $(,)? }),* $(,)? }
     fls { $($fname:ident => $f0:ident . $f1:ident : $fkind:ident = $fdoc:literal),* $(,)? }) => {
        /// `(name, kind, doc)` of every field of the table, in its order: what `params.rs`
        /// is generated from.
        #[cfg(test)]
        pub(crate) const TABLE: &[(&str, &str, &str)] = &[
            $($((stringify!($field), stringify!($kind), $doc),)*)*
            $((stringify!($fname), stringify!($fkind), $fdoc),)*
        ];

        /// Every parameter in C form; `tick_period_s` is the C-only one.
        fn params_to_c(p: &PaperParams<f32>, tick_period_s: f32) -> omrctl_params {
            omrctl_params {
                $($($field: kinds::$kind::to_c(&p.$group.$field),)*)*
                $($fname: kinds::$fkind::to_c(&p.fls.$f0.$f1),)*
                tick_period_s,
            }
        }

        /// The core's parameters and the tick period of `c` (validated later by
        /// `Ctrl::new`), or the field that is no value of its kind.
        fn params_from_c(c: &omrctl_params) -> Result<(PaperParams<f32>, f32), Bad> {
            // Exhaustive: a field of the C struct missing from the table does not compile.
            let omrctl_params { $($($field,)*)* $($fname,)* tick_period_s } = *c;
            $($( let $field = kinds::$kind::from_c(&$field, stringify!($field))?; )*)*
            // Every field of the basis is overwritten from the table below.
            let mut fls = omrctl_core::PerAxisFls::paper();
            $( fls.$f0.$f1 = kinds::$fkind::from_c(&$fname, stringify!($fname))?; )*
            let p = Params {
                $($group: omrctl_core::$gty { $($field,)* },)*
                fls,
            };
            Ok((p, tick_period_s))
        }
    };
}
omrctl_core::for_each_param!(c_params);

/// Words of the parameters in the trace format (`omrctl_params_from_words`).
pub const OMRCTL_PARAM_WORDS: usize = 265;
const _: () = assert!(OMRCTL_PARAM_WORDS == omrctl_fw_ctl::codec::PARAM_WORDS);

/// The parameters of trace-format words, in C form.
fn params_of_words(w: &[u32; OMRCTL_PARAM_WORDS], tick_period_s: f32) -> Option<omrctl_params> {
    omrctl_fw_ctl::codec::params_from_words(w)
        .ok()
        .map(|p| params_to_c(&p, tick_period_s))
}

/// `tick_period_s` in `(0, dt_max]`: a longer tick would make every interval too long.
fn check_tick_period(period: f32, dt_max: f32) -> Result<(), Bad> {
    if !(period.is_finite() && period > 0.0) {
        return Err((
            "tick_period_s",
            "must be > 0 and finite (seconds per tick of omrctl_input.ticks)",
        ));
    }
    if period > dt_max {
        return Err((
            "tick_period_s",
            "must be <= dt_max (one tick would be a rejected interval)",
        ));
    }
    Ok(())
}

fn model_from_c(m: &omrctl_model) -> RobotModel<f64> {
    let omrctl_model {
        m,
        j,
        r,
        l,
        a,
        b,
        mu,
        load_share,
    } = *m;
    RobotModel {
        m,
        j,
        r,
        l,
        a: Vector3::from(a),
        b: Vector3::from(b),
        mu,
        load_share: Vector3::from(load_share),
    }
}

fn model_to_c(m: &RobotModel<f64>) -> omrctl_model {
    let RobotModel {
        m,
        j,
        r,
        l,
        a,
        b,
        mu,
        load_share,
    } = *m;
    omrctl_model {
        m,
        j,
        r,
        l,
        a: [a[0], a[1], a[2]],
        b: [b[0], b[1], b[2]],
        mu,
        load_share: [load_share[0], load_share[1], load_share[2]],
    }
}

/// The index of the first invalid constant of `m` in `omrctl_model` viewed as 14 doubles
/// (the core's validation, which names it; shares that sum above 1 give the first share's
/// index), or -1.
fn model_error_index(m: &omrctl_model) -> i32 {
    const NAMES: [&str; 15] = [
        "model.m",
        "model.J",
        "model.r",
        "model.l",
        "model.a[0]",
        "model.a[1]",
        "model.a[2]",
        "model.b[0]",
        "model.b[1]",
        "model.b[2]",
        "model.mu",
        "model.load_share[0]",
        "model.load_share[1]",
        "model.load_share[2]",
        "model.load_share",
    ];
    match model_from_c(m).validate() {
        Ok(()) => -1,
        Err(e) => NAMES
            .iter()
            .position(|n| *n == e.field)
            .map_or(0, |i| i.min(11) as i32),
    }
}

// ---------------------------------------------------------------------------------------
// The storage behind `omrctl_controller`.

/// `Slot::magic` after a successful initialisation: `timed` holds a controller.
const INIT_OK: u32 = u32::from_le_bytes(*b"OMRC");
/// `Slot::magic` after a failed initialisation: the error fields are valid, `timed` not.
const INIT_FAILED: u32 = u32::from_le_bytes(*b"OMRF");

const FIELD_BYTES: usize = 32;
const REASON_BYTES: usize = 96;

/// The controller and its clock: `dt` of each step from the tick counter.
struct Timed {
    ctrl: Ctrl,
    clock: TickClock<f32>,
}

/// What `omrctl_controller` really holds. Every field but `timed` is valid for any bit
/// pattern, so a `Slot` may be viewed in storage the caller never initialised; `timed`
/// is initialised exactly when `magic == INIT_OK`.
#[repr(C)]
struct Slot {
    magic: u32,
    /// Input index of the last `OMRCTL_ERR_NON_FINITE`, else -1.
    err_index: i32,
    /// NUL-terminated name of the field of the last error ("" if none).
    err_field: [u8; FIELD_BYTES],
    /// NUL-terminated reason of the last error ("" if none).
    err_reason: [u8; REASON_BYTES],
    timed: MaybeUninit<Timed>,
}

const _: () = assert!(
    size_of::<Slot>() <= size_of::<omrctl_controller>(),
    "raise OMRCTL_CONTROLLER_WORDS"
);
const _: () = assert!(align_of::<Slot>() <= align_of::<omrctl_controller>());
// The C layouts the header promises (no padding surprises; the header test and
// OMRCTL_ABI_CHECK() check the C side).
const _: () = assert!(size_of::<omrctl_input>() == 16 * 4);
const _: () = assert!(size_of::<omrctl_output>() == 31 * 4 + 4);
const _: () = assert!(size_of::<omrctl_state>() == 163 * 4 + 4 + 8);
const _: () = assert!(size_of::<omrctl_model>() == 14 * 8);
const _: () = assert!(size_of::<CtrlState>() == size_of::<omrctl_state>());

/// `s` as a NUL-terminated string in `buf` (cut to fit).
fn put_str<const N: usize>(buf: &mut [u8; N], s: &str) {
    let n = s.len().min(N - 1);
    buf[..n].copy_from_slice(&s.as_bytes()[..n]);
    buf[n..].fill(0);
}

/// The input's 16 words in `omrctl_input` order, by the core's field names.
const INPUT_NAMES: [&str; 16] = [
    "ticks",
    "xi[0]",
    "xi[1]",
    "xi[2]",
    "xi_dot[0]",
    "xi_dot[1]",
    "xi_dot[2]",
    "xi_d[0]",
    "xi_d[1]",
    "xi_d[2]",
    "xi_d_dot[0]",
    "xi_d_dot[1]",
    "xi_d_dot[2]",
    "xi_d_ddot[0]",
    "xi_d_ddot[1]",
    "xi_d_ddot[2]",
];

impl Slot {
    fn timed_mut(&mut self) -> Result<&mut Timed, omrctl_status> {
        if self.magic != INIT_OK {
            return Err(OMRCTL_ERR_UNINITIALISED);
        }
        #[allow(unsafe_code)]
        // SAFETY: `magic == INIT_OK` only after `init` wrote `timed` (it is set in no other
        // place), and nothing de-initialises `timed` without resetting `magic` first.
        Ok(unsafe { self.timed.assume_init_mut() })
    }

    fn timed(&self) -> Result<&Timed, omrctl_status> {
        if self.magic != INIT_OK {
            return Err(OMRCTL_ERR_UNINITIALISED);
        }
        #[allow(unsafe_code)]
        // SAFETY: as in `timed_mut`.
        Ok(unsafe { self.timed.assume_init_ref() })
    }

    fn clear_error(&mut self) {
        self.err_index = -1;
        // Only after an error: rewriting the buffers on every step costs instructions.
        if self.err_field[0] != 0 || self.err_reason[0] != 0 {
            put_str(&mut self.err_field, "");
            put_str(&mut self.err_reason, "");
        }
    }

    fn set_error(&mut self, status: omrctl_status, field: &str, reason: &str) -> omrctl_status {
        self.err_index = if status == OMRCTL_ERR_NON_FINITE {
            INPUT_NAMES
                .iter()
                .position(|n| *n == field)
                .map_or(-1, |i| i as i32)
        } else {
            -1
        };
        put_str(&mut self.err_field, field);
        put_str(&mut self.err_reason, reason);
        status
    }

    /// Valid error fields (`omrctl_error_*`) after any initialisation, else none.
    fn has_error_fields(&self) -> bool {
        self.magic == INIT_OK || self.magic == INIT_FAILED
    }

    fn init(&mut self, params: Result<(PaperParams<f32>, f32), Bad>) -> omrctl_status {
        self.magic = INIT_FAILED;
        self.clear_error();
        let built = params.and_then(|(p, period)| {
            let ctrl = Ctrl::new(p).map_err(|e| (e.field, e.reason))?;
            check_tick_period(period, ctrl.params().guard.dt_max)?;
            Ok(Timed {
                ctrl,
                clock: TickClock::new(period),
            })
        });
        match built {
            Ok(t) => {
                self.timed.write(t);
                self.magic = INIT_OK;
                OMRCTL_OK
            }
            Err((field, reason)) => self.set_error(OMRCTL_ERR_PARAM, field, reason),
        }
    }

    /// One step, `dt` from the clock. The clock's reference moves to this sample's ticks
    /// unless the sample is rejected for its data (non-finite, overflow): then the next
    /// sample is measured from the last accepted one, over the whole time `u` was held.
    fn step(&mut self, input: &omrctl_input) -> Result<omrctl_output, omrctl_status> {
        let t = self.timed_mut()?;
        let before = t.clock;
        // Filled in place (not copied out of a result) and converted from there.
        let mut o = Output::zeros();
        let r = t
            .clock
            .interval(input.ticks)
            .and_then(|dt| t.ctrl.step_into(&to_input(input, dt), &mut o));
        if let Err(StepError::NonFinite { .. } | StepError::Overflow { .. }) = r {
            t.clock = before;
        }
        self.clear_error();
        match r {
            Ok(()) => Ok(from_output(&o)),
            Err(StepError::NonFinite { field }) => {
                Err(self.set_error(OMRCTL_ERR_NON_FINITE, field, "is not finite"))
            }
            Err(StepError::TimeNotIncreasing) => Err(self.set_error(
                OMRCTL_ERR_TIME_NOT_INCREASING,
                "ticks",
                "did not advance since the previous sample",
            )),
            Err(StepError::IntervalNotPositive) => Err(self.set_error(
                OMRCTL_ERR_INTERVAL,
                "ticks",
                "the interval since the previous sample is not > 0",
            )),
            Err(StepError::IntervalTooLong) => Err(self.set_error(
                OMRCTL_ERR_INTERVAL,
                "ticks",
                "the interval since the previous sample exceeds dt_max",
            )),
            Err(StepError::Overflow { field }) => Err(self.set_error(
                OMRCTL_ERR_OVERFLOW,
                field,
                "overflowed: the inputs are finite but too large",
            )),
        }
    }

    fn last_u(&self) -> Result<[f32; 3], omrctl_status> {
        Ok(a3(&self.timed()?.ctrl.last_u()))
    }

    fn reset(&mut self) -> omrctl_status {
        match self.timed_mut() {
            Ok(t) => {
                t.ctrl.reset();
                t.clock.reset();
            }
            Err(e) => return e,
        }
        self.clear_error();
        OMRCTL_OK
    }

    fn snapshot(&self) -> Result<omrctl_state, omrctl_status> {
        Ok(from_state(self.timed()?.ctrl.state()))
    }

    /// Installs `s` and makes `now_ticks` the clock's reference (the counter restarted
    /// with the reboot the snapshot survived), so the next sample is not rejected.
    fn restore(&mut self, s: &omrctl_state, now_ticks: u32) -> omrctl_status {
        let r = match self.timed_mut() {
            Ok(t) => t.ctrl.restore(to_state(s)).map(|()| {
                t.clock.reset();
                // The first reading of a fresh clock is its reference (interval 0).
                let _ = t.clock.interval(now_ticks);
            }),
            Err(e) => return e,
        };
        self.clear_error();
        match r {
            Ok(()) => OMRCTL_OK,
            Err(e) => self.set_error(OMRCTL_ERR_STATE, e.field, e.reason),
        }
    }
}

fn to_case(case: u32) -> Option<PaperCase> {
    match case {
        OMRCTL_CASE_1 => Some(PaperCase::Case1),
        OMRCTL_CASE_2 => Some(PaperCase::Case2),
        _ => None,
    }
}

// ---------------------------------------------------------------------------------------
// Conversions between the C structs and the core's types.

fn v3(a: [f32; 3]) -> Vector3<f32> {
    Vector3::from(a)
}

fn a3(v: &Vector3<f32>) -> [f32; 3] {
    [v[0], v[1], v[2]]
}

fn to_input(i: &omrctl_input, dt: f32) -> Input<f32> {
    Input {
        dt,
        xi: v3(i.xi),
        xi_dot: v3(i.xi_dot),
        xi_d: v3(i.xi_d),
        xi_d_dot: v3(i.xi_d_dot),
        xi_d_ddot: v3(i.xi_d_ddot),
    }
}

/// Sets one `omrctl_output` field; the switch is `switch_` in C (`switch` is a keyword).
macro_rules! set_output {
    ($c:ident, switch, $v:expr) => {
        $c.switch_ = $v
    };
    ($c:ident, $f:ident, $v:expr) => {
        $c.$f = $v
    };
}

/// `from_output`, generated from the core's output table: a field of the table missing from
/// `omrctl_output` does not compile (and the test `the_header_lists_every_output_field`
/// catches one the table lacks).
macro_rules! c_output {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        fn from_output(o: &Output<f32>) -> omrctl_output {
            let mut c = omrctl_output::default();
            $(set_output!(c, $field, out_kind::$kind(&o.$field));)*
            c
        }

        /// The output table's field names, in C spelling.
        #[cfg(test)]
        pub(crate) const OUTPUT_NAMES: &[&str] = &[$(c_output_name(stringify!($field))),*];
    };
}
omrctl_core::for_each_output!(c_output);

#[cfg(test)]
const fn c_output_name(name: &'static str) -> &'static str {
    if matches!(name.as_bytes(), b"switch") {
        "switch_"
    } else {
        name
    }
}

/// Each output kind as its C value.
mod out_kind {
    use super::{a3, Vector3};
    pub fn vec3(v: &Vector3<f32>) -> [f32; 3] {
        a3(v)
    }
    pub fn scalar(x: &f32) -> f32 {
        *x
    }
    pub fn flag(x: &bool) -> bool {
        *x
    }
}

/// The conversions between the core's state and `omrctl_state`, from the core's state
/// table (`omrctl_core::for_each_state!`), exhaustive both ways.
macro_rules! c_state {
    (est { $($e:ident : $ekind:ident = $edoc:literal),* $(,)? }
     held { $($h:ident : $hkind:ident = $hdoc:literal),* $(,)? }
     count { $($n:ident : $nkind:ident = $ndoc:literal),* $(,)? }) => {
        fn from_state(s: &CtrlState) -> omrctl_state {
            omrctl_state {
                $( $e: state_kind::$ekind::to_c(&s.est.$e), )*
                $( $h: state_kind::$hkind::to_c(&s.$h), )*
                $( $n: s.$n, )*
            }
        }

        fn to_state(s: &omrctl_state) -> CtrlState {
            CtrlState {
                est: Estimates { $( $e: state_kind::$ekind::from_c(&s.$e), )* },
                $( $h: state_kind::$hkind::from_c(&s.$h), )*
                $( $n: s.$n, )*
            }
        }
    };
}
omrctl_core::for_each_state!(c_state);

/// Each state kind to and from its C value (matrices column-major, as nalgebra stores
/// them and the header documents).
mod state_kind {
    macro_rules! matrix {
        ($kind:ident, $rows:expr, $len:ident) => {
            pub mod $kind {
                use crate::$len;
                use nalgebra::SMatrix;
                pub fn to_c(m: &SMatrix<f32, { $rows }, 3>) -> [f32; $len] {
                    let mut a = [0.0; $len];
                    a.copy_from_slice(m.as_slice());
                    a
                }
                pub fn from_c(a: &[f32; $len]) -> SMatrix<f32, { $rows }, 3> {
                    SMatrix::from_column_slice(a)
                }
            }
        };
    }
    matrix!(mat6x3, 6, OMRCTL_THETA_A_LEN);
    matrix!(mat_nb, omrctl_fw_ctl::NB, OMRCTL_THETA_B_LEN);

    pub mod vec3 {
        use crate::{a3, v3, Vector3};
        pub fn to_c(v: &Vector3<f32>) -> [f32; 3] {
            a3(v)
        }
        pub fn from_c(a: &[f32; 3]) -> Vector3<f32> {
            v3(*a)
        }
    }

    pub mod scalar {
        pub fn to_c(x: &f32) -> f32 {
            *x
        }
        pub fn from_c(x: &f32) -> f32 {
            *x
        }
    }
}

fn status_name(s: omrctl_status) -> &'static core::ffi::CStr {
    match s {
        OMRCTL_OK => c"OMRCTL_OK",
        OMRCTL_ERR_NULL => c"OMRCTL_ERR_NULL",
        OMRCTL_ERR_UNINITIALISED => c"OMRCTL_ERR_UNINITIALISED",
        OMRCTL_ERR_CASE => c"OMRCTL_ERR_CASE",
        OMRCTL_ERR_PARAM => c"OMRCTL_ERR_PARAM",
        OMRCTL_ERR_NON_FINITE => c"OMRCTL_ERR_NON_FINITE",
        OMRCTL_ERR_TIME_NOT_INCREASING => c"OMRCTL_ERR_TIME_NOT_INCREASING",
        OMRCTL_ERR_OVERFLOW => c"OMRCTL_ERR_OVERFLOW",
        OMRCTL_ERR_STATE => c"OMRCTL_ERR_STATE",
        OMRCTL_ERR_ABI => c"OMRCTL_ERR_ABI",
        OMRCTL_ERR_INTERVAL => c"OMRCTL_ERR_INTERVAL",
        OMRCTL_ERR_MODEL => c"OMRCTL_ERR_MODEL",
        _ => c"unknown omrctl_status",
    }
}

/// The library is `no_std`: a panic (none is reachable: every input is validated, and
/// the core returns errors rather than panicking) stops here.
#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests;
