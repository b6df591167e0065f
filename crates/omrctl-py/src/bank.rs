//! `ControllerBank`: N independent controllers stepped in one call, with the GIL released
//! while they run, and `BankOutput`, the step's results as (N, 3) and (N,) arrays.

use crate::controller::{write_flat, OUTPUT_FIELDS, OUTPUT_SIZE};
use crate::convert::{
    as_step_error, borrow_error, f64_array, integer, real_array, real_input, shape_str,
    signed_integer, try_vec, type_name, INPUT_WHAT,
};
use crate::errors::{exclusive, param_error, shared, StepError};
use crate::kinds;
use crate::params::PyParams;
use crate::scalar::{Dtype, Scalar};
use crate::snapshot::PySnapshot;
use crate::timed::Timed;
use nalgebra::Vector3;
use numpy::ndarray::{ArrayView2, Ix2, Ix3};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use omrctl_core::{Input, Output, PaperParams};
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The class name that `ConcurrentUseError` messages give.
const NAME: &str = "ControllerBank";

/// A bank of N controllers of one dtype, each with its own parameters and state.
///
/// `ControllerBank(params, n=None, dtype="float64")`: `params` is one `Params` (then `n`
/// is required) or a sequence of N `Params`.
#[pyclass(module = "omrctl", name = "ControllerBank")]
pub struct PyControllerBank {
    rows: Rows,
    /// The parameters as given: one entry shared by every row, or one per row.
    params: Vec<PaperParams<f64>>,
    n: usize,
}

/// The controllers, one `Vec` per dtype so that a row takes only its own type's size.
enum Rows {
    F64(Vec<Timed<f64>>),
    F32(Vec<Timed<f32>>),
}

/// The largest bank of `T` rows: one whose rows' bytes fit in an `isize` (Rust's limit on
/// one allocation). A larger `n` is a `ValueError`; a smaller one that the machine cannot
/// hold is a `MemoryError` ([`try_vec`]).
pub fn max_rows<T: Scalar>() -> usize {
    (isize::MAX as usize) / core::mem::size_of::<Timed<T>>().max(1)
}

/// `n` controllers from `params`, which has one entry per row or one for all.
fn build<T: Scalar>(params: &[PaperParams<f64>], n: usize) -> PyResult<Vec<Timed<T>>> {
    if n > max_rows::<T>() {
        return Err(PyValueError::new_err(format!(
            "ControllerBank `n` = {n} is beyond the largest bank of {} controllers \
             ({} rows of {} bytes fit in the address space)",
            T::DTYPE.name(),
            max_rows::<T>(),
            core::mem::size_of::<Timed<T>>()
        )));
    }
    let what = format!("ControllerBank `n` = {n} controllers");
    let mut rows = try_vec(n, &what)?;
    if let [p] = params {
        let c = Timed::new(p).map_err(param_error)?;
        rows.extend(core::iter::repeat_n(c, n));
        return Ok(rows);
    }
    for (i, p) in params.iter().enumerate() {
        rows.push(
            Timed::new(p)
                .map_err(|e| crate::errors::ParamError::new_err(format!("params[{i}]: {e}")))?,
        );
    }
    Ok(rows)
}

/// Steps every row; runs without the GIL.
fn step_rows<T: Scalar>(rows: &mut [Timed<T>], inputs: &[(f64, Input<f64>)], cols: &mut Columns) {
    for (c, (t, i)) in rows.iter_mut().zip(inputs) {
        cols.push(c.step(*t, i));
    }
}

/// Steps every row into its `OUTPUT_SIZE` floats of `out`; returns the rejected rows
/// (`failed` has room for every row, so pushing never allocates).
fn step_rows_into<T: Scalar>(
    rows: &mut [Timed<T>],
    inputs: &[(f64, Input<f64>)],
    out: &mut [f64],
    failed: &mut Vec<(usize, omrctl_core::StepError)>,
) {
    for (i, ((c, (t, inp)), o)) in rows
        .iter_mut()
        .zip(inputs)
        .zip(out.chunks_exact_mut(OUTPUT_SIZE))
        .enumerate()
    {
        match c.step(*t, inp) {
            Ok(r) => write_flat(&r, o),
            Err(e) => {
                o.fill(f64::NAN);
                failed.push((i, e));
            }
        }
    }
}

/// Row `i` of an (N, 3) view as a vector (shapes are checked before).
#[inline]
fn row3(v: &ArrayView2<'_, f64>, i: usize) -> Vector3<f64> {
    let at = |j: usize| v.get([i, j]).copied().unwrap_or(f64::NAN);
    Vector3::new(at(0), at(1), at(2))
}

/// The step's inputs of all rows, copied out of the numpy arrays (under the type policy
/// of [`crate::convert`]) so that stepping can run without the GIL.
fn gather(
    n: usize,
    t: &Bound<'_, PyAny>,
    vecs: [&Bound<'_, PyAny>; 5],
) -> PyResult<Vec<(f64, Input<f64>)>> {
    let times = times(n, t)?;
    let mut arrays = Vec::with_capacity(5);
    for (obj, what) in vecs.into_iter().zip(INPUT_WHAT) {
        let a = real_array(obj, what).map_err(as_step_error)?;
        if a.shape() != [n, 3] {
            return Err(StepError::new_err(format!(
                "{what} must have shape ({n}, 3), got {}",
                shape_str(a.shape())
            )));
        }
        let a = a
            .try_readonly()
            .map_err(|e| as_step_error(borrow_error(what, e)))?;
        arrays.push(a);
    }
    let views: Vec<ArrayView2<'_, f64>> = arrays
        .iter()
        .filter_map(|a| a.as_array().into_dimensionality::<Ix2>().ok())
        .collect();
    let [xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot] = views.as_slice() else {
        return Err(StepError::new_err("the bank's inputs must be 2-D arrays"));
    };
    let mut out = try_vec(n, "the bank's inputs")?;
    out.extend(times.iter().enumerate().map(|(i, t)| {
        (
            *t,
            Input {
                dt: 0.0,
                xi: row3(xi, i),
                xi_dot: row3(xi_dot, i),
                xi_d: row3(xi_d, i),
                xi_d_dot: row3(xi_d_dot, i),
                xi_d_ddot: row3(xi_d_ddot, i),
            },
        )
    }));
    Ok(out)
}

/// `t` as N times: a real number is used for every row, else an array of shape (N,).
fn times(n: usize, t: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    const WHAT: &str = "input `t`";
    let is_array = t
        .cast::<PyUntypedArray>()
        .map(|a| a.ndim() > 0)
        .unwrap_or(false)
        || t.is_instance_of::<PyList>()
        || t.is_instance_of::<pyo3::types::PyTuple>();
    let mut out = try_vec(n, "the bank's times")?;
    if !is_array {
        let x = real_input(t, WHAT)?;
        out.extend(core::iter::repeat_n(x, n));
        return Ok(out);
    }
    let a = real_array(t, WHAT).map_err(as_step_error)?;
    if a.shape() != [n] {
        return Err(StepError::new_err(format!(
            "{WHAT} must be a real number or have shape ({n},), got {}",
            shape_str(a.shape())
        )));
    }
    let a = a
        .try_readonly()
        .map_err(|e| as_step_error(borrow_error(WHAT, e)))?;
    out.extend(a.as_array().iter().copied());
    Ok(out)
}

/// The results of all rows of one step, in row order.
struct Columns {
    rows: Vec<Result<Output<f64>, omrctl_core::StepError>>,
}

impl Columns {
    fn for_rows(n: usize) -> PyResult<Self> {
        Ok(Self {
            rows: try_vec(n, "the bank's outputs")?,
        })
    }

    #[inline]
    fn push(&mut self, r: Result<Output<f64>, omrctl_core::StepError>) {
        self.rows.push(r);
    }
}

macro_rules! py_bank_output {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        /// One bank step's results: every `Output` field as an array with one row per
        /// controller ((N, 3) vectors, (N,) scalars and flags; NaN or False in failed
        /// rows), plus `ok` (N,) and `error`, a list with the rejection message of each
        /// failed row (None where `ok`).
        #[pyclass(frozen, module = "omrctl", name = "BankOutput")]
        pub struct PyBankOutput {
            $(
                #[doc = $doc]
                #[pyo3(get)]
                $field: Py<PyAny>,
            )*
            /// Row stepped, (N,) bool.
            #[pyo3(get)]
            ok: Py<PyArray1<bool>>,
            /// Rejection message per row (None where `ok`).
            #[pyo3(get)]
            error: Py<PyList>,
        }

        impl Columns {
            fn into_py(self, py: Python<'_>) -> PyResult<PyBankOutput> {
                let rows = &self.rows;
                let n = rows.len();
                let ok = |i: usize| rows.get(i).and_then(|r| r.as_ref().ok());
                Ok(PyBankOutput {
                    $($field: kinds::column::$kind(py, n, |i| ok(i).map(|o| o.$field))?.unbind(),)*
                    ok: kinds::column::flag(py, n, |i| Some(ok(i).is_some()))?.cast_into::<PyArray1<bool>>()?.unbind(),
                    error: PyList::new(
                        py,
                        rows.iter().map(|r| r.as_ref().err().map(|e| crate::errors::step_error_message(*e))),
                    )?
                    .unbind(),
                })
            }
        }
    };
}
omrctl_core::for_each_output!(py_bank_output);

impl PyControllerBank {
    fn len(&self) -> usize {
        self.n
    }

    /// Row `i` (an integer under the type policy; negative from the end).
    fn row_index(&self, i: &Bound<'_, PyAny>) -> PyResult<usize> {
        let i = signed_integer(
            i,
            "controller index `i`",
            i128::from(i64::MIN),
            i128::from(i64::MAX),
        )?;
        self.index(isize::try_from(i).unwrap_or(isize::MAX))
    }

    fn index(&self, i: isize) -> PyResult<usize> {
        let n = self.len() as isize;
        let j = if i < 0 { i + n } else { i };
        if (0..n).contains(&j) {
            Ok(j as usize)
        } else {
            Err(PyIndexError::new_err(format!(
                "controller index {i} out of range for a bank of {n}"
            )))
        }
    }

    /// The bank's `params` argument as a list of parameters, and `n`.
    fn params_arg(
        params: &Bound<'_, PyAny>,
        n: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(Vec<PaperParams<f64>>, usize)> {
        let n = match n {
            Some(n) if !n.is_none() => {
                let v = integer(n, "ControllerBank `n`", u64::MAX)?;
                Some(usize::try_from(v).map_err(|_| {
                    PyValueError::new_err(format!(
                        "ControllerBank `n` = {v} is beyond this machine's address space"
                    ))
                })?)
            }
            _ => None,
        };
        if let Ok(p) = params.cast::<PyParams>() {
            let n = n.ok_or_else(|| {
                PyValueError::new_err("n is required when params is a single Params")
            })?;
            return Ok((vec![p.get().p], n));
        }
        let mut v = Vec::new();
        for item in params
            .try_iter()
            .map_err(|_| PyTypeError::new_err("params must be a Params or a sequence of Params"))?
        {
            let item = item?;
            let p = item.cast::<PyParams>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "params[{}] must be a Params, got {}",
                    v.len(),
                    type_name(&item)
                ))
            })?;
            v.push(p.get().p);
        }
        if let Some(n) = n {
            if n != v.len() {
                return Err(PyValueError::new_err(format!(
                    "n = {n} but {} Params were given",
                    v.len()
                )));
            }
        }
        let n = v.len();
        Ok((v, n))
    }
}

#[pymethods]
impl PyControllerBank {
    #[new]
    #[pyo3(signature = (params, n = None, dtype = None))]
    fn new(
        params: &Bound<'_, PyAny>,
        n: Option<&Bound<'_, PyAny>>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let dtype = match dtype {
            Some(d) => Dtype::from_py(d)?,
            None => Dtype::F64,
        };
        let (list, n) = Self::params_arg(params, n)?;
        if n == 0 {
            return Err(PyValueError::new_err(
                "a bank needs at least one controller",
            ));
        }
        let rows = match dtype {
            Dtype::F64 => Rows::F64(build(&list, n)?),
            Dtype::F32 => Rows::F32(build(&list, n)?),
        };
        Ok(Self {
            rows,
            params: list,
            n,
        })
    }

    /// Steps every controller once. `t` is a real number or shape (N,); the vectors have
    /// shape (N, 3) (arrays of any real dtype, or lists of real numbers). A row whose step
    /// is rejected keeps its state, gets `ok[i] = False`, its message in `error[i]` and
    /// NaN outputs; the other rows are stepped as usual. A mis-shaped input raises
    /// `StepError`, a value that is not real numbers `TypeError`, and steps nothing.
    /// The GIL is released while the rows step, so other Python threads run meanwhile;
    /// a call on the same bank from another thread meanwhile raises `ConcurrentUseError`.
    #[pyo3(signature = (t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot))]
    #[allow(clippy::too_many_arguments)]
    fn step(
        slf: &Bound<'_, Self>,
        t: &Bound<'_, PyAny>,
        xi: &Bound<'_, PyAny>,
        xi_dot: &Bound<'_, PyAny>,
        xi_d: &Bound<'_, PyAny>,
        xi_d_dot: &Bound<'_, PyAny>,
        xi_d_ddot: &Bound<'_, PyAny>,
    ) -> PyResult<PyBankOutput> {
        let py = slf.py();
        let n = shared(slf, NAME)?.len();
        let inputs = gather(n, t, [xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot])?;
        let mut cols = Columns::for_rows(n)?;
        let mut this = exclusive(slf, NAME)?;
        let rows = &mut this.rows;
        let c = &mut cols;
        py.detach(move || match rows {
            Rows::F64(r) => step_rows(r, &inputs, c),
            Rows::F32(r) => step_rows(r, &inputs, c),
        });
        drop(this);
        cols.into_py(py)
    }

    /// The fast path of `step`: inputs from `inputs`, a float64 array of shape (N, 5, 3)
    /// (per row: ξ, ξ̇, ξ_d, ξ̇_d, ξ̈_d), outputs written into `out`, a writeable
    /// C-contiguous float64 array of shape (N, `Output.SIZE`) in the layout of
    /// `Output.layout()`; a rejected row keeps its state and its `out` row is NaN. Returns
    /// `(row, message)` of each rejected row (empty when all stepped). Wrong arrays raise
    /// `TypeError`/`ValueError` naming the argument, its shape and dtype. The GIL is
    /// released while the rows step.
    fn step_into(
        slf: &Bound<'_, Self>,
        t: &Bound<'_, PyAny>,
        inputs: &Bound<'_, PyAny>,
        out: &Bound<'_, PyAny>,
    ) -> PyResult<Vec<(usize, String)>> {
        const INPUTS: &str = "step_into: `inputs`";
        const OUT: &str = "step_into: `out`";
        let py = slf.py();
        let n = shared(slf, NAME)?.len();
        let times = times(n, t)?;
        let inputs = f64_array::<Ix3>(inputs, INPUTS, &[n, 5, 3])?;
        let inputs = inputs.try_readonly().map_err(|e| borrow_error(INPUTS, e))?;
        let out = f64_array::<Ix2>(out, OUT, &[n, OUTPUT_SIZE])?;
        let v = inputs.as_array();
        let at = |i: usize, k: usize, j: usize| v.get([i, k, j]).copied().unwrap_or(f64::NAN);
        let row = |i: usize, k: usize| Vector3::new(at(i, k, 0), at(i, k, 1), at(i, k, 2));
        let mut gathered = try_vec(n, "the bank's inputs")?;
        gathered.extend(times.iter().enumerate().map(|(i, t)| {
            (
                *t,
                Input {
                    dt: 0.0,
                    xi: row(i, 0),
                    xi_dot: row(i, 1),
                    xi_d: row(i, 2),
                    xi_d_dot: row(i, 3),
                    xi_d_ddot: row(i, 4),
                },
            )
        }));
        let mut out = out.try_readwrite().map_err(|e| borrow_error(OUT, e))?;
        let flat = out.as_slice_mut().map_err(|_| {
            PyValueError::new_err("step_into: `out` must be a C-contiguous float64 array")
        })?;
        let mut failed = try_vec(n, "the bank's rejections")?;
        let mut this = exclusive(slf, NAME)?;
        let rows = &mut this.rows;
        let f = &mut failed;
        py.detach(move || match rows {
            Rows::F64(r) => step_rows_into(r, &gathered, flat, f),
            Rows::F32(r) => step_rows_into(r, &gathered, flat, f),
        });
        Ok(failed
            .into_iter()
            .map(|(i, e)| (i, crate::errors::step_error_message(e)))
            .collect())
    }

    /// Back to the initial state: controller `i` only, or all of them.
    #[pyo3(signature = (i = None))]
    fn reset(slf: &Bound<'_, Self>, i: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let mut this = exclusive(slf, NAME)?;
        let range = match i.filter(|i| !i.is_none()) {
            Some(i) => {
                let i = this.row_index(i)?;
                i..i + 1
            }
            None => 0..this.len(),
        };
        match &mut this.rows {
            Rows::F64(r) => r
                .iter_mut()
                .skip(range.start)
                .take(range.len())
                .for_each(Timed::reset),
            Rows::F32(r) => r
                .iter_mut()
                .skip(range.start)
                .take(range.len())
                .for_each(Timed::reset),
        }
        Ok(())
    }

    /// A copy of controller `i`'s state.
    fn snapshot(slf: &Bound<'_, Self>, i: &Bound<'_, PyAny>) -> PyResult<PySnapshot> {
        let this = shared(slf, NAME)?;
        let i = this.row_index(i)?;
        let snap = match &this.rows {
            Rows::F64(r) => r.get(i).map(PySnapshot::of),
            Rows::F32(r) => r.get(i).map(PySnapshot::of),
        };
        snap.ok_or_else(|| PyIndexError::new_err(format!("controller index {i} out of range")))
    }

    /// Restores controller `i` from `snapshot` (same rules as `Controller.restore`).
    fn restore(
        slf: &Bound<'_, Self>,
        i: &Bound<'_, PyAny>,
        snapshot: PyRef<'_, PySnapshot>,
    ) -> PyResult<()> {
        let mut this = exclusive(slf, NAME)?;
        let i = this.row_index(i)?;
        let missing = || PyIndexError::new_err(format!("controller index {i} out of range"));
        match &mut this.rows {
            Rows::F64(r) => snapshot.restore_into(r.get_mut(i).ok_or_else(missing)?),
            Rows::F32(r) => snapshot.restore_into(r.get_mut(i).ok_or_else(missing)?),
        }
    }

    /// The parameters of every controller.
    #[getter]
    fn params(slf: &Bound<'_, Self>) -> PyResult<Vec<PyParams>> {
        let this = shared(slf, NAME)?;
        let mut out = try_vec(this.n, "the bank's parameters")?;
        match this.params.as_slice() {
            [p] => out.extend(core::iter::repeat_n(PyParams { p: *p }, this.n)),
            ps => out.extend(ps.iter().map(|p| PyParams { p: *p })),
        }
        Ok(out)
    }

    /// "float64" or "float32".
    #[getter]
    fn dtype(slf: &Bound<'_, Self>) -> PyResult<&'static str> {
        Ok(shared(slf, NAME)?.dtype_name())
    }

    fn __len__(slf: &Bound<'_, Self>) -> PyResult<usize> {
        Ok(shared(slf, NAME)?.len())
    }

    fn __repr__(slf: &Bound<'_, Self>) -> PyResult<String> {
        let this = shared(slf, NAME)?;
        Ok(format!(
            "ControllerBank(n={}, dtype='{}')",
            this.len(),
            this.dtype_name()
        ))
    }
}

impl PyControllerBank {
    fn dtype_name(&self) -> &'static str {
        match self.rows {
            Rows::F64(_) => f64::DTYPE.name(),
            Rows::F32(_) => f32::DTYPE.name(),
        }
    }
}

#[pymethods]
impl PyBankOutput {
    /// Every `Output` field plus `ok` and `error`, by name.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(slf.py());
        for name in OUTPUT_FIELDS.iter().chain(&["ok", "error"]) {
            d.set_item(name, slf.getattr(*name)?)?;
        }
        Ok(d)
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.error.bind(py).len()
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let errors = self.error.bind(py);
        let failed = errors.iter().filter(|e| !e.is_none()).count();
        format!("BankOutput(n={}, failed={failed})", errors.len())
    }
}
