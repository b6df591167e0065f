//! `omrctl_params`, generated from the core's parameter table (`omrctl_core::for_each_param!`)
//! and `C_ONLY_PARAMS` by the test `generated_sources_are_up_to_date`:
//! `scripts/codegen` rewrites this file and then include/omrctl.h. Do not edit.

use super::{OMRCTL_THETA_A_LEN, OMRCTL_THETA_B_LEN};

/// Every parameter of the controller, named as in Rust and Python (the fields of the
/// core's `Params`, its groups flattened), and the C-only `tick_period_s`. Fill it with
/// `omrctl_params_paper` or `omrctl_params_recommended`, change what you need, set
/// `tick_period_s`, then call `omrctl_init_params`, which validates every field.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct omrctl_params {
    /// ρ_0 (m, m, rad) > 0, the bound at the first step, eq (15).
    pub rho_0: [f32; 3],
    /// ρ_∞, 0 < ρ_∞ < ρ_0, the steady-state bound, eq (15).
    pub rho_inf: [f32; 3],
    /// α_0 > 0 (1/s), the decay rate of the bound, eq (15).
    pub alpha_0: [f32; 3],
    /// x_max in (0, 1), clamp of |e|/ρ before eq (18) (D1).
    pub x_max: f32,
    /// True: the error transformation (16)-(20) enforces the funnel; False: the ablation s = ė + λ_s e.
    pub prescribed_performance: bool,
    /// λ_s > 0 (1/s), slope of the sliding variable s = ε̇ + λ_s ε (eq 20).
    pub lambda_s: f32,
    /// k_s > 0 (1/s), feedback gain of (27) and (31).
    pub k_s: f32,
    /// g_o > 0, lower bound of (29) scaling the sliding-mode term (31).
    pub g_o: f32,
    /// b_max > 0 (or inf), upper bound on the input gain limiting the sliding-mode gain (D4).
    pub b_max: f32,
    /// w > 0, width of the smooth switch (32).
    pub w: f32,
    /// φ >= 0, boundary layer of the sign function in (31) (D3).
    pub boundary_layer: f32,
    /// u_max > 0 (V, or inf), wheel-voltage limit (D5).
    pub u_max: f32,
    /// f_max > 0 (N per wheel, or inf), traction limit: the rim forces are scaled so that every |f_i| <= f_max, before the voltage limit (D10).
    pub f_max: f32,
    /// a_i/r > 0 (N/V), rim force per volt of each motor: the traction limit's motor model (D10).
    pub rim_gain: [f32; 3],
    /// b_i/r^2 >= 0 (N s/m), back-EMF force per rim speed of each motor: the traction limit's motor model (D10).
    pub rim_damping: [f32; 3],
    /// l > 0 (m), centre-to-wheel distance in H (6) and Y_a (23).
    pub l: f32,
    /// True: the smooth switch (30)-(32); False: the ablation u = u_a alone.
    pub smooth_switch: bool,
    /// γ_1 > 0, adaptation gain of (37).
    pub gamma_1: f32,
    /// γ_2 >= 0, weight of the composite terms of (37).
    pub gamma_2: f32,
    /// σ_1 >= 0, σ-modification leakage of (37).
    pub sigma_1: f32,
    /// β > 1/2, gain of the serial-parallel model (35).
    pub beta: f32,
    /// Discrete realisation of (35) and (37): "implicit" or "forward_euler" (D7). C: `OMRCTL_REALISATION_IMPLICIT` or `OMRCTL_REALISATION_FORWARD_EULER`.
    pub realisation: u32,
    /// Where the σ-modification of ϑ_a pulls: "zero" (paper) or "prior" (D9). C: `OMRCTL_LEAK_ZERO` or `OMRCTL_LEAK_PRIOR`.
    pub leak: u32,
    /// True: freeze the adaptation near the wall and when saturated, recover outside it (D8).
    pub recovery: bool,
    /// x_freeze in (0, 1]: with recovery, adaptation is frozen while some |e|/ρ >= x_freeze.
    pub x_freeze: f32,
    /// dt_max > 0 (s): a step whose interval exceeds it is rejected.
    pub dt_max: f32,
    /// ϑ_a,prior (6x3), the nominal input-gain parameters; the σ-modification centre with leak="prior" (D9). Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_prior: [f32; OMRCTL_THETA_A_LEN],
    /// Lower corner of the projection box of ϑ_a (6x3; -inf: none) (D9). Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_min: [f32; OMRCTL_THETA_A_LEN],
    /// Upper corner of the projection box of ϑ_a (6x3; inf: none) (D9). Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_max: [f32; OMRCTL_THETA_A_LEN],
    /// diag(M^-1) of the known damping term of η (24) (D9; zero: none).
    pub eta_inv_mass: [f32; 3],
    /// b_i/r^2 (N s/m) of the known damping term of η (24) (D9; zero: none).
    pub eta_rim_damping: [f32; 3],
    /// ϑ_a(0), shape (6, 3). Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_hat_0: [f32; OMRCTL_THETA_A_LEN],
    /// ϑ_b(0), shape (NB, 3). Column-major: element (i, j) is `[i + 45 * j]`.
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
