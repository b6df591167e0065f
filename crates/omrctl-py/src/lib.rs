//! Python bindings of `omrctl-core`: the extension module `omrctl._omrctl`, re-exported by
//! the `omrctl` package (`python/omrctl/__init__.py`). Its stubs are written by hand in
//! `python/omrctl/_omrctl.pyi`; `tests/test_package_stubs.py` checks them with `mypy.stubtest`.
//!
//! One module per concern: [`params`] (the immutable `Params`, generated from the core's
//! parameter table through [`kinds`]), [`model`] (`RobotModel`), [`controller`] (one
//! `Controller` and its `Output`), [`snapshot`] (the picklable `Snapshot` of the runtime
//! state), [`bank`] (`ControllerBank`, N controllers stepped in one call without the GIL),
//! [`convert`] (numpy ↔ nalgebra, the only place that deals with row- versus column-major
//! order, and the type policy every binding reads its numbers under) and [`errors`] (the
//! exception types, and the one-thread-at-a-time borrow of a binding object).
//!
//! Every controller runs on `f64` or `f32` ([`scalar::Dtype`]); the Python side always
//! sees `float64` numbers except in a `float32` snapshot, which keeps its own bits.
//!
//! The modules depend one way, each only on those below it: [`errors`], [`scalar`],
//! [`convert`], [`kinds`], [`model`], [`params`], [`estimator`], [`timed`] (a controller
//! with the Python-side clock), [`snapshot`], [`controller`], [`bank`]
//! (`tests/test_package_binding_layers.py` checks it).

// No Rust panic may cross into Python: no unwrap/expect, no panicking macro, no slice
// index that can fail (tests/test_package_bank_limits.py checks that these stay denied).
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::unreachable,
    clippy::todo,
    clippy::unimplemented,
    clippy::indexing_slicing
)]

pub mod bank;
pub mod controller;
pub mod convert;
pub mod errors;
pub mod estimator;
pub mod kinds;
pub mod model;
pub mod params;
pub mod scalar;
pub mod snapshot;
pub mod timed;

use pyo3::prelude::*;

/// Adaptive fuzzy sliding-mode control with prescribed performance for three-wheeled
/// omnidirectional mobile robots (the compiled core of the `omrctl` package).
#[pymodule]
mod _omrctl {
    use pyo3::prelude::*;

    #[pymodule_export]
    use crate::bank::{PyBankOutput, PyControllerBank};
    #[pymodule_export]
    use crate::controller::{PyController, PyOutput};
    #[pymodule_export]
    use crate::errors::{ConcurrentUseError, ParamError, StepError};
    #[pymodule_export]
    use crate::estimator::{
        EstimatorError, PyEstimator, PyEstimatorBank, PyEstimatorOutput, PyEstimatorParams,
        PyEstimatorSnapshot,
    };
    #[pymodule_export]
    use crate::model::PyRobotModel;
    #[pymodule_export]
    use crate::params::PyParams;
    #[pymodule_export]
    use crate::snapshot::PySnapshot;

    /// The seed `Params.paper` uses for its random initial estimates by default.
    #[pymodule_export]
    const PAPER_SEED: u64 = omrctl_core::PAPER_SEED;

    /// g (m/s²), the standard gravity of `RobotModel.normal_load`.
    #[pymodule_export]
    const GRAVITY: f64 = omrctl_core::GRAVITY;

    /// `Params.recommended`'s traction limit as a share of the model's smallest wheel grip.
    #[pymodule_export]
    const RECOMMENDED_GRIP_MARGIN: f64 = omrctl_core::RECOMMENDED_GRIP_MARGIN;

    /// Length of the fuzzy basis `Y_b` of the paper's per-axis FLS (rows of `theta_b_hat`).
    #[pymodule_export]
    const NB: usize = crate::scalar::NB;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))
    }
}
