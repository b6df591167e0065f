//! Conversions at the Python boundary, all in one place.
//!
//! nalgebra stores matrices column-major, numpy's default is row-major: element `(i, j)`
//! of an `SMatrix` is `a[i, j]` of the numpy array, whatever either layout is. Only the
//! functions here index across the boundary.

use crate::errors::StepError;
use crate::scalar::Scalar;
use nalgebra::{SMatrix, SVector, Vector3};
use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, Element, IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayLikeDyn,
    PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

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
    Array2::from_shape_fn((R, C), |(i, j)| m[(i, j)]).into_pyarray(py)
}

fn shape_str(shape: &[usize]) -> String {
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

/// Any array-like of shape `(R, C)` (lists, tuples, arrays of any real dtype) as a matrix.
/// `what` names it in the error, e.g. "`theta_a_hat_0`".
pub fn mat_from_py<T: Scalar, const R: usize, const C: usize>(
    obj: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<SMatrix<T, R, C>> {
    let a = array_like::<T>(obj, what)?;
    let v = a.as_array();
    if v.shape() != [R, C] {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape ({R}, {C}), got {}",
            shape_str(v.shape())
        )));
    }
    Ok(SMatrix::from_fn(|i, j| v[[i, j]]))
}

/// Any array-like of shape `(N,)` as a vector; with `broadcast`, a scalar fills it.
pub fn vec_from_py<T: Scalar, const N: usize>(
    obj: &Bound<'_, PyAny>,
    what: &str,
    broadcast: bool,
) -> PyResult<SVector<T, N>> {
    let a = array_like::<T>(obj, what)?;
    let v = a.as_array();
    match v.shape() {
        [] if broadcast => Ok(SVector::repeat(v[[]])),
        [n] if *n == N => Ok(SVector::from_fn(|i, _| v[[i]])),
        s => Err(PyValueError::new_err(format!(
            "{what} must have shape ({N},){}, got {}",
            if broadcast { " or be a scalar" } else { "" },
            shape_str(s)
        ))),
    }
}

/// `numpy.asarray(obj, dtype=T)` with an error naming the field.
fn array_like<'py, T: Scalar>(
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<PyArrayLikeDyn<'py, T, AllowTypeChange>> {
    obj.extract::<PyArrayLikeDyn<'py, T, AllowTypeChange>>()
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "{what} must be an array of real numbers: {}",
                e.value(obj.py())
            ))
        })
}

/// Names of the components of each step input, for error messages.
const COMPONENTS: [[&str; 3]; 5] = [
    ["xi[0]", "xi[1]", "xi[2]"],
    ["xi_dot[0]", "xi_dot[1]", "xi_dot[2]"],
    ["xi_d[0]", "xi_d[1]", "xi_d[2]"],
    ["xi_d_dot[0]", "xi_d_dot[1]", "xi_d_dot[2]"],
    ["xi_d_ddot[0]", "xi_d_ddot[1]", "xi_d_ddot[2]"],
];

/// The step inputs in order; `vec3`'s `which` indexes this.
pub const INPUT_NAMES: [&str; 5] = ["xi", "xi_dot", "xi_d", "xi_d_dot", "xi_d_ddot"];

#[inline]
fn real(item: &Bound<'_, PyAny>, which: usize, i: usize) -> PyResult<f64> {
    real_named(item, COMPONENTS[which][i])
}

/// A real number for the input `name`. An int beyond the float range is a real number
/// that is not finite as a float: a `StepError` (a `ValueError`) naming the field, like
/// an infinite float. Anything else that is not a real number is a `TypeError` naming it.
#[inline]
pub fn real_named(item: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    item.extract::<f64>().map_err(|e| not_real(item, name, e))
}

#[cold]
fn not_real(item: &Bound<'_, PyAny>, name: &str, err: PyErr) -> PyErr {
    let py = item.py();
    if err.is_instance_of::<pyo3::exceptions::PyOverflowError>(py) {
        return StepError::new_err(format!(
            "input `{name}` is not finite (out of the float range)"
        ));
    }
    let ty = item
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    PyTypeError::new_err(format!("input `{name}` must be a real number, got {ty}"))
}

#[cold]
fn wrong_length(which: usize, len: usize) -> PyErr {
    StepError::new_err(format!(
        "input `{}` must have length 3, got {len}",
        INPUT_NAMES[which]
    ))
}

/// Step input number `which` (see [`INPUT_NAMES`]) as a vector. The hot path of
/// `Controller.step`: exact lists, tuples and 1-D `float64` arrays are read directly; any
/// other sequence of three reals goes through `len()` and indexing.
#[inline]
pub fn vec3(obj: &Bound<'_, PyAny>, which: usize) -> PyResult<Vector3<f64>> {
    if let Ok(l) = obj.cast_exact::<PyList>() {
        if l.len() != 3 {
            return Err(wrong_length(which, l.len()));
        }
        return Ok(Vector3::new(
            real(&l.get_item(0)?, which, 0)?,
            real(&l.get_item(1)?, which, 1)?,
            real(&l.get_item(2)?, which, 2)?,
        ));
    }
    if let Ok(t) = obj.cast_exact::<PyTuple>() {
        if t.len() != 3 {
            return Err(wrong_length(which, t.len()));
        }
        return Ok(Vector3::new(
            real(&t.get_item(0)?, which, 0)?,
            real(&t.get_item(1)?, which, 1)?,
            real(&t.get_item(2)?, which, 2)?,
        ));
    }
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if a.len() != 3 {
            return Err(wrong_length(which, a.len()));
        }
        let g = |i: usize| a.get_owned([i]).unwrap_or(f64::NAN);
        return Ok(Vector3::new(g(0), g(1), g(2)));
    }
    vec3_generic(obj, which)
}

#[cold]
fn vec3_generic(obj: &Bound<'_, PyAny>, which: usize) -> PyResult<Vector3<f64>> {
    if let Ok(a) = obj.cast::<numpy::PyUntypedArray>() {
        // numpy would cast complex values to float, dropping the imaginary part.
        if a.dtype().kind() == b'c' {
            return Err(PyTypeError::new_err(format!(
                "input `{}` must be an array of real numbers, got complex",
                INPUT_NAMES[which]
            )));
        }
        if a.ndim() != 1 {
            return Err(StepError::new_err(format!(
                "input `{}` must have shape (3,), got {}",
                INPUT_NAMES[which],
                shape_str(a.shape())
            )));
        }
    }
    let len = obj.len().map_err(|_| {
        PyTypeError::new_err(format!(
            "input `{}` must be a sequence of 3 real numbers",
            INPUT_NAMES[which]
        ))
    })?;
    if len != 3 {
        return Err(wrong_length(which, len));
    }
    let mut v = Vector3::zeros();
    for i in 0..3 {
        v[i] = real(&obj.get_item(i)?, which, i)?;
    }
    Ok(v)
}
