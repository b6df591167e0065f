//! `omrctl_params`, generated from the core's parameter table (`omrctl_core::for_each_param!`)
//! and `C_ONLY_PARAMS` by `sources.rs`: `scripts/codegen` rewrites this file and then
//! include/omrctl.h. Do not edit.

use super::{OMRCTL_THETA_A_LEN, OMRCTL_THETA_B_LEN};

/// Every parameter of the controller, named as in Rust and Python (the fields of the
/// core's `Params`, its groups flattened), and the C-only `tick_period_s`. Fill it with
/// `omrctl_params_paper` or `omrctl_params_recommended`, change what you need, set
/// `tick_period_s`, then call `omrctl_init_params`, which validates every field.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct omrctl_params {
    /// ρ_0 > 0 (m, m, rad), the bound at the first step, eq (15). Paper: 0.5.
    pub rho_0: [f32; 3],
    /// ρ_∞, 0 < ρ_∞ < ρ_0, the steady-state bound, eq (15). Paper: 0.05 (Case 1), 0.02 (Case 2).
    pub rho_inf: [f32; 3],
    /// α_0 > 0 (1/s), the decay rate of the bound, eq (15). Paper: 0.5 (Case 1), 1.0 (Case 2).
    pub alpha_0: [f32; 3],
    /// x_max in (0, 1): |e_i|/ρ_i is clamped to it before eq (18), so the transform stays finite on or outside the funnel wall (D1). Default 0.999.
    pub x_max: f32,
    /// True (default): the error transformation (16)-(20) enforces the funnel (14); False: the ablation with a plain sliding surface s = ė + λ_s e (G = I).
    pub prescribed_performance: bool,
    /// λ_s > 0 (1/s), slope of the sliding variable s = ε̇ + λ_s ε (eq 20). Paper: 1.
    pub lambda_s: f32,
    /// k_s > 0 (1/s), feedback gain of (27) and (31). Paper: 1.
    pub k_s: f32,
    /// g_o > 0, the lower bound of (29) that scales the sliding-mode term (31). Paper: 0.1.
    pub g_o: f32,
    /// b_max > 0 (or inf), an upper bound ½‖BH + HᵀBᵀ‖ <= b_max, B = r⁻¹M⁻¹HᵀI_a, that limits the sliding-mode gain so that one sampling interval cannot overshoot (D4); inf gives the paper's gain. Section 4's robot has 6.16; default 8.
    pub b_max: f32,
    /// w > 0, width of the smooth switch (32); the paper's δ = 0.5 is read as w (errata item 7). Default 0.5.
    pub w: f32,
    /// φ >= 0, boundary layer replacing s/|s| in (31) by s/max(|s|, φ) (Remark 1, D3); 0 gives the literal sign function. Default 0.05.
    pub boundary_layer: f32,
    /// u_max > 0 (V, or inf), wheel-voltage limit applied by uniform scaling (D5); inf disables it. Default 12.
    pub u_max: f32,
    /// f_max > 0 (N per wheel, or inf), the traction limit (D10): the commanded rim forces f_i = k_i u_i - e_i are scaled, direction kept, so that every |f_i| <= f_max, before the voltage limit; inf disables it. Paper: inf; recommended: the model's grip with a margin (RECOMMENDED_GRIP_MARGIN).
    pub f_max: f32,
    /// k_i = a_i/r > 0 (N/V), the rim force per volt of each motor, (9)-(10) (RobotModel.rim_gain): the traction limit's motor model (D10). Default: Section 4's robot, (4, 6, 8).
    pub rim_gain: [f32; 3],
    /// b_i/r² >= 0 (N s/m), the back-EMF force per rim speed of each motor (RobotModel.rim_damping): the traction limit's motor model (D10). Default: Section 4's robot, (4, 6, 8).
    pub rim_damping: [f32; 3],
    /// l > 0 (m), the centre-to-wheel distance in H (6) and Y_a (23). Paper: 0.4.
    pub l: f32,
    /// True (default): the smooth switch (30)-(32) blends in the sliding-mode term; False: the ablation u = u_a alone (ϱ ≡ 1), which divides by det(Y_aᵀϑ̂_a).
    pub smooth_switch: bool,
    /// γ_1 > 0, adaptation gain of (37). Paper: 1.
    pub gamma_1: f32,
    /// γ_2 >= 0, weight of the composite (prediction-error) terms of (37); 0 gives the plain Lyapunov update. Paper: 1.
    pub gamma_2: f32,
    /// σ_1 >= 0, σ-modification leakage of (37). Paper: 0.1.
    pub sigma_1: f32,
    /// β > 1/2, gain of the serial-parallel model (35) (Theorem 1). Default 1.
    pub beta: f32,
    /// Discrete realisation of (35) and (37) (D7): "implicit" (default) or "forward_euler". C: `OMRCTL_REALISATION_IMPLICIT` or `OMRCTL_REALISATION_FORWARD_EULER`.
    pub realisation: u32,
    /// Where the σ-modification of ϑ̂_a pulls: "zero" (the paper's law) or "prior" (D9). C: `OMRCTL_LEAK_ZERO` or `OMRCTL_LEAK_PRIOR`.
    pub leak: u32,
    /// True (default): freeze the adaptation while some |e_i|/ρ_i >= x_freeze or the last voltage was at u_max, adapt on the prediction error alone while the last voltage was held at the traction limit f_max (D10), and recover (plain surface, sliding-mode term alone) while some |e_i| >= x_max ρ_i (D8); False: the clamped law throughout.
    pub recovery: bool,
    /// x_freeze in (0, 1]: with recovery, the adaptation is frozen while some |e_i|/ρ_i >= x_freeze. Default 0.9.
    pub x_freeze: f32,
    /// dt_max > 0 (s): a step whose interval exceeds it is rejected (a stalled loop, a clock jump), and the controller keeps its state. Default 1.
    pub dt_max: f32,
    /// ϑ_a,prior (6x3), the nominal input-gain parameters (RobotModel.theta_a); the centre of the σ-modification with leak="prior" (D9). Paper: zero (unused). Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_prior: [f32; OMRCTL_THETA_A_LEN],
    /// Lower corner of the projection box of ϑ̂_a (6x3; -inf: none): after every update each entry is clamped into [theta_a_min, theta_a_max] (D9). Paper: -inf. Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_min: [f32; OMRCTL_THETA_A_LEN],
    /// Upper corner of the projection box of ϑ̂_a (6x3; inf: none) (D9). Paper: inf. Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_max: [f32; OMRCTL_THETA_A_LEN],
    /// diag(M⁻¹) of the known damping term η_b = -M⁻¹Hᵀdiag(d)Hξ̇ of η (24), from RobotModel.inv_mass (D9). Paper: zero (no known term; the FLS learns all of η).
    pub eta_inv_mass: [f32; 3],
    /// d = b_i/r² (N s/m) of the known damping term of η (24), from RobotModel.rim_damping (D9). Paper: zero.
    pub eta_rim_damping: [f32; 3],
    /// ϑ̂_a(0), shape (6, 3). Paper: randomly generated within [0, 0.2]. Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_hat_0: [f32; OMRCTL_THETA_A_LEN],
    /// ϑ̂_b(0), shape (NB, 3). Paper: randomly generated within [0, 0.2]. Column-major: element (i, j) is `[i + 45 * j]`.
    pub theta_b_hat_0: [f32; OMRCTL_THETA_B_LEN],
    /// Centres of the five pose memberships (48).
    pub fls_position_centres: [f32; 5],
    /// Widths of the five pose memberships (48).
    pub fls_position_widths: [f32; 5],
    /// Centres of the three velocity memberships (48).
    pub fls_velocity_centres: [f32; 3],
    /// Widths of the three velocity memberships (48).
    pub fls_velocity_widths: [f32; 3],
    /// Seconds per tick of `omrctl_input.ticks` (e.g. 1e-6 for a 1 MHz timer), > 0 and <= dt_max. Not a paper parameter: `omrctl_params_paper` and `omrctl_params_recommended` leave it 0, which `omrctl_init_params` rejects until it is set.
    pub tick_period_s: f32,
}
