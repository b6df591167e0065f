#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![doc = include_str!("../README.md")]

pub mod adapt;
pub mod controller;
pub mod error;
pub mod fls;
pub mod funnel;
pub mod kinematics;
pub mod law;
pub mod params;
pub mod rng;
pub mod scalar;

pub use adapt::{Estimates, Realisation};
pub use controller::{Controller, Input, Output, PaperController, State};
pub use error::{ParamError, StepError};
pub use fls::{FullGridFls, FuzzyBasis, MembershipSet, PerAxisFls};
pub use params::{PaperCase, PaperParams, Params, PAPER_SEED};
pub use scalar::Real;
