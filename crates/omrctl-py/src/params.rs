//! `Params`: the immutable controller parameters. Every field, its getter, its setter in
//! `replace`, `to_dict`/`from_dict` and `repr` are generated from the core's one table,
//! `omrctl_core::for_each_param!`; the fields are flat in Python (`p.k_s`, not
//! `p.law.k_s`), with the fuzzy basis as the four `fls_*` fields. Always held in `f64`;
//! a `float32` controller rounds them (`omrctl_core::Params::cast`).

use crate::errors::param_error;
use crate::kinds;
use crate::model::PyRobotModel;
use omrctl_core::{PaperCase, PaperParams};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// Controller parameters (immutable; derive variants with `replace`).
///
/// `Params.paper(case)` gives Section 4's values and `Params.recommended(case, model)` the
/// recommended configuration (docs/derivation.md §9). Values are checked when a
/// `Controller` is built (or by `validate()`), so `replace` may pass through invalid
/// combinations.
#[pyclass(frozen, module = "omrctl", name = "Params")]
#[derive(Clone, Debug)]
pub struct PyParams {
    /// The master copy, in `f64`.
    pub p: PaperParams<f64>,
}

/// The `case` argument (an integer, 1 or 2, under the type policy of [`crate::convert`]).
fn paper_case(case: Option<&Bound<'_, PyAny>>) -> PyResult<PaperCase> {
    let case = match case {
        Some(c) => crate::convert::integer(c, "`case`", u64::MAX)?,
        None => 1,
    };
    match case {
        1 => Ok(PaperCase::Case1),
        2 => Ok(PaperCase::Case2),
        _ => Err(PyValueError::new_err(format!(
            "case must be 1 or 2, got {case}"
        ))),
    }
}

fn unknown_field(name: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "Params has no field `{name}` (fields: {})",
        FIELDS.join(", ")
    ))
}

macro_rules! py_params {
    (groups { $($group:ident : $gty:ident { $($field:ident : $kind:ident = $doc:literal),* $(,)? }),* $(,)? }
     fls { $($fname:ident => $f0:ident . $f1:ident : $fkind:ident = $fdoc:literal),* $(,)? }) => {
        /// Every field, in the order of the core's table (the fuzzy basis last).
        pub const FIELDS: &[&str] = &[$($(stringify!($field),)*)* $(stringify!($fname),)*];

        /// `(field, kind, doc)` of every field, as the core's table declares them.
        pub const FIELD_TABLE: &[(&str, &str, &str)] = &[
            $($((stringify!($field), stringify!($kind), $doc),)*)*
            $((stringify!($fname), stringify!($fkind), $fdoc),)*
        ];

        impl PyParams {
            fn get<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
                let p = &self.p;
                match name {
                    $($(stringify!($field) => kinds::$kind::get(py, &p.$group.$field),)*)*
                    $(stringify!($fname) => kinds::$fkind::get(py, &p.fls.$f0.$f1),)*
                    _ => Err(unknown_field(name)),
                }
            }

            fn set(&mut self, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
                let what = format!("Params field `{name}`");
                let p = &mut self.p;
                match name {
                    $($(stringify!($field) => kinds::$kind::set(&mut p.$group.$field, v, &what),)*)*
                    $(stringify!($fname) => kinds::$fkind::set(&mut p.fls.$f0.$f1, v, &what),)*
                    _ => Err(unknown_field(name)),
                }
            }

            fn repr_fields(&self) -> Vec<String> {
                let p = &self.p;
                vec![
                    $($(format!("{}={}", stringify!($field), kinds::$kind::repr(&p.$group.$field)),)*)*
                    $(format!("{}={}", stringify!($fname), kinds::$fkind::repr(&p.fls.$f0.$f1)),)*
                ]
            }
        }

        #[pymethods]
        impl PyParams {
            /// Section 4's values for `case` (1 or 2), with the initial estimates
            /// `theta_a_hat_0`, `theta_b_hat_0` drawn from U[0, 0.2) with `seed` (default
            /// `PAPER_SEED`). The paper's law: no prior, no projection.
            #[staticmethod]
            #[pyo3(signature = (case = None, *, seed = None))]
            fn paper(case: Option<&Bound<'_, PyAny>>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
                let mut p = PaperParams::<f64>::paper(paper_case(case)?);
                if let Some(seed) = seed.filter(|s| !s.is_none()) {
                    let seed = crate::convert::integer(seed, "`seed`", u64::MAX)?;
                    p = p.with_random_estimates(seed, 0.0, 0.2);
                }
                Ok(Self { p })
            }

            /// The recommended configuration for `case` on the robot `model` (default
            /// `RobotModel.paper()`): the paper's law started at the model's ϑ_a, with the
            /// σ-modification centred on it, parameter projection, the model's damping as
            /// a known part of η, and gains tuned as the PID baseline is
            /// (docs/derivation.md §9).
            #[staticmethod]
            #[pyo3(signature = (case = None, model = None))]
            fn recommended(case: Option<&Bound<'_, PyAny>>, model: Option<PyRef<'_, PyRobotModel>>) -> PyResult<Self> {
                let m = model.map(|m| m.m).unwrap_or_else(omrctl_core::RobotModel::paper);
                let case = paper_case(case)?;
                Ok(Self { p: PaperParams::recommended(case, &m).map_err(param_error)? })
            }

            /// A copy with the given fields replaced (vector fields also take a scalar for
            /// all three axes). Unknown names raise `TypeError`; nothing is validated here.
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

            /// Raises `ParamError` (a `ValueError`) naming the first invalid field.
            fn validate(&self) -> PyResult<()> {
                self.p.validate().map_err(param_error)
            }

            /// Every field by name: floats, bools, the enums as strings, vectors and
            /// matrices as new `float64` arrays.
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
                kinds::require_fields(d, FIELDS, "Params")?;
                Self { p: PaperParams::paper(PaperCase::Case1) }.replace(Some(d))
            }

            /// The names of every field, in order.
            #[classattr]
            #[pyo3(name = "FIELDS")]
            fn fields_attr<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
                PyTuple::new(py, FIELDS)
            }

            /// `(name, kind, description)` of every field, from the core's table: what the
            /// stubs (`scripts/gen-stubs`) and the C interface are checked against.
            #[staticmethod]
            fn schema() -> Vec<(&'static str, &'static str, &'static str)> {
                FIELD_TABLE.to_vec()
            }

            /// The one-line description of field `name` (its symbol, range and role).
            #[staticmethod]
            fn describe(name: &str) -> PyResult<&'static str> {
                FIELD_TABLE
                    .iter()
                    .find(|(n, _, _)| *n == name)
                    .map(|(_, _, doc)| *doc)
                    .ok_or_else(|| unknown_field(name))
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
                format!("Params({})", self.repr_fields().join(", "))
            }

            $($(
                #[doc = $doc]
                #[getter]
                fn $field<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                    kinds::$kind::get(py, &self.p.$group.$field)
                }
            )*)*
            $(
                #[doc = $fdoc]
                #[getter]
                fn $fname<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                    kinds::$fkind::get(py, &self.p.fls.$f0.$f1)
                }
            )*
        }
    };
}
omrctl_core::for_each_param!(py_params);
