//! The `extern "C"` functions. Each turns its raw pointers into a reference or a copy
//! through the helpers below (NULL and alignment checked: `OMRCTL_ERR_NULL`) and
//! hands over to the safe code in lib.rs. This is the only module allowed `unsafe`.
#![allow(unsafe_code)]
// Every function has the same contract (pointers NULL or valid, storage unshared during the
// call); it is stated once, in the header's preamble (cbindgen.toml), not per function.
#![allow(clippy::missing_safety_doc)]

use super::*;
use core::ffi::c_char;

/// `p` as an exclusive reference, `None` if it is NULL or misaligned.
///
/// # Safety
/// A non-NULL, aligned `p` must point to a valid, initialised `T` that nothing else reads
/// or writes while the reference lives.
unsafe fn ref_mut<'a, T>(p: *mut T) -> Option<&'a mut T> {
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: non-NULL and aligned (checked above); valid and unaliased by the contract.
    Some(unsafe { &mut *p })
}

/// `p` as a shared reference, `None` if it is NULL or misaligned.
///
/// # Safety
/// A non-NULL, aligned `p` must point to a valid, initialised `T` that nothing writes
/// while the reference lives.
unsafe fn ref_<'a, T>(p: *const T) -> Option<&'a T> {
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: non-NULL and aligned (checked above); valid and not written by the contract.
    Some(unsafe { &*p })
}

/// A copy of `*p`, `None` if `p` is NULL or misaligned.
///
/// # Safety
/// A non-NULL, aligned `p` must point to a valid, initialised `T`.
unsafe fn read<T: Copy>(p: *const T) -> Option<T> {
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: non-NULL and aligned (checked above); valid by the contract. A copy, so
    // that the caller's object may overlap another argument.
    Some(unsafe { p.read() })
}

/// Writes `v` to `*p` (without reading or dropping what was there); `false` if `p` is
/// NULL or misaligned.
///
/// # Safety
/// A non-NULL, aligned `p` must be valid for a write of a `T`.
unsafe fn write<T>(p: *mut T, v: T) -> bool {
    if p.is_null() || !p.is_aligned() {
        return false;
    }
    // SAFETY: non-NULL and aligned (checked above); writable by the contract.
    unsafe { p.write(v) };
    true
}

/// The `Slot` in the caller's storage. Every field of `Slot` but the `MaybeUninit` one
/// is an integer or a byte array, so any storage content is a valid `Slot`.
///
/// # Safety
/// As for [`ref_mut`], with `c` pointing to a whole `omrctl_controller`.
unsafe fn slot<'a>(c: *mut omrctl_controller) -> Option<&'a mut Slot> {
    // SAFETY: `Slot` fits in `omrctl_controller` with no stricter alignment (asserted in
    // lib.rs); the rest is the caller's contract.
    unsafe { ref_mut(c.cast::<Slot>()) }
}

/// As [`slot`], read-only.
///
/// # Safety
/// As for [`ref_`], with `c` pointing to a whole `omrctl_controller`.
unsafe fn slot_ref<'a>(c: *const omrctl_controller) -> Option<&'a Slot> {
    // SAFETY: as in `slot`.
    unsafe { ref_(c.cast::<Slot>()) }
}

/// Initialises `ctrl` with the paper's controller for `paper_case` (`OMRCTL_CASE_1` or
/// `OMRCTL_CASE_2`): Section 4's gains, initial estimates drawn from [0, 0.2) with seed
/// 2023 (what `omrctl_params_paper` gives), timed by a counter of `tick_period_s` seconds
/// per tick. Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL`, `OMRCTL_ERR_CASE` or
/// `OMRCTL_ERR_PARAM` (a `tick_period_s` that is not in `(0, dt_max]`).
#[no_mangle]
pub unsafe extern "C" fn omrctl_init(
    ctrl: *mut omrctl_controller,
    paper_case: u32,
    tick_period_s: f32,
) -> omrctl_status {
    // SAFETY: the caller passes controller storage (see above).
    let Some(s) = (unsafe { slot(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    match to_case(paper_case) {
        Some(case) => s.init(Ok((
            omrctl_fw_ctl::params(omrctl_fw_ctl::Preset::Paper, case),
            tick_period_s,
        ))),
        None => {
            s.init(Err((
                "paper_case",
                "must be OMRCTL_CASE_1 or OMRCTL_CASE_2",
            )));
            OMRCTL_ERR_CASE
        }
    }
}

/// Fills `*params` with the paper's values for `paper_case`: Section 4's gains, the
/// defaults of docs/derivation.md §8 where the paper is silent, no prior, no projection,
/// and the initial estimates drawn from [0, 0.2) with seed 2023. `tick_period_s` is left
/// 0: set it. Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL` or `OMRCTL_ERR_CASE` (then
/// `*params` is not written).
#[no_mangle]
pub unsafe extern "C" fn omrctl_params_paper(
    paper_case: u32,
    params: *mut omrctl_params,
) -> omrctl_status {
    let Some(case) = to_case(paper_case) else {
        return OMRCTL_ERR_CASE;
    };
    let p = params_to_c(
        &omrctl_fw_ctl::params(omrctl_fw_ctl::Preset::Paper, case),
        0.0,
    );
    // SAFETY: `params` points to an `omrctl_params` to fill.
    if unsafe { write(params, p) } {
        OMRCTL_OK
    } else {
        OMRCTL_ERR_NULL
    }
}

/// Fills `*model` with Section 4's robot (m = 10, J = 0.5, r = 0.05, l = 0.4,
/// a = [0.2, 0.3, 0.4], b = [0.01, 0.015, 0.02]). Returns `OMRCTL_OK` or `OMRCTL_ERR_NULL`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_model_paper(model: *mut omrctl_model) -> omrctl_status {
    // SAFETY: `model` points to an `omrctl_model` to fill.
    if unsafe { write(model, model_to_c(&RobotModel::paper())) } {
        OMRCTL_OK
    } else {
        OMRCTL_ERR_NULL
    }
}

/// The index of the first invalid constant of `*model` in `omrctl_model` viewed as 10
/// doubles (0 = `m`, 1 = `j`, 2 = `r`, 3 = `l`, 4–6 = `a`, 7–9 = `b`), or -1 if every
/// constant is valid (and for a NULL or misaligned `model`).
#[no_mangle]
pub unsafe extern "C" fn omrctl_model_error_index(model: *const omrctl_model) -> i32 {
    // SAFETY: `model` points to an `omrctl_model`; it is copied.
    match unsafe { read(model) } {
        Some(m) => model_error_index(&m),
        None => -1,
    }
}

/// Fills `*params` with the recommended configuration for `paper_case` on the robot
/// `*model` (deviation D9, docs/derivation.md §9): the paper's law started at the model's
/// ϑ_a, the σ-modification centred on it, a projection box around it, the model's
/// damping as a known part of η, and gains tuned as the PID baseline is. Computed in
/// double precision and rounded, as Python's float32 controller is. `tick_period_s` is
/// left 0: set it. Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL`, `OMRCTL_ERR_CASE` or
/// `OMRCTL_ERR_MODEL` (see `omrctl_model_error_index`); on error `*params` is not
/// written. Costs about 12 KiB of flash on a Cortex-M4F (double-precision eigenvalues
/// in software): a firmware may instead store the result as a constant.
#[no_mangle]
pub unsafe extern "C" fn omrctl_params_recommended(
    paper_case: u32,
    model: *const omrctl_model,
    params: *mut omrctl_params,
) -> omrctl_status {
    let Some(case) = to_case(paper_case) else {
        return OMRCTL_ERR_CASE;
    };
    // SAFETY: `model` points to an `omrctl_model`; it is copied.
    let Some(m) = (unsafe { read(model) }) else {
        return OMRCTL_ERR_NULL;
    };
    if params.is_null() || !params.is_aligned() {
        return OMRCTL_ERR_NULL;
    }
    if model_error_index(&m) >= 0 {
        return OMRCTL_ERR_MODEL;
    }
    let Ok(r) = omrctl_fw_ctl::recommended(case, &model_from_c(&m)) else {
        return OMRCTL_ERR_MODEL;
    };
    let p = params_to_c(&r, 0.0);
    // SAFETY: `params` points to an `omrctl_params` to fill (checked non-NULL and aligned).
    unsafe { write(params, p) };
    OMRCTL_OK
}

/// Redraws the initial estimates `theta_a_hat_0` and `theta_b_hat_0` of `*params`, each
/// entry independently from `[lo, hi)` (SplitMix64 with `seed`, in double precision, then
/// rounded; ϑ̂_a first, then ϑ̂_b, each column-major), as `Params.paper(seed=...)` does in
/// Python. The paper's draw is seed 2023 from [0, 0.2). Doubles, because the core draws
/// in double precision: 0.2 as a float would give other estimates. Returns `OMRCTL_OK`,
/// `OMRCTL_ERR_NULL`, or `OMRCTL_ERR_PARAM` if `lo` or `hi` is not finite or `lo > hi`
/// (then `*params` is unchanged).
#[no_mangle]
pub unsafe extern "C" fn omrctl_params_random_estimates(
    params: *mut omrctl_params,
    seed: u64,
    lo: f64,
    hi: f64,
) -> omrctl_status {
    // SAFETY: `params` points to an `omrctl_params`; it is copied, then written back.
    let Some(mut c) = (unsafe { read(params) }) else {
        return OMRCTL_ERR_NULL;
    };
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return OMRCTL_ERR_PARAM;
    }
    // The core's draw, on any parameter set (it depends on nothing else); only the two
    // estimates of `*params` change.
    let p = omrctl_fw_ctl::params(omrctl_fw_ctl::Preset::Paper, PaperCase::Case1)
        .with_random_estimates(seed, lo, hi);
    c.theta_a_hat_0 = kinds::mat6x3::to_c(&p.init.theta_a_hat_0);
    c.theta_b_hat_0 = kinds::mat_nb::to_c(&p.init.theta_b_hat_0);
    // SAFETY: as above.
    unsafe { write(params, c) };
    OMRCTL_OK
}

/// Initialises `ctrl` with `*params` (start from `omrctl_params_paper` or
/// `omrctl_params_recommended`, and set `tick_period_s`). Returns `OMRCTL_OK`,
/// `OMRCTL_ERR_NULL` or `OMRCTL_ERR_PARAM` (the controller is then left uninitialised;
/// `omrctl_error_field` and `omrctl_error_reason` tell what was wrong).
#[no_mangle]
pub unsafe extern "C" fn omrctl_init_params(
    ctrl: *mut omrctl_controller,
    params: *const omrctl_params,
) -> omrctl_status {
    // SAFETY: `params` points to an `omrctl_params`; it is copied.
    let Some(p) = (unsafe { read(params) }) else {
        return OMRCTL_ERR_NULL;
    };
    // SAFETY: the caller passes controller storage.
    let Some(s) = (unsafe { slot(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    s.init(params_from_c(&p))
}

/// One control step: writes the voltages and their parts to `*output`. The interval
/// since the previous sample comes from `input->ticks` (wrap-around handled). Returns
/// `OMRCTL_OK`, or `OMRCTL_ERR_NULL`, `OMRCTL_ERR_UNINITIALISED`, `OMRCTL_ERR_NON_FINITE`,
/// `OMRCTL_ERR_TIME_NOT_INCREASING`, `OMRCTL_ERR_INTERVAL` or `OMRCTL_ERR_OVERFLOW`; on
/// any error `*output` is not written and the controller's state (`omrctl_snapshot`) is
/// exactly what it was: keep applying `omrctl_last_u`. The clock's reference tick moves
/// to this sample unless it was rejected for its data (`OMRCTL_ERR_NON_FINITE`,
/// `OMRCTL_ERR_OVERFLOW`): after a stall or a counter jump the next sample is measured
/// from the rejected one, so the controller resumes at once. `input` may overlap
/// `output`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_step(
    ctrl: *mut omrctl_controller,
    input: *const omrctl_input,
    output: *mut omrctl_output,
) -> omrctl_status {
    // SAFETY: `input` points to an `omrctl_input`; it is copied first.
    let Some(i) = (unsafe { read(input) }) else {
        return OMRCTL_ERR_NULL;
    };
    if output.is_null() || !output.is_aligned() {
        return OMRCTL_ERR_NULL;
    }
    // SAFETY: the caller passes controller storage.
    let Some(s) = (unsafe { slot(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    match s.step(&i) {
        Ok(o) => {
            // SAFETY: `output` points to an `omrctl_output` to fill (checked non-NULL and
            // aligned above).
            unsafe { write(output, o) };
            OMRCTL_OK
        }
        Err(e) => e,
    }
}

/// Writes to `u[0..3]` the voltages of the last accepted step (zero before the first):
/// what to keep applying (zero-order hold) when `omrctl_step` rejects a sample. Returns
/// `OMRCTL_OK`, `OMRCTL_ERR_NULL` or `OMRCTL_ERR_UNINITIALISED`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_last_u(
    ctrl: *const omrctl_controller,
    u: *mut f32,
) -> omrctl_status {
    // SAFETY: the caller passes controller storage; it is only read.
    let Some(s) = (unsafe { slot_ref(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    if u.is_null() || !u.is_aligned() {
        return OMRCTL_ERR_NULL;
    }
    match s.last_u() {
        Ok(v) => {
            // SAFETY: `u` points to 3 writable floats (the contract), non-NULL and aligned
            // (checked above); written as one `[f32; 3]`, whose alignment is a float's.
            unsafe { write(u.cast::<[f32; 3]>(), v) };
            OMRCTL_OK
        }
        Err(e) => e,
    }
}

/// Back to the initial state (initial estimates, no history, the clock without a
/// reference), keeping the parameters. Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL` or
/// `OMRCTL_ERR_UNINITIALISED`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_reset(ctrl: *mut omrctl_controller) -> omrctl_status {
    // SAFETY: the caller passes controller storage.
    let Some(s) = (unsafe { slot(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    s.reset()
}

/// Copies the controller's runtime state to `*state`. Returns `OMRCTL_OK`,
/// `OMRCTL_ERR_NULL` or `OMRCTL_ERR_UNINITIALISED`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_snapshot(
    ctrl: *const omrctl_controller,
    state: *mut omrctl_state,
) -> omrctl_status {
    // SAFETY: the caller passes controller storage; it is only read.
    let Some(s) = (unsafe { slot_ref(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    let snap = match s.snapshot() {
        Ok(v) => v,
        Err(e) => return e,
    };
    // SAFETY: `state` points to an `omrctl_state` to fill.
    if unsafe { write(state, snap) } {
        OMRCTL_OK
    } else {
        OMRCTL_ERR_NULL
    }
}

/// The CRC-32 of `*state`'s values (0 if `state` is NULL or misaligned): store it beside a
/// snapshot and compare it before `omrctl_restore`, so that a state corrupted in storage
/// (a flipped bit usually leaves it finite, which validation cannot tell) is not run. It
/// is the checksum the Rust core (`State::checksum`) computes for the same state. Python's
/// `Snapshot.checksum` also covers its float64 clock reference `t_prev`, which this state
/// does not hold (a restore here takes `now_ticks` instead).
#[no_mangle]
pub unsafe extern "C" fn omrctl_state_checksum(state: *const omrctl_state) -> u32 {
    // SAFETY: `state` points to an `omrctl_state`; it is copied.
    match unsafe { read(state) } {
        Some(s) => to_state(&s).checksum(),
        None => 0,
    }
}

/// Replaces the controller's runtime state by `*state` (taken from a controller with
/// the same parameters, e.g. before a reboot) and makes `now_ticks`, the counter's value
/// now, the clock's reference: the next `omrctl_step` measures its interval from it, so
/// the first sample after a reboot (whose counter restarted) is not rejected. Returns
/// `OMRCTL_OK`, `OMRCTL_ERR_NULL`, `OMRCTL_ERR_UNINITIALISED` or `OMRCTL_ERR_STATE` (a
/// non-finite value or a negative `elapsed`; the state and the clock are then
/// unchanged).
#[no_mangle]
pub unsafe extern "C" fn omrctl_restore(
    ctrl: *mut omrctl_controller,
    state: *const omrctl_state,
    now_ticks: u32,
) -> omrctl_status {
    // SAFETY: `state` points to an `omrctl_state`; it is copied.
    let Some(snap) = (unsafe { read(state) }) else {
        return OMRCTL_ERR_NULL;
    };
    // SAFETY: the caller passes controller storage.
    let Some(s) = (unsafe { slot(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    s.restore(&snap, now_ticks)
}

/// After `OMRCTL_ERR_NON_FINITE`: the index of the offending value in `omrctl_input`
/// viewed as 16 words (0 = `ticks`, never reported, 1–3 = `xi`, 4–6 = `xi_dot`,
/// 7–9 = `xi_d`, 10–12 = `xi_d_dot`, 13–15 = `xi_d_ddot`). -1 after any other result.
#[no_mangle]
pub unsafe extern "C" fn omrctl_error_index(ctrl: *const omrctl_controller) -> i32 {
    // SAFETY: the caller passes controller storage; it is only read.
    match unsafe { slot_ref(ctrl) } {
        Some(s) if s.has_error_fields() => s.err_index,
        _ => -1,
    }
}

/// The field behind the last error of `ctrl` (e.g. `"xi_dot[2]"` after
/// `OMRCTL_ERR_NON_FINITE`, `"ticks"` after `OMRCTL_ERR_INTERVAL`, `"u"` after
/// `OMRCTL_ERR_OVERFLOW`, `"beta"` after `OMRCTL_ERR_PARAM`), or `""`. NUL-terminated; points into `*ctrl` and is valid until
/// its next use.
#[no_mangle]
pub unsafe extern "C" fn omrctl_error_field(ctrl: *const omrctl_controller) -> *const c_char {
    // SAFETY: the caller passes controller storage; it is only read.
    match unsafe { slot_ref(ctrl) } {
        Some(s) if s.has_error_fields() => s.err_field.as_ptr().cast(),
        _ => c"".as_ptr(),
    }
}

/// Why the last error was returned (e.g. `"must be > 1/2 (Theorem 1)"` after
/// `OMRCTL_ERR_PARAM`, `"the interval since the previous sample exceeds dt_max"` after
/// `OMRCTL_ERR_INTERVAL`), or `""`. As `omrctl_error_field`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_error_reason(ctrl: *const omrctl_controller) -> *const c_char {
    // SAFETY: the caller passes controller storage; it is only read.
    match unsafe { slot_ref(ctrl) } {
        Some(s) if s.has_error_fields() => s.err_reason.as_ptr().cast(),
        _ => c"".as_ptr(),
    }
}

/// The status's name, e.g. `"OMRCTL_ERR_NON_FINITE"` (a static string).
#[no_mangle]
pub extern "C" fn omrctl_status_name(status: omrctl_status) -> *const c_char {
    status_name(status).as_ptr()
}

/// `OMRCTL_OK` if the caller's header matches the library (same `OMRCTL_ABI_VERSION`, same
/// struct sizes), else `OMRCTL_ERR_ABI`. Call it through `OMRCTL_ABI_CHECK()`.
#[no_mangle]
pub extern "C" fn omrctl_abi_check(
    abi_version: u32,
    controller_size: usize,
    input_size: usize,
    output_size: usize,
    state_size: usize,
    params_size: usize,
    model_size: usize,
) -> omrctl_status {
    let ours = (
        OMRCTL_ABI_VERSION,
        size_of::<omrctl_controller>(),
        size_of::<omrctl_input>(),
        size_of::<omrctl_output>(),
        size_of::<omrctl_state>(),
        size_of::<omrctl_params>(),
        size_of::<omrctl_model>(),
    );
    if (
        abi_version,
        controller_size,
        input_size,
        output_size,
        state_size,
        params_size,
        model_size,
    ) == ours
    {
        OMRCTL_OK
    } else {
        OMRCTL_ERR_ABI
    }
}

/// The estimator's storage as its `EstSlot` (NULL/misaligned: `None`).
///
/// # Safety
/// As for [`ref_mut`], with `e` pointing to a whole `omrctl_estimator`.
unsafe fn est_slot<'a>(e: *mut omrctl_estimator) -> Option<&'a mut estimator::EstSlot64> {
    // SAFETY: `EstSlot64` fits in `omrctl_estimator` with no stricter alignment (asserted
    // in estimator.rs); every field but the `MaybeUninit` one is valid for any bits.
    unsafe { ref_mut(e.cast::<estimator::EstSlot64>()) }
}

/// As [`est_slot`], read-only.
///
/// # Safety
/// As for [`ref_`], with `e` pointing to a whole `omrctl_estimator`.
unsafe fn est_slot_ref<'a>(e: *const omrctl_estimator) -> Option<&'a estimator::EstSlot64> {
    // SAFETY: as in `est_slot`.
    unsafe { ref_(e.cast::<estimator::EstSlot64>()) }
}

/// The 8-sample estimator's storage as its `EstSlot8` (NULL/misaligned: `None`).
///
/// # Safety
/// As for [`ref_mut`], with `e` pointing to a whole `omrctl_estimator8`.
unsafe fn est8_slot<'a>(e: *mut omrctl_estimator8) -> Option<&'a mut estimator::EstSlot8> {
    // SAFETY: `EstSlot8` fits in `omrctl_estimator8` with no stricter alignment (asserted
    // in estimator.rs); every field but the `MaybeUninit` one is valid for any bits.
    unsafe { ref_mut(e.cast::<estimator::EstSlot8>()) }
}

/// As [`est8_slot`], read-only.
///
/// # Safety
/// As for [`ref_`], with `e` pointing to a whole `omrctl_estimator8`.
unsafe fn est8_slot_ref<'a>(e: *const omrctl_estimator8) -> Option<&'a estimator::EstSlot8> {
    // SAFETY: as in `est8_slot`.
    unsafe { ref_(e.cast::<estimator::EstSlot8>()) }
}

/// `*output = update(*input)` of either estimator: the shared body of the update functions.
///
/// # Safety
/// `input` and `output` as for [`read`] and [`write`].
unsafe fn est_update<const N: usize>(
    s: Option<&mut estimator::EstSlot<N>>,
    input: *const omrctl_estimator_input,
    output: *mut omrctl_estimator_output,
) -> omrctl_status {
    // SAFETY: the caller passes an input.
    let (Some(s), Some(i)) = (s, unsafe { read(input) }) else {
        return OMRCTL_ERR_NULL;
    };
    if output.is_null() || !output.is_aligned() {
        return OMRCTL_ERR_NULL;
    }
    match s.update(&i) {
        Ok(o) => {
            // SAFETY: checked non-NULL and aligned above; writable by the contract.
            unsafe { write(output, o) };
            OMRCTL_OK
        }
        Err(status) => status,
    }
}

/// `init(*params, *model, tick_period_s)` of either estimator.
///
/// # Safety
/// `params` and `model` as for [`read`].
unsafe fn est_init<const N: usize>(
    s: Option<&mut estimator::EstSlot<N>>,
    params: *const omrctl_estimator_params,
    model: *const omrctl_model,
    tick_period_s: f32,
) -> omrctl_status {
    // SAFETY: the caller passes a params struct and a model (copied).
    match (s, unsafe { read(params) }, unsafe { read(model) }) {
        (Some(s), Some(p), Some(m)) => s.init(&p, &m, tick_period_s),
        _ => OMRCTL_ERR_NULL,
    }
}

/// `restore(*state)` of either estimator.
///
/// # Safety
/// `state` as for [`read`].
unsafe fn est_restore<const N: usize>(
    s: Option<&mut estimator::EstSlot<N>>,
    state: *const omrctl_estimator_state,
) -> omrctl_status {
    // SAFETY: the caller passes a state (copied).
    match (s, unsafe { read(state) }) {
        (Some(s), Some(st)) => s.restore(&st),
        _ => OMRCTL_ERR_NULL,
    }
}

/// `reanchor(input->counts, input->ticks)` of either estimator.
///
/// # Safety
/// `input` as for [`read`].
unsafe fn est_reanchor<const N: usize>(
    s: Option<&mut estimator::EstSlot<N>>,
    input: *const omrctl_estimator_input,
) -> omrctl_status {
    // SAFETY: the caller passes an input (copied).
    match (s, unsafe { read(input) }) {
        (Some(s), Some(i)) => s.reanchor(i.counts, i.ticks),
        _ => OMRCTL_ERR_NULL,
    }
}

/// `*state = snapshot()` of either estimator.
///
/// # Safety
/// `state` as for [`write`].
unsafe fn est_snapshot<const N: usize>(
    s: Option<&estimator::EstSlot<N>>,
    state: *mut omrctl_estimator_state,
) -> omrctl_status {
    let Some(s) = s else {
        return OMRCTL_ERR_NULL;
    };
    let snap = match s.snapshot() {
        Ok(v) => v,
        Err(e) => return e,
    };
    // SAFETY: the caller passes a state to fill.
    if unsafe { write(state, snap) } {
        OMRCTL_OK
    } else {
        OMRCTL_ERR_NULL
    }
}

/// Fills `*params` with the estimator's defaults (docs/estimator.md §5). Returns
/// `OMRCTL_OK` or `OMRCTL_ERR_NULL`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator_params_default(
    params: *mut omrctl_estimator_params,
) -> omrctl_status {
    // SAFETY: the caller passes a params struct.
    if unsafe { write(params, estimator::default_params()) } {
        OMRCTL_OK
    } else {
        OMRCTL_ERR_NULL
    }
}

/// Initialises `est` with `params` and the robot `model` (its predictor and wheel
/// geometry), timed by a counter of `tick_period_s` seconds per tick. Returns `OMRCTL_OK`,
/// `OMRCTL_ERR_NULL` or `OMRCTL_ERR_PARAM` (then `est` is uninitialised).
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator_init(
    est: *mut omrctl_estimator,
    params: *const omrctl_estimator_params,
    model: *const omrctl_model,
    tick_period_s: f32,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage, a params struct and a model.
    unsafe { est_init(est_slot(est), params, model, tick_period_s) }
}

/// One update from `*input`; on `OMRCTL_OK` writes `*output`. Errors: `OMRCTL_ERR_NULL`,
/// `OMRCTL_ERR_UNINITIALISED`, `OMRCTL_ERR_NON_FINITE`, `OMRCTL_ERR_PARAM` (an input out
/// of range: an encoder jump beyond `omega_max`, a negative fix age, a fix beyond 1e6),
/// `OMRCTL_ERR_TIME_NOT_INCREASING`, `OMRCTL_ERR_INTERVAL`, `OMRCTL_ERR_OVERFLOW`; the
/// state is then unchanged and `*output` not written.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator_update(
    est: *mut omrctl_estimator,
    input: *const omrctl_estimator_input,
    output: *mut omrctl_estimator_output,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage, an input and an output.
    unsafe { est_update(est_slot(est), input, output) }
}

/// Back to the initial state (the next update is a first one). `OMRCTL_OK`,
/// `OMRCTL_ERR_NULL` or `OMRCTL_ERR_UNINITIALISED`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator_reset(est: *mut omrctl_estimator) -> omrctl_status {
    // SAFETY: the caller passes estimator storage.
    match unsafe { est_slot(est) } {
        Some(s) => s.reset(),
        None => OMRCTL_ERR_NULL,
    }
}

/// Writes the estimator's runtime state without its history to `*state` (see
/// `omrctl_estimator_state`). `OMRCTL_OK`, `OMRCTL_ERR_NULL` or `OMRCTL_ERR_UNINITIALISED`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator_snapshot(
    est: *const omrctl_estimator,
    state: *mut omrctl_estimator_state,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage (only read) and a state to fill.
    unsafe { est_snapshot(est_slot_ref(est), state) }
}

/// Replaces the estimator's runtime state by `*state` (from an estimator with the same
/// parameters, e.g. before a reset) with an empty history: the next update continues
/// from it. Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL`, `OMRCTL_ERR_UNINITIALISED` or
/// `OMRCTL_ERR_STATE` (the core's checks refused it: a non-finite value, a negative
/// variance; the state is then unchanged).
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator_restore(
    est: *mut omrctl_estimator,
    state: *const omrctl_estimator_state,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage and a state (copied).
    unsafe { est_restore(est_slot(est), state) }
}

/// Makes `input->counts` and `input->ticks` the encoders' and the tick counter's
/// reference, changing nothing else (no update: after a stall or a reboot, the next
/// update's interval and encoder increments are measured from this sample). Returns
/// `OMRCTL_OK`, `OMRCTL_ERR_NULL`, `OMRCTL_ERR_UNINITIALISED` or `OMRCTL_ERR_STATE`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator_reanchor(
    est: *mut omrctl_estimator,
    input: *const omrctl_estimator_input,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage and an input (copied).
    unsafe { est_reanchor(est_slot(est), input) }
}

/// `omrctl_estimator_init` for the 8-sample estimator.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator8_init(
    est: *mut omrctl_estimator8,
    params: *const omrctl_estimator_params,
    model: *const omrctl_model,
    tick_period_s: f32,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage, a params struct and a model.
    unsafe { est_init(est8_slot(est), params, model, tick_period_s) }
}

/// `omrctl_estimator_update` for the 8-sample estimator (a fix older than 7 samples is
/// refused: `fix_rejected`).
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator8_update(
    est: *mut omrctl_estimator8,
    input: *const omrctl_estimator_input,
    output: *mut omrctl_estimator_output,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage, an input and an output.
    unsafe { est_update(est8_slot(est), input, output) }
}

/// `omrctl_estimator_reset` for the 8-sample estimator.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator8_reset(est: *mut omrctl_estimator8) -> omrctl_status {
    // SAFETY: the caller passes estimator storage.
    match unsafe { est8_slot(est) } {
        Some(s) => s.reset(),
        None => OMRCTL_ERR_NULL,
    }
}

/// `omrctl_estimator_snapshot` for the 8-sample estimator.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator8_snapshot(
    est: *const omrctl_estimator8,
    state: *mut omrctl_estimator_state,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage (only read) and a state to fill.
    unsafe { est_snapshot(est8_slot_ref(est), state) }
}

/// `omrctl_estimator_restore` for the 8-sample estimator.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator8_restore(
    est: *mut omrctl_estimator8,
    state: *const omrctl_estimator_state,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage and a state (copied).
    unsafe { est_restore(est8_slot(est), state) }
}

/// `omrctl_estimator_reanchor` for the 8-sample estimator.
#[no_mangle]
pub unsafe extern "C" fn omrctl_estimator8_reanchor(
    est: *mut omrctl_estimator8,
    input: *const omrctl_estimator_input,
) -> omrctl_status {
    // SAFETY: the caller passes estimator storage and an input (copied).
    unsafe { est_reanchor(est8_slot(est), input) }
}

/// `*s, *c = sin x, cos x` in float with the core's `sin_cos_f32` (what the Rust firmware
/// computes its on-board references with, so C and Rust agree on every bit). Returns
/// `OMRCTL_OK` or `OMRCTL_ERR_NULL`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_sin_cos_f32(x: f32, s: *mut f32, c: *mut f32) -> omrctl_status {
    if s.is_null() || !s.is_aligned() || c.is_null() || !c.is_aligned() {
        return OMRCTL_ERR_NULL;
    }
    let (sv, cv) = omrctl_core::sin_cos_f32(x);
    // SAFETY: both checked non-NULL and aligned above; writable by the contract.
    unsafe {
        write(s, sv);
        write(c, cv);
    }
    OMRCTL_OK
}

/// Fills `*params` from `n_words` words in the trace format's parameter order
/// (`OMRCTL_PARAM_WORDS` of them: every field of the table, floats as their bits, written
/// on the host, e.g. by a build step, so that a firmware embeds the very bits the host
/// computed without the code that computes them), with `tick_period_s`. Returns
/// `OMRCTL_OK`, `OMRCTL_ERR_NULL`, or `OMRCTL_ERR_PARAM` (`n_words` is not
/// `OMRCTL_PARAM_WORDS`, or a word is no value of its field; `*params` is then not
/// written). The values are validated by `omrctl_init_params`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_params_from_words(
    words: *const u32,
    n_words: usize,
    tick_period_s: f32,
    params: *mut omrctl_params,
) -> omrctl_status {
    if words.is_null() || !words.is_aligned() || params.is_null() || !params.is_aligned() {
        return OMRCTL_ERR_NULL;
    }
    if n_words != OMRCTL_PARAM_WORDS {
        return OMRCTL_ERR_PARAM;
    }
    // SAFETY: non-NULL and aligned (checked above); the caller passes `n_words` readable
    // words, which is the length of the array read.
    let w = unsafe { words.cast::<[u32; OMRCTL_PARAM_WORDS]>().read() };
    match params_of_words(&w, tick_period_s) {
        Some(p) => {
            // SAFETY: checked non-NULL and aligned above; writable by the contract.
            unsafe { write(params, p) };
            OMRCTL_OK
        }
        None => OMRCTL_ERR_PARAM,
    }
}
