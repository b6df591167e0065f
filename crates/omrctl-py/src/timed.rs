//! A core controller with the Python-side clock ([`Timed`]), of either dtype
//! ([`AnyController`]), and its outputs widened to `f64`. Above [`crate::scalar`]; the
//! snapshot, the controller and the bank are built on it.

use crate::scalar::{Dtype, Scalar};
use omrctl_core::{Input, Output, PaperController, PaperParams, Real, StepError};

/// Each output kind widened to `f64` (exact).
mod widen {
    use crate::scalar::Scalar;
    use nalgebra::Vector3;
    pub fn vec3<T: Scalar>(v: Vector3<T>) -> Vector3<f64> {
        v.map(T::widen)
    }
    pub fn scalar<T: Scalar>(x: T) -> f64 {
        x.widen()
    }
    pub fn flag(x: bool) -> bool {
        x
    }
}

macro_rules! widen_outputs {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        /// A `T` output widened to `f64` (exact), field by field from the core's table.
        pub fn widen_output<T: Scalar>(o: &Output<T>) -> Output<f64> {
            Output { $($field: widen::$kind(o.$field)),* }
        }
    };
}
omrctl_core::for_each_output!(widen_outputs);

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
        Ok(widen_output(&o))
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.ctrl.reset();
        self.t_prev = 0.0;
        self.stall = None;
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

    /// The voltage of the last accepted step (what to hold on a rejected sample).
    pub fn last_u(&self) -> nalgebra::Vector3<f64> {
        match self {
            AnyController::F64(c) => c.ctrl.last_u(),
            AnyController::F32(c) => c.ctrl.last_u().map(f64::from),
        }
    }
}
