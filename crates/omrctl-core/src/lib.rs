#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![cfg_attr(
    all(feature = "hw-sqrt", target_arch = "arm"),
    feature(core_float_math)
)]
#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

#[macro_use]
mod table;

mod adapt;
mod controller;
pub mod crc;
mod error;
mod estimate;
mod fls;
// The funnel's error transformation and the law's limits, public for the crate's
// integration tests only (tests/s_dynamics.rs, tests/traction.rs), not an API.
#[doc(hidden)]
pub mod funnel;
pub mod kinematics;
#[doc(hidden)]
pub mod law;
mod model;
mod params;
mod rng;
mod scalar;
mod state;

pub use adapt::{Estimates, Realisation};
pub use controller::{Controller, Input, Output, PaperController, State, TickClock};
pub use error::{ParamError, StepError};
pub use estimate::{
    DefaultEstimator, EstimateError, Estimator, EstimatorInput, EstimatorOutput, EstimatorParams,
    EstimatorState, PoseFix, DEFAULT_HORIZON,
};
pub use fls::{FullGridFls, FuzzyBasis, Grid, MembershipSet, PerAxisFls};
pub use model::{RobotModel, GRAVITY};
pub use params::{
    input_gain_bounds, AdaptParams, CastFls, FunnelParams, GuardParams, InitParams, LawParams,
    Leak, PaperCase, PaperParams, Params, PriorParams, PAPER_SEED, PARAM_LIMIT,
    RECOMMENDED_BANDWIDTH, RECOMMENDED_BOX, RECOMMENDED_GRIP_MARGIN,
};
pub use rng::SplitMix64;
pub use scalar::{sin_cos_f32, Real};
