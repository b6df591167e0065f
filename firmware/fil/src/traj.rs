//! References the firmware computes on board, chosen by a SENSOR_TRAJ frame
//! ([`crate::wire::SENSOR_TRAJ`]) instead of carried in it: the frame then holds the choice
//! and the period index `k` since the trajectory's start (36 bytes of reference become 5).
//!
//! [`TRAJ_CIRCLE`] is Section 4's circle of the paper cases, as the Python host's
//! `omrctl.world.references.Circle()` defines it with its defaults:
//! ξ_d(t) = [R cos ωt, R sin ωt, 0], R = 0.5 m, ω = 0.4 rad/s, with
//! ξ̇_d = [−Rω sin ωt, Rω cos ωt, 0] and ξ̈_d = [−Rω² cos ωt, −Rω² sin ωt, 0], in f32 with
//! the core's `sin_cos_f32`, at t = k · [`crate::PERIOD_S`] (k / 1000 correctly rounded).

use omrctl_core::sin_cos_f32;

/// Trajectory choice 1: Section 4's circle `0.5 [cos 0.4t, sin 0.4t, 0]`.
pub const TRAJ_CIRCLE: u8 = 1;
/// R of [`TRAJ_CIRCLE`] (m).
pub const CIRCLE_R: f32 = 0.5;
/// ω of [`TRAJ_CIRCLE`] (rad/s).
pub const CIRCLE_OMEGA: f32 = 0.4;

/// The reference ξ_d, ξ̇_d, ξ̈_d of trajectory `traj` at period `k` after its start;
/// `None` for an unknown choice.
pub fn reference(traj: u8, k: u32) -> Option<[[f32; 3]; 3]> {
    match traj {
        TRAJ_CIRCLE => {
            // k ≤ 2^24 is exact in f32 (4.6 h at 1 kHz); beyond, t rounds to the f32 grid.
            let t = k as f32 / 1000.0;
            let (s, c) = sin_cos_f32(CIRCLE_OMEGA * t);
            let rw = CIRCLE_R * CIRCLE_OMEGA;
            let rw2 = rw * CIRCLE_OMEGA;
            Some([
                [CIRCLE_R * c, CIRCLE_R * s, 0.0],
                [-rw * s, rw * c, 0.0],
                [-rw2 * c, -rw2 * s, 0.0],
            ])
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The on-board circle against the f64 formula (what the Python host's Circle
    /// computes): within a few f32 ulps over 20 s, and an unknown choice is refused.
    #[test]
    fn circle_matches_the_f64_reference() {
        let mut worst = 0.0f64;
        for k in (0..20_000u32).step_by(7) {
            let r = reference(TRAJ_CIRCLE, k).unwrap();
            let t = f64::from(k) * 1e-3;
            let (s, c) = (0.4 * t).sin_cos();
            let want = [
                [0.5 * c, 0.5 * s, 0.0],
                [-0.2 * s, 0.2 * c, 0.0],
                [-0.08 * c, -0.08 * s, 0.0],
            ];
            for (a, b) in r.iter().flatten().zip(want.iter().flatten()) {
                worst = worst.max((f64::from(*a) - b).abs());
            }
        }
        assert!(worst < 2e-6, "worst {worst}");
        assert!(worst > 0.0, "f32 cannot equal f64 everywhere");
        assert_eq!(reference(0, 5), None);
        assert_eq!(reference(2, 5), None);
    }
}
