//! The estimator's C interface (`omrctl_estimator_*`): the core's `estimate` module in
//! `f32` with a 64-sample history, in caller-provided storage like the controller. The
//! parameter and output structs are generated from the core's tables
//! (`estimator_gen.rs`, by the test `generated_sources_are_up_to_date`); the conversions
//! below destructure them exhaustively through the same tables.

use super::{
    model_from_c, omrctl_model, omrctl_status, OMRCTL_ERR_INTERVAL, OMRCTL_ERR_NON_FINITE,
    OMRCTL_ERR_OVERFLOW, OMRCTL_ERR_PARAM, OMRCTL_ERR_TIME_NOT_INCREASING,
    OMRCTL_ERR_UNINITIALISED, OMRCTL_OK,
};
pub use crate::estimator_gen::{omrctl_estimator_output, omrctl_estimator_params};
use core::mem::{align_of, size_of, MaybeUninit};
use nalgebra::Vector3;
use omrctl_core::{
    DefaultEstimator, EstimateError, EstimatorInput, EstimatorOutput, EstimatorParams, PoseFix,
};

/// 64-bit words of `omrctl_estimator`.
pub const OMRCTL_ESTIMATOR_WORDS: usize = 640;

/// Storage for one estimator, provided by the caller. Opaque; initialise it with
/// `omrctl_estimator_init` before any other use.
#[repr(C)]
pub struct omrctl_estimator {
    _opaque: [u64; OMRCTL_ESTIMATOR_WORDS],
}

#[cfg(test)]
impl omrctl_estimator {
    /// Zeroed (uninitialised) storage, for the tests.
    pub(crate) fn zeroed() -> Self {
        Self {
            _opaque: [0; OMRCTL_ESTIMATOR_WORDS],
        }
    }
}

/// One sample of the robot's sensors.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct omrctl_estimator_input {
    /// A free-running counter read at the sample, in units of the `tick_period_s` given to
    /// `omrctl_estimator_init`; it may wrap around 2^32.
    pub ticks: u32,
    /// The three free-running encoder counters (they may wrap around 2^32).
    pub counts: [u32; 3],
    /// The z rate gyro (rad/s), bias included.
    pub gyro_z: f32,
    /// The wheel voltages applied over the last interval (V), read when `has_u`.
    pub u: [f32; 3],
    /// A pose fix `(x, y, theta)` (m, m, rad), read when `has_fix`.
    pub fix: [f32; 3],
    /// The fix's age (s), `>= 0`.
    pub fix_age: f32,
    /// `u` holds the applied voltages (for the model predictor).
    pub has_u: bool,
    /// `fix` and `fix_age` hold a pose fix.
    pub has_fix: bool,
}

const INIT_OK: u32 = 0x4553_5430;

/// What `omrctl_estimator` holds; `est` is initialised exactly when `magic == INIT_OK`.
#[repr(C)]
pub(crate) struct EstSlot {
    magic: u32,
    period: f32,
    est: MaybeUninit<DefaultEstimator<f32>>,
}

const _: () = assert!(
    size_of::<EstSlot>() <= size_of::<omrctl_estimator>(),
    "raise OMRCTL_ESTIMATOR_WORDS"
);
const _: () = assert!(align_of::<EstSlot>() <= align_of::<omrctl_estimator>());

macro_rules! params_conv {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        /// The C struct as the core's parameters (every field, by the table).
        pub(crate) fn params_from_c(c: &omrctl_estimator_params) -> EstimatorParams<f32> {
            let omrctl_estimator_params { $($field),* } = *c;
            EstimatorParams { $($field: conv::$kind($field)),* }
        }
        /// The core's parameters as the C struct.
        pub(crate) fn params_to_c(p: &EstimatorParams<f32>) -> omrctl_estimator_params {
            let EstimatorParams { $($field),* } = *p;
            omrctl_estimator_params { $($field: back::$kind($field)),* }
        }
    };
}
omrctl_core::for_each_estimator_param!(params_conv);

macro_rules! output_conv {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        /// The core's output as the C struct (every field, by the table).
        pub(crate) fn output_to_c(o: &EstimatorOutput<f32>) -> omrctl_estimator_output {
            let EstimatorOutput { $($field),* } = *o;
            omrctl_estimator_output { $($field: back::$kind($field)),* }
        }
    };
}
omrctl_core::for_each_estimator_output!(output_conv);

mod conv {
    use nalgebra::Vector3;
    pub fn scalar(x: f32) -> f32 {
        x
    }
    pub fn vec3(x: [f32; 3]) -> Vector3<f32> {
        Vector3::new(x[0], x[1], x[2])
    }
    pub fn flag(x: bool) -> bool {
        x
    }
}

mod back {
    use nalgebra::Vector3;
    pub fn scalar(x: f32) -> f32 {
        x
    }
    pub fn vec3(x: Vector3<f32>) -> [f32; 3] {
        [x[0], x[1], x[2]]
    }
    pub fn flag(x: bool) -> bool {
        x
    }
    pub fn flag3(x: [bool; 3]) -> [bool; 3] {
        x
    }
}

/// The defaults of docs/estimator.md §5.
pub(crate) fn default_params() -> omrctl_estimator_params {
    params_to_c(&EstimatorParams::default())
}

fn status_of(e: EstimateError) -> omrctl_status {
    match e {
        EstimateError::NonFinite { .. } => OMRCTL_ERR_NON_FINITE,
        EstimateError::OutOfRange { .. } => OMRCTL_ERR_PARAM,
        EstimateError::IntervalNotPositive => OMRCTL_ERR_TIME_NOT_INCREASING,
        EstimateError::IntervalTooLong => OMRCTL_ERR_INTERVAL,
        EstimateError::Overflow { .. } => OMRCTL_ERR_OVERFLOW,
    }
}

impl EstSlot {
    pub(crate) fn init(
        &mut self,
        p: &omrctl_estimator_params,
        m: &omrctl_model,
        period: f32,
    ) -> omrctl_status {
        self.magic = 0;
        if !(period > 0.0 && period.is_finite()) {
            return OMRCTL_ERR_PARAM;
        }
        let model = model_from_c(m).cast::<f32>();
        match DefaultEstimator::new(params_from_c(p), model) {
            Ok(e) => {
                self.est.write(e);
                self.period = period;
                self.magic = INIT_OK;
                OMRCTL_OK
            }
            Err(_) => OMRCTL_ERR_PARAM,
        }
    }

    fn est_mut(&mut self) -> Result<&mut DefaultEstimator<f32>, omrctl_status> {
        if self.magic != INIT_OK {
            return Err(OMRCTL_ERR_UNINITIALISED);
        }
        #[allow(unsafe_code)]
        // SAFETY: `magic == INIT_OK` only after `init` wrote `est` (set in no other place).
        Ok(unsafe { self.est.assume_init_mut() })
    }

    pub(crate) fn update(
        &mut self,
        i: &omrctl_estimator_input,
    ) -> Result<omrctl_estimator_output, omrctl_status> {
        let period = self.period;
        let e = self.est_mut()?;
        let input = EstimatorInput {
            dt: 0.0,
            counts: i.counts,
            gyro_z: i.gyro_z,
            u: i.has_u.then(|| Vector3::new(i.u[0], i.u[1], i.u[2])),
            pose_fix: i.has_fix.then(|| PoseFix {
                xi: Vector3::new(i.fix[0], i.fix[1], i.fix[2]),
                age: i.fix_age,
            }),
        };
        e.update_at_ticks(i.ticks, period, &input)
            .map(|o| output_to_c(&o))
            .map_err(status_of)
    }

    pub(crate) fn reset(&mut self) -> omrctl_status {
        match self.est_mut() {
            Ok(e) => {
                e.reset();
                OMRCTL_OK
            }
            Err(s) => s,
        }
    }
}
