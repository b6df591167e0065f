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
/// 2023. Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL` or `OMRCTL_ERR_CASE`.
#[no_mangle]
pub unsafe extern "C" fn omrctl_init(
    ctrl: *mut omrctl_controller,
    paper_case: u32,
) -> omrctl_status {
    // SAFETY: the caller passes controller storage (see above).
    let Some(s) = (unsafe { slot(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    match paper_case_params(paper_case) {
        Some(p) => s.init(Ok(p)),
        None => {
            s.init(Err((
                "paper_case",
                "must be OMRCTL_CASE_1 or OMRCTL_CASE_2",
            )));
            OMRCTL_ERR_CASE
        }
    }
}

fn paper_case_params(case: u32) -> Option<PaperParams<f32>> {
    to_case(case).map(PaperParams::paper)
}

/// Fills `*params` with the paper's values for `paper_case`, as `omrctl_init` uses them.
/// Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL` or `OMRCTL_ERR_CASE` (then `*params` is not
/// written).
#[no_mangle]
pub unsafe extern "C" fn omrctl_params_paper(
    paper_case: u32,
    params: *mut omrctl_params,
) -> omrctl_status {
    let Some(case) = to_case(paper_case) else {
        return OMRCTL_ERR_CASE;
    };
    // SAFETY: `params` points to an `omrctl_params` to fill.
    if unsafe { write(params, params_paper(case)) } {
        OMRCTL_OK
    } else {
        OMRCTL_ERR_NULL
    }
}

/// Initialises `ctrl` with `*params` (start from `omrctl_params_paper`). Returns
/// `OMRCTL_OK`, `OMRCTL_ERR_NULL` or `OMRCTL_ERR_PARAM` (the controller is then left
/// uninitialised; `omrctl_error_field` and `omrctl_error_reason` tell what was wrong).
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
    s.init(to_params(&p))
}

/// One control step: writes the voltages and their parts to `*output`. Returns
/// `OMRCTL_OK`, or `OMRCTL_ERR_NULL`, `OMRCTL_ERR_UNINITIALISED`, `OMRCTL_ERR_NON_FINITE`,
/// `OMRCTL_ERR_TIME_NOT_INCREASING` or `OMRCTL_ERR_OVERFLOW`; on any error `*output` is
/// not written and the controller's state is exactly what it was. `input` may overlap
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

/// Back to the initial state (initial estimates, no history), keeping the parameters.
/// Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL` or `OMRCTL_ERR_UNINITIALISED`.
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

/// Replaces the controller's runtime state by `*state` (taken from a controller with
/// the same parameters). Returns `OMRCTL_OK`, `OMRCTL_ERR_NULL`,
/// `OMRCTL_ERR_UNINITIALISED` or `OMRCTL_ERR_STATE` (a non-finite value; the state is
/// then unchanged).
#[no_mangle]
pub unsafe extern "C" fn omrctl_restore(
    ctrl: *mut omrctl_controller,
    state: *const omrctl_state,
) -> omrctl_status {
    // SAFETY: `state` points to an `omrctl_state`; it is copied.
    let Some(snap) = (unsafe { read(state) }) else {
        return OMRCTL_ERR_NULL;
    };
    // SAFETY: the caller passes controller storage.
    let Some(s) = (unsafe { slot(ctrl) }) else {
        return OMRCTL_ERR_NULL;
    };
    s.restore(&snap)
}

/// After `OMRCTL_ERR_NON_FINITE`: the index of the offending value in `omrctl_input`
/// viewed as 16 floats (0 = `t`, 1–3 = `xi`, 4–6 = `xi_dot`, 7–9 = `xi_d`,
/// 10–12 = `xi_d_dot`, 13–15 = `xi_d_ddot`). -1 after any other result.
#[no_mangle]
pub unsafe extern "C" fn omrctl_error_index(ctrl: *const omrctl_controller) -> i32 {
    // SAFETY: the caller passes controller storage; it is only read.
    match unsafe { slot_ref(ctrl) } {
        Some(s) if s.has_error_fields() => s.err_index,
        _ => -1,
    }
}

/// The field behind the last error of `ctrl` (e.g. `"xi_dot[2]"` after
/// `OMRCTL_ERR_NON_FINITE`, `"u"` after `OMRCTL_ERR_OVERFLOW`, `"beta"` after
/// `OMRCTL_ERR_PARAM`), or `""`. NUL-terminated; points into `*ctrl` and is valid until
/// its next use.
#[no_mangle]
pub unsafe extern "C" fn omrctl_error_field(ctrl: *const omrctl_controller) -> *const c_char {
    // SAFETY: the caller passes controller storage; it is only read.
    match unsafe { slot_ref(ctrl) } {
        Some(s) if s.has_error_fields() => s.err_field.as_ptr().cast(),
        _ => c"".as_ptr(),
    }
}

/// Why the last `OMRCTL_ERR_PARAM` or `OMRCTL_ERR_STATE` was returned (e.g.
/// `"must be > 1/2 (Theorem 1)"`), or `""`. As `omrctl_error_field`.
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
) -> omrctl_status {
    let ours = (
        OMRCTL_ABI_VERSION,
        size_of::<omrctl_controller>(),
        size_of::<omrctl_input>(),
        size_of::<omrctl_output>(),
        size_of::<omrctl_state>(),
        size_of::<omrctl_params>(),
    );
    if (
        abi_version,
        controller_size,
        input_size,
        output_size,
        state_size,
        params_size,
    ) == ours
    {
        OMRCTL_OK
    } else {
        OMRCTL_ERR_ABI
    }
}
