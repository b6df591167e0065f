//! The two scalar types a controller can run on, and the Python names for them.

use crate::snapshot::{AnyState, PySnapshot};
use omrctl_core::{Input, Output, PaperController, PaperParams, Real, State};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Length of the paper FLS's basis `Y_b` (3 axes × 5 pose terms × 3 velocity terms).
pub const NB: usize = 45;

/// The controller's runtime state for the paper FLS.
pub type PaperState<T> = State<T, NB>;

/// `float64` or `float32`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// `f64`, numpy `float64`.
    F64,
    /// `f32`, numpy `float32` (the firmware's scalar).
    F32,
}

impl Dtype {
    /// The numpy name.
    pub fn name(self) -> &'static str {
        match self {
            Dtype::F64 => "float64",
            Dtype::F32 => "float32",
        }
    }

    /// Accepts anything `numpy.dtype()` accepts ("float64", "f4", `numpy.float32`, ...)
    /// that names `float64` or `float32`.
    pub fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        let name: String = match obj.extract::<String>() {
            Ok(s) if s == "float64" || s == "float32" => s,
            _ => {
                let np = numpy::get_array_module(obj.py())?;
                np.getattr("dtype")?
                    .call1((obj,))
                    .map_err(|_| bad_dtype(obj))?
                    .getattr("name")?
                    .extract()?
            }
        };
        match name.as_str() {
            "float64" => Ok(Dtype::F64),
            "float32" => Ok(Dtype::F32),
            _ => Err(bad_dtype(obj)),
        }
    }
}

fn bad_dtype(obj: &Bound<'_, PyAny>) -> PyErr {
    let shown = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    PyValueError::new_err(format!(
        "dtype must be \"float64\" or \"float32\", got {shown}"
    ))
}

/// A scalar the bindings run the core on, with lossless widening to `f64` for Python.
pub trait Scalar: Real + numpy::Element + Send + Sync + for<'a, 'py> FromPyObject<'a, 'py> {
    /// The matching [`Dtype`].
    const DTYPE: Dtype;
    /// Rounds an `f64` to `Self` (exact for `f64`, round-to-nearest for `f32`).
    fn narrow(x: f64) -> Self;
    /// Widens to `f64` (always exact).
    fn widen(self) -> f64;
    /// A state of this dtype as an [`AnyState`].
    fn wrap_state(s: PaperState<Self>) -> AnyState;
    /// The state if `s` is of this dtype.
    fn unwrap_state(s: &AnyState) -> Option<&PaperState<Self>>;
}

impl Scalar for f64 {
    const DTYPE: Dtype = Dtype::F64;
    #[inline(always)]
    fn narrow(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn widen(self) -> f64 {
        self
    }
    fn wrap_state(s: PaperState<Self>) -> AnyState {
        AnyState::F64(s)
    }
    fn unwrap_state(s: &AnyState) -> Option<&PaperState<Self>> {
        match s {
            AnyState::F64(s) => Some(s),
            AnyState::F32(_) => None,
        }
    }
}

impl Scalar for f32 {
    const DTYPE: Dtype = Dtype::F32;
    #[inline(always)]
    fn narrow(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn widen(self) -> f64 {
        f64::from(self)
    }
    fn wrap_state(s: PaperState<Self>) -> AnyState {
        AnyState::F32(s)
    }
    fn unwrap_state(s: &AnyState) -> Option<&PaperState<Self>> {
        match s {
            AnyState::F32(s) => Some(s),
            AnyState::F64(_) => None,
        }
    }
}

/// The `f64` parameters (the Python-side master copy) rounded to `T`. Rounding the paper
/// values gives exactly `PaperParams::<f32>::paper`, which draws in `f64` and rounds too.
pub fn cast_params<T: Scalar>(p: &PaperParams<f64>) -> PaperParams<T> {
    let f = T::narrow;
    omrctl_core::Params {
        lambda_s: f(p.lambda_s),
        k_s: f(p.k_s),
        gamma_1: f(p.gamma_1),
        gamma_2: f(p.gamma_2),
        sigma_1: f(p.sigma_1),
        g_o: f(p.g_o),
        b_max: f(p.b_max),
        w: f(p.w),
        beta: f(p.beta),
        rho_0: p.rho_0.map(f),
        rho_inf: p.rho_inf.map(f),
        alpha_0: p.alpha_0.map(f),
        l: f(p.l),
        boundary_layer: f(p.boundary_layer),
        u_max: f(p.u_max),
        x_max: f(p.x_max),
        realisation: p.realisation,
        prescribed_performance: p.prescribed_performance,
        smooth_switch: p.smooth_switch,
        recovery: p.recovery,
        x_freeze: f(p.x_freeze),
        fls: omrctl_core::PerAxisFls {
            position: omrctl_core::MembershipSet {
                centres: p.fls.position.centres.map(f),
                widths: p.fls.position.widths.map(f),
            },
            velocity: omrctl_core::MembershipSet {
                centres: p.fls.velocity.centres.map(f),
                widths: p.fls.velocity.widths.map(f),
            },
        },
        theta_a_hat_0: p.theta_a_hat_0.map(f),
        theta_b_hat_0: p.theta_b_hat_0.map(f),
    }
}

/// One step on a `T` controller with `f64` input and output.
#[inline]
pub fn step_as<T: Scalar>(
    c: &mut PaperController<T>,
    i: &Input<f64>,
) -> Result<Output<f64>, omrctl_core::StepError> {
    let f = T::narrow;
    let o = c.step(&Input {
        t: f(i.t),
        xi: i.xi.map(f),
        xi_dot: i.xi_dot.map(f),
        xi_d: i.xi_d.map(f),
        xi_d_dot: i.xi_d_dot.map(f),
        xi_d_ddot: i.xi_d_ddot.map(f),
    })?;
    let g = T::widen;
    Ok(Output {
        u: o.u.map(g),
        u_a: o.u_a.map(g),
        u_s: o.u_s.map(g),
        switch: g(o.switch),
        s: o.s.map(g),
        eps: o.eps.map(g),
        e: o.e.map(g),
        rho: o.rho.map(g),
        det: g(o.det),
        s_hat: o.s_hat.map(g),
        eta_hat: o.eta_hat.map(g),
        dt: g(o.dt),
        saturated: o.saturated,
        funnel_violated: o.funnel_violated,
    })
}

/// A controller of either dtype (one `Controller`; a bank keeps one `Vec` per dtype
/// instead, so that float32 rows take half the memory).
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one per Python object: the padding is immaterial
pub enum AnyController {
    /// On `f64`.
    F64(PaperController<f64>),
    /// On `f32`.
    F32(PaperController<f32>),
}

impl AnyController {
    /// Validates `p` (rounded to `dtype`) and builds the controller.
    pub fn new(p: &PaperParams<f64>, dtype: Dtype) -> Result<Self, omrctl_core::ParamError> {
        Ok(match dtype {
            Dtype::F64 => AnyController::F64(PaperController::new(*p)?),
            Dtype::F32 => AnyController::F32(PaperController::new(cast_params(p))?),
        })
    }

    /// The dtype.
    pub fn dtype(&self) -> Dtype {
        match self {
            AnyController::F64(_) => Dtype::F64,
            AnyController::F32(_) => Dtype::F32,
        }
    }

    /// One step; on error the state is unchanged (the core's guarantee).
    #[inline]
    pub fn step(&mut self, i: &Input<f64>) -> Result<Output<f64>, omrctl_core::StepError> {
        match self {
            AnyController::F64(c) => step_as(c, i),
            AnyController::F32(c) => step_as(c, i),
        }
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        match self {
            AnyController::F64(c) => c.reset(),
            AnyController::F32(c) => c.reset(),
        }
    }

    /// A copy of the state.
    pub fn snapshot(&self) -> PySnapshot {
        match self {
            AnyController::F64(c) => PySnapshot::of(c),
            AnyController::F32(c) => PySnapshot::of(c),
        }
    }

    /// Restores `snap` (see [`PySnapshot::restore_into`]).
    pub fn restore(&mut self, snap: &PySnapshot) -> PyResult<()> {
        match self {
            AnyController::F64(c) => snap.restore_into(c),
            AnyController::F32(c) => snap.restore_into(c),
        }
    }
}
