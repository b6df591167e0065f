//! `EstimatorParams`, `Estimator`, `EstimatorOutput` and `EstimatorSnapshot`: the core's
//! `estimate` module. The parameter fields and the output getters are generated from the
//! core's tables `for_each_estimator_param!` and `for_each_estimator_output!` through the
//! same `kinds` modules as the controller's. Runs in `f64`.

use crate::convert::{integer, real, real_array, signed_integer, try_vec, vec_from_py, vec_to_py};
use crate::errors::param_error;
use crate::errors::{exclusive, shared};
use crate::kinds;
use crate::model::PyRobotModel;
use nalgebra::Vector3;
use numpy::PyArray1;
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use omrctl_core::DEFAULT_HORIZON;
use omrctl_core::{
    DefaultEstimator, EstimateError, EstimatorInput, EstimatorOutput, EstimatorParams,
    EstimatorState, PoseFix, RobotModel,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

create_exception!(
    omrctl,
    EstimatorError,
    PyValueError,
    "A rejected `Estimator.update()`: a non-finite or out-of-range input, or a time that \
     did not increase. The message names the field; the estimator's state is exactly what \
     it was before the call."
);

#[cold]
fn estimate_error(e: EstimateError) -> PyErr {
    let msg = match e {
        EstimateError::IntervalNotPositive => {
            "input `t` must increase strictly from one update to the next; state unchanged"
                .to_string()
        }
        EstimateError::IntervalTooLong => {
            "input `t` is more than `dt_max` after the previous update; state unchanged".to_string()
        }
        e => e.to_string(),
    };
    EstimatorError::new_err(msg)
}

/// Estimator parameters (immutable; derive variants with `replace`). Defaults in
/// docs/estimator.md §5.
#[pyclass(frozen, module = "omrctl", name = "EstimatorParams")]
#[derive(Clone, Debug)]
pub struct PyEstimatorParams {
    /// The master copy.
    pub p: EstimatorParams<f64>,
}

fn unknown_field(name: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "EstimatorParams has no field `{name}` (fields: {})",
        FIELDS.join(", ")
    ))
}

macro_rules! py_estimator_params {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        /// Every field, in the order of the core's table.
        pub const FIELDS: &[&str] = &[$(stringify!($field),)*];
        /// `(field, kind, doc)` of every field.
        pub const FIELD_TABLE: &[(&str, &str, &str)] = &[$((stringify!($field), stringify!($kind), $doc),)*];

        impl PyEstimatorParams {
            fn get<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
                match name {
                    $(stringify!($field) => kinds::$kind::get(py, &self.p.$field),)*
                    _ => Err(unknown_field(name)),
                }
            }
            fn set(&mut self, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
                let what = format!("EstimatorParams field `{name}`");
                match name {
                    $(stringify!($field) => kinds::$kind::set(&mut self.p.$field, v, &what),)*
                    _ => Err(unknown_field(name)),
                }
            }
            fn repr_fields(&self) -> Vec<String> {
                vec![$(format!("{}={}", stringify!($field), kinds::$kind::repr(&self.p.$field)),)*]
            }
        }

        #[pymethods]
        impl PyEstimatorParams {
            /// The defaults of docs/estimator.md §5, with `changes` applied (as `replace`).
            #[new]
            #[pyo3(signature = (**changes))]
            fn new(changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                Self { p: EstimatorParams::default() }.replace(changes)
            }

            /// A copy with the given fields replaced. Unknown names raise `TypeError`.
            #[pyo3(signature = (**changes))]
            fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                let mut out = self.clone();
                if let Some(d) = changes {
                    for (k, v) in d.iter() {
                        let k: String = k.extract()?;
                        out.set(&k, &v)?;
                    }
                }
                Ok(out)
            }

            /// Raises `ParamError` naming the first invalid field.
            fn validate(&self) -> PyResult<()> {
                self.p.validate().map_err(param_error)
            }

            /// Every field by name.
            fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                for name in FIELDS {
                    d.set_item(*name, self.get(py, name)?)?;
                }
                Ok(d)
            }

            /// The inverse of `to_dict`: needs every field, and no others.
            #[staticmethod]
            fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
                kinds::require_fields(d, FIELDS, "EstimatorParams")?;
                Self { p: EstimatorParams::default() }.replace(Some(d))
            }

            /// The names of every field, in order.
            #[classattr]
            #[pyo3(name = "FIELDS")]
            fn fields_attr<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
                PyTuple::new(py, FIELDS)
            }

            /// `(name, kind, description)` of every field, from the core's table.
            #[staticmethod]
            fn schema() -> Vec<(&'static str, &'static str, &'static str)> {
                FIELD_TABLE.to_vec()
            }

            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
                let py = slf.py();
                let ctor = py.get_type::<Self>().getattr("from_dict")?;
                let d = slf.get().to_dict(py)?;
                PyTuple::new(py, [ctor, PyTuple::new(py, [d])?.into_any()])
            }

            fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
                self.p == other.p
            }

            #[classattr]
            const __hash__: Option<Py<PyAny>> = None;

            fn __repr__(&self) -> String {
                format!("EstimatorParams({})", self.repr_fields().join(", "))
            }

            $(
                #[doc = $doc]
                #[getter]
                fn $field<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                    kinds::$kind::get(py, &self.p.$field)
                }
            )*
        }
    };
}
omrctl_core::for_each_estimator_param!(py_estimator_params);

/// How an output kind reads in Python (`flag3`: a tuple of three bools).
mod out_kind {
    use super::*;
    pub fn vec3<'py>(py: Python<'py>, x: &Vector3<f64>) -> PyResult<Bound<'py, PyAny>> {
        Ok(vec_to_py(py, x).into_any())
    }
    pub fn scalar<'py>(py: Python<'py>, x: &f64) -> PyResult<Bound<'py, PyAny>> {
        Ok(x.into_pyobject(py)?.into_any())
    }
    pub fn flag<'py>(py: Python<'py>, x: &bool) -> PyResult<Bound<'py, PyAny>> {
        Ok(pyo3::types::PyBool::new(py, *x).to_owned().into_any())
    }
    pub fn flag3<'py>(py: Python<'py>, x: &[bool; 3]) -> PyResult<Bound<'py, PyAny>> {
        Ok(PyTuple::new(py, x.iter().copied())?.into_any())
    }
}

/// What one `Estimator.update` estimated (every field of the core's output table).
#[pyclass(frozen, module = "omrctl", name = "EstimatorOutput")]
pub struct PyEstimatorOutput {
    o: EstimatorOutput<f64>,
}

macro_rules! py_estimator_output {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        const OUTPUT_TABLE: &[(&str, &str, &str)] = &[$((stringify!($field), stringify!($kind), $doc),)*];

        #[pymethods]
        impl PyEstimatorOutput {
            $(
                #[doc = $doc]
                #[getter]
                fn $field<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                    out_kind::$kind(py, &self.o.$field)
                }
            )*

            /// `(name, kind, description)` of every output, from the core's table.
            #[staticmethod]
            fn schema() -> Vec<(&'static str, &'static str, &'static str)> {
                OUTPUT_TABLE.to_vec()
            }

            /// Every output by name.
            fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                $(d.set_item(stringify!($field), out_kind::$kind(py, &self.o.$field)?)?;)*
                Ok(d)
            }

            /// Alias of `slipping`: the per-wheel slip flags.
            #[getter]
            fn slip_flags<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                out_kind::flag3(py, &self.o.slipping)
            }

            fn __repr__(&self) -> String {
                format!(
                    "EstimatorOutput(xi={:?}, xi_dot={:?}, slip={:?}, slipping={:?})",
                    self.o.xi.as_slice(),
                    self.o.xi_dot.as_slice(),
                    self.o.slip.as_slice(),
                    self.o.slipping
                )
            }
        }
    };
}
omrctl_core::for_each_estimator_output!(py_estimator_output);

/// A copy of an estimator's runtime state, with the time of its last update.
#[pyclass(frozen, module = "omrctl", name = "EstimatorSnapshot")]
#[derive(Clone)]
pub struct PyEstimatorSnapshot {
    state: EstimatorState<f64, DEFAULT_HORIZON>,
    t_prev: Option<f64>,
}

#[pymethods]
impl PyEstimatorSnapshot {
    /// CRC-32 of the state (the core's `EstimatorState::checksum`) and of `t_prev`.
    #[getter]
    fn checksum(&self) -> u32 {
        let mut c = omrctl_core::crc::Crc32::new();
        c.update(&self.state.checksum().to_le_bytes());
        c.update(&self.t_prev.unwrap_or(f64::NAN).to_bits().to_le_bytes());
        c.finish()
    }

    /// The gyro-bias estimate held in the state.
    #[getter]
    fn gyro_bias(&self) -> f64 {
        self.state.x[3]
    }

    /// The pose held in the state.
    #[getter]
    fn xi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.state.pose)
    }

    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        let bits = |s: &PyEstimatorSnapshot| s.t_prev.map(f64::to_bits);
        self.state == other.state && bits(self) == bits(&other)
    }

    #[classattr]
    const __hash__: Option<Py<PyAny>> = None;
}

/// The state estimator of `omrctl_core::estimate` (docs/estimator.md).
///
/// `Estimator(params=None, model=None)`: `params` an `EstimatorParams` (default: the
/// defaults), `model` the `RobotModel` of the predictor and of the wheel geometry
/// (default `RobotModel.paper()`).
#[pyclass(module = "omrctl", name = "Estimator")]
pub struct PyEstimator {
    core: Box<DefaultEstimator<f64>>,
    t_prev: Option<f64>,
}

/// A counter as Python gives it (any integer, e.g. a numpy int64, negative too), reduced
/// modulo 2³² (the core's wrapping counters).
fn counter(item: &Bound<'_, PyAny>, i: usize) -> PyResult<u32> {
    let what = format!("input `counts[{i}]`");
    let v = signed_integer(item, &what, i128::from(i64::MIN), i128::from(u64::MAX))?;
    u32::try_from(v.rem_euclid(1i128 << 32))
        .map_err(|_| PyValueError::new_err(format!("{what} is out of range")))
}

fn counts_of(obj: &Bound<'_, PyAny>) -> PyResult<[u32; 3]> {
    let n = obj
        .len()
        .map_err(|_| PyTypeError::new_err("input `counts` must be a sequence of three integers"))?;
    if n != 3 {
        return Err(EstimatorError::new_err(format!(
            "input `counts` must have 3 entries, got {n}"
        )));
    }
    let mut out = [0u32; 3];
    for (i, o) in out.iter_mut().enumerate() {
        *o = counter(&obj.get_item(i)?, i)?;
    }
    Ok(out)
}

fn pose_fix_of(obj: &Bound<'_, PyAny>) -> PyResult<PoseFix<f64>> {
    let bad = || {
        PyTypeError::new_err("input `pose_fix` must be ((x, y, theta), age) or (x, y, theta, age)")
    };
    let n = obj.len().map_err(|_| bad())?;
    match n {
        2 => Ok(PoseFix {
            xi: vec_from_py::<f64, 3>(&obj.get_item(0)?, "input `pose_fix.xi`", false)?,
            age: real(&obj.get_item(1)?, "input `pose_fix.age`")?,
        }),
        4 => {
            let f = |i: usize, name: &str| real(&obj.get_item(i)?, name);
            Ok(PoseFix {
                xi: Vector3::new(
                    f(0, "input `pose_fix.xi[0]`")?,
                    f(1, "input `pose_fix.xi[1]`")?,
                    f(2, "input `pose_fix.xi[2]`")?,
                ),
                age: f(3, "input `pose_fix.age`")?,
            })
        }
        _ => Err(bad()),
    }
}

#[pymethods]
impl PyEstimator {
    #[new]
    #[pyo3(signature = (params = None, model = None))]
    fn new(
        params: Option<PyRef<'_, PyEstimatorParams>>,
        model: Option<PyRef<'_, PyRobotModel>>,
    ) -> PyResult<Self> {
        let p = params.map(|p| p.p).unwrap_or_default();
        let m = model.map(|m| m.m).unwrap_or_else(RobotModel::paper);
        Ok(Self {
            core: Box::new(DefaultEstimator::new(p, m).map_err(param_error)?),
            t_prev: None,
        })
    }

    /// One update at time `t` (s, strictly increasing): `counts` the three encoder
    /// counters (integers, wrapping modulo 2³²), `gyro_z` the rate gyro (rad/s), `u` the
    /// voltages applied over the last interval (for the model predictor), `pose_fix`
    /// `((x, y, theta), age)` or `(x, y, theta, age)`. Raises `EstimatorError` (a
    /// `ValueError`) naming the field; the state is then unchanged.
    #[pyo3(signature = (t, counts, gyro_z, u = None, pose_fix = None))]
    fn update(
        &mut self,
        t: &Bound<'_, PyAny>,
        counts: &Bound<'_, PyAny>,
        gyro_z: &Bound<'_, PyAny>,
        u: Option<&Bound<'_, PyAny>>,
        pose_fix: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyEstimatorOutput> {
        let t = real(t, "input `t`")?;
        if !t.is_finite() {
            return Err(EstimatorError::new_err(
                "input `t` is not finite; state unchanged",
            ));
        }
        let dt = match self.t_prev {
            Some(tp) => t - tp,
            None => 0.0,
        };
        let input = EstimatorInput {
            dt,
            counts: counts_of(counts)?,
            gyro_z: real(gyro_z, "input `gyro_z`")?,
            u: u.filter(|u| !u.is_none())
                .map(|u| vec_from_py::<f64, 3>(u, "input `u`", false))
                .transpose()?,
            pose_fix: pose_fix
                .filter(|f| !f.is_none())
                .map(pose_fix_of)
                .transpose()?,
        };
        let o = self.core.update(&input).map_err(estimate_error)?;
        self.t_prev = Some(t);
        Ok(PyEstimatorOutput { o })
    }

    /// A copy of the runtime state.
    fn snapshot(&self) -> PyEstimatorSnapshot {
        PyEstimatorSnapshot {
            state: self.core.snapshot(),
            t_prev: self.t_prev,
        }
    }

    /// Replaces the state by `snapshot`; `ParamError` for an invalid one (state kept).
    fn restore(&mut self, snapshot: PyRef<'_, PyEstimatorSnapshot>) -> PyResult<()> {
        self.core.restore(snapshot.state).map_err(param_error)?;
        self.t_prev = snapshot.t_prev;
        Ok(())
    }

    /// Back to the initial state; the next update is a first one.
    fn reset(&mut self) {
        self.core.reset();
        self.t_prev = None;
    }

    /// The parameters.
    #[getter]
    fn params(&self) -> PyEstimatorParams {
        PyEstimatorParams {
            p: *self.core.params(),
        }
    }
}

/// A bank of N estimators (one robot each), updated in one call with the GIL released.
///
/// `EstimatorBank(n, params=None, model=None)`; `update(t, counts, gyro_z, u=None,
/// pose_fix=None)` takes `counts` (N, 3) integers, `gyro_z` (N,), `u` (N, 3) or None and
/// `pose_fix` (N, 4) rows `(x, y, theta, age)` with NaN rows for "no fix", or None. It
/// returns a dict of the output table's fields as (N, 3) / (N,) arrays (NaN, False in the
/// rows that failed), plus `failed` (N,) and `errors` (the message per failed row, else
/// None). A failed row keeps its state.
#[pyclass(module = "omrctl", name = "EstimatorBank")]
pub struct PyEstimatorBank {
    rows: Vec<DefaultEstimator<f64>>,
    t_prev: Vec<Option<f64>>,
}

/// `counts` of a bank: an (N, 3) array of integers (numpy integer dtype, or nested lists
/// of Python ints), each reduced modulo 2³².
fn int_rows(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<[u32; 3]>> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("asarray", (obj,))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "i" && kind != "u" {
        return Err(PyTypeError::new_err(format!(
            "input `counts` must be integers of shape ({n}, 3), got dtype kind '{kind}'"
        )));
    }
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape != [n, 3] {
        return Err(EstimatorError::new_err(format!(
            "input `counts` must have shape ({n}, 3), got {shape:?}"
        )));
    }
    let m = a
        .call_method1("astype", ("int64",))?
        .call_method1("__mod__", (1u64 << 32,))?;
    let flat: Vec<i64> = m.call_method0("ravel")?.call_method0("tolist")?.extract()?;
    let mut out = try_vec(n, "the bank's counts")?;
    for c in flat.chunks_exact(3) {
        let mut r = [0u32; 3];
        for (o, v) in r.iter_mut().zip(c) {
            *o = u32::try_from(*v)
                .map_err(|_| PyValueError::new_err("input `counts` is out of range"))?;
        }
        out.push(r);
    }
    Ok(out)
}

/// An (N,) or (N, K) input of real numbers under the type policy ([`real_array`]).
fn float_rows<const K: usize>(
    obj: &Bound<'_, PyAny>,
    n: usize,
    what: &str,
) -> PyResult<Vec<[f64; K]>> {
    let label = format!("input `{what}`");
    let a = real_array(obj, &label)?;
    let want: Vec<usize> = if K == 1 { vec![n] } else { vec![n, K] };
    if a.shape() != want.as_slice() {
        return Err(EstimatorError::new_err(format!(
            "{label} must have shape {want:?}, got {:?}",
            a.shape()
        )));
    }
    let r = a
        .try_readonly()
        .map_err(|e| crate::convert::borrow_error(&label, e))?;
    let mut out = try_vec(n, "the bank's inputs")?;
    let mut row = [0.0; K];
    for (k, x) in r.as_array().iter().enumerate() {
        if let Some(slot) = row.get_mut(k % K) {
            *slot = *x;
        }
        if k % K == K - 1 {
            out.push(row);
        }
    }
    Ok(out)
}

/// Columns of the bank's result, by output kind.
mod bank_column {
    use super::*;
    use numpy::ndarray::Array2;
    use numpy::IntoPyArray;
    pub fn vec3<'py>(
        py: Python<'py>,
        rows: &[Option<Vector3<f64>>],
    ) -> PyResult<Bound<'py, PyAny>> {
        kinds::column::vec3(py, rows.len(), |i| rows.get(i).copied().flatten())
    }
    pub fn scalar<'py>(py: Python<'py>, rows: &[Option<f64>]) -> PyResult<Bound<'py, PyAny>> {
        kinds::column::scalar(py, rows.len(), |i| rows.get(i).copied().flatten())
    }
    pub fn flag<'py>(py: Python<'py>, rows: &[Option<bool>]) -> PyResult<Bound<'py, PyAny>> {
        kinds::column::flag(py, rows.len(), |i| rows.get(i).copied().flatten())
    }
    pub fn flag3<'py>(py: Python<'py>, rows: &[Option<[bool; 3]>]) -> PyResult<Bound<'py, PyAny>> {
        let a = Array2::from_shape_fn((rows.len(), 3), |(i, j)| {
            rows.get(i)
                .copied()
                .flatten()
                .and_then(|f| f.get(j).copied())
                .unwrap_or(false)
        });
        Ok(a.into_pyarray(py).into_any())
    }
}

macro_rules! bank_result {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        fn bank_result<'py>(
            py: Python<'py>,
            outs: &[Option<EstimatorOutput<f64>>],
        ) -> PyResult<Bound<'py, PyDict>> {
            let d = PyDict::new(py);
            $(
                let col: Vec<_> = outs.iter().map(|o| o.map(|o| o.$field)).collect();
                d.set_item(stringify!($field), bank_column::$kind(py, &col)?)?;
            )*
            Ok(d)
        }
    };
}
omrctl_core::for_each_estimator_output!(bank_result);

#[pymethods]
impl PyEstimatorBank {
    #[new]
    #[pyo3(signature = (n, params = None, model = None))]
    fn new(
        n: &Bound<'_, PyAny>,
        params: Option<PyRef<'_, PyEstimatorParams>>,
        model: Option<PyRef<'_, PyRobotModel>>,
    ) -> PyResult<Self> {
        let limit = isize::MAX as usize / core::mem::size_of::<DefaultEstimator<f64>>();
        let n = integer(n, "EstimatorBank `n`", limit as u64)?;
        let n = usize::try_from(n)
            .map_err(|_| PyValueError::new_err("EstimatorBank `n` is out of range"))?;
        if n == 0 {
            return Err(PyValueError::new_err("EstimatorBank `n` must be >= 1"));
        }
        let p = params.map(|p| p.p).unwrap_or_default();
        let m = model.map(|m| m.m).unwrap_or_else(RobotModel::paper);
        let e = DefaultEstimator::new(p, m).map_err(param_error)?;
        let mut rows = try_vec(n, "the bank's estimators")?;
        rows.resize(n, e);
        let mut t_prev = try_vec(n, "the bank's clocks")?;
        t_prev.resize(n, None);
        Ok(Self { rows, t_prev })
    }

    /// The number of rows.
    #[getter]
    fn n(slf: &Bound<'_, Self>) -> PyResult<usize> {
        Ok(shared(slf, "EstimatorBank.n")?.rows.len())
    }

    /// One update of every row at time `t`; see the class doc.
    #[pyo3(signature = (t, counts, gyro_z, u = None, pose_fix = None))]
    fn update<'py>(
        slf: &Bound<'py, Self>,
        t: &Bound<'py, PyAny>,
        counts: &Bound<'py, PyAny>,
        gyro_z: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
        pose_fix: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        const NAME: &str = "EstimatorBank.update";
        let py = slf.py();
        let n = shared(slf, NAME)?.rows.len();
        let t = real(t, "input `t`")?;
        if !t.is_finite() {
            return Err(EstimatorError::new_err(
                "input `t` is not finite; state unchanged",
            ));
        }
        let counts = int_rows(counts, n)?;
        let gyro = float_rows::<1>(gyro_z, n, "gyro_z")?;
        let u = u
            .filter(|u| !u.is_none())
            .map(|u| float_rows::<3>(u, n, "u"))
            .transpose()?;
        let fixes = pose_fix
            .filter(|f| !f.is_none())
            .map(|f| float_rows::<4>(f, n, "pose_fix"))
            .transpose()?;
        let mut results: Vec<Result<EstimatorOutput<f64>, EstimateError>> =
            try_vec(n, "the bank's results")?;
        let mut this = exclusive(slf, NAME)?;
        let this = &mut *this;
        let (rows, t_prev) = (&mut this.rows, &mut this.t_prev);
        let res = &mut results;
        py.detach(move || {
            for (i, ((row, tp), (c, g))) in rows
                .iter_mut()
                .zip(t_prev.iter_mut())
                .zip(counts.iter().zip(gyro.iter()))
                .enumerate()
            {
                let fix = fixes.as_ref().and_then(|f| f.get(i)).and_then(|r| {
                    let [x, y, th, age] = *r;
                    (!r.iter().all(|v| v.is_nan())).then(|| PoseFix {
                        xi: Vector3::new(x, y, th),
                        age,
                    })
                });
                let input = EstimatorInput {
                    dt: tp.map_or(0.0, |p| t - p),
                    counts: *c,
                    gyro_z: g[0],
                    u: u.as_ref().and_then(|u| u.get(i)).map(|v| Vector3::from(*v)),
                    pose_fix: fix,
                };
                let r = row.update(&input);
                if r.is_ok() {
                    *tp = Some(t);
                }
                res.push(r);
            }
        });
        let outs: Vec<Option<EstimatorOutput<f64>>> =
            results.iter().map(|r| r.as_ref().ok().copied()).collect();
        let d = bank_result(py, &outs)?;
        let failed: Vec<Option<bool>> = results.iter().map(|r| Some(r.is_err())).collect();
        d.set_item("failed", bank_column::flag(py, &failed)?)?;
        let errors: Vec<Option<String>> = results
            .iter()
            .map(|r| r.as_ref().err().map(|e| estimate_error(*e).to_string()))
            .collect();
        d.set_item("errors", errors)?;
        Ok(d)
    }

    /// Row `i`'s state.
    fn snapshot(slf: &Bound<'_, Self>, i: &Bound<'_, PyAny>) -> PyResult<PyEstimatorSnapshot> {
        const NAME: &str = "EstimatorBank.snapshot";
        let this = shared(slf, NAME)?;
        let i = row_index(i, this.rows.len())?;
        let (e, tp) = this
            .rows
            .get(i)
            .zip(this.t_prev.get(i))
            .ok_or_else(row_error)?;
        Ok(PyEstimatorSnapshot {
            state: e.snapshot(),
            t_prev: *tp,
        })
    }

    /// Replaces row `i`'s state; `ParamError` for an invalid one (state kept).
    fn restore(
        slf: &Bound<'_, Self>,
        i: &Bound<'_, PyAny>,
        snapshot: PyRef<'_, PyEstimatorSnapshot>,
    ) -> PyResult<()> {
        const NAME: &str = "EstimatorBank.restore";
        let mut this = exclusive(slf, NAME)?;
        let this = &mut *this;
        let i = row_index(i, this.rows.len())?;
        let (e, tp) = this
            .rows
            .get_mut(i)
            .zip(this.t_prev.get_mut(i))
            .ok_or_else(row_error)?;
        e.restore(snapshot.state).map_err(param_error)?;
        *tp = snapshot.t_prev;
        Ok(())
    }
}

fn row_error() -> PyErr {
    pyo3::exceptions::PyIndexError::new_err("EstimatorBank: row out of range")
}

/// A row index in `[-n, n)` under the type policy (negative counts from the end).
fn row_index(i: &Bound<'_, PyAny>, n: usize) -> PyResult<usize> {
    let n_i = i128::try_from(n).map_err(|_| row_error())?;
    let v = signed_integer(i, "EstimatorBank row `i`", -n_i, n_i - 1)?;
    usize::try_from(if v < 0 { v + n_i } else { v }).map_err(|_| row_error())
}
