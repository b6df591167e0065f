//! `omrctl_state`, generated from the core's state table (`omrctl_core::for_each_state!`)
//! by `sources.rs`: `scripts/codegen` rewrites this file and then include/omrctl.h.
//! Do not edit.

use super::{OMRCTL_THETA_A_LEN, OMRCTL_THETA_B_LEN};

/// A controller's whole runtime state, as plain data: store it (e.g. in flash before a
/// reboot) and hand it to `omrctl_restore` for a bitwise-equal continuation. Matrices are
/// column-major: `theta_a_hat[i + 6 * j]` is ϑ̂_a(i, j), `theta_b_hat[i + 45 * j]` is
/// ϑ̂_b(i, j). Only meaningful for a controller with the same parameters. The tick
/// counter's reference is not part of it (after a reboot the counter restarts):
/// `omrctl_restore` takes the counter's value now.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct omrctl_state {
    /// ϑ̂_a (6×3), the estimate of the input-gain parameters (23) (ERRATA item 2). Column-major: element (i, j) is `[i + 6 * j]`.
    pub theta_a_hat: [f32; OMRCTL_THETA_A_LEN],
    /// ϑ̂_b (NB×3), the FLS weights approximating η (25). Column-major: element (i, j) is `[i + 45 * j]`.
    pub theta_b_hat: [f32; OMRCTL_THETA_B_LEN],
    /// ŝ, the state of the serial-parallel model (35).
    pub s_hat: [f32; 3],
    /// The voltage applied since the last step (held until the next): what to keep applying when a sample is rejected (last_u).
    pub u_prev: [f32; 3],
    /// Its adaptive share κ λ ϱ u_a (κ the voltage-limit scale, λ the traction limit's force scale).
    pub q_u_a_prev: [f32; 3],
    /// The funnel clock (s): the sum of the accepted intervals since the first step, held once ρ has reached ρ_∞ to machine precision, so it cannot run out (D2).
    pub elapsed: f32,
    /// Accepted steps since construction or reset.
    pub steps: u64,
}
