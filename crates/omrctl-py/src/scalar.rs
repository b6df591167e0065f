//! The two scalar types a controller can run on, and the Python names for them.

use crate::snapshot::{AnyState, PySnapshot};
use omrctl_core::{Input, Output, PaperController, PaperParams, Real, State, StepError};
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
    p.cast::<T>()
}

/// A core controller with the Python-side clock: Python passes the time `t` of each
/// sample (`f64`, so it does not run out), the core takes the interval `dt = t − t_prev`.
#[derive(Clone, Debug)]
pub struct Timed<T: Real> {
    /// The controller.
    pub ctrl: PaperController<T>,
    /// Time of the last accepted step (meaningless before the first).
    pub t_prev: f64,
    /// The time of a step rejected as a stall (interval beyond `dt_max`) since the last
    /// accepted one: the next interval is measured from it. Not part of a snapshot (like
    /// the C interface's tick reference).
    pub stall: Option<f64>,
    /// The clock's range, [`clock_limit`] of `dt_max`: a step's `t` and a restored
    /// `t_prev` lie in `[-t_limit, t_limit]`.
    pub t_limit: f64,
}

/// The range of the Python-side clock for an interval limit `dt_max`: `|t| ≤ 2⁵² dt_max`.
/// Within it neighbouring floats are at most `dt_max` apart (the spacing at `t` is at
/// most `|t| 2⁻⁵²`), so some later `t` can always follow an accepted one; beyond it (say
/// `t = 1e300`) none could, and a controller that took such a `t` would reject every
/// later step. With `dt_max = 1 s` the range is ±4.5e15 s; Unix times fit for any
/// `dt_max` down to 1 µs.
pub fn clock_limit(dt_max: f64) -> f64 {
    dt_max * 4_503_599_627_370_496.0
}

impl<T: Scalar> Timed<T> {
    /// Validates `p` (rounded to `T`) and builds the controller.
    pub fn new(p: &PaperParams<f64>) -> Result<Self, omrctl_core::ParamError> {
        Ok(Self {
            ctrl: PaperController::new(cast_params(p))?,
            t_prev: 0.0,
            stall: None,
            t_limit: clock_limit(p.guard.dt_max),
        })
    }

    /// One step at time `t` (`i.dt` is ignored: the interval comes from `t`). A
    /// non-finite `t`, one beyond the clock's range ([`clock_limit`], reported as an
    /// `Overflow` of `t`) or one that does not increase is rejected, naming `t`; on any error
    /// the controller's state (and its snapshot) is unchanged. After a step rejected
    /// because its interval exceeds `dt_max` (a stall), the next interval is measured from
    /// that step's `t`, so one stall costs one sample, as with the C interface's tick
    /// counter.
    #[inline]
    pub fn step(&mut self, t: f64, i: &Input<f64>) -> Result<Output<f64>, StepError> {
        if t.is_nan() || t.abs() > self.t_limit {
            return Err(if t.is_finite() {
                StepError::Overflow { field: "t" }
            } else {
                StepError::NonFinite { field: "t" }
            });
        }
        let first = self.ctrl.state().steps == 0;
        let dt = if first {
            0.0
        } else {
            t - self.stall.unwrap_or(self.t_prev)
        };
        if !first && dt.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
            return Err(StepError::TimeNotIncreasing);
        }
        let f = T::narrow;
        let o = self
            .ctrl
            .step(&Input {
                dt: f(dt),
                xi: i.xi.map(f),
                xi_dot: i.xi_dot.map(f),
                xi_d: i.xi_d.map(f),
                xi_d_dot: i.xi_d_dot.map(f),
                xi_d_ddot: i.xi_d_ddot.map(f),
            })
            .inspect_err(|e| {
                if *e == StepError::IntervalTooLong {
                    self.stall = Some(t);
                }
            })?;
        self.t_prev = t;
        self.stall = None;
        Ok(crate::controller::widen_output(&o))
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.ctrl.reset();
        self.t_prev = 0.0;
        self.stall = None;
    }

    /// The state and the clock.
    pub fn snapshot(&self) -> PySnapshot {
        PySnapshot::of(self)
    }

    /// Restores `snap` (see [`PySnapshot::restore_into`]).
    pub fn restore(&mut self, snap: &PySnapshot) -> PyResult<()> {
        snap.restore_into(self)
    }
}

/// A controller of either dtype (one `Controller`; a bank keeps one `Vec` per dtype
/// instead, so that float32 rows take half the memory).
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one per Python object: the padding is immaterial
pub enum AnyController {
    /// On `f64`.
    F64(Timed<f64>),
    /// On `f32`.
    F32(Timed<f32>),
}

impl AnyController {
    /// Validates `p` (rounded to `dtype`) and builds the controller.
    pub fn new(p: &PaperParams<f64>, dtype: Dtype) -> Result<Self, omrctl_core::ParamError> {
        Ok(match dtype {
            Dtype::F64 => AnyController::F64(Timed::new(p)?),
            Dtype::F32 => AnyController::F32(Timed::new(p)?),
        })
    }

    /// The dtype.
    pub fn dtype(&self) -> Dtype {
        match self {
            AnyController::F64(_) => Dtype::F64,
            AnyController::F32(_) => Dtype::F32,
        }
    }

    /// One step at time `t`; on error the state is unchanged (the core's guarantee).
    #[inline]
    pub fn step(&mut self, t: f64, i: &Input<f64>) -> Result<Output<f64>, StepError> {
        match self {
            AnyController::F64(c) => c.step(t, i),
            AnyController::F32(c) => c.step(t, i),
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
            AnyController::F64(c) => c.snapshot(),
            AnyController::F32(c) => c.snapshot(),
        }
    }

    /// Restores `snap` (see [`PySnapshot::restore_into`]).
    pub fn restore(&mut self, snap: &PySnapshot) -> PyResult<()> {
        match self {
            AnyController::F64(c) => c.restore(snap),
            AnyController::F32(c) => c.restore(snap),
        }
    }

    /// The voltage of the last accepted step (what to hold on a rejected sample).
    pub fn last_u(&self) -> nalgebra::Vector3<f64> {
        match self {
            AnyController::F64(c) => c.ctrl.last_u(),
            AnyController::F32(c) => c.ctrl.last_u().map(f64::from),
        }
    }
}
