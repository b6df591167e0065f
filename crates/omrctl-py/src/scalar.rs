//! The two scalar types a controller can run on, the Python names for them, and a state of
//! either. The bottom of the bindings: it uses no other module of the crate.

use omrctl_core::{Real, State};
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

/// A state of either dtype.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)] // one per Python object: the padding is immaterial
pub enum AnyState {
    /// `f64`.
    F64(PaperState<f64>),
    /// `f32`.
    F32(PaperState<f32>),
}
