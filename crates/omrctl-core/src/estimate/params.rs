//! Validated, immutable estimator parameters ([`EstimatorParams`]), declared once in
//! [`for_each_estimator_param!`] as the controller's are in [`crate::for_each_param!`].
//! Their meaning and the equations they enter are in `docs/estimator.md`.

use crate::error::ParamError;
use crate::params::range;
use crate::scalar::{c, Real};
use nalgebra::Vector3;
use simba::scalar::SupersetOf;

/// The table of every [`EstimatorParams`] field: `name: kind = "doc", range r, default
/// value;`, kinds `scalar`, `vec3` and `flag`. The struct and its field docs, `Default`,
/// `cast` and `validate` are generated from it here (`r` a function of
/// [`crate::params::range`]); [`for_each_estimator_param!`] hands the bindings and the C
/// interface each row's name, kind and doc.
#[doc(hidden)]
#[macro_export]
macro_rules! __estimator_param_table {
    ([$($m:tt)*] $args:tt) => {
        $($m)*! {
            $args
            counts_per_rev: scalar = "N > 0, encoder counts per wheel revolution (E6).",
                range whole_at_least_one, default c(2048.0);
            model_predictor: flag = "True: predict the velocity from the applied voltages through the model (E2); False: a random walk (E3).",
                range any, default true;
            use_gyro: flag = "True: the gyro enters the update (E5); False: ignored.",
                range any, default true;
            slip_detector: flag = "True: a wheel failing the gate (E7) is left out of the update; False: every wheel is used.",
                range any, default true;
            latency_compensation: flag = "True: a pose fix is fused at the sample it was measured (E10); False: as if measured now.",
                range any, default true;
            accel_noise: scalar = "σ_a > 0 (m/s²/√Hz), acceleration error of the model predictor, body x and y (E4).",
                range positive, default c(0.2);
            yaw_accel_noise: scalar = "σ_α > 0 (rad/s²/√Hz), yaw-acceleration error of the model predictor (E4).",
                range positive, default c(1.0);
            free_accel_noise: scalar = "σ_a,free > 0 (m/s²/√Hz), acceleration of the random-walk prediction (E3).",
                range positive, default c(0.5);
            free_yaw_accel_noise: scalar = "σ_α,free > 0 (rad/s²/√Hz), yaw acceleration of the random-walk prediction (E3).",
                range positive, default c(5.0);
            wheel_rate_noise: scalar = "σ_ω >= 0 (rad/s), wheel-rate error beyond the quantisation (E6).",
                range non_negative, default c(0.05);
            gyro_noise: scalar = "σ_g > 0 (rad/s), noise of one gyro sample (E5).",
                range positive, default c(0.005);
            gyro_bias_walk: scalar = "σ_b >= 0 (rad/s/√s), random walk of the gyro bias (E4).",
                range non_negative, default c(1e-4);
            gyro_bias_sigma_0: scalar = "σ_b,0 > 0 (rad/s), prior standard deviation of the gyro bias (E1).",
                range positive, default c(0.02);
            velocity_sigma_0: vec3 = "σ_ν,0 > 0 (m/s, m/s, rad/s), prior standard deviation of the body velocity (E1).",
                range axes_positive, default Vector3::repeat(c(0.05));
            pose_0: vec3 = "ξ(0) (m, m, rad), the pose before any fix.",
                range axes_bounded, default Vector3::zeros();
            pose_sigma_0: vec3 = "σ_ξ,0 > 0 (m, m, rad), prior standard deviation of the pose (E1).",
                range axes_positive, default Vector3::repeat(c(0.01));
            pose_walk: vec3 = "q_ξ >= 0 (m/√s, m/√s, rad/√s), random walk of the dead-reckoned pose (E8).",
                range axes_non_negative, default Vector3::new(c(0.02), c(0.02), c(0.01));
            fix_noise: vec3 = "σ_fix > 0 (m, m, rad), standard deviation of a pose fix (E9).",
                range axes_positive, default Vector3::repeat(c(0.002));
            fix_gate: scalar = "d²_max > 0, Mahalanobis gate of a pose fix (E9).",
                range positive, default c(16.27);
            fix_reset_after: scalar = "n_reset >= 0 (whole), refused fixes in a row after which the next resets the pose (E9'); 0: never.",
                range whole_non_negative, default c(10.0);
            output_tau: scalar = "τ_o >= 0 (s), time constant with which a fix's correction reaches the output pose (E11); 0: at once.",
                range non_negative, default c(0.5);
            wheel_gate: scalar = "g_w > 0, per-sample gate of a wheel's normalised innovation (E7).",
                range positive, default c(4.0);
            slip_tau: scalar = "τ_s > 0 (s), time constant of the slip score (E7).",
                range positive, default c(0.004);
            slip_threshold: scalar = "κ_s > 0, slip flag threshold of the score (E7).",
                range positive, default c(1.5);
            omega_max: scalar = "ω_max > 0 (rad/s), fastest plausible wheel; a faster encoder increment is rejected.",
                range positive, default c(2000.0);
            dt_max: scalar = "dt_max > 0 (s), an update whose interval exceeds it is rejected.",
                range positive, default c(0.1);
        }
    };
}

/// The table of every [`EstimatorParams`] field: it calls `$cb! { name: kind = "doc", ... }`,
/// kinds `scalar`, `vec3` and `flag`. The bindings and the stubs are generated from it.
#[macro_export]
macro_rules! for_each_estimator_param {
    ($cb:ident) => {
        $crate::__estimator_param_table! { [$crate::__estimator_param_rows] [$cb] }
    };
}

/// The rows of the estimator's table without their ranges and defaults.
#[doc(hidden)]
#[macro_export]
macro_rules! __estimator_param_rows {
    ([$cb:ident] $( $field:ident : $kind:ident = $doc:literal, range $range:ident, default $default:expr; )*) => {
        $cb! { $( $field: $kind = $doc, )* }
    };
}

macro_rules! define_estimator_params {
    ([] $( $field:ident : $kind:ident = $doc:literal, range $range:ident, default $default:expr; )*) => {
        /// Every constant of the estimator (`docs/estimator.md` §5). Build with
        /// [`EstimatorParams::default`] and override fields; [`crate::estimate::Estimator::new`]
        /// validates them.
        pub struct EstimatorParams<T> {
            $( #[doc = $doc] pub $field: kind_type!($kind), )*
        }

        plain_data_impls!(EstimatorParams [] { $($field),* });

        impl<T: Real> Default for EstimatorParams<T> {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }

        impl<T: Real> EstimatorParams<T> {
            /// Checks every field in the table's order; the error names the first
            /// offending one (or its axis).
            pub fn validate(&self) -> Result<(), ParamError> {
                $(
                    range::$range(
                        &self.$field,
                        &range::Name {
                            field: stringify!($field),
                            axes: [
                                concat!(stringify!($field), "[0]"),
                                concat!(stringify!($field), "[1]"),
                                concat!(stringify!($field), "[2]"),
                            ],
                        },
                    )?;
                )*
                Ok(())
            }

            /// The same parameters in another scalar type, each value rounded to nearest.
            pub fn cast<U: Real + SupersetOf<T>>(&self) -> EstimatorParams<U> {
                let s = |x: T| -> U { nalgebra::convert_ref(&x) };
                EstimatorParams { $( $field: param_cast!($kind, s, self.$field), )* }
            }
        }
    };
}
__estimator_param_table! { [define_estimator_params] [] }
