//! `omrctl_estimator_params` and `omrctl_estimator_output`, generated from the core's
//! tables (`for_each_estimator_param!`, `for_each_estimator_output!`) by `sources.rs`
//! (`scripts/codegen`). Do not edit.

/// Every parameter of the estimator, named as in Rust and Python. Fill it with
/// `omrctl_estimator_params_default`, change what you need, then call
/// `omrctl_estimator_init`, which validates every field.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct omrctl_estimator_params {
    /// N > 0, encoder counts per wheel revolution (E6).
    pub counts_per_rev: f32,
    /// True: predict the velocity from the applied voltages through the model (E2); False: a random walk (E3).
    pub model_predictor: bool,
    /// True: the gyro enters the update (E5); False: ignored.
    pub use_gyro: bool,
    /// True: a wheel failing the gate (E7) is left out of the update; False: every wheel is used.
    pub slip_detector: bool,
    /// True: a pose fix is fused at the sample it was measured (E10); False: as if measured now.
    pub latency_compensation: bool,
    /// σ_a > 0 (m/s²/√Hz), acceleration error of the model predictor, body x and y (E4).
    pub accel_noise: f32,
    /// σ_α > 0 (rad/s²/√Hz), yaw-acceleration error of the model predictor (E4).
    pub yaw_accel_noise: f32,
    /// σ_a,free > 0 (m/s²/√Hz), acceleration of the random-walk prediction (E3).
    pub free_accel_noise: f32,
    /// σ_α,free > 0 (rad/s²/√Hz), yaw acceleration of the random-walk prediction (E3).
    pub free_yaw_accel_noise: f32,
    /// σ_ω >= 0 (rad/s), wheel-rate error beyond the quantisation (E6).
    pub wheel_rate_noise: f32,
    /// σ_g > 0 (rad/s), noise of one gyro sample (E5).
    pub gyro_noise: f32,
    /// σ_b >= 0 (rad/s/√s), random walk of the gyro bias (E4).
    pub gyro_bias_walk: f32,
    /// σ_b,0 > 0 (rad/s), prior standard deviation of the gyro bias (E1).
    pub gyro_bias_sigma_0: f32,
    /// σ_ν,0 > 0 (m/s, m/s, rad/s), prior standard deviation of the body velocity (E1).
    pub velocity_sigma_0: [f32; 3],
    /// ξ(0) (m, m, rad), the pose before any fix.
    pub pose_0: [f32; 3],
    /// σ_ξ,0 > 0 (m, m, rad), prior standard deviation of the pose (E1).
    pub pose_sigma_0: [f32; 3],
    /// q_ξ >= 0 (m/√s, m/√s, rad/√s), random walk of the dead-reckoned pose (E8).
    pub pose_walk: [f32; 3],
    /// σ_fix > 0 (m, m, rad), standard deviation of a pose fix (E9).
    pub fix_noise: [f32; 3],
    /// d²_max > 0, Mahalanobis gate of a pose fix (E9).
    pub fix_gate: f32,
    /// n_reset >= 0 (whole), refused fixes in a row after which the next resets the pose (E9'); 0: never.
    pub fix_reset_after: f32,
    /// τ_o >= 0 (s), time constant with which a fix's correction reaches the output pose (E11); 0: at once.
    pub output_tau: f32,
    /// g_w > 0, per-sample gate of a wheel's normalised innovation (E7).
    pub wheel_gate: f32,
    /// τ_s > 0 (s), time constant of the slip score (E7).
    pub slip_tau: f32,
    /// κ_s > 0, slip flag threshold of the score (E7).
    pub slip_threshold: f32,
    /// ω_max > 0 (rad/s), fastest plausible wheel; a faster encoder increment is rejected.
    pub omega_max: f32,
    /// dt_max > 0 (s), an update whose interval exceeds it is rejected.
    pub dt_max: f32,
}

/// What one `omrctl_estimator_update` estimated.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct omrctl_estimator_output {
    /// ξ̂ = (x, y, θ) (m, m, rad), θ unwrapped: the controller's xi.
    pub xi: [f32; 3],
    /// ξ̂̇ (m/s, m/s, rad/s), world frame: the controller's xi_dot.
    pub xi_dot: [f32; 3],
    /// ν̂ = Rᵀ(θ̂) ξ̂̇, the body-frame velocity (E2).
    pub nu: [f32; 3],
    /// Wheel rates the encoders measured over the interval (rad/s).
    pub wheel_speeds: [f32; 3],
    /// Per-wheel slip score, the low-passed normalised innovation (E7).
    pub slip: [f32; 3],
    /// Per-wheel slip flag: score above slip_threshold (E7).
    pub slipping: [bool; 3],
    /// The gyro-bias estimate (rad/s).
    pub gyro_bias: f32,
    /// Standard deviation of ξ̂ (m, m, rad).
    pub xi_sigma: [f32; 3],
    /// True when a pose fix was given and fused (E9).
    pub fix_accepted: bool,
    /// True when a pose fix was given and refused (gate or older than the horizon).
    pub fix_rejected: bool,
    /// True when the fix reset the pose after fix_reset_after refusals in a row (E9').
    pub fix_reset: bool,
    /// Squared Mahalanobis distance of the fix (0 without one).
    pub fix_distance: f32,
    /// Interval of this update (0 on the first).
    pub dt: f32,
}
