#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![doc = include_str!("../README.md")]

#[macro_use]
mod table;

pub mod adapt;
pub mod controller;
pub mod crc;
pub mod error;
pub mod estimate;
pub mod fls;
pub mod funnel;
pub mod kinematics;
pub mod law;
pub mod model;
pub mod params;
pub mod rng;
pub mod scalar;
pub mod state;

pub use adapt::{Estimates, Realisation};
pub use controller::{Controller, Input, Output, PaperController, State, TickClock};
pub use error::{ParamError, StepError};
pub use estimate::{
    DefaultEstimator, EstimateError, Estimator, EstimatorInput, EstimatorOutput, EstimatorParams,
    EstimatorState, PoseFix,
};
pub use fls::{FullGridFls, FuzzyBasis, Grid, MembershipSet, PerAxisFls};
pub use model::{RobotModel, GRAVITY};
pub use params::{
    AdaptParams, CastFls, FunnelParams, GuardParams, InitParams, LawParams, Leak, PaperCase,
    PaperParams, Params, PriorParams, PAPER_SEED, RECOMMENDED_BANDWIDTH, RECOMMENDED_BOX,
    RECOMMENDED_GRIP_MARGIN,
};
pub use scalar::Real;
