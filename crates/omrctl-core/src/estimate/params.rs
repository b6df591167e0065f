//! Validated, immutable estimator parameters ([`EstimatorParams`]), declared once in
//! [`for_each_estimator_param!`] as the controller's are in [`crate::for_each_param!`].
//! Their meaning and the equations they enter are in `docs/estimator.md`.

use crate::error::ParamError;
use crate::params::check;
use crate::scalar::{c, Real};
use nalgebra::Vector3;
use simba::scalar::SupersetOf;

/// Every constant of the estimator (`docs/estimator.md` §5). Build with
/// [`EstimatorParams::default`] and override fields; [`crate::estimate::Estimator::new`]
/// validates them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorParams<T> {
    /// N > 0, encoder counts per wheel revolution (after quadrature and gearing). Default 2048.
    pub counts_per_rev: T,
    /// `true` (default): the velocity prediction uses the applied voltages through the
    /// model (11), eq (E2); `false` (or no `u` given): a random walk, eq (E3).
    pub model_predictor: bool,
    /// `true` (default): the gyro enters the update (E5); `false`: it is ignored.
    pub use_gyro: bool,
    /// `true` (default): a wheel whose innovation fails the gate (E7) is left out of the
    /// update; `false`: every wheel is always used (scores are still reported).
    pub slip_detector: bool,
    /// `true` (default): a pose fix is fused at the sample it was measured (E10);
    /// `false`: as if it were measured now.
    pub latency_compensation: bool,
    /// σ_a (m/s²/√Hz): density of the model predictor's acceleration error, body x and y (E4). Default 0.2.
    pub accel_noise: T,
    /// σ_α (rad/s²/√Hz): density of the model predictor's yaw-acceleration error (E4). Default 1.
    pub yaw_accel_noise: T,
    /// σ_a,free (m/s²/√Hz): acceleration density of the random-walk prediction (E3). Default 0.5.
    pub free_accel_noise: T,
    /// σ_α,free (rad/s²/√Hz): yaw-acceleration density of the random-walk prediction (E3). Default 5.
    pub free_yaw_accel_noise: T,
    /// σ_ω (rad/s): wheel-rate error beyond the quantisation, e.g. wheel radius error (E6). Default 0.05.
    pub wheel_rate_noise: T,
    /// σ_g (rad/s): the noise of one gyro sample (E5). Default 0.005.
    pub gyro_noise: T,
    /// σ_b (rad/s/√s): the random walk of the gyro bias (E4). Default 1e-4.
    pub gyro_bias_walk: T,
    /// σ_b,0 (rad/s): the prior standard deviation of the bias (E1). Default 0.02.
    pub gyro_bias_sigma_0: T,
    /// σ_ν,0 (m/s, m/s, rad/s): prior standard deviation of the body velocity (E1). Default 0.05.
    pub velocity_sigma_0: Vector3<T>,
    /// ξ̂(0) (m, m, rad): the pose before any fix. Default 0.
    pub pose_0: Vector3<T>,
    /// σ_ξ,0 (m, m, rad): prior standard deviation of the pose (E1). Default 0.01.
    pub pose_sigma_0: Vector3<T>,
    /// q_ξ (m/√s, m/√s, rad/√s): random walk of the dead-reckoned pose (E8). Default (0.02, 0.02, 0.01).
    pub pose_walk: Vector3<T>,
    /// σ_fix (m, m, rad): standard deviation of a pose fix (E9). Default 0.002.
    pub fix_noise: Vector3<T>,
    /// d²_max: a fix whose squared Mahalanobis distance exceeds it is rejected (E9).
    /// Default 16.27 (χ², 3 degrees of freedom, 99.9 %).
    pub fix_gate: T,
    /// n_reset: after this many fixes in a row refused by the gate, the next one resets
    /// the pose to the fix (E9'); 0 never resets. Default 10 (0.2 s at 50 Hz).
    pub fix_reset_after: T,
    /// τ_o (s): a fix's correction reaches the output pose through a first-order lag of
    /// this time constant (E11), so the controller sees no step at each fix; 0: at once.
    /// Default 0.5.
    pub output_tau: T,
    /// g_w: a wheel whose normalised innovation exceeds it in one sample is left out of
    /// that sample's update (E7). Default 4 (the quantisation alone stays below √6).
    pub wheel_gate: T,
    /// τ_s (s): time constant of the slip score's low-pass (E7). Default 0.004.
    pub slip_tau: T,
    /// κ_s: a wheel is flagged as slipping while its score exceeds it (E7). Default 1.5.
    pub slip_threshold: T,
    /// ω_max (rad/s): an encoder increment implying a faster wheel is rejected as bad input. Default 2000.
    pub omega_max: T,
    /// dt_max (s): an update whose interval exceeds it is rejected. Default 0.1.
    pub dt_max: T,
}

/// The table of every [`EstimatorParams`] field: `name: kind = "doc"`, kinds `scalar`,
/// `vec3` and `flag`. The bindings and the stubs are generated from it.
#[macro_export]
macro_rules! for_each_estimator_param {
    ($cb:ident) => {
        $cb! {
            counts_per_rev: scalar = "N > 0, encoder counts per wheel revolution (E6).",
            model_predictor: flag = "True: predict the velocity from the applied voltages through the model (E2); False: a random walk (E3).",
            use_gyro: flag = "True: the gyro enters the update (E5); False: ignored.",
            slip_detector: flag = "True: a wheel failing the gate (E7) is left out of the update; False: every wheel is used.",
            latency_compensation: flag = "True: a pose fix is fused at the sample it was measured (E10); False: as if measured now.",
            accel_noise: scalar = "σ_a > 0 (m/s²/√Hz), acceleration error of the model predictor, body x and y (E4).",
            yaw_accel_noise: scalar = "σ_α > 0 (rad/s²/√Hz), yaw-acceleration error of the model predictor (E4).",
            free_accel_noise: scalar = "σ_a,free > 0 (m/s²/√Hz), acceleration of the random-walk prediction (E3).",
            free_yaw_accel_noise: scalar = "σ_α,free > 0 (rad/s²/√Hz), yaw acceleration of the random-walk prediction (E3).",
            wheel_rate_noise: scalar = "σ_ω >= 0 (rad/s), wheel-rate error beyond the quantisation (E6).",
            gyro_noise: scalar = "σ_g > 0 (rad/s), noise of one gyro sample (E5).",
            gyro_bias_walk: scalar = "σ_b >= 0 (rad/s/√s), random walk of the gyro bias (E4).",
            gyro_bias_sigma_0: scalar = "σ_b,0 > 0 (rad/s), prior standard deviation of the gyro bias (E1).",
            velocity_sigma_0: vec3 = "σ_ν,0 > 0 (m/s, m/s, rad/s), prior standard deviation of the body velocity (E1).",
            pose_0: vec3 = "ξ(0) (m, m, rad), the pose before any fix.",
            pose_sigma_0: vec3 = "σ_ξ,0 > 0 (m, m, rad), prior standard deviation of the pose (E1).",
            pose_walk: vec3 = "q_ξ >= 0 (m/√s, m/√s, rad/√s), random walk of the dead-reckoned pose (E8).",
            fix_noise: vec3 = "σ_fix > 0 (m, m, rad), standard deviation of a pose fix (E9).",
            fix_gate: scalar = "d²_max > 0, Mahalanobis gate of a pose fix (E9).",
            fix_reset_after: scalar = "n_reset >= 0 (whole), refused fixes in a row after which the next resets the pose (E9'); 0: never.",
            output_tau: scalar = "τ_o >= 0 (s), time constant with which a fix's correction reaches the output pose (E11); 0: at once.",
            wheel_gate: scalar = "g_w > 0, per-sample gate of a wheel's normalised innovation (E7).",
            slip_tau: scalar = "τ_s > 0 (s), time constant of the slip score (E7).",
            slip_threshold: scalar = "κ_s > 0, slip flag threshold of the score (E7).",
            omega_max: scalar = "ω_max > 0 (rad/s), fastest plausible wheel; a faster encoder increment is rejected.",
            dt_max: scalar = "dt_max > 0 (s), an update whose interval exceeds it is rejected.",
        }
    };
}

macro_rules! check_table_is_complete {
    ($($field:ident : $kind:ident = $doc:literal),* $(,)?) => {
        #[allow(dead_code)]
        fn _every_field_is_in_the_table<T>(p: EstimatorParams<T>) {
            let EstimatorParams { $($field: _),* } = p;
        }
    };
}
for_each_estimator_param!(check_table_is_complete);

impl<T: Real> Default for EstimatorParams<T> {
    fn default() -> Self {
        Self {
            counts_per_rev: c(2048.0),
            model_predictor: true,
            use_gyro: true,
            slip_detector: true,
            latency_compensation: true,
            accel_noise: c(0.2),
            yaw_accel_noise: c(1.0),
            free_accel_noise: c(0.5),
            free_yaw_accel_noise: c(5.0),
            wheel_rate_noise: c(0.05),
            gyro_noise: c(0.005),
            gyro_bias_walk: c(1e-4),
            gyro_bias_sigma_0: c(0.02),
            velocity_sigma_0: Vector3::repeat(c(0.05)),
            pose_0: Vector3::zeros(),
            pose_sigma_0: Vector3::repeat(c(0.01)),
            pose_walk: Vector3::new(c(0.02), c(0.02), c(0.01)),
            fix_noise: Vector3::repeat(c(0.002)),
            fix_gate: c(16.27),
            fix_reset_after: c(10.0),
            output_tau: c(0.5),
            wheel_gate: c(4.0),
            slip_tau: c(0.004),
            slip_threshold: c(1.5),
            omega_max: c(2000.0),
            dt_max: c(0.1),
        }
    }
}

const V3: [[&str; 3]; 5] = [
    [
        "velocity_sigma_0[0]",
        "velocity_sigma_0[1]",
        "velocity_sigma_0[2]",
    ],
    ["pose_0[0]", "pose_0[1]", "pose_0[2]"],
    ["pose_sigma_0[0]", "pose_sigma_0[1]", "pose_sigma_0[2]"],
    ["pose_walk[0]", "pose_walk[1]", "pose_walk[2]"],
    ["fix_noise[0]", "fix_noise[1]", "fix_noise[2]"],
];

impl<T: Real> EstimatorParams<T> {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ParamError> {
        check::positive(self.counts_per_rev, "counts_per_rev")?;
        if self.counts_per_rev < T::one() || self.counts_per_rev.fract() != T::zero() {
            return Err(ParamError::new(
                "counts_per_rev",
                "must be a whole number >= 1",
            ));
        }
        check::positive(self.accel_noise, "accel_noise")?;
        check::positive(self.yaw_accel_noise, "yaw_accel_noise")?;
        check::positive(self.free_accel_noise, "free_accel_noise")?;
        check::positive(self.free_yaw_accel_noise, "free_yaw_accel_noise")?;
        check::non_negative(self.wheel_rate_noise, "wheel_rate_noise")?;
        check::positive(self.gyro_noise, "gyro_noise")?;
        check::non_negative(self.gyro_bias_walk, "gyro_bias_walk")?;
        check::positive(self.gyro_bias_sigma_0, "gyro_bias_sigma_0")?;
        #[allow(clippy::needless_range_loop)]
        for i in 0..3 {
            check::positive(self.velocity_sigma_0[i], V3[0][i])?;
            check::bounded(self.pose_0[i], V3[1][i])?;
            check::positive(self.pose_sigma_0[i], V3[2][i])?;
            check::non_negative(self.pose_walk[i], V3[3][i])?;
            check::positive(self.fix_noise[i], V3[4][i])?;
        }
        check::positive(self.fix_gate, "fix_gate")?;
        check::non_negative(self.fix_reset_after, "fix_reset_after")?;
        check::non_negative(self.output_tau, "output_tau")?;
        if self.fix_reset_after.fract() != T::zero() {
            return Err(ParamError::new("fix_reset_after", "must be a whole number"));
        }
        check::positive(self.wheel_gate, "wheel_gate")?;
        check::positive(self.slip_tau, "slip_tau")?;
        check::positive(self.slip_threshold, "slip_threshold")?;
        check::positive(self.omega_max, "omega_max")?;
        check::positive(self.dt_max, "dt_max")
    }

    /// The same parameters in another scalar type, each value rounded to nearest.
    pub fn cast<U: Real + SupersetOf<T>>(&self) -> EstimatorParams<U> {
        let s = |x: T| -> U { nalgebra::convert_ref(&x) };
        EstimatorParams {
            counts_per_rev: s(self.counts_per_rev),
            model_predictor: self.model_predictor,
            use_gyro: self.use_gyro,
            slip_detector: self.slip_detector,
            latency_compensation: self.latency_compensation,
            accel_noise: s(self.accel_noise),
            yaw_accel_noise: s(self.yaw_accel_noise),
            free_accel_noise: s(self.free_accel_noise),
            free_yaw_accel_noise: s(self.free_yaw_accel_noise),
            wheel_rate_noise: s(self.wheel_rate_noise),
            gyro_noise: s(self.gyro_noise),
            gyro_bias_walk: s(self.gyro_bias_walk),
            gyro_bias_sigma_0: s(self.gyro_bias_sigma_0),
            velocity_sigma_0: self.velocity_sigma_0.cast(),
            pose_0: self.pose_0.cast(),
            pose_sigma_0: self.pose_sigma_0.cast(),
            pose_walk: self.pose_walk.cast(),
            fix_noise: self.fix_noise.cast(),
            fix_gate: s(self.fix_gate),
            fix_reset_after: s(self.fix_reset_after),
            output_tau: s(self.output_tau),
            wheel_gate: s(self.wheel_gate),
            slip_tau: s(self.slip_tau),
            slip_threshold: s(self.slip_threshold),
            omega_max: s(self.omega_max),
            dt_max: s(self.dt_max),
        }
    }
}
