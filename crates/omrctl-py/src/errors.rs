//! Exceptions. `StepError` and `ParamError` derive from `ValueError`, and their messages
//! are the core's `Display`, which names the offending field; `ConcurrentUseError`
//! derives from `RuntimeError`. (The orphan rule forbids `From<core error> for PyErr`
//! here, so the conversions are plain functions.)

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::{PyClass, PyErr};

create_exception!(
    omrctl,
    StepError,
    PyValueError,
    "A rejected `step()`: a non-finite or mis-shaped input, or a time that did not increase. \
     The message names the field (e.g. \"input `xi_dot[2]` is not finite\"); the \
     controller's state is exactly what it was before the call."
);

create_exception!(
    omrctl,
    ParamError,
    PyValueError,
    "Invalid controller parameters. The message names the field, e.g. \
     \"invalid parameter `rho_inf[1]`: must be < rho_0 (eq 15)\"."
);

/// The message of a core `StepError` as Python sees it. Python passes the time `t`, not
/// the interval, so an interval beyond `dt_max` is reported on `t`.
#[cold]
pub fn step_error_message(e: omrctl_core::StepError) -> String {
    match e {
        omrctl_core::StepError::IntervalTooLong => "input `t` is more than `dt_max` after the \
             previous step (a stalled loop or a clock jump); state unchanged, and the next \
             interval is measured from this `t`"
            .into(),
        omrctl_core::StepError::Overflow { field: "t" } => "input `t` is beyond the clock's \
             range |t| <= 2^52 * dt_max, from which no later step could follow; state unchanged"
            .into(),
        omrctl_core::StepError::TimeNotIncreasing => {
            "input `t` must increase strictly from one step to the next; state unchanged".into()
        }
        e => e.to_string(),
    }
}

/// A core `StepError` as a Python `StepError`.
#[cold]
pub fn step_error(e: omrctl_core::StepError) -> PyErr {
    StepError::new_err(step_error_message(e))
}

/// A core `ParamError` as a Python `ParamError`.
#[cold]
pub fn param_error(e: omrctl_core::ParamError) -> PyErr {
    ParamError::new_err(e.to_string())
}

create_exception!(
    omrctl,
    ConcurrentUseError,
    PyRuntimeError,
    "A controller, bank or estimator used by two threads at once: one object is used by \
     one thread at a time (a controller shared between threads needs a lock; a bank is \
     not stepped from two threads). Raised by the call that overlaps another on the same \
     object, which then changes nothing; objects of their own run in parallel."
);

#[cold]
fn concurrent_use(what: &str) -> PyErr {
    ConcurrentUseError::new_err(format!(
        "this {what} is in use by another call (another thread): one {what} is used by \
         one thread at a time; nothing was changed"
    ))
}

/// `slf` borrowed for a call that changes it; `ConcurrentUseError` naming `what` (the
/// Python class) when another call holds it. Every binding type's mutating methods take
/// `slf: &Bound<Self>` and borrow through this.
pub fn exclusive<'py, T: PyClass<Frozen = pyo3::pyclass::boolean_struct::False>>(
    slf: &Bound<'py, T>,
    what: &str,
) -> PyResult<PyRefMut<'py, T>> {
    slf.try_borrow_mut().map_err(|_| concurrent_use(what))
}

/// `slf` borrowed for a call that reads it; `ConcurrentUseError` when a call that
/// changes it is running (a bank's step, without the GIL, in another thread).
pub fn shared<'py, T: PyClass>(slf: &Bound<'py, T>, what: &str) -> PyResult<PyRef<'py, T>> {
    slf.try_borrow().map_err(|_| concurrent_use(what))
}
