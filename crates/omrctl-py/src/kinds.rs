//! How each kind of parameter field (the `kind` column of `omrctl_core::for_each_param!`)
//! crosses the Python boundary: read as a Python value, written from one with an error
//! naming the field, and shown in `repr`. One module per kind, all with the same three
//! functions, so that the generated code in `params.rs` is the same for every field:
//! `get` (the Python value), `set` (from a Python value, the error naming the field) and
//! `repr`.
#![allow(missing_docs)]

pub use crate::convert::type_name;
use crate::convert::{mat_from_py, mat_to_py, real, vec_from_py, vec_to_py};
use nalgebra::{SMatrix, Vector3};
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBool;

/// `Err` naming `what` and the fields of `names` that `d` lacks (`from_dict`'s check).
pub fn require_fields(
    d: &Bound<'_, pyo3::types::PyDict>,
    names: &[&str],
    what: &str,
) -> PyResult<()> {
    let missing: Vec<&str> = names
        .iter()
        .copied()
        .filter(|f| !d.contains(*f).unwrap_or(false))
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{what}.from_dict: missing field(s) {}",
            missing.join(", ")
        )))
    }
}

/// Floats in the form Python's `repr` prints them.
pub fn fmt_floats(xs: &[f64]) -> String {
    let parts: Vec<String> = xs.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", parts.join(", "))
}

/// An output column of `n` rows of one kind, as a numpy array ((n, 3) or (n,)), with
/// NaN (false for flags) in the rows that failed; `row(i)` is row `i`'s value. The
/// buffers are allocated with [`crate::convert::try_vec`] (a `MemoryError`, not an abort).
pub mod column {
    use super::*;
    use crate::convert::try_vec;
    use numpy::ndarray::{Array1, Array2};
    use numpy::IntoPyArray;
    pub fn vec3<'py>(
        py: Python<'py>,
        n: usize,
        row: impl Fn(usize) -> Option<Vector3<f64>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let len = n
            .checked_mul(3)
            .ok_or_else(|| PyValueError::new_err("output column too long"))?;
        let mut data = try_vec(len, "an output column")?;
        for i in 0..n {
            let v = row(i).unwrap_or_else(|| Vector3::repeat(f64::NAN));
            data.extend_from_slice(v.as_slice());
        }
        let a = Array2::from_shape_vec((n, 3), data)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any())
    }
    pub fn scalar<'py>(
        py: Python<'py>,
        n: usize,
        row: impl Fn(usize) -> Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut data = try_vec(n, "an output column")?;
        data.extend((0..n).map(|i| row(i).unwrap_or(f64::NAN)));
        Ok(Array1::from_vec(data).into_pyarray(py).into_any())
    }
    pub fn flag<'py>(
        py: Python<'py>,
        n: usize,
        row: impl Fn(usize) -> Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut data = try_vec(n, "an output column")?;
        data.extend((0..n).map(|i| row(i).unwrap_or(false)));
        Ok(Array1::from_vec(data).into_pyarray(py).into_any())
    }
}

/// A real number under the type policy of [`crate::convert`].
pub mod scalar {
    use super::*;
    pub fn get<'py>(py: Python<'py>, x: &f64) -> PyResult<Bound<'py, PyAny>> {
        Ok(x.into_pyobject(py)?.into_any())
    }
    pub fn set(x: &mut f64, v: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
        *x = real(v, what)?;
        Ok(())
    }
    pub fn repr(x: &f64) -> String {
        format!("{x:?}")
    }
}

/// Three reals (per axis or per wheel); a scalar fills all three.
pub mod vec3 {
    use super::*;
    pub fn get<'py>(py: Python<'py>, x: &Vector3<f64>) -> PyResult<Bound<'py, PyAny>> {
        Ok(vec_to_py(py, x).into_any())
    }
    pub fn set(x: &mut Vector3<f64>, v: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
        *x = vec_from_py::<f64, 3>(v, what, true)?;
        Ok(())
    }
    pub fn repr(x: &Vector3<f64>) -> String {
        fmt_floats(x.as_slice())
    }
}

/// A bool (not an int).
pub mod flag {
    use super::*;
    pub fn get<'py>(py: Python<'py>, x: &bool) -> PyResult<Bound<'py, PyAny>> {
        Ok(PyBool::new(py, *x).to_owned().into_any())
    }
    pub fn set(x: &mut bool, v: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
        *x = v.cast::<PyBool>().map(|b| b.is_true()).map_err(|_| {
            PyTypeError::new_err(format!("{what} must be a bool, got {}", type_name(v)))
        })?;
        Ok(())
    }
    pub fn repr(x: &bool) -> String {
        if *x { "True" } else { "False" }.into()
    }
}

/// An enum as one of its names.
macro_rules! named_enum {
    ($module:ident, $ty:ty, $($variant:path => $name:literal),+ $(,)?) => {
        /// A string naming the variant.
        pub mod $module {
            use super::*;
            /// The variant's name.
            pub fn name(x: &$ty) -> &'static str {
                match x { $($variant => $name),+ }
            }
            pub fn get<'py>(py: Python<'py>, x: &$ty) -> PyResult<Bound<'py, PyAny>> {
                Ok(name(x).into_pyobject(py)?.into_any())
            }
            pub fn set(x: &mut $ty, v: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
                if !v.is_instance_of::<pyo3::types::PyString>() {
                    let names = [$(concat!("\"", $name, "\"")),+].join(" or ");
                    return Err(PyTypeError::new_err(format!(
                        "{what} must be the string {names}, got {}",
                        type_name(v)
                    )));
                }
                *x = match v.extract::<String>().as_deref() {
                    $(Ok($name) => $variant,)+
                    _ => {
                        let names = [$(concat!("\"", $name, "\"")),+].join(" or ");
                        return Err(PyValueError::new_err(format!(
                            "{what} must be {names}, got {}",
                            crate::convert::short_repr(v)
                        )));
                    }
                };
                Ok(())
            }
            pub fn repr(x: &$ty) -> String {
                format!("'{}'", name(x))
            }
        }
    };
}
named_enum!(realisation, omrctl_core::Realisation,
    omrctl_core::Realisation::Implicit => "implicit",
    omrctl_core::Realisation::ForwardEuler => "forward_euler");
named_enum!(leak, omrctl_core::Leak,
    omrctl_core::Leak::Zero => "zero",
    omrctl_core::Leak::Prior => "prior");

/// A fixed-shape matrix, as a 2-D array of that shape.
macro_rules! matrix_kind {
    ($module:ident, $rows:expr) => {
        /// A matrix of fixed shape.
        pub mod $module {
            use super::*;
            pub fn get<'py>(
                py: Python<'py>,
                x: &SMatrix<f64, { $rows }, 3>,
            ) -> PyResult<Bound<'py, PyAny>> {
                Ok(mat_to_py(py, x).into_any())
            }
            pub fn set(
                x: &mut SMatrix<f64, { $rows }, 3>,
                v: &Bound<'_, PyAny>,
                what: &str,
            ) -> PyResult<()> {
                *x = mat_from_py::<f64, { $rows }, 3>(v, what)?;
                Ok(())
            }
            pub fn repr(_: &SMatrix<f64, { $rows }, 3>) -> String {
                format!("<{}x3 array>", $rows)
            }
        }
    };
}
matrix_kind!(mat6x3, 6);
matrix_kind!(mat_nb, crate::scalar::NB);

/// A fixed-length array of reals (memberships); widths also take a scalar for all.
macro_rules! array_kind {
    ($module:ident, $n:expr) => {
        /// An array of fixed length.
        pub mod $module {
            use super::*;
            pub fn get<'py>(py: Python<'py>, x: &[f64; $n]) -> PyResult<Bound<'py, PyAny>> {
                Ok(PyArray1::from_slice(py, x).into_any())
            }
            pub fn set(x: &mut [f64; $n], v: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
                *x = vec_from_py::<f64, $n>(v, what, what.contains("widths"))?.into();
                Ok(())
            }
            pub fn repr(x: &[f64; $n]) -> String {
                fmt_floats(x)
            }
        }
    };
}
array_kind!(arr5, 5);
array_kind!(arr3, 3);
