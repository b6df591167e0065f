//! The estimator's C interface (`omrctl_estimator_*`): the core's `estimate` module in
//! `f32` with a 64-sample history, in caller-provided storage like the controller; and
//! `omrctl_estimator8_*`, the same with an 8-sample history (fixes up to 7 samples old),
//! a fifth of the storage and of the update's copies (a control loop whose fixes carry
//! no age, such as the firmware-in-the-loop one). The
//! parameter and output structs are generated from the core's tables
//! (`estimator_gen.rs`, by the test `generated_sources_are_up_to_date`); the conversions
//! below destructure them exhaustively through the same tables.

use super::{
    model_from_c, omrctl_model, omrctl_status, OMRCTL_ERR_INTERVAL, OMRCTL_ERR_NON_FINITE,
    OMRCTL_ERR_OVERFLOW, OMRCTL_ERR_PARAM, OMRCTL_ERR_STATE, OMRCTL_ERR_TIME_NOT_INCREASING,
    OMRCTL_ERR_UNINITIALISED, OMRCTL_OK,
};
pub use crate::estimator_gen::{omrctl_estimator_output, omrctl_estimator_params};
use core::mem::{align_of, size_of, MaybeUninit};
use nalgebra::Vector3;
use omrctl_core::{
    EstimateError, Estimator, EstimatorInput, EstimatorOutput, EstimatorParams, EstimatorState,
    PoseFix,
};

/// 64-bit words of `omrctl_estimator`.
pub const OMRCTL_ESTIMATOR_WORDS: usize = 640;
/// 64-bit words of `omrctl_estimator8`.
pub const OMRCTL_ESTIMATOR8_WORDS: usize = 320;
/// Samples of past history `omrctl_estimator` keeps (a fix may be up to this many
/// samples minus one old).
pub const OMRCTL_ESTIMATOR_HISTORY: usize = 64;
/// Samples of past history `omrctl_estimator8` keeps.
pub const OMRCTL_ESTIMATOR8_HISTORY: usize = 8;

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

/// Storage for one estimator with an 8-sample history (`omrctl_estimator8_*`), provided
/// by the caller. Opaque; initialise it with `omrctl_estimator8_init` before any other
/// use.
#[repr(C)]
pub struct omrctl_estimator8 {
    _opaque: [u64; OMRCTL_ESTIMATOR8_WORDS],
}

#[cfg(test)]
impl omrctl_estimator8 {
    /// Zeroed (uninitialised) storage, for the tests.
    pub(crate) fn zeroed() -> Self {
        Self {
            _opaque: [0; OMRCTL_ESTIMATOR8_WORDS],
        }
    }
}

/// An estimator's runtime state without its history of past samples, as plain data:
/// keep it (e.g. in RAM that survives a reset) and hand it to `omrctl_estimator_restore`
/// or `omrctl_estimator8_restore`. A restored estimator starts with an empty history, so
/// a fix measured before the snapshot cannot be fused after it. Only meaningful for an
/// estimator with the same parameters.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct omrctl_estimator_state {
    /// The filter state (ν_x, ν_y, ω, b): body velocity and gyro bias (E1).
    pub x: [f32; 4],
    /// Its covariance, 4×4 row-major: `p[4 * i + j]` is P(i, j).
    pub p: [f32; 16],
    /// The pose ξ̂ (m, m, rad).
    pub pose: [f32; 3],
    /// Its covariance, 3×3 column-major: `p_pose[i + 3 * j]` is element (i, j).
    pub p_pose: [f32; 9],
    /// The signed low-passed normalised wheel innovations (E7).
    pub score: [f32; 3],
    /// The part of the fixes' corrections not yet passed to the output pose (E11).
    pub offset: [f32; 3],
    /// The slip flags of the last update.
    pub slipping: [bool; 3],
    /// Accepted updates since initialisation or reset.
    pub steps: u64,
    /// The encoder counters of the last accepted update.
    pub counts_prev: [u32; 3],
    /// Pose fixes refused by the gate in a row (E9').
    pub rejections: u32,
    /// The tick counter of the last accepted update.
    pub ticks_prev: u32,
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

/// What `omrctl_estimator` (N = 64) and `omrctl_estimator8` (N = 8) hold; `est` is
/// initialised exactly when `magic == INIT_OK`.
#[repr(C)]
pub(crate) struct EstSlot<const N: usize> {
    magic: u32,
    period: f32,
    est: MaybeUninit<Estimator<f32, N>>,
}

/// The storage of `omrctl_estimator`.
pub(crate) type EstSlot64 = EstSlot<OMRCTL_ESTIMATOR_HISTORY>;
/// The storage of `omrctl_estimator8`.
pub(crate) type EstSlot8 = EstSlot<OMRCTL_ESTIMATOR8_HISTORY>;

const _: () = assert!(
    size_of::<EstSlot64>() <= size_of::<omrctl_estimator>(),
    "raise OMRCTL_ESTIMATOR_WORDS"
);
const _: () = assert!(align_of::<EstSlot64>() <= align_of::<omrctl_estimator>());
const _: () = assert!(
    size_of::<EstSlot8>() <= size_of::<omrctl_estimator8>(),
    "raise OMRCTL_ESTIMATOR8_WORDS"
);
const _: () = assert!(align_of::<EstSlot8>() <= align_of::<omrctl_estimator8>());
// The 64-sample estimator is the core's default one.
const _: () = assert!(
    size_of::<Estimator<f32, OMRCTL_ESTIMATOR_HISTORY>>()
        == size_of::<omrctl_core::DefaultEstimator<f32>>()
);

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

/// The state without its history, as the C struct.
fn state_to_c<const N: usize>(s: &EstimatorState<f32, N>) -> omrctl_estimator_state {
    let mut p = [0.0; 16];
    for (i, row) in s.p.iter().enumerate() {
        p[4 * i..4 * i + 4].copy_from_slice(row);
    }
    let mut p_pose = [0.0; 9];
    p_pose.copy_from_slice(s.p_pose.as_slice());
    omrctl_estimator_state {
        x: s.x,
        p,
        pose: [s.pose[0], s.pose[1], s.pose[2]],
        p_pose,
        score: [s.score[0], s.score[1], s.score[2]],
        offset: [s.offset[0], s.offset[1], s.offset[2]],
        slipping: s.slipping,
        steps: s.steps,
        counts_prev: s.counts_prev,
        rejections: s.rejections,
        ticks_prev: s.ticks_prev,
    }
}

/// `c` over `base` (whose history is emptied): the state a restore installs.
fn state_from_c<const N: usize>(
    c: &omrctl_estimator_state,
    base: &EstimatorState<f32, N>,
) -> EstimatorState<f32, N> {
    let omrctl_estimator_state {
        x,
        p,
        pose,
        p_pose,
        score,
        offset,
        slipping,
        steps,
        counts_prev,
        rejections,
        ticks_prev,
    } = *c;
    let mut s = *base;
    s.x = x;
    for (i, row) in s.p.iter_mut().enumerate() {
        row.copy_from_slice(&p[4 * i..4 * i + 4]);
    }
    s.pose = Vector3::from(pose);
    s.p_pose = nalgebra::Matrix3::from_column_slice(&p_pose);
    s.score = Vector3::from(score);
    s.offset = Vector3::from(offset);
    s.slipping = slipping;
    s.steps = steps;
    s.counts_prev = counts_prev;
    s.rejections = rejections;
    s.ticks_prev = ticks_prev;
    for h in &mut s.history {
        *h = [0.0; 10];
    }
    s.head = 0;
    s.len = 0;
    s
}

impl<const N: usize> EstSlot<N> {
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
        match Estimator::<f32, N>::new(params_from_c(p), model) {
            Ok(e) => {
                self.est.write(e);
                self.period = period;
                self.magic = INIT_OK;
                OMRCTL_OK
            }
            Err(_) => OMRCTL_ERR_PARAM,
        }
    }

    fn est_mut(&mut self) -> Result<&mut Estimator<f32, N>, omrctl_status> {
        if self.magic != INIT_OK {
            return Err(OMRCTL_ERR_UNINITIALISED);
        }
        #[allow(unsafe_code)]
        // SAFETY: `magic == INIT_OK` only after `init` wrote `est` (set in no other place).
        Ok(unsafe { self.est.assume_init_mut() })
    }

    fn est(&self) -> Result<&Estimator<f32, N>, omrctl_status> {
        if self.magic != INIT_OK {
            return Err(OMRCTL_ERR_UNINITIALISED);
        }
        #[allow(unsafe_code)]
        // SAFETY: as in `est_mut`.
        Ok(unsafe { self.est.assume_init_ref() })
    }

    pub(crate) fn snapshot(&self) -> Result<omrctl_estimator_state, omrctl_status> {
        Ok(state_to_c(self.est()?.state()))
    }

    /// Installs `c` with an empty history; `OMRCTL_ERR_STATE` (state unchanged) if the
    /// core's checks refuse it (a non-finite value, a negative variance).
    pub(crate) fn restore(&mut self, c: &omrctl_estimator_state) -> omrctl_status {
        let e = match self.est_mut() {
            Ok(e) => e,
            Err(s) => return s,
        };
        let s = state_from_c(c, e.state());
        match e.restore(s) {
            Ok(()) => OMRCTL_OK,
            Err(_) => OMRCTL_ERR_STATE,
        }
    }

    /// The encoder counters' and the tick counter's reference become `counts` and
    /// `ticks`; nothing else changes (the history is kept).
    pub(crate) fn reanchor(&mut self, counts: [u32; 3], ticks: u32) -> omrctl_status {
        let e = match self.est_mut() {
            Ok(e) => e,
            Err(s) => return s,
        };
        let mut s = *e.state();
        s.counts_prev = counts;
        s.ticks_prev = ticks;
        match e.restore(s) {
            Ok(()) => OMRCTL_OK,
            Err(_) => OMRCTL_ERR_STATE,
        }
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
