//! C interface to the paper controller (`PaperController<f32>`: per-axis FLS, 45 rules)
//! for firmware written in C. Built as `libomrctl_c.a`; the header `include/omrctl.h` is
//! generated from this file by cbindgen (the `header_is_up_to_date` test keeps the two in
//! sync).
//!
//! The crate denies `unsafe_code`. It is allowed in two places only: `ffi.rs`, the
//! `extern "C"` functions, which turn the caller's raw pointers into references after
//! NULL and alignment checks; and `Slot::ctrl{,_mut}`, which read the controller out of
//! its `MaybeUninit` once the initialisation marker says it was written. Everything else
//! is safe Rust on plain `#[repr(C)]` values.
//!
//! The controller lives in caller-provided storage ([`omrctl_controller`], a fixed-size,
//! 8-byte aligned blob: C firmware has no heap). Nothing is global, so any number of
//! controllers can run side by side, and the library never allocates.
#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code)]
#![allow(non_camel_case_types)]

mod ffi;

pub use ffi::*;

use core::mem::{align_of, size_of, MaybeUninit};
use nalgebra::{SMatrix, Vector3};
use omrctl_core::{
    Estimates, Input, Output, PaperCase, PaperParams, ParamError, Realisation, StepError,
};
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
/// and why. The controller is left uninitialised.
pub const OMRCTL_ERR_PARAM: omrctl_status = 4;
/// An input value is NaN or infinite; `omrctl_error_index` gives its index in
/// `omrctl_input` viewed as 16 floats (0 = `t`, 1–3 = `xi`, …, 13–15 = `xi_d_ddot`),
/// `omrctl_error_field` its name (e.g. `"xi_dot[2]"`). The state is unchanged.
pub const OMRCTL_ERR_NON_FINITE: omrctl_status = 5;
/// `t` did not increase strictly since the previous accepted step. The state is
/// unchanged.
pub const OMRCTL_ERR_TIME_NOT_INCREASING: omrctl_status = 6;
/// The inputs were finite but so large that a computed quantity overflowed
/// (`omrctl_error_field` names the first one). The state is unchanged.
pub const OMRCTL_ERR_OVERFLOW: omrctl_status = 7;
/// `omrctl_restore` was given a snapshot with a non-finite value. The state is unchanged.
pub const OMRCTL_ERR_STATE: omrctl_status = 8;
/// `omrctl_abi_check`: the header the caller was compiled with does not match the
/// library.
pub const OMRCTL_ERR_ABI: omrctl_status = 9;

/// Section 4's Case 1: `rho_inf = 0.05`, `alpha_0 = 0.5`.
pub const OMRCTL_CASE_1: u32 = 1;
/// Section 4's Case 2: `rho_inf = 0.02`, `alpha_0 = 1.0`.
pub const OMRCTL_CASE_2: u32 = 2;

/// `omrctl_params.realisation`: backward (implicit) Euler adaptation, the default.
pub const OMRCTL_REALISATION_IMPLICIT: u32 = 0;
/// `omrctl_params.realisation`: forward Euler, the literal transcription (diverges at
/// realistic rates; for comparisons only).
pub const OMRCTL_REALISATION_FORWARD_EULER: u32 = 1;

/// Bumped whenever a type or a function's meaning changes; see `OMRCTL_ABI_CHECK()`.
pub const OMRCTL_ABI_VERSION: u32 = 1;
/// Size of `omrctl_controller` in 64-bit words.
pub const OMRCTL_CONTROLLER_WORDS: usize = 200;
/// Number of fuzzy rules (length of the basis `Y_b`).
pub const OMRCTL_RULES: usize = 45;
/// Elements of ϑ̂_a (6×3) in `omrctl_state`.
pub const OMRCTL_THETA_A_LEN: usize = 18;
/// Elements of ϑ̂_b (45×3) in `omrctl_state`.
pub const OMRCTL_THETA_B_LEN: usize = 135;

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
    /// Time of the sample (s); must increase strictly from step to step. The interval
    /// between steps is the adaptation's time step, so jitter is handled.
    pub t: f32,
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
    /// The adaptive share `switch_weight * u_a` of eq (30), before the limit.
    pub u_a: [f32; 3],
    /// The sliding-mode share `(1 - switch_weight) * u_s` of eq (30), before the limit.
    pub u_s: [f32; 3],
    /// The smooth switch ϱ ∈ [0, 1] of eq (32).
    pub switch_weight: f32,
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
    /// The FLS estimate `eta_hat` of the unknown dynamics (24).
    pub eta_hat: [f32; 3],
    /// Interval since the previous step (0 on the first step, when nothing is adapted).
    pub dt: f32,
    /// The voltage limit scaled `u` down.
    pub saturated: bool,
    /// Some `|e_i| >= x_max * rho_i`: the error is on or outside the funnel wall.
    pub funnel_violated: bool,
}

/// A controller's whole runtime state, as plain data: store it (e.g. in flash before a
/// reboot) and hand it to `omrctl_restore` for a bitwise-equal continuation. Matrices are
/// column-major: `theta_a_hat[i + 6 * j]` is ϑ̂_a(i, j), `theta_b_hat[i + 45 * j]` is
/// ϑ̂_b(i, j). Only meaningful for a controller with the same parameters.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct omrctl_state {
    /// ϑ̂_a, 6×3, column-major.
    pub theta_a_hat: [f32; OMRCTL_THETA_A_LEN],
    /// ϑ̂_b, 45×3, column-major.
    pub theta_b_hat: [f32; OMRCTL_THETA_B_LEN],
    /// The serial-parallel model state `s_hat`.
    pub s_hat: [f32; 3],
    /// The voltage applied since the last step.
    pub u_prev: [f32; 3],
    /// Its adaptive share.
    pub q_u_a_prev: [f32; 3],
    /// Time of the last accepted step.
    pub t_prev: f32,
    /// Time of the first step (`rho` is evaluated at `t - t_0`).
    pub t_0: f32,
    /// Accepted steps since initialisation or reset.
    pub steps: u64,
}

/// The controller's gains and constants, named after the paper's symbols (see the Rust
/// crate omrctl-core, `Params`, for each one's meaning and valid range). Fill it with
/// `omrctl_params_paper`, change what you need, then call `omrctl_init_params`. The fuzzy
/// memberships are the paper's (eq 48).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct omrctl_params {
    /// Seed of the random initial estimates ϑ̂_a(0), ϑ̂_b(0) (paper: 2023).
    pub seed: u64,
    /// They are drawn from `[theta_lo, theta_hi)` (paper: [0, 0.2)). Doubles, as the
    /// core draws them: the paper's 0.2 as a float would give other estimates.
    pub theta_lo: f64,
    /// Upper end of that range.
    pub theta_hi: f64,
    /// λ_s > 0, slope of the sliding variable (eq 20).
    pub lambda_s: f32,
    /// k_s > 0, feedback gain of (27) and (31).
    pub k_s: f32,
    /// γ₁ > 0, adaptation gain of (37).
    pub gamma_1: f32,
    /// γ₂ ≥ 0, weight of the composite terms of (37).
    pub gamma_2: f32,
    /// σ₁ ≥ 0, σ-modification leakage of (37).
    pub sigma_1: f32,
    /// g_o > 0, lower bound of (29).
    pub g_o: f32,
    /// b_max > 0 (or +inf), upper bound on the input gain.
    pub b_max: f32,
    /// w > 0, width of the smooth switch (32).
    pub w: f32,
    /// β > 1/2, gain of the serial-parallel model (35).
    pub beta: f32,
    /// ρ₀ per axis (m, m, rad), eq (15).
    pub rho_0: [f32; 3],
    /// ρ_∞ per axis, `0 < rho_inf < rho_0`.
    pub rho_inf: [f32; 3],
    /// α₀ per axis (1/s) > 0.
    pub alpha_0: [f32; 3],
    /// l > 0 (m), centre-to-wheel distance.
    pub l: f32,
    /// φ ≥ 0, boundary layer of the sliding-mode term (0: sign function).
    pub boundary_layer: f32,
    /// u_max > 0 (V), wheel-voltage limit (+inf: none).
    pub u_max: f32,
    /// x_max ∈ (0, 1), clamp of `|e_i| / rho_i` before eq (18).
    pub x_max: f32,
    /// `OMRCTL_REALISATION_IMPLICIT` or `OMRCTL_REALISATION_FORWARD_EULER`.
    pub realisation: u32,
}

// ---------------------------------------------------------------------------------------
// The storage behind `omrctl_controller`.

/// `Slot::magic` after a successful initialisation: `ctrl` holds a controller.
const INIT_OK: u32 = u32::from_le_bytes(*b"OMRC");
/// `Slot::magic` after a failed initialisation: the error fields are valid, `ctrl` not.
const INIT_FAILED: u32 = u32::from_le_bytes(*b"OMRF");

const FIELD_BYTES: usize = 32;
const REASON_BYTES: usize = 48;

/// What `omrctl_controller` really holds. Every field but `ctrl` is valid for any bit
/// pattern, so a `Slot` may be viewed in storage the caller never initialised; `ctrl` is
/// initialised exactly when `magic == INIT_OK`.
#[repr(C)]
struct Slot {
    magic: u32,
    /// Input index of the last `OMRCTL_ERR_NON_FINITE`, else -1.
    err_index: i32,
    /// NUL-terminated name of the field of the last error ("" if none).
    err_field: [u8; FIELD_BYTES],
    /// NUL-terminated reason of the last `OMRCTL_ERR_PARAM` ("" otherwise).
    err_reason: [u8; REASON_BYTES],
    ctrl: MaybeUninit<Ctrl>,
}

const _: () = assert!(
    size_of::<Slot>() <= size_of::<omrctl_controller>(),
    "raise OMRCTL_CONTROLLER_WORDS"
);
const _: () = assert!(align_of::<Slot>() <= align_of::<omrctl_controller>());
// The C layouts the header promises (no padding surprises; the header test and
// OMRCTL_ABI_CHECK() check the C side).
const _: () = assert!(size_of::<omrctl_input>() == 16 * 4);
const _: () = assert!(size_of::<omrctl_output>() == 30 * 4 + 4);
const _: () = assert!(size_of::<omrctl_state>() == 164 * 4 + 8);
const _: () = assert!(size_of::<CtrlState>() == size_of::<omrctl_state>());
const _: () = assert!(OMRCTL_THETA_B_LEN == OMRCTL_RULES * 3);

/// `s` as a NUL-terminated string in `buf` (cut to fit).
fn put_str<const N: usize>(buf: &mut [u8; N], s: &str) {
    let n = s.len().min(N - 1);
    buf[..n].copy_from_slice(&s.as_bytes()[..n]);
    buf[n..].fill(0);
}

/// The input's 16 floats in `omrctl_input` order, by the core's field names.
const INPUT_NAMES: [&str; 16] = [
    "t",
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
    fn ctrl_mut(&mut self) -> Result<&mut Ctrl, omrctl_status> {
        if self.magic != INIT_OK {
            return Err(OMRCTL_ERR_UNINITIALISED);
        }
        #[allow(unsafe_code)]
        // SAFETY: `magic == INIT_OK` only after `init` wrote `ctrl` (it is set in no other
        // place), and nothing de-initialises `ctrl` without resetting `magic` first.
        Ok(unsafe { self.ctrl.assume_init_mut() })
    }

    fn ctrl(&self) -> Result<&Ctrl, omrctl_status> {
        if self.magic != INIT_OK {
            return Err(OMRCTL_ERR_UNINITIALISED);
        }
        #[allow(unsafe_code)]
        // SAFETY: as in `ctrl_mut`.
        Ok(unsafe { self.ctrl.assume_init_ref() })
    }

    fn clear_error(&mut self) {
        self.err_index = -1;
        // Only after an error: rewriting 80 bytes on every step costs instructions.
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

    fn init(
        &mut self,
        params: Result<PaperParams<f32>, (&'static str, &'static str)>,
    ) -> omrctl_status {
        self.magic = INIT_FAILED;
        self.clear_error();
        let built = match params {
            Ok(p) => Ctrl::new(p).map_err(|e: ParamError| (e.field, e.reason)),
            Err(e) => Err(e),
        };
        match built {
            Ok(c) => {
                self.ctrl.write(c);
                self.magic = INIT_OK;
                OMRCTL_OK
            }
            Err((field, reason)) => self.set_error(OMRCTL_ERR_PARAM, field, reason),
        }
    }

    fn step(&mut self, input: &omrctl_input) -> Result<omrctl_output, omrctl_status> {
        let r = self.ctrl_mut()?.step(&to_input(input));
        self.clear_error();
        match r {
            Ok(o) => Ok(from_output(&o)),
            Err(StepError::NonFinite { field }) => {
                Err(self.set_error(OMRCTL_ERR_NON_FINITE, field, ""))
            }
            Err(StepError::TimeNotIncreasing) => {
                Err(self.set_error(OMRCTL_ERR_TIME_NOT_INCREASING, "t", ""))
            }
            Err(StepError::Overflow { field }) => {
                Err(self.set_error(OMRCTL_ERR_OVERFLOW, field, ""))
            }
        }
    }

    fn reset(&mut self) -> omrctl_status {
        match self.ctrl_mut() {
            Ok(c) => c.reset(),
            Err(e) => return e,
        }
        self.clear_error();
        OMRCTL_OK
    }

    fn snapshot(&self) -> Result<omrctl_state, omrctl_status> {
        Ok(from_state(self.ctrl()?.state()))
    }

    fn restore(&mut self, s: &omrctl_state) -> omrctl_status {
        let r = match self.ctrl_mut() {
            Ok(c) => c.restore(to_state(s)),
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

fn to_input(i: &omrctl_input) -> Input<f32> {
    Input {
        t: i.t,
        xi: v3(i.xi),
        xi_dot: v3(i.xi_dot),
        xi_d: v3(i.xi_d),
        xi_d_dot: v3(i.xi_d_dot),
        xi_d_ddot: v3(i.xi_d_ddot),
    }
}

fn from_output(o: &Output<f32>) -> omrctl_output {
    omrctl_output {
        u: a3(&o.u),
        u_a: a3(&o.u_a),
        u_s: a3(&o.u_s),
        switch_weight: o.switch,
        s: a3(&o.s),
        eps: a3(&o.eps),
        e: a3(&o.e),
        rho: a3(&o.rho),
        det: o.det,
        s_hat: a3(&o.s_hat),
        eta_hat: a3(&o.eta_hat),
        dt: o.dt,
        saturated: o.saturated,
        funnel_violated: o.funnel_violated,
    }
}

fn from_state(s: &CtrlState) -> omrctl_state {
    let mut out = omrctl_state {
        theta_a_hat: [0.0; OMRCTL_THETA_A_LEN],
        theta_b_hat: [0.0; OMRCTL_THETA_B_LEN],
        s_hat: a3(&s.est.s_hat),
        u_prev: a3(&s.u_prev),
        q_u_a_prev: a3(&s.q_u_a_prev),
        t_prev: s.t_prev,
        t_0: s.t_0,
        steps: s.steps,
    };
    // nalgebra's storage is column-major, as the header documents.
    out.theta_a_hat
        .copy_from_slice(s.est.theta_a_hat.as_slice());
    out.theta_b_hat
        .copy_from_slice(s.est.theta_b_hat.as_slice());
    out
}

fn to_state(s: &omrctl_state) -> CtrlState {
    CtrlState {
        est: Estimates {
            theta_a_hat: SMatrix::from_column_slice(&s.theta_a_hat),
            theta_b_hat: SMatrix::from_column_slice(&s.theta_b_hat),
            s_hat: v3(s.s_hat),
        },
        u_prev: v3(s.u_prev),
        q_u_a_prev: v3(s.q_u_a_prev),
        t_prev: s.t_prev,
        t_0: s.t_0,
        steps: s.steps,
    }
}

fn params_paper(case: PaperCase) -> omrctl_params {
    let p = PaperParams::<f32>::paper(case);
    omrctl_params {
        seed: omrctl_core::PAPER_SEED,
        theta_lo: 0.0,
        theta_hi: 0.2,
        lambda_s: p.lambda_s,
        k_s: p.k_s,
        gamma_1: p.gamma_1,
        gamma_2: p.gamma_2,
        sigma_1: p.sigma_1,
        g_o: p.g_o,
        b_max: p.b_max,
        w: p.w,
        beta: p.beta,
        rho_0: a3(&p.rho_0),
        rho_inf: a3(&p.rho_inf),
        alpha_0: a3(&p.alpha_0),
        l: p.l,
        boundary_layer: p.boundary_layer,
        u_max: p.u_max,
        x_max: p.x_max,
        realisation: match p.realisation {
            Realisation::Implicit => OMRCTL_REALISATION_IMPLICIT,
            Realisation::ForwardEuler => OMRCTL_REALISATION_FORWARD_EULER,
        },
    }
}

/// The core's parameters for `c` (validated later by `Ctrl::new`), or the offending field.
fn to_params(c: &omrctl_params) -> Result<PaperParams<f32>, (&'static str, &'static str)> {
    let realisation = match c.realisation {
        OMRCTL_REALISATION_IMPLICIT => Realisation::Implicit,
        OMRCTL_REALISATION_FORWARD_EULER => Realisation::ForwardEuler,
        _ => {
            return Err((
                "realisation",
                "must be OMRCTL_REALISATION_IMPLICIT or _FORWARD_EULER",
            ))
        }
    };
    let mut p = PaperParams::<f32>::paper(PaperCase::Case1);
    p.lambda_s = c.lambda_s;
    p.k_s = c.k_s;
    p.gamma_1 = c.gamma_1;
    p.gamma_2 = c.gamma_2;
    p.sigma_1 = c.sigma_1;
    p.g_o = c.g_o;
    p.b_max = c.b_max;
    p.w = c.w;
    p.beta = c.beta;
    p.rho_0 = v3(c.rho_0);
    p.rho_inf = v3(c.rho_inf);
    p.alpha_0 = v3(c.alpha_0);
    p.l = c.l;
    p.boundary_layer = c.boundary_layer;
    p.u_max = c.u_max;
    p.x_max = c.x_max;
    p.realisation = realisation;
    Ok(p.with_random_estimates(c.seed, c.theta_lo, c.theta_hi))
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
