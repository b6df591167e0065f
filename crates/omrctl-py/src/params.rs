//! `Params`: the immutable controller parameters, named after the paper's symbols as in
//! the Rust `omrctl_core::Params`. The fuzzy basis `fls` is flattened into the four
//! `fls_*` fields. Always held in `f64`; a `float32` controller rounds them.

use crate::convert::{mat_from_py, mat_to_py, vec_from_py, vec_to_py};
use crate::errors::param_error;
use numpy::{PyArray1, PyArray2};
use omrctl_core::{PaperCase, PaperParams, Realisation};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyTuple};

/// Every field, in the order of the Rust struct (with `fls` flattened).
pub const FIELDS: [&str; 27] = [
    "lambda_s",
    "k_s",
    "gamma_1",
    "gamma_2",
    "sigma_1",
    "g_o",
    "b_max",
    "w",
    "beta",
    "rho_0",
    "rho_inf",
    "alpha_0",
    "l",
    "boundary_layer",
    "u_max",
    "x_max",
    "realisation",
    "prescribed_performance",
    "smooth_switch",
    "recovery",
    "x_freeze",
    "fls_position_centres",
    "fls_position_widths",
    "fls_velocity_centres",
    "fls_velocity_widths",
    "theta_a_hat_0",
    "theta_b_hat_0",
];

fn realisation_name(r: Realisation) -> &'static str {
    match r {
        Realisation::Implicit => "implicit",
        Realisation::ForwardEuler => "forward_euler",
    }
}

fn parse_realisation(v: &Bound<'_, PyAny>) -> PyResult<Realisation> {
    match v.extract::<String>().as_deref() {
        Ok("implicit") => Ok(Realisation::Implicit),
        Ok("forward_euler") => Ok(Realisation::ForwardEuler),
        _ => Err(PyValueError::new_err(format!(
            "Params field `realisation` must be \"implicit\" or \"forward_euler\", got {}",
            v.repr()?
        ))),
    }
}

/// Controller parameters (immutable; derive variants with `replace`).
///
/// `Params.paper(case)` gives Section 4's values. Values are checked when a `Controller`
/// is built (or by `validate()`), so `replace` may pass through invalid combinations.
#[pyclass(frozen, module = "omrctl", name = "Params")]
#[derive(Clone, Debug)]
pub struct PyParams {
    /// The master copy, in `f64`.
    pub p: PaperParams<f64>,
}

impl PyParams {
    fn get<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let p = &self.p;
        let any = |a: Bound<'py, PyArray1<f64>>| a.into_any();
        let flag = |b: bool| PyBool::new(py, b).to_owned().into_any();
        Ok(match name {
            "lambda_s" => p.lambda_s.into_pyobject(py)?.into_any(),
            "k_s" => p.k_s.into_pyobject(py)?.into_any(),
            "gamma_1" => p.gamma_1.into_pyobject(py)?.into_any(),
            "gamma_2" => p.gamma_2.into_pyobject(py)?.into_any(),
            "sigma_1" => p.sigma_1.into_pyobject(py)?.into_any(),
            "g_o" => p.g_o.into_pyobject(py)?.into_any(),
            "b_max" => p.b_max.into_pyobject(py)?.into_any(),
            "w" => p.w.into_pyobject(py)?.into_any(),
            "beta" => p.beta.into_pyobject(py)?.into_any(),
            "rho_0" => any(vec_to_py(py, &p.rho_0)),
            "rho_inf" => any(vec_to_py(py, &p.rho_inf)),
            "alpha_0" => any(vec_to_py(py, &p.alpha_0)),
            "l" => p.l.into_pyobject(py)?.into_any(),
            "boundary_layer" => p.boundary_layer.into_pyobject(py)?.into_any(),
            "u_max" => p.u_max.into_pyobject(py)?.into_any(),
            "x_max" => p.x_max.into_pyobject(py)?.into_any(),
            "realisation" => realisation_name(p.realisation)
                .into_pyobject(py)?
                .into_any(),
            "prescribed_performance" => flag(p.prescribed_performance),
            "smooth_switch" => flag(p.smooth_switch),
            "recovery" => flag(p.recovery),
            "x_freeze" => p.x_freeze.into_pyobject(py)?.into_any(),
            "fls_position_centres" => any(PyArray1::from_slice(py, &p.fls.position.centres)),
            "fls_position_widths" => any(PyArray1::from_slice(py, &p.fls.position.widths)),
            "fls_velocity_centres" => any(PyArray1::from_slice(py, &p.fls.velocity.centres)),
            "fls_velocity_widths" => any(PyArray1::from_slice(py, &p.fls.velocity.widths)),
            "theta_a_hat_0" => mat_to_py(py, &p.theta_a_hat_0).into_any(),
            "theta_b_hat_0" => mat_to_py(py, &p.theta_b_hat_0).into_any(),
            _ => return Err(unknown_field(name)),
        })
    }

    fn set(&mut self, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let what = format!("Params field `{name}`");
        let scalar = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
            v.extract::<f64>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{what} must be a real number, got {}",
                    type_name(v)
                ))
            })
        };
        let arr = |v: &Bound<'_, PyAny>, broadcast| vec_from_py::<f64, 3>(v, &what, broadcast);
        let flag = |v: &Bound<'_, PyAny>| -> PyResult<bool> {
            v.cast::<PyBool>().map(|b| b.is_true()).map_err(|_| {
                PyTypeError::new_err(format!("{what} must be a bool, got {}", type_name(v)))
            })
        };
        let p = &mut self.p;
        match name {
            "lambda_s" => p.lambda_s = scalar(v)?,
            "k_s" => p.k_s = scalar(v)?,
            "gamma_1" => p.gamma_1 = scalar(v)?,
            "gamma_2" => p.gamma_2 = scalar(v)?,
            "sigma_1" => p.sigma_1 = scalar(v)?,
            "g_o" => p.g_o = scalar(v)?,
            "b_max" => p.b_max = scalar(v)?,
            "w" => p.w = scalar(v)?,
            "beta" => p.beta = scalar(v)?,
            "rho_0" => p.rho_0 = arr(v, true)?,
            "rho_inf" => p.rho_inf = arr(v, true)?,
            "alpha_0" => p.alpha_0 = arr(v, true)?,
            "l" => p.l = scalar(v)?,
            "boundary_layer" => p.boundary_layer = scalar(v)?,
            "u_max" => p.u_max = scalar(v)?,
            "x_max" => p.x_max = scalar(v)?,
            "realisation" => p.realisation = parse_realisation(v)?,
            "prescribed_performance" => p.prescribed_performance = flag(v)?,
            "smooth_switch" => p.smooth_switch = flag(v)?,
            "recovery" => p.recovery = flag(v)?,
            "x_freeze" => p.x_freeze = scalar(v)?,
            "fls_position_centres" => {
                p.fls.position.centres = vec_from_py::<f64, 5>(v, &what, false)?.into()
            }
            "fls_position_widths" => {
                p.fls.position.widths = vec_from_py::<f64, 5>(v, &what, true)?.into()
            }
            "fls_velocity_centres" => {
                p.fls.velocity.centres = vec_from_py::<f64, 3>(v, &what, false)?.into()
            }
            "fls_velocity_widths" => {
                p.fls.velocity.widths = vec_from_py::<f64, 3>(v, &what, true)?.into()
            }
            "theta_a_hat_0" => p.theta_a_hat_0 = mat_from_py::<f64, 6, 3>(v, &what)?,
            "theta_b_hat_0" => {
                p.theta_b_hat_0 = mat_from_py::<f64, { crate::scalar::NB }, 3>(v, &what)?
            }
            _ => return Err(unknown_field(name)),
        }
        Ok(())
    }

    fn apply(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut out = self.clone();
        if let Some(d) = changes {
            for (k, v) in d.iter() {
                let k: String = k.extract()?;
                out.set(&k, &v)?;
            }
        }
        Ok(out)
    }
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn unknown_field(name: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "Params has no field `{name}` (fields: {})",
        FIELDS.join(", ")
    ))
}

fn fmt_floats(xs: &[f64]) -> String {
    let parts: Vec<String> = xs.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", parts.join(", "))
}

#[pymethods]
impl PyParams {
    /// Section 4's values for `case` (1 or 2), with the initial estimates `theta_a_hat_0`,
    /// `theta_b_hat_0` drawn from U[0, 0.2) with `seed` (default `PAPER_SEED`).
    #[staticmethod]
    #[pyo3(signature = (case = 1, *, seed = None))]
    fn paper(case: i64, seed: Option<u64>) -> PyResult<Self> {
        let case = match case {
            1 => PaperCase::Case1,
            2 => PaperCase::Case2,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "case must be 1 or 2, got {case}"
                )))
            }
        };
        let mut p = PaperParams::<f64>::paper(case);
        if let Some(seed) = seed {
            p = p.with_random_estimates(seed, 0.0, 0.2);
        }
        Ok(Self { p })
    }

    /// A copy with the given fields replaced (vector fields also take a scalar for all
    /// three axes). Unknown names raise `TypeError`; nothing is validated here.
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        self.apply(changes)
    }

    /// Raises `ParamError` (a `ValueError`) naming the first invalid field.
    fn validate(&self) -> PyResult<()> {
        self.p.validate().map_err(param_error)
    }

    /// Every field by name: floats, `realisation` as a string, vectors and matrices as
    /// new `float64` arrays.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for name in FIELDS {
            d.set_item(name, self.get(py, name)?)?;
        }
        Ok(d)
    }

    /// The inverse of `to_dict`: needs every field, and no others.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let missing: Vec<&str> = FIELDS
            .iter()
            .copied()
            .filter(|f| !d.contains(*f).unwrap_or(false))
            .collect();
        if !missing.is_empty() {
            return Err(PyValueError::new_err(format!(
                "Params.from_dict: missing field(s) {}",
                missing.join(", ")
            )));
        }
        Self {
            p: PaperParams::paper(PaperCase::Case1),
        }
        .apply(Some(d))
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
        let p = &self.p;
        let mut s = String::from("Params(");
        let scalars = [
            ("lambda_s", p.lambda_s),
            ("k_s", p.k_s),
            ("gamma_1", p.gamma_1),
            ("gamma_2", p.gamma_2),
            ("sigma_1", p.sigma_1),
            ("g_o", p.g_o),
            ("b_max", p.b_max),
            ("w", p.w),
            ("beta", p.beta),
        ];
        for (n, v) in scalars {
            s += &format!("{n}={v:?}, ");
        }
        for (n, v) in [
            ("rho_0", p.rho_0),
            ("rho_inf", p.rho_inf),
            ("alpha_0", p.alpha_0),
        ] {
            s += &format!("{n}={}, ", fmt_floats(v.as_slice()));
        }
        for (n, v) in [
            ("l", p.l),
            ("boundary_layer", p.boundary_layer),
            ("u_max", p.u_max),
            ("x_max", p.x_max),
            ("x_freeze", p.x_freeze),
        ] {
            s += &format!("{n}={v:?}, ");
        }
        s += &format!("realisation='{}', ", realisation_name(p.realisation));
        let py_bool = |b: bool| if b { "True" } else { "False" };
        s += &format!(
            "prescribed_performance={}, smooth_switch={}, recovery={}, ",
            py_bool(p.prescribed_performance),
            py_bool(p.smooth_switch),
            py_bool(p.recovery)
        );
        s += &format!(
            "fls_position_centres={}, fls_position_widths={}, ",
            fmt_floats(&p.fls.position.centres),
            fmt_floats(&p.fls.position.widths)
        );
        s += &format!(
            "fls_velocity_centres={}, fls_velocity_widths={}, ",
            fmt_floats(&p.fls.velocity.centres),
            fmt_floats(&p.fls.velocity.widths)
        );
        s += "theta_a_hat_0=<6x3 array>, theta_b_hat_0=<45x3 array>)";
        s
    }

    /// λ_s > 0, slope of the sliding variable s = ε̇ + λ_s ε (eq 20).
    #[getter]
    fn lambda_s(&self) -> f64 {
        self.p.lambda_s
    }
    /// k_s > 0, feedback gain of (27) and (31).
    #[getter]
    fn k_s(&self) -> f64 {
        self.p.k_s
    }
    /// γ₁ > 0, adaptation gain of (37).
    #[getter]
    fn gamma_1(&self) -> f64 {
        self.p.gamma_1
    }
    /// γ₂ ≥ 0, weight of the composite terms of (37).
    #[getter]
    fn gamma_2(&self) -> f64 {
        self.p.gamma_2
    }
    /// σ₁ ≥ 0, σ-modification leakage of (37).
    #[getter]
    fn sigma_1(&self) -> f64 {
        self.p.sigma_1
    }
    /// g_o > 0, lower bound of (29) scaling the sliding-mode term (31).
    #[getter]
    fn g_o(&self) -> f64 {
        self.p.g_o
    }
    /// b_max > 0 (or inf), upper bound on the input gain limiting the sliding-mode gain.
    #[getter]
    fn b_max(&self) -> f64 {
        self.p.b_max
    }
    /// w > 0, width of the smooth switch (32).
    #[getter]
    fn w(&self) -> f64 {
        self.p.w
    }
    /// β > 1/2, gain of the serial-parallel model (35).
    #[getter]
    fn beta(&self) -> f64 {
        self.p.beta
    }
    /// ρ_0 (m, m, rad), eq (15).
    #[getter]
    fn rho_0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.p.rho_0)
    }
    /// ρ_∞, 0 < ρ_∞ < ρ_0, eq (15).
    #[getter]
    fn rho_inf<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.p.rho_inf)
    }
    /// α_0 > 0 (1/s), eq (15).
    #[getter]
    fn alpha_0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.p.alpha_0)
    }
    /// l > 0 (m), centre-to-wheel distance, eq (6).
    #[getter]
    fn l(&self) -> f64 {
        self.p.l
    }
    /// φ ≥ 0, boundary layer of the sign function in (31).
    #[getter]
    fn boundary_layer(&self) -> f64 {
        self.p.boundary_layer
    }
    /// u_max > 0 (V, or inf), wheel-voltage limit.
    #[getter]
    fn u_max(&self) -> f64 {
        self.p.u_max
    }
    /// x_max in (0, 1), clamp of |e|/ρ before eq (18).
    #[getter]
    fn x_max(&self) -> f64 {
        self.p.x_max
    }
    /// Discrete-time realisation of (35) and (37): "implicit" or "forward_euler".
    #[getter]
    fn realisation(&self) -> &'static str {
        realisation_name(self.p.realisation)
    }
    /// True (default): the error transformation (16)–(20) enforces the funnel (14); False:
    /// the ablation with a plain sliding surface s = ė + λ_s e, for comparisons only.
    #[getter]
    fn prescribed_performance(&self) -> bool {
        self.p.prescribed_performance
    }
    /// True (default): the smooth switch (30)–(32) blends in the sliding-mode term; False:
    /// the ablation u = u_a alone (ϱ ≡ 1), for comparisons only.
    #[getter]
    fn smooth_switch(&self) -> bool {
        self.p.smooth_switch
    }
    /// True (default): adaptation frozen near the funnel wall (|e|/ρ ≥ x_freeze) and while
    /// the voltage is saturated; outside the funnel the plain surface and the sliding-mode
    /// term alone bring the error back. False: the clamped law throughout.
    #[getter]
    fn recovery(&self) -> bool {
        self.p.recovery
    }
    /// x_freeze in (0, 1]: with recovery, adaptation is frozen while some |e|/ρ ≥ x_freeze.
    #[getter]
    fn x_freeze(&self) -> f64 {
        self.p.x_freeze
    }
    /// Centres of the five pose memberships (48).
    #[getter]
    fn fls_position_centres<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.p.fls.position.centres)
    }
    /// Widths of the five pose memberships (48).
    #[getter]
    fn fls_position_widths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.p.fls.position.widths)
    }
    /// Centres of the three velocity memberships (48).
    #[getter]
    fn fls_velocity_centres<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.p.fls.velocity.centres)
    }
    /// Widths of the three velocity memberships (48).
    #[getter]
    fn fls_velocity_widths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.p.fls.velocity.widths)
    }
    /// ϑ̂_a(0), shape (6, 3).
    #[getter]
    fn theta_a_hat_0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_to_py(py, &self.p.theta_a_hat_0)
    }
    /// ϑ̂_b(0), shape (45, 3).
    #[getter]
    fn theta_b_hat_0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_to_py::<f64, { crate::scalar::NB }, 3>(py, &self.p.theta_b_hat_0)
    }
}
