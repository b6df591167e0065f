//! `RobotModel`: the robot's physical constants (`omrctl_core::RobotModel`), the one
//! description the prior of `Params.recommended`, the simulated plants and the baselines'
//! nominal models all derive from.

use crate::convert::{mat_to_py, vec_to_py};
use crate::errors::param_error;
use crate::kinds;
use numpy::{PyArray1, PyArray2};
use omrctl_core::RobotModel;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// The names of the constants, in order.
pub const MODEL_FIELDS: [&str; 8] = ["m", "J", "r", "l", "a", "b", "mu", "load_share"];

/// The constants of the plant (11)-(12): mass `m` (kg), inertia `J` (kg m²), wheel radius
/// `r` (m), centre-to-wheel distance `l` (m), motor constants `a` (N m/V, 3) and `b`
/// (N m s/rad, 3) of (9), the tyre-floor friction coefficient `mu` and each wheel's share
/// `load_share` (3) of the weight m g. Immutable; `replace` derives variants. Validated on
/// construction.
#[pyclass(frozen, module = "omrctl", name = "RobotModel")]
#[derive(Clone, Copy, Debug)]
pub struct PyRobotModel {
    /// The constants.
    pub m: RobotModel<f64>,
}

impl PyRobotModel {
    fn checked(m: RobotModel<f64>) -> PyResult<Self> {
        m.validate().map_err(param_error)?;
        Ok(Self { m })
    }

    fn set(&mut self, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let what = format!("RobotModel field `{name}`");
        let m = &mut self.m;
        match name {
            "m" => kinds::scalar::set(&mut m.m, v, &what),
            "J" => kinds::scalar::set(&mut m.j, v, &what),
            "r" => kinds::scalar::set(&mut m.r, v, &what),
            "l" => kinds::scalar::set(&mut m.l, v, &what),
            "a" => kinds::vec3::set(&mut m.a, v, &what),
            "b" => kinds::vec3::set(&mut m.b, v, &what),
            "mu" => kinds::scalar::set(&mut m.mu, v, &what),
            "load_share" => kinds::vec3::set(&mut m.load_share, v, &what),
            _ => Err(PyTypeError::new_err(format!(
                "RobotModel has no field `{name}` (fields: {})",
                MODEL_FIELDS.join(", ")
            ))),
        }
    }
}

#[pymethods]
#[allow(clippy::wrong_self_convention)] // `to_dict` is the Python name, as on `Params`
impl PyRobotModel {
    #[new]
    #[pyo3(signature = (m, J, r, l, a, b, mu = None, load_share = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        m: &Bound<'_, PyAny>,
        J: &Bound<'_, PyAny>,
        r: &Bound<'_, PyAny>,
        l: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        mu: Option<&Bound<'_, PyAny>>,
        load_share: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut out = Self::paper();
        for (name, v) in MODEL_FIELDS.iter().zip([m, J, r, l, a, b]) {
            out.set(name, v)?;
        }
        for (name, v) in [("mu", mu), ("load_share", load_share)] {
            if let Some(v) = v {
                out.set(name, v)?;
            }
        }
        Self::checked(out.m)
    }

    /// Section 4's robot: m = 10, J = 0.5, r = 0.05, l = 0.4, a = (0.2, 0.3, 0.4),
    /// b = (0.01, 0.015, 0.02), and (not in the paper) mu = inf (the non-slip condition of (10): Section 4's
    /// robot never slips), load_share = 1/3 each.
    #[staticmethod]
    fn paper() -> Self {
        Self {
            m: RobotModel::paper(),
        }
    }

    /// A copy with the given constants replaced (`a`, `b`, `load_share` also take a scalar
    /// for all three wheels); validated. The normal loads follow `m` (they are shares of
    /// m g).
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut out = *self;
        if let Some(d) = changes {
            for (k, v) in d.iter() {
                out.set(&k.extract::<String>()?, &v)?;
            }
        }
        Self::checked(out.m)
    }

    /// The constants by name (`a`, `b` as new float64 arrays).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("m", self.m.m)?;
        d.set_item("J", self.m.j)?;
        d.set_item("r", self.m.r)?;
        d.set_item("l", self.m.l)?;
        d.set_item("a", vec_to_py(py, &self.m.a))?;
        d.set_item("b", vec_to_py(py, &self.m.b))?;
        d.set_item("mu", self.m.mu)?;
        d.set_item("load_share", vec_to_py(py, &self.m.load_share))?;
        Ok(d)
    }

    /// The inverse of `to_dict`: needs every constant, and no others.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        kinds::require_fields(d, &MODEL_FIELDS, "RobotModel")?;
        Self::paper().replace(Some(d))
    }

    /// The names of the constants, in order.
    #[classattr]
    #[pyo3(name = "FIELDS")]
    fn fields_attr<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, MODEL_FIELDS)
    }

    /// Mass m (kg).
    #[getter]
    fn m(&self) -> f64 {
        self.m.m
    }
    /// Moment of inertia J about the vertical axis (kg m²).
    #[getter(J)]
    fn j(&self) -> f64 {
        self.m.j
    }
    /// Wheel radius r (m).
    #[getter]
    fn r(&self) -> f64 {
        self.m.r
    }
    /// Centre-to-wheel distance l (m).
    #[getter]
    fn l(&self) -> f64 {
        self.m.l
    }
    /// Motor torque constants a_i of (9) (N m/V), shape (3,).
    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.m.a)
    }
    /// Motor damping constants b_i of (9) (N m s/rad), shape (3,).
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.m.b)
    }

    /// Tyre-floor sliding friction coefficient mu.
    #[getter]
    fn mu(&self) -> f64 {
        self.m.mu
    }
    /// Each wheel's share of the weight m g, shape (3,).
    #[getter]
    fn load_share<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.m.load_share)
    }
    /// The normal load on each wheel, N_i = load_share_i m g (N), shape (3,), with
    /// g = `omrctl.GRAVITY`.
    #[getter]
    fn normal_load<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.m.normal_load())
    }
    /// The grip of each wheel, mu N_i (N), shape (3,): the largest rim force it can put
    /// on the floor before it slips.
    #[getter]
    fn grip_force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.m.grip_force())
    }
    /// The rim force per volt a_i / r (N/V), shape (3,).
    #[getter]
    fn rim_gain<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.m.rim_gain())
    }

    /// ϑ_a (6, 3) of eq (23) (docs/errata.md item 2): `Y_aᵀ(θ) ϑ_a = r⁻¹ M⁻¹ Hᵀ I_a`.
    #[getter]
    fn theta_a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_to_py(py, &self.m.theta_a())
    }

    /// diag(M⁻¹) = (1/m, 1/m, 1/J), shape (3,).
    #[getter]
    fn inv_mass<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.m.inv_mass())
    }

    /// b_i / r² (N s/m), shape (3,): the wheel damping as rim force per rim speed.
    #[getter]
    fn rim_damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.m.rim_damping())
    }

    /// The input gain B(θ) = r⁻¹ M⁻¹ Hᵀ(θ) I_a (3, 3) of ξ̈ = B u + η.
    fn input_gain<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let theta = crate::convert::real(theta, "`theta`")?;
        Ok(mat_to_py(py, &self.m.input_gain(theta)))
    }

    /// det B, the same for every θ.
    #[getter]
    fn det_input_gain(&self) -> f64 {
        self.m.det_input_gain()
    }

    /// (g_o, b_max) bounds for every robot with an invertible input gain:
    /// λ_min(HᵀI_aH)/(r max(m, J)) and the largest eigenvalue of BH (docs/derivation.md §4).
    #[getter]
    fn input_gain_bounds(&self) -> (f64, f64) {
        omrctl_core::input_gain_bounds(&self.m)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let ctor = py.get_type::<Self>().getattr("from_dict")?;
        let d = slf.get().to_dict(py)?;
        PyTuple::new(py, [ctor, PyTuple::new(py, [d])?.into_any()])
    }

    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        self.m == other.m
    }

    #[classattr]
    const __hash__: Option<Py<PyAny>> = None;

    fn __repr__(&self) -> String {
        let m = &self.m;
        format!(
            "RobotModel(m={:?}, J={:?}, r={:?}, l={:?}, a={}, b={}, mu={:?}, load_share={})",
            m.m,
            m.j,
            m.r,
            m.l,
            kinds::fmt_floats(m.a.as_slice()),
            kinds::fmt_floats(m.b.as_slice()),
            m.mu,
            kinds::fmt_floats(m.load_share.as_slice())
        )
    }
}
