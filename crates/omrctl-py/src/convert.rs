//! Conversions at the Python boundary, all in one place, and the type policy they enforce.
//!
//! **The type policy.** A number is a real number: a Python `float` or `int`, or a numpy
//! real floating or integer scalar (or 0-d array). An array is a numpy array of a real
//! floating or integer dtype, or a list or tuple (nested for a matrix) of numbers. Python's
//! and numpy's `bool`, `str`, `bytes`, `dict`, complex numbers, `None` and any other
//! object are refused with a `TypeError` that names the field; a real value of the wrong
//! shape, an int beyond the float range or a count out of range is a `ValueError` naming
//! it. Every binding reads its numbers through [`real`], [`integer`], [`real_array`] (and
//! [`vec_from_py`], [`mat_from_py`], [`vec3`] on top of them) and its fast-path buffers
//! through [`f64_array`], so a new binding type gets the same policy by calling them.
//!
//! nalgebra stores matrices column-major, numpy's default is row-major: element `(i, j)`
//! of an `SMatrix` is `a[i, j]` of the numpy array, whatever either layout is. Only the
//! functions here index across the boundary, and only with `get`, never a panicking index.

use crate::errors::StepError;
use crate::scalar::Scalar;
use nalgebra::{SMatrix, SVector, Vector3};
use numpy::ndarray::{Array2, Dimension};
use numpy::{
    Element, IntoPyArray, PyArray, PyArray1, PyArray2, PyArrayDescr, PyArrayDescrMethods,
    PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyMemoryError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyTuple};

/// A vector as a new 1-D numpy array.
pub fn vec_to_py<'py, T: Element + Copy, const N: usize>(
    py: Python<'py>,
    v: &SVector<T, N>,
) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A matrix as a new C-ordered 2-D numpy array, `a[i, j] = m[(i, j)]`.
pub fn mat_to_py<'py, T: Element + Copy, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &SMatrix<T, R, C>,
) -> Bound<'py, PyArray2<T>> {
    let flat: Vec<T> = (0..R)
        .flat_map(|i| (0..C).filter_map(move |j| m.get((i, j)).copied()))
        .collect();
    match Array2::from_shape_vec((R, C), flat) {
        Ok(a) => a.into_pyarray(py),
        Err(_) => PyArray2::zeros(py, [R, C], false),
    }
}

pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The type name of `v`, for error messages.
pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// `Vec::with_capacity(n)` that reports an allocation failure or a size overflow as a
/// Python `MemoryError` naming `what` instead of aborting the interpreter. Every buffer
/// whose length a caller chooses (a bank's rows and columns) is allocated through it.
pub fn try_vec<T>(n: usize, what: &str) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        PyMemoryError::new_err(format!(
            "cannot allocate {what}: {n} elements of {} bytes",
            core::mem::size_of::<T>()
        ))
    })?;
    Ok(v)
}

// ------------------------------------------------------------------------- numbers

/// A real number for `what` (a description naming the field, e.g. "input `t`" or
/// "Params field `k_s`"), under the type policy. The fast path is a Python `float` (and
/// `numpy.float64`, its subclass); everything else goes through [`real_other`].
#[inline]
pub fn real(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    match obj.cast::<PyFloat>() {
        Ok(f) => Ok(f.value()),
        Err(_) => real_other(obj, what),
    }
}

/// `Some(kind)` of a numpy scalar or 0-d array (numpy's one-letter kind: `f`, `i`, `u`,
/// `b`, `c`, ...), `None` for anything else.
fn numpy_scalar_kind(obj: &Bound<'_, PyAny>) -> PyResult<Option<u8>> {
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        return Ok((a.ndim() == 0).then(|| a.dtype().kind()));
    }
    // `numpy.generic` from numpy itself: the array module of `get_array_module` is
    // `numpy.core.multiarray` under numpy 1.x, which has no `generic`.
    let generic = obj.py().import("numpy")?.getattr("generic")?;
    if !obj.is_instance(&generic)? {
        return Ok(None);
    }
    let dtype = obj.getattr("dtype")?;
    Ok(dtype.cast::<PyArrayDescr>().ok().map(|d| d.kind()))
}

/// Whether numpy's dtype kind `k` is a real number's (floating, signed or unsigned int).
fn real_kind(k: u8) -> bool {
    matches!(k, b'f' | b'i' | b'u')
}

#[cold]
fn real_other(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    if obj.is_instance_of::<PyBool>() {
        return Err(not_real(obj, what));
    }
    if let Ok(i) = obj.cast::<PyInt>() {
        return i.extract::<f64>().map_err(|_| {
            PyValueError::new_err(format!("{what} is not finite (out of the float range)"))
        });
    }
    match numpy_scalar_kind(obj)? {
        Some(k) if real_kind(k) => obj.call_method0("__float__")?.extract::<f64>(),
        _ => Err(not_real(obj, what)),
    }
}

#[cold]
fn not_real(obj: &Bound<'_, PyAny>, what: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "{what} must be a real number, got {}",
        type_name(obj)
    ))
}

/// An integer in `[0, max]` for `what` (a count, a seed, a case): a Python `int` or a
/// numpy integer scalar; bool, float and everything else are a `TypeError` naming it,
/// a value out of range a `ValueError` naming it.
pub fn integer(obj: &Bound<'_, PyAny>, what: &str, max: u64) -> PyResult<u64> {
    let v = signed_integer(obj, what, 0, i128::from(max))?;
    u64::try_from(v).map_err(|_| PyValueError::new_err(format!("{what} is out of range")))
}

/// An integer in `[lo, hi]` for `what` (an index may be negative), under the same
/// policy as [`integer`].
pub fn signed_integer(obj: &Bound<'_, PyAny>, what: &str, lo: i128, hi: i128) -> PyResult<i128> {
    let is_int = !obj.is_instance_of::<PyBool>()
        && (obj.is_instance_of::<PyInt>() || matches!(numpy_scalar_kind(obj)?, Some(b'i' | b'u')));
    if !is_int {
        return Err(PyTypeError::new_err(format!(
            "{what} must be an integer, got {}",
            type_name(obj)
        )));
    }
    let out_of_range = || {
        PyValueError::new_err(format!(
            "{what} must be an integer in [{lo}, {hi}], got {}",
            short_repr(obj)
        ))
    };
    let v: i128 = obj
        .call_method0("__index__")?
        .extract()
        .map_err(|_| out_of_range())?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(out_of_range())
    }
}

/// `repr(obj)` cut to 40 characters (a value in an error message must not be its size).
pub fn short_repr(obj: &Bound<'_, PyAny>) -> String {
    let full = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| format!("a {}", type_name(obj)));
    if full.chars().count() > 40 {
        format!("{}...", full.chars().take(37).collect::<String>())
    } else {
        full
    }
}

// ------------------------------------------------------------------------- arrays

/// Nesting depth beyond which a list is refused before it is walked (the deepest field
/// is a matrix, two levels; a bank's inputs are two as well).
const MAX_NESTING: usize = 4;

/// `obj` as a float64 numpy array of any shape, under the type policy: an array of a
/// real dtype (converted), a list or tuple of numbers (nested for more dimensions, every
/// element checked, so `[True, 0.5]` is refused although numpy would take it), a real
/// number (a 0-d array), or another object numpy turns into an array of a real dtype.
pub fn real_array<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    if let Ok(a) = obj.cast::<PyArrayDyn<f32>>() {
        // Widened here, exactly: numpy's cast would warn about a signalling NaN's bits
        // (a float32 snapshot corrupted in storage), which is refused later anyway.
        let r = a.try_readonly().map_err(|e| borrow_error(what, e))?;
        return Ok(r.as_array().mapv(f64::from).into_pyarray(py));
    }
    let sequence = obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>();
    if sequence {
        check_items(obj, what, 0)?;
    } else if obj.cast::<PyUntypedArray>().is_err() {
        if obj.cast::<PyFloat>().is_ok() || obj.is_instance_of::<PyInt>() {
            let x = real(obj, what)?;
            return Ok(numpy::ndarray::arr0(x).into_dyn().into_pyarray(py));
        }
        if obj.is_instance_of::<PyBool>() {
            return Err(not_real(obj, what));
        }
    }
    let np = numpy::get_array_module(py)?;
    // A list whose every item is real converts as float64 directly: a ragged one is then
    // a ValueError under every numpy (numpy 1.x would otherwise warn and make an object
    // array of it).
    let asarray = np.getattr("asarray")?;
    let converted = if sequence {
        asarray.call1((obj, numpy::dtype::<f64>(py)))
    } else {
        asarray.call1((obj,))
    };
    let a = converted.map_err(|e| {
        if e.is_instance_of::<PyValueError>(py) {
            PyValueError::new_err(format!(
                "{what} must be a rectangular array of real numbers"
            ))
        } else {
            not_real_array(obj, what, None)
        }
    })?;
    let arr = a
        .cast::<PyUntypedArray>()
        .map_err(|_| not_real_array(obj, what, None))?;
    let kind = arr.dtype().kind();
    if !real_kind(kind) {
        return Err(not_real_array(obj, what, Some(arr)));
    }
    let f = a.call_method1("astype", (numpy::dtype::<f64>(py),))?;
    Ok(f.cast::<PyArrayDyn<f64>>()?.clone())
}

/// Every element of a (nested) list or tuple is a real number or an array of a real
/// dtype; depth beyond [`MAX_NESTING`] is refused before going deeper.
fn check_items(obj: &Bound<'_, PyAny>, what: &str, depth: usize) -> PyResult<()> {
    if depth >= MAX_NESTING {
        return Err(PyValueError::new_err(format!(
            "{what} is nested more than {MAX_NESTING} levels deep"
        )));
    }
    for (i, item) in obj.try_iter()?.enumerate() {
        let item = item?;
        if item.is_instance_of::<PyList>() || item.is_instance_of::<PyTuple>() {
            check_items(&item, what, depth + 1)?;
        } else if let Ok(a) = item.cast::<PyUntypedArray>() {
            if !real_kind(a.dtype().kind()) {
                return Err(not_real_array(obj, what, Some(a)));
            }
        } else if real(&item, what).is_err() {
            return Err(PyTypeError::new_err(format!(
                "{what} must hold real numbers only, but item {i} is a {}",
                type_name(&item)
            )));
        }
    }
    Ok(())
}

#[cold]
fn not_real_array(
    obj: &Bound<'_, PyAny>,
    what: &str,
    arr: Option<&Bound<'_, PyUntypedArray>>,
) -> PyErr {
    let got = match arr {
        Some(a) => format!("an array of dtype {}", dtype_name(a)),
        None => format!("a {}", type_name(obj)),
    };
    PyTypeError::new_err(format!(
        "{what} must be real numbers (an array of a real dtype), got {got}"
    ))
}

fn dtype_name(a: &Bound<'_, PyUntypedArray>) -> String {
    a.dtype().to_string()
}

/// A numpy array that must be exactly float64 with `shape` (the fast paths' buffers):
/// `TypeError` naming `what`, the expected shape and dtype for anything else that is not
/// a float64 array, `ValueError` for a float64 array of another shape.
pub fn f64_array<'py, D: Dimension>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArray<f64, D>>> {
    if let Ok(a) = obj.cast::<PyArray<f64, D>>() {
        if a.shape() == shape {
            return Ok(a.clone());
        }
    }
    f64_array_error(obj, what, shape)
}

/// Why `obj` is not a float64 array of `shape` (the cold path of [`f64_array`]).
#[cold]
fn f64_array_error<'py, D: Dimension>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArray<f64, D>>> {
    let expected = || {
        format!(
            "{what} must be a float64 array of shape {}",
            shape_str(shape)
        )
    };
    let a = obj
        .cast::<PyUntypedArray>()
        .map_err(|_| PyTypeError::new_err(format!("{}, got a {}", expected(), type_name(obj))))?;
    if !a.dtype().is_equiv_to(&numpy::dtype::<f64>(obj.py())) {
        return Err(PyTypeError::new_err(format!(
            "{}, got an array of dtype {} and shape {}",
            expected(),
            dtype_name(a),
            shape_str(a.shape())
        )));
    }
    if a.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "{}, got shape {}",
            expected(),
            shape_str(a.shape())
        )));
    }
    obj.cast::<PyArray<f64, D>>()
        .cloned()
        .map_err(|_| PyTypeError::new_err(expected()))
}

/// The message of a fast-path buffer that could not be borrowed.
#[cold]
pub fn borrow_error(what: &str, e: numpy::BorrowError) -> PyErr {
    PyValueError::new_err(match e {
        numpy::BorrowError::NotWriteable => format!("{what} is not writeable"),
        _ => format!("{what} overlaps another argument of the call (or is in use)"),
    })
}

/// Any array-like of shape `(R, C)` under the type policy as a matrix. `what` names it
/// in the error, e.g. "Params field `theta_a_hat_0`".
pub fn mat_from_py<T: Scalar, const R: usize, const C: usize>(
    obj: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<SMatrix<T, R, C>> {
    let a = real_array(obj, what)?;
    let a = a.try_readonly().map_err(|e| borrow_error(what, e))?;
    let v = a.as_array();
    if v.shape() != [R, C] {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape ({R}, {C}), got {}",
            shape_str(v.shape())
        )));
    }
    Ok(SMatrix::from_fn(|i, j| {
        T::narrow(v.get([i, j]).copied().unwrap_or(f64::NAN))
    }))
}

/// Any array-like of shape `(N,)` under the type policy as a vector; with `broadcast`, a
/// scalar fills it.
pub fn vec_from_py<T: Scalar, const N: usize>(
    obj: &Bound<'_, PyAny>,
    what: &str,
    broadcast: bool,
) -> PyResult<SVector<T, N>> {
    let a = real_array(obj, what)?;
    let a = a.try_readonly().map_err(|e| borrow_error(what, e))?;
    let v = a.as_array();
    let at = |i: &[usize]| T::narrow(v.get(i).copied().unwrap_or(f64::NAN));
    match v.shape() {
        [] if broadcast => Ok(SVector::repeat(at(&[]))),
        [n] if *n == N => Ok(SVector::from_fn(|i, _| at(&[i]))),
        s => Err(PyValueError::new_err(format!(
            "{what} must have shape ({N},){}, got {}",
            if broadcast { " or be a scalar" } else { "" },
            shape_str(s)
        ))),
    }
}

// ------------------------------------------------------------------------- step inputs

/// Each step input's components as the errors name them, by input (see [`INPUT_NAMES`]).
const COMPONENTS: [[&str; 3]; 5] = [
    ["input `xi[0]`", "input `xi[1]`", "input `xi[2]`"],
    [
        "input `xi_dot[0]`",
        "input `xi_dot[1]`",
        "input `xi_dot[2]`",
    ],
    ["input `xi_d[0]`", "input `xi_d[1]`", "input `xi_d[2]`"],
    [
        "input `xi_d_dot[0]`",
        "input `xi_d_dot[1]`",
        "input `xi_d_dot[2]`",
    ],
    [
        "input `xi_d_ddot[0]`",
        "input `xi_d_ddot[1]`",
        "input `xi_d_ddot[2]`",
    ],
];

/// The step inputs in order; `vec3`'s `which` indexes this.
pub const INPUT_NAMES: [&str; 5] = ["xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot"];

/// The step inputs as the errors name them, in [`INPUT_NAMES`] order.
pub const INPUT_WHAT: [&str; 5] = [
    "input `xi`",
    "input `xi_dot`",
    "input `xi_d`",
    "input `xi_d_dot`",
    "input `xi_d_ddot`",
];

/// The name of step input `which` for messages.
fn input_what(which: usize) -> &'static str {
    INPUT_WHAT.get(which).copied().unwrap_or("input")
}

/// A step's value error as a `StepError` (a `ValueError`), type errors unchanged: the
/// step's callers catch `StepError` for every rejected value.
#[cold]
pub fn as_step_error(e: PyErr) -> PyErr {
    Python::attach(|py| {
        if e.is_instance_of::<PyValueError>(py) && !e.is_instance_of::<StepError>(py) {
            StepError::new_err(e.value(py).to_string())
        } else {
            e
        }
    })
}

/// A real number for the step input `what`: [`real`], with a value error (an int beyond
/// the float range) raised as a `StepError`.
#[inline]
pub fn real_input(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    real(obj, what).map_err(as_step_error)
}

#[inline]
fn component(item: &Bound<'_, PyAny>, which: usize, i: usize) -> PyResult<f64> {
    let what = COMPONENTS
        .get(which)
        .and_then(|c| c.get(i))
        .copied()
        .unwrap_or("input");
    real_input(item, what)
}

#[cold]
fn wrong_length(which: usize, len: usize) -> PyErr {
    StepError::new_err(format!(
        "{} must have length 3, got {len}",
        input_what(which)
    ))
}

/// Step input number `which` (see [`INPUT_NAMES`]) as a vector. The hot path of
/// `Controller.step`: exact lists, tuples and 1-D `float64` arrays are read directly; any
/// other value goes through [`real_array`] (the type policy) and a shape check.
#[inline]
pub fn vec3(obj: &Bound<'_, PyAny>, which: usize) -> PyResult<Vector3<f64>> {
    if let Ok(l) = obj.cast_exact::<PyList>() {
        if l.len() != 3 {
            return Err(wrong_length(which, l.len()));
        }
        return Ok(Vector3::new(
            component(&l.get_item(0)?, which, 0)?,
            component(&l.get_item(1)?, which, 1)?,
            component(&l.get_item(2)?, which, 2)?,
        ));
    }
    if let Ok(t) = obj.cast_exact::<PyTuple>() {
        if t.len() != 3 {
            return Err(wrong_length(which, t.len()));
        }
        return Ok(Vector3::new(
            component(&t.get_item(0)?, which, 0)?,
            component(&t.get_item(1)?, which, 1)?,
            component(&t.get_item(2)?, which, 2)?,
        ));
    }
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if a.len() != 3 {
            return Err(wrong_length(which, a.len()));
        }
        let g = |i: usize| a.get_owned([i]).unwrap_or(f64::NAN);
        return Ok(Vector3::new(g(0), g(1), g(2)));
    }
    vec3_other(obj, which)
}

#[cold]
fn vec3_other(obj: &Bound<'_, PyAny>, which: usize) -> PyResult<Vector3<f64>> {
    let what = input_what(which);
    // A number is not a vector (a 0-d array is one of the wrong shape, below).
    let is_scalar = obj.cast::<PyFloat>().is_ok() || obj.is_instance_of::<PyInt>();
    if is_scalar {
        return Err(PyTypeError::new_err(format!(
            "{what} must be a sequence of 3 real numbers, got {}",
            type_name(obj)
        )));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        // A list subclass: its items, one by one, like an exact list.
        let len = obj.len()?;
        if len != 3 {
            return Err(wrong_length(which, len));
        }
        let mut v = Vector3::zeros();
        for (i, x) in v.iter_mut().enumerate() {
            *x = component(&obj.get_item(i)?, which, i)?;
        }
        return Ok(v);
    }
    let a = real_array(obj, what).map_err(as_step_error)?;
    match a.shape() {
        [3] => {
            let g = |i: usize| a.get_owned(vec![i]).unwrap_or(f64::NAN);
            Ok(Vector3::new(g(0), g(1), g(2)))
        }
        [n] => Err(wrong_length(which, *n)),
        s => Err(StepError::new_err(format!(
            "{what} must have shape (3,), got {}",
            shape_str(s)
        ))),
    }
}
