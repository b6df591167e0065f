//! Closed loop on the test bed's plant of eq (11) with Section 4's h.
//!
//! - The paper preset: the Case 1 and Case 2 circles for 20 s at 200 Hz, 1 kHz and 10 kHz;
//!   every sample inside the funnel, every voltage within u_max, the last 5 s below ρ_∞.
//! - The recommended preset (D9) on a robot 20–30 % off its model: the adaptive law in
//!   charge, and tests that fail when its adaptive or fuzzy part is broken.

use nalgebra::{SMatrix, Vector3};
use omrctl_core::{PaperCase, PaperParams, Realisation, RobotModel};
use omrctl_testbed::{Plant, Run, Scenario};

fn check(case: PaperCase, rate: f64) {
    let p = PaperParams::<f64>::paper(case);
    let u_max = p.law.u_max;
    let r = Scenario::paper(rate, 20.0).run(p);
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
    p.law.b_max = f64::INFINITY;
    let r = Scenario::paper(1000.0, 20.0).run(p);
    assert!(r.saturated_share > 0.5, "{r:?}");
    let d = Scenario::paper(1000.0, 20.0).run(PaperParams::<f64>::paper(PaperCase::Case1));
    assert!(d.saturated_share < 0.01, "{d:?}");
}

/// Timing jitter: the adaptation takes `dt` from the input.
#[test]
fn jittered_sampling_holds_the_funnel() {
    let p = PaperParams::<f64>::paper(PaperCase::Case1);
    let sc = Scenario {
        jitter: 0.4,
        seed: 11,
        ..Scenario::paper(1000.0, 20.0)
    };
    let r = sc.run(p);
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
    p.guard.recovery = false;
    p.adapt.gamma_1 = 5.0;
    p.adapt.gamma_2 = 5.0;
    let implicit = Scenario::paper(1000.0, 20.0).run(p);
    p.adapt.realisation = Realisation::ForwardEuler;
    let euler = Scenario::paper(1000.0, 20.0).run(p);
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
    p.funnel.prescribed_performance = false;
    let plain = Scenario::paper(1000.0, 20.0).run(p);
    assert!(plain.all_finite && plain.errors == 0, "{plain:?}");
    let mut p = PaperParams::<f64>::paper(PaperCase::Case1);
    p.law.smooth_switch = false;
    p.guard.recovery = false; // recovery sets ϱ = 0 outside the funnel, i.e. switches back
    let no_switch = Scenario::paper(1000.0, 20.0).run(p);
    // Measured: max |e|/ρ ≈ 656, the estimate's determinant crosses zero.
    assert!(
        no_switch.max_ratio > 1.0,
        "u_a alone held the funnel: {no_switch:?}"
    );
}

/// 200 N along x for 0.2 s at t = 10 s: enough to leave the Case 1 funnel.
fn push(t: f64) -> Vector3<f64> {
    if (10.0..10.2).contains(&t) {
        Vector3::new(200.0, 0.0, 0.0)
    } else {
        Vector3::zeros()
    }
}

/// The push (Case 1, 1 kHz): (time the error first left the funnel, time until it was
/// back for good, max |e| over the last 5 s).
fn pushed(recovery: bool) -> (f64, f64, f64) {
    let mut p = PaperParams::<f64>::paper(PaperCase::Case1);
    p.guard.recovery = recovery;
    let sc = Scenario {
        force: push,
        ..Scenario::paper(1000.0, 20.0)
    };
    let (mut left_at, mut back_at) = (f64::NAN, f64::NAN);
    let r = sc.run_with(p, |s| {
        let (t, o) = (s.t, s.out);
        let out = (0..3).any(|i| o.e[i].abs() >= o.rho[i]);
        if out && left_at.is_nan() {
            left_at = t;
        }
        if out {
            back_at = f64::NAN;
        } else if !left_at.is_nan() && back_at.is_nan() {
            back_at = t;
        }
    });
    (left_at, back_at - left_at, r.tail_max_e)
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
    // Without the guard the robot does not come back: its tail error stays above the
    // recovery bound (measured 0.42 m to tens of metres, depending on rounding; 0.0039 m
    // with the guard).
    let (_, _, tail_clamped) = pushed(false);
    assert!(
        tail_clamped > 0.05,
        "the clamped law alone recovered (tail {tail_clamped}): update the docs"
    );
}

// ------------------------------------------------------------------ recommended preset

fn recommended(case: PaperCase) -> PaperParams<f64> {
    PaperParams::recommended(case, &RobotModel::paper()).unwrap()
}

/// What one run of the recommended preset on [`Plant::off_model`] measured.
struct OffModel {
    run: Run,
    /// Share of steps after t = 1 s with ϱ > 0.5.
    in_charge: f64,
    /// RMS over the last 10 s of `η̂ − η` per axis (η of the true plant at its state).
    eta_err: Vector3<f64>,
    /// RMS of η there.
    eta_rms: Vector3<f64>,
}

fn run_off_model(p: PaperParams<f64>, rate: f64) -> OffModel {
    let plant = Plant::off_model();
    let sc = Scenario {
        plant,
        ..Scenario::paper(rate, 20.0)
    };
    let (mut after_1s, mut in_charge) = (0usize, 0usize);
    let (mut err2, mut eta2, mut n) = (Vector3::zeros(), Vector3::<f64>::zeros(), 0.0);
    let run = sc.run_with(p, |s| {
        if s.t >= 1.0 {
            after_1s += 1;
            in_charge += (s.out.switch > 0.5) as usize;
        }
        if s.t >= 10.0 {
            let eta = plant.eta(&s.xi, &s.xi_dot);
            let d = s.out.eta_hat - eta;
            err2 += d.component_mul(&d);
            eta2 += eta.component_mul(&eta);
            n += 1.0;
        }
    });
    OffModel {
        run,
        in_charge: in_charge as f64 / after_1s.max(1) as f64,
        eta_err: (err2 / n).map(f64::sqrt),
        eta_rms: (eta2 / n).map(f64::sqrt),
    }
}

/// The recommended preset holds the funnel, keeps the adaptive law in charge after the
/// start, and tracks a robot 20–30 % off its model with ten times the paper's h.
#[test]
fn recommended_preset_tracks_an_off_model_robot_with_the_adaptive_law_in_charge() {
    for case in [PaperCase::Case1, PaperCase::Case2] {
        for rate in [200.0, 1000.0] {
            let m = run_off_model(recommended(case), rate);
            let (r, share) = (&m.run, m.in_charge);
            let tag = format!("{case:?} {rate} Hz: share {share} {r:?}");
            assert!(r.all_finite && r.errors == 0, "{tag}");
            assert!(r.max_ratio < 1.0 && r.funnel_flags == 0, "{tag}");
            assert!(share >= 0.99, "{tag}");
            assert!(r.tail_max_e < 1e-4, "{tag}");
        }
    }
}

/// The adaptive part does the work, and the FLS output reaches the wheels:
/// - adaptation off (γ₁ → 10⁻⁶): the tail error grows (measured ×212, asserted ×20);
/// - ϑ̂_b(0) corrupted (0.5 everywhere, η̂(0) ≈ 1.5 m/s² wrong) with the adaptation on: it
///   is unlearnt in the transient, the tail is as good (measured ×0.56, asserted < ×2);
/// - the same corruption with the adaptation off: it stays in u (measured ×309 of the
///   preset, asserted ×100), so a broken η̂ path would show.
#[test]
fn recommended_preset_needs_its_adaptation() {
    let base = run_off_model(recommended(PaperCase::Case1), 1000.0).run;
    let mut off = recommended(PaperCase::Case1);
    off.adapt.gamma_1 = 1e-6;
    let off_run = run_off_model(off, 1000.0).run;
    let mut bad = recommended(PaperCase::Case1);
    bad.init.theta_b_hat_0 = SMatrix::repeat(0.5);
    let bad_run = run_off_model(bad, 1000.0).run;
    let mut bad_off = bad;
    bad_off.adapt.gamma_1 = 1e-6;
    let bad_off = run_off_model(bad_off, 1000.0).run;
    eprintln!(
        "tail: recommended {:e}, adaptation off {:e}, corrupted ϑ̂_b(0) {:e}, corrupted and off {:e}",
        base.tail_max_e, off_run.tail_max_e, bad_run.tail_max_e, bad_off.tail_max_e
    );
    assert!(
        off_run.tail_max_e > 20.0 * base.tail_max_e,
        "{base:?}\n{off_run:?}"
    );
    assert!(bad_run.max_ratio < 1.0, "{bad_run:?}");
    assert!(bad_run.tail_max_e < 2.0 * base.tail_max_e, "{bad_run:?}");
    assert!(bad_off.tail_max_e > 100.0 * base.tail_max_e, "{bad_off:?}");
}

/// The learned η̂ (FLS plus the prior's damping term) approximates the true η of the
/// off-model robot: over the last 10 s, RMS(η̂ − η)/RMS(η) per axis was measured 0.15,
/// 0.32, 0.20 (asserted < 0.45). With the adaptation off, η̂ is the prior's damping term
/// alone: 0.27, 1.03, 0.65 (friction dominates η_x, ten times the paper's h dominates η_y
/// and η_θ); learning must at least cut that by 30 % on every axis (measured 44–70 %).
#[test]
fn recommended_preset_learns_eta() {
    let m = run_off_model(recommended(PaperCase::Case1), 1000.0);
    let mut p = recommended(PaperCase::Case1);
    p.adapt.gamma_1 = 1e-6;
    let off = run_off_model(p, 1000.0);
    let ratio = m.eta_err.component_div(&m.eta_rms);
    let ratio_off = off.eta_err.component_div(&off.eta_rms);
    eprintln!("RMS(η̂ − η)/RMS(η): learning {ratio:?}, adaptation off {ratio_off:?}");
    for i in 0..3 {
        assert!(ratio[i] < 0.45, "axis {i}: {ratio:?}");
        assert!(
            ratio[i] < 0.7 * ratio_off[i],
            "axis {i}: {ratio:?} vs {ratio_off:?}"
        );
    }
}

/// Fig. 5 in the paper's order: the paper's law started at the model (ϑ̂_a(0) = ϑ_a,nom)
/// with its σ-leak toward zero. ϱ starts at 1, and the leak (and the adaptation) drive
/// det B̂ down until the sliding-mode term takes over, as Section 4 describes.
#[test]
fn paper_law_started_at_the_model_hands_over_as_in_fig_5() {
    let mut p = PaperParams::<f64>::paper(PaperCase::Case1);
    p.init.theta_a_hat_0 = RobotModel::paper().theta_a();
    let mut first = f64::NAN;
    let mut q0 = f64::NAN;
    let r = Scenario::paper(1000.0, 20.0).run_with(p, |s| {
        if q0.is_nan() {
            q0 = s.out.switch;
        }
        if s.out.switch < 0.5 && first.is_nan() {
            first = s.t;
        }
    });
    assert!(q0 > 0.999, "ϱ(0) = {q0}");
    assert!(
        (1.0..10.0).contains(&first),
        "ϱ first below 0.5 at {first} s"
    );
    assert!(r.max_ratio < 1.0 && r.all_finite, "{r:?}");
}
