//! Closed loop on the test-only plant of eq (11) with Section 4's h: the Case 1 and Case 2
//! circles for 20 s at 200 Hz, 1 kHz and 10 kHz. Every sample must stay inside the funnel,
//! every voltage within u_max, and the last 5 s below ρ_∞.

mod common;
use omrctl_core::{PaperCase, PaperParams};

fn check(case: PaperCase, rate: f64) {
    let p = PaperParams::<f64>::paper(case);
    let u_max = p.u_max;
    let r = common::run_loop(p, rate, 20.0);
    let tag = format!("{case:?} at {rate} Hz: {r:?}");
    assert!(r.all_finite && r.errors == 0, "{tag}");
    assert!(r.max_ratio < 1.0, "left the funnel: {tag}");
    assert_eq!(r.funnel_flags, 0, "{tag}");
    assert!(r.max_u <= u_max, "{tag}");
    assert!(
        r.tail_max_e < r.min_rho_inf,
        "tail error not below rho_inf: {tag}"
    );
}

#[test]
fn case1_200hz() {
    check(PaperCase::Case1, 200.0);
}
#[test]
fn case1_1khz() {
    check(PaperCase::Case1, 1000.0);
}
#[test]
fn case1_10khz() {
    check(PaperCase::Case1, 10_000.0);
}
#[test]
fn case2_200hz() {
    check(PaperCase::Case2, 200.0);
}
#[test]
fn case2_1khz() {
    check(PaperCase::Case2, 1000.0);
}
#[test]
fn case2_10khz() {
    check(PaperCase::Case2, 10_000.0);
}

/// The paper's own sliding-mode gain (no sampled-data limit, `b_max = ∞`) is what the
/// default deviates from: at 1 kHz it chatters against the voltage limit. Whether it then
/// also leaves the funnel depends on rounding (a bit-level change in the core has flipped
/// it), so the robust symptom is asserted: the voltage is saturated most of the time,
/// against about 0.1 % with the limit (`case1_1khz`). If this ever fails, the deviation
/// is no longer needed and the docs must change.
#[test]
fn paper_gain_without_sampled_limit_chatters_at_1khz() {
    let mut p = PaperParams::<f64>::paper(PaperCase::Case1);
    p.b_max = f64::INFINITY;
    let r = common::run_loop(p, 1000.0, 20.0);
    assert!(r.saturated_share > 0.5, "{r:?}");
    let d = common::run_loop(PaperParams::<f64>::paper(PaperCase::Case1), 1000.0, 20.0);
    assert!(d.saturated_share < 0.01, "{d:?}");
}

/// Timing jitter: the adaptation takes `dt` from consecutive step times.
#[test]
fn jittered_sampling_holds_the_funnel() {
    let p = PaperParams::<f64>::paper(PaperCase::Case1);
    let r = common::run_loop_jittered(p, 1000.0, 20.0, 0.4, 11);
    assert!(
        r.all_finite && r.errors == 0 && r.max_ratio < 1.0 && r.tail_max_e < 0.05,
        "{r:?}"
    );
}

/// Why the implicit realisation is the default: with faster adaptation (γ₁ = γ₂ = 5) forward
/// Euler of (35)/(37) diverges at 1 kHz while the implicit update holds the funnel. The
/// recovery guards are off here: they also rescue forward Euler (freezing on saturation),
/// which would hide the difference between the two realisations.
#[test]
fn implicit_adaptation_tolerates_gains_that_break_forward_euler() {
    let mut p = PaperParams::<f64>::paper(PaperCase::Case1);
    p.recovery = false;
    p.gamma_1 = 5.0;
    p.gamma_2 = 5.0;
    let implicit = common::run_loop(p, 1000.0, 20.0);
    p.realisation = omrctl_core::Realisation::ForwardEuler;
    let euler = common::run_loop(p, 1000.0, 20.0);
    assert!(
        implicit.all_finite && implicit.max_ratio < 1.0,
        "{implicit:?}"
    );
    assert!(!euler.all_finite || euler.max_ratio >= 1.0, "{euler:?}");
}

/// The ablations run through the same step: without prescribed performance the loop still
/// runs (nothing enforces the funnel); without the switch, u_a alone divides by a
/// determinant that starts near zero, and the loop leaves the funnel.
#[test]
fn ablations_are_selectable() {
    let mut p = PaperParams::<f64>::paper(PaperCase::Case1);
    p.prescribed_performance = false;
    let plain = common::run_loop(p, 1000.0, 20.0);
    assert!(plain.all_finite && plain.errors == 0, "{plain:?}");
    let mut p = PaperParams::<f64>::paper(PaperCase::Case1);
    p.smooth_switch = false;
    p.recovery = false; // recovery sets ϱ = 0 outside the funnel, i.e. switches back
    let no_switch = common::run_loop(p, 1000.0, 20.0);
    // Measured: max |e|/ρ ≈ 656, the estimate's determinant crosses zero.
    assert!(
        no_switch.max_ratio > 1.0,
        "u_a alone held the funnel: {no_switch:?}"
    );
}

/// A push out of the funnel (200 N along x for 0.2 s at t = 10 s, Case 1, 1 kHz): with
/// `recovery` the error comes back inside and the tail is below ρ_∞; with the clamped
/// law alone (`recovery = false`) the robot is driven away (measured: tens of metres).
fn pushed(recovery: bool) -> (f64, f64, f64) {
    use nalgebra::Vector3;
    use omrctl_core::{Controller, Input};
    let mut p = PaperParams::<f64>::paper(PaperCase::Case1);
    p.recovery = recovery;
    let mut c = Controller::new(p).unwrap();
    let plant = common::Plant::default();
    let (mut xi, mut xd) = (Vector3::new(0.1, 0.1, 0.1), Vector3::zeros());
    let (mut left_at, mut back_at, mut tail) = (f64::NAN, f64::NAN, 0.0f64);
    for k in 0..20_000 {
        let t = k as f64 * 1e-3;
        let (r, rd, rdd) = common::circle(t);
        let o = c
            .step(&Input {
                t,
                xi,
                xi_dot: xd,
                xi_d: r,
                xi_d_dot: rd,
                xi_d_ddot: rdd,
            })
            .unwrap();
        let out = (0..3).any(|i| (xi[i] - r[i]).abs() >= o.rho[i]);
        if out && left_at.is_nan() {
            left_at = t;
        }
        if !out && !left_at.is_nan() && back_at.is_nan() {
            back_at = t;
        }
        if t >= 15.0 {
            tail = tail.max((xi - r).amax());
        }
        let d = if (10.0..10.2).contains(&t) {
            Vector3::new(200.0, 0.0, 0.0)
        } else {
            Vector3::zeros()
        };
        plant.advance_forced(&mut xi, &mut xd, &o.u, 1e-3, &d);
    }
    (left_at, back_at - left_at, tail)
}

#[test]
fn recovers_from_a_push_out_of_the_funnel() {
    let (left, back_after, tail) = pushed(true);
    assert!(
        (10.0..10.3).contains(&left),
        "the push must leave the funnel: left at {left}"
    );
    assert!(back_after < 3.0, "re-entered after {back_after} s");
    assert!(tail < 0.05, "tail {tail}");
    let (_, _, tail_clamped) = pushed(false);
    assert!(
        tail_clamped > 1.0,
        "the clamped law alone recovered (tail {tail_clamped}): update the docs"
    );
}
