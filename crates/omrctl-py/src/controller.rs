//! `Controller` (one controller of either dtype) and `Output` (one step's result).

use crate::convert::{borrow_error, f64_array, real_input, vec3, vec_to_py};
use crate::errors::{exclusive, param_error, shared, step_error};
use crate::kinds;
use crate::params::PyParams;
use crate::scalar::Dtype;
use crate::snapshot::PySnapshot;
use crate::timed::AnyController;
use numpy::ndarray::{Ix1, Ix2};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2};
use omrctl_core::{Input, Output, PaperParams};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// The class name that `ConcurrentUseError` messages give.
const NAME: &str = "Controller";

/// The adaptive fuzzy sliding-mode controller with prescribed performance.
///
/// `Controller(params, dtype="float64")`; `dtype="float32"` runs the core on `f32` with
/// the parameters rounded to `f32` (inputs are rounded too, outputs widened to float64).
#[pyclass(module = "omrctl", name = "Controller")]
pub struct PyController {
    pub(crate) core: AnyController,
    pub(crate) params: PaperParams<f64>,
}

impl PyController {
    /// Builds and validates; `ParamError` names the field.
    pub fn build(params: &PaperParams<f64>, dtype: Dtype) -> PyResult<Self> {
        Ok(Self {
            core: AnyController::new(params, dtype).map_err(param_error)?,
            params: *params,
        })
    }
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (params, dtype = None))]
    fn new(params: PyRef<'_, PyParams>, dtype: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let dtype = match dtype {
            Some(d) => Dtype::from_py(d)?,
            None => Dtype::F64,
        };
        Self::build(&params.p, dtype)
    }

    /// One control step (Algorithm 1, lines 6–9) at time `t` (s, strictly increasing).
    ///
    /// Each vector is three real numbers: a list, a tuple or a 1-D array of any real
    /// dtype. Raises `StepError` (a `ValueError`) naming the field for a non-finite input,
    /// a wrong length or a non-increasing `t`, `TypeError` naming it for a value that is
    /// not a real number; the state is then unchanged.
    #[pyo3(signature = (t, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot))]
    fn step(
        slf: &Bound<'_, Self>,
        t: &Bound<'_, PyAny>,
        xi: &Bound<'_, PyAny>,
        xi_dot: &Bound<'_, PyAny>,
        xi_d: &Bound<'_, PyAny>,
        xi_d_dot: &Bound<'_, PyAny>,
        xi_d_ddot: &Bound<'_, PyAny>,
    ) -> PyResult<PyOutput> {
        let t = real_input(t, "input `t`")?;
        let input = Input {
            dt: 0.0,
            xi: vec3(xi, 0)?,
            xi_dot: vec3(xi_dot, 1)?,
            xi_d: vec3(xi_d, 2)?,
            xi_d_dot: vec3(xi_d_dot, 3)?,
            xi_d_ddot: vec3(xi_d_ddot, 4)?,
        };
        match exclusive(slf, NAME)?.core.step(t, &input) {
            Ok(o) => Ok(PyOutput { o }),
            Err(e) => Err(step_error(e)),
        }
    }

    /// The fast path of `step` for tight loops: the same step, reading its inputs from
    /// `inputs`, a float64 array of shape (5, 3) (rows ξ, ξ̇, ξ_d, ξ̇_d, ξ̈_d), and writing
    /// every output into `out`, a writeable C-contiguous float64 array of shape
    /// (`Output.SIZE`,) in the layout of `Output.layout()`. Nothing is allocated per call.
    /// Raises `StepError` as `step` does (then `out` is untouched), `TypeError` naming
    /// the argument, its shape and dtype for an array of another dtype or a non-array,
    /// `ValueError` naming it for another shape or a read-only `out`.
    fn step_into(
        slf: &Bound<'_, Self>,
        t: &Bound<'_, PyAny>,
        inputs: &Bound<'_, PyAny>,
        out: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        const INPUTS: &str = "step_into: `inputs` (rows xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)";
        const OUT: &str = "step_into: `out`";
        let t = real_input(t, "input `t`")?;
        let inputs = f64_array::<Ix2>(inputs, INPUTS, &[5, 3])?;
        let input = flat_input(&inputs.try_readonly().map_err(|e| borrow_error(INPUTS, e))?);
        let out = f64_array::<Ix1>(out, OUT, &[OUTPUT_SIZE])?;
        let mut out = out.try_readwrite().map_err(|e| borrow_error(OUT, e))?;
        let out = out.as_slice_mut().map_err(|_| {
            PyValueError::new_err("step_into: `out` must be a C-contiguous float64 array")
        })?;
        let o = exclusive(slf, NAME)?
            .core
            .step(t, &input)
            .map_err(step_error)?;
        write_flat(&o, out);
        Ok(())
    }

    /// Back to the initial state (initial estimates, no history).
    fn reset(slf: &Bound<'_, Self>) -> PyResult<()> {
        exclusive(slf, NAME)?.core.reset();
        Ok(())
    }

    /// The estimated input gain `B̂ = Y_aᵀ(θ) ϑ̂_a` (3, 3) at heading `theta` (eq 23), from
    /// the current estimates: compare with `RobotModel.input_gain(theta)` to see what the
    /// adaptation has learnt.
    fn input_gain_estimate<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let theta = crate::convert::real(theta, "`theta`")?;
        let y = omrctl_core::kinematics::y_a_transpose(theta, self.params.law.l);
        let th = match &self.core {
            AnyController::F64(c) => c.ctrl.state().est.theta_a_hat,
            AnyController::F32(c) => c.ctrl.state().est.theta_a_hat.map(f64::from),
        };
        Ok(crate::convert::mat_to_py(py, &(y * th)))
    }

    /// The voltage of the last accepted step, shape (3,): what to keep applying when a
    /// step is rejected (zero before the first step).
    fn last_u<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vec_to_py(slf.py(), &shared(slf, NAME)?.core.last_u()))
    }

    /// A copy of the runtime state.
    fn snapshot(slf: &Bound<'_, Self>) -> PyResult<PySnapshot> {
        Ok(shared(slf, NAME)?.core.snapshot())
    }

    /// Replaces the state by `snapshot`, checked against this controller's parameters.
    /// Raises `ValueError` naming the field for a snapshot this controller cannot be in
    /// (a non-finite value, a held voltage beyond `u_max`, an estimate outside its box,
    /// a funnel clock below zero, a `t_prev` no later step can follow) or one of the
    /// other dtype (convert it explicitly with `snapshot.astype(...)`); the state is
    /// then unchanged.
    fn restore(slf: &Bound<'_, Self>, snapshot: PyRef<'_, PySnapshot>) -> PyResult<()> {
        exclusive(slf, NAME)?.core.restore(&snapshot)
    }

    /// The parameters (as given, in float64).
    #[getter]
    fn params(&self) -> PyParams {
        PyParams { p: self.params }
    }

    /// "float64" or "float32".
    #[getter]
    fn dtype(&self) -> &'static str {
        self.core.dtype().name()
    }

    fn __repr__(&self) -> String {
        let snap = self.core.snapshot();
        format!(
            "Controller(dtype='{}', steps={})",
            self.core.dtype().name(),
            snap.steps()
        )
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        (self.params(), self.dtype()).into_pyobject(py)
    }

    fn __getstate__(&self) -> PySnapshot {
        self.core.snapshot()
    }

    fn __setstate__(slf: &Bound<'_, Self>, state: PyRef<'_, PySnapshot>) -> PyResult<()> {
        exclusive(slf, NAME)?.core.restore(&state)
    }
}

/// What one step computed: the voltage `u` and every part of it.
///
/// Vectors are new float64 arrays of shape (3,) on each access, scalars floats, flags
/// bools. Symbols: `switch` is ϱ (32), `rho` is ρ (15), `eps` is ε (18), `s` is (20).
#[pyclass(frozen, module = "omrctl", name = "Output")]
pub struct PyOutput {
    pub(crate) o: Output<f64>,
}

macro_rules! py_output {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        /// Names of the `Output` fields, in the core's order.
        pub const OUTPUT_FIELDS: &[&str] = &[$(stringify!($field)),*];

        /// `(field, kind, doc)` of every `Output` field, as the core's table declares them.
        pub const OUTPUT_TABLE: &[(&str, &str, &str)] = &[$((stringify!($field), stringify!($kind), $doc)),*];

        /// Floats per output in the flat layout of `step_into`: every field in table
        /// order, vectors as 3 floats, flags as 0.0/1.0.
        pub const OUTPUT_SIZE: usize = 0 $(+ flat::$kind::LEN)*;

        /// `(name, offset, length)` of every field in the flat layout.
        pub fn output_layout() -> Vec<(&'static str, usize, usize)> {
            let mut v = Vec::new();
            let mut at = 0;
            $(
                v.push((stringify!($field), at, flat::$kind::LEN));
                at += flat::$kind::LEN;
            )*
            let _ = at;
            v
        }

        /// Writes `o` into `out` (`OUTPUT_SIZE` floats) in the flat layout (a shorter
        /// `out` gets the fields that fit).
        #[inline]
        pub fn write_flat(o: &Output<f64>, out: &mut [f64]) {
            let mut at = 0;
            $(
                if let Some(dst) = out.get_mut(at..at + flat::$kind::LEN) {
                    flat::$kind::write(&o.$field, dst);
                }
                at += flat::$kind::LEN;
            )*
            let _ = at;
        }

        #[pymethods]
        impl PyOutput {
            $(
                #[doc = $doc]
                #[getter]
                fn $field<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                    kinds::$kind::get(py, &self.o.$field)
                }
            )*

            /// Every field by name.
            fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                $(d.set_item(stringify!($field), kinds::$kind::get(py, &self.o.$field)?)?;)*
                Ok(d)
            }

            /// `(name, kind, description)` of every field, from the core's table.
            #[staticmethod]
            fn schema() -> Vec<(&'static str, &'static str, &'static str)> {
                OUTPUT_TABLE.to_vec()
            }

            /// `(name, offset, length)` of every field in the flat float64 layout that
            /// `Controller.step_into` writes (vectors as 3 floats, flags as 0.0 or 1.0).
            #[staticmethod]
            fn layout() -> Vec<(&'static str, usize, usize)> {
                output_layout()
            }

            /// The number of floats of the flat layout.
            #[classattr]
            #[pyo3(name = "SIZE")]
            fn size_attr() -> usize {
                OUTPUT_SIZE
            }

            fn __repr__(&self) -> String {
                let parts: Vec<String> = vec![
                    $(format!("{}={}", stringify!($field), kinds::$kind::repr(&self.o.$field))),*
                ];
                format!("Output({})", parts.join(", "))
            }
        }
    };
}
omrctl_core::for_each_output!(py_output);

/// Each output kind in the flat float64 layout of `step_into`.
mod flat {
    use nalgebra::Vector3;
    pub mod vec3 {
        use super::*;
        pub const LEN: usize = 3;
        #[inline]
        pub fn write(v: &Vector3<f64>, out: &mut [f64]) {
            for (o, x) in out.iter_mut().zip(v.iter()) {
                *o = *x;
            }
        }
    }
    pub mod scalar {
        pub const LEN: usize = 1;
        #[inline]
        pub fn write(x: &f64, out: &mut [f64]) {
            if let Some(o) = out.first_mut() {
                *o = *x;
            }
        }
    }
    pub mod flag {
        pub const LEN: usize = 1;
        #[inline]
        pub fn write(x: &bool, out: &mut [f64]) {
            if let Some(o) = out.first_mut() {
                *o = if *x { 1.0 } else { 0.0 };
            }
        }
    }
}

/// The (5, 3) input array of `step_into` (its shape checked by the caller) as the core's
/// input (rows ξ, ξ̇, ξ_d, ξ̇_d, ξ̈_d).
#[inline]
pub(crate) fn flat_input(a: &PyReadonlyArray2<'_, f64>) -> Input<f64> {
    let v = a.as_array();
    let at = |k: usize, j: usize| v.get([k, j]).copied().unwrap_or(f64::NAN);
    let row = |k: usize| nalgebra::Vector3::new(at(k, 0), at(k, 1), at(k, 2));
    Input {
        dt: 0.0,
        xi: row(0),
        xi_dot: row(1),
        xi_d: row(2),
        xi_d_dot: row(3),
        xi_d_ddot: row(4),
    }
}
