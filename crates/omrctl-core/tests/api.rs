//! The public contract of `Controller`: validated parameters, rejected steps that change
//! nothing, snapshots, reset, the singularity of the switch, and f32/f64 agreement.

use nalgebra::{SMatrix, Vector3};
use omrctl_core::{
    Controller, Input, Leak, PaperCase, PaperController, PaperParams, RobotModel, StepError,
    TickClock, RECOMMENDED_BANDWIDTH,
};
use omrctl_testbed as bed;

/// The input of a sample 1 ms after the previous one, at time `t` on the circle.
fn input(t: f64) -> Input<f64> {
    let (r, rd, rdd) = bed::circle(t);
    Input {
        dt: 1e-3,
        xi: Vector3::new(0.1 + 0.2 * t, 0.1, 0.1 - 0.01 * t),
        xi_dot: Vector3::new(0.2, 0.0, -0.01),
        xi_d: r,
        xi_d_dot: rd,
        xi_d_ddot: rdd,
    }
}

fn paper() -> PaperParams<f64> {
    PaperParams::paper(PaperCase::Case1)
}

#[test]
fn paper_presets_carry_section_4_values() {
    let p1 = paper();
    let p2 = PaperParams::<f64>::paper(PaperCase::Case2);
    assert_eq!(
        (
            p1.law.lambda_s,
            p1.law.k_s,
            p1.adapt.gamma_1,
            p1.adapt.gamma_2,
            p1.adapt.sigma_1,
            p1.law.g_o
        ),
        (1.0, 1.0, 1.0, 1.0, 0.1, 0.1)
    );
    assert_eq!(
        (p1.funnel.rho_0, p1.funnel.rho_inf, p1.funnel.alpha_0),
        (
            Vector3::repeat(0.5),
            Vector3::repeat(0.05),
            Vector3::repeat(0.5)
        )
    );
    assert_eq!(
        (p2.funnel.rho_inf, p2.funnel.alpha_0),
        (Vector3::repeat(0.02), Vector3::repeat(1.0))
    );
    assert_eq!(p1.law.l, 0.4);
    assert!(p1
        .init
        .theta_a_hat_0
        .iter()
        .chain(p1.init.theta_b_hat_0.iter())
        .all(|&x| (0.0..0.2).contains(&x)));
    // The paper's law: no prior, no projection, σ-leak toward zero.
    assert_eq!(p1.adapt.leak, Leak::Zero);
    assert!(p1.prior.theta_a_prior.iter().all(|&x| x == 0.0));
    assert!(p1.prior.theta_a_min.iter().all(|&x| x == f64::NEG_INFINITY));
    assert!(p1.prior.theta_a_max.iter().all(|&x| x == f64::INFINITY));
    assert_eq!(p1.prior.eta_inv_mass, Vector3::zeros());
    // Seeded: the same preset twice is identical, another seed differs.
    assert_eq!(p1, paper());
    assert_ne!(
        p1.with_random_estimates(5, 0.0, 0.2).init.theta_a_hat_0,
        p1.init.theta_a_hat_0
    );
}

#[test]
fn invalid_parameters_name_the_field() {
    type Mutation = Box<dyn Fn(&mut PaperParams<f64>)>;
    let cases: Vec<(&str, Mutation)> = vec![
        ("beta", Box::new(|p| p.adapt.beta = 0.5)),
        ("beta", Box::new(|p| p.adapt.beta = f64::NAN)),
        ("lambda_s", Box::new(|p| p.law.lambda_s = 0.0)),
        ("k_s", Box::new(|p| p.law.k_s = -1.0)),
        ("gamma_1", Box::new(|p| p.adapt.gamma_1 = f64::INFINITY)),
        ("gamma_2", Box::new(|p| p.adapt.gamma_2 = -0.1)),
        ("sigma_1", Box::new(|p| p.adapt.sigma_1 = f64::NAN)),
        ("g_o", Box::new(|p| p.law.g_o = 0.0)),
        ("b_max", Box::new(|p| p.law.b_max = f64::NAN)),
        ("w", Box::new(|p| p.law.w = -0.5)),
        ("rho_inf[1]", Box::new(|p| p.funnel.rho_inf[1] = 0.5)),
        ("rho_inf[2]", Box::new(|p| p.funnel.rho_inf[2] = 0.7)),
        ("rho_0[0]", Box::new(|p| p.funnel.rho_0[0] = f64::NAN)),
        ("alpha_0[2]", Box::new(|p| p.funnel.alpha_0[2] = 0.0)),
        ("l", Box::new(|p| p.law.l = 0.0)),
        ("boundary_layer", Box::new(|p| p.law.boundary_layer = -1e-3)),
        ("u_max", Box::new(|p| p.law.u_max = 0.0)),
        ("u_max", Box::new(|p| p.law.u_max = f64::NAN)),
        ("x_max", Box::new(|p| p.funnel.x_max = 1.0)),
        (
            "theta_a_hat_0",
            Box::new(|p| p.init.theta_a_hat_0[(3, 2)] = f64::NAN),
        ),
        (
            "theta_b_hat_0",
            Box::new(|p| p.init.theta_b_hat_0[(44, 0)] = f64::INFINITY),
        ),
        (
            "fls_position_widths",
            Box::new(|p| p.fls.position.widths[4] = 0.0),
        ),
        (
            "fls_velocity_centres",
            Box::new(|p| p.fls.velocity.centres[0] = f64::NAN),
        ),
        // Finite but so large (or small) that every step would overflow (found by the
        // Python property tests): rejected by name instead.
        ("alpha_0[0]", Box::new(|p| p.funnel.alpha_0[0] = 1e300)),
        ("lambda_s", Box::new(|p| p.law.lambda_s = 1e300)),
        ("gamma_2", Box::new(|p| p.adapt.gamma_2 = 1e7)),
        ("l", Box::new(|p| p.law.l = 1e300)),
        ("rho_inf[0]", Box::new(|p| p.funnel.rho_inf[0] = 1e-300)),
        (
            "fls_position_widths",
            Box::new(|p| p.fls.position.widths[0] = 1e-300),
        ),
        (
            "theta_b_hat_0",
            Box::new(|p| p.init.theta_b_hat_0[(0, 0)] = 1e300),
        ),
        (
            "theta_a_hat_0",
            Box::new(|p| p.init.theta_a_hat_0[(0, 0)] = -1e7),
        ),
    ];
    for (field, mutate) in cases {
        let mut p = paper();
        mutate(&mut p);
        let err = Controller::new(p).unwrap_err();
        assert_eq!(err.field, field, "{err}");
        assert!(err.to_string().contains(field));
    }
    // Limits that are allowed: no voltage limit, the paper's SMC gain, γ₂ = σ₁ = φ = 0.
    let mut p = paper();
    p.law.u_max = f64::INFINITY;
    p.law.b_max = f64::INFINITY;
    p.adapt.gamma_2 = 0.0;
    p.adapt.sigma_1 = 0.0;
    p.law.boundary_layer = 0.0;
    assert!(Controller::new(p).is_ok());
}

#[test]
fn rejected_steps_leave_the_state_untouched() {
    let mut c = Controller::new(paper()).unwrap();
    let mut twin = Controller::new(paper()).unwrap();
    for k in 0..50 {
        let i = input(k as f64 * 1e-3);
        c.step(&i).unwrap();
        twin.step(&i).unwrap();
    }
    let before = c.snapshot();
    let good = input(0.05);
    let mut bad = good;
    bad.xi_dot[2] = f64::NAN;
    assert_eq!(
        c.step(&bad),
        Err(StepError::NonFinite { field: "xi_dot[2]" })
    );
    bad = good;
    bad.xi_d_ddot[0] = f64::NEG_INFINITY;
    assert_eq!(
        c.step(&bad),
        Err(StepError::NonFinite {
            field: "xi_d_ddot[0]"
        })
    );
    bad = good;
    bad.dt = f64::NAN;
    assert_eq!(c.step(&bad), Err(StepError::NonFinite { field: "dt" }));
    bad.dt = -1e-3; // time running backwards
    assert_eq!(c.step(&bad), Err(StepError::IntervalNotPositive));
    bad.dt = 0.0; // no time passed
    assert_eq!(c.step(&bad), Err(StepError::IntervalNotPositive));
    bad.dt = 1.5; // a stalled loop: beyond dt_max = 1 s
    assert_eq!(c.step(&bad), Err(StepError::IntervalTooLong));
    bad = good;
    bad.xi_dot = Vector3::repeat(1e200); // finite but overflowing ẋ²
    assert!(matches!(c.step(&bad), Err(StepError::Overflow { .. })));
    assert_eq!(c.snapshot(), before);
    // The next good step is exactly what a controller that never saw the bad inputs gives.
    let a = c.step(&good).unwrap();
    let b = twin.step(&good).unwrap();
    assert_eq!(a, b);
    assert_eq!(c.snapshot(), twin.snapshot());
}

#[test]
fn snapshot_restore_continues_bitwise_and_reset_starts_over() {
    let mut c = Controller::new(paper()).unwrap();
    let mut outs = Vec::new();
    for k in 0..400 {
        outs.push(c.step(&input(k as f64 * 1e-3)).unwrap());
        if k == 199 {
            // Continue in a *new* controller from the snapshot (a reboot).
            let snap = c.snapshot();
            let mut warm = Controller::new(paper()).unwrap();
            warm.restore(snap).unwrap();
            for j in 200..400 {
                let i = input(j as f64 * 1e-3);
                let w = warm.step(&i).unwrap();
                let o = c.step(&i).unwrap();
                assert_eq!(w, o, "step {j}");
            }
            break;
        }
    }
    c.reset();
    let fresh = Controller::new(paper()).unwrap();
    assert_eq!(c.snapshot(), fresh.snapshot());
    assert_eq!(c.step(&input(0.0)).unwrap(), outs[0]);
    // A non-finite snapshot is refused and changes nothing.
    let good = c.snapshot();
    let mut s = good;
    s.est.theta_b_hat[(3, 1)] = f64::NAN;
    assert_eq!(c.restore(s).unwrap_err().field, "state");
    assert_eq!(c.snapshot(), good);
}

#[test]
fn funnel_clock_starts_at_the_first_step_and_saturates() {
    // The first step's dt is ignored: the funnel starts at ρ_0 whatever it says.
    let mut a = Controller::new(paper()).unwrap();
    let mut b = Controller::new(paper()).unwrap();
    let i0 = input(0.0);
    let mut i1 = i0;
    i1.dt = 1.7e9;
    let (oa, ob) = (a.step(&i0).unwrap(), b.step(&i1).unwrap());
    assert_eq!(oa.rho, ob.rho);
    assert_eq!(oa.rho, Vector3::repeat(0.5));
    assert_eq!(a.state().elapsed, 0.0);
    // Ten steps of 1 ms: the clock is their sum, and ρ follows eq (15) at that time.
    for k in 1..=10 {
        a.step(&input(k as f64 * 1e-3)).unwrap();
    }
    let t = a.state().elapsed;
    assert!((t - 0.01).abs() < 1e-15, "{t}");
    // After any number of steps the clock stops where e^{−α t} is negligible, so it
    // cannot run out: a week of steps later ρ is ρ_∞ exactly.
    let mut s = a.snapshot();
    s.elapsed = 7.0 * 86_400.0;
    s.steps = 604_800_000;
    a.restore(s).unwrap();
    let o = a.step(&input(0.02)).unwrap();
    assert_eq!(o.rho, Vector3::repeat(0.05));
    let held = a.state().elapsed;
    assert!(held < 1e3, "the clock must saturate, got {held}");
    a.step(&input(0.021)).unwrap();
    assert_eq!(a.state().elapsed, held);
}

/// Found as a bug of the absolute-time input: above t = 16 384 s the f32 spacing
/// (1.95 ms) exceeded the 1 ms period and every other step was rejected. With dt as the
/// input, an f32 controller that has run for a week steps at 1 kHz like a new one.
#[test]
fn an_f32_controller_runs_after_a_week_at_1_khz() {
    let mut c = PaperController::<f32>::new(PaperParams::paper(PaperCase::Case1)).unwrap();
    let i = |t: f64| -> Input<f32> {
        let x = input(t);
        Input {
            dt: 1e-3,
            xi: x.xi.cast(),
            xi_dot: x.xi_dot.cast(),
            xi_d: x.xi_d.cast(),
            xi_d_dot: x.xi_d_dot.cast(),
            xi_d_ddot: x.xi_d_ddot.cast(),
        }
    };
    c.step(&i(0.0)).unwrap();
    let mut s = c.snapshot();
    s.elapsed = 604_800.0;
    c.restore(s).unwrap();
    for k in 1..=10 {
        let o = c.step(&i(k as f64 * 1e-3)).unwrap();
        assert_eq!(o.dt, 1e-3);
    }
}

#[test]
fn tick_clock_handles_the_u32_wrap() {
    let mut clock = TickClock::<f64>::new(1e-6); // a 1 MHz timer
    let start = u32::MAX - 2500; // 2.5 ms before the wrap
    assert_eq!(clock.interval(start), Ok(0.0));
    let mut now = start;
    for _ in 0..10 {
        now = now.wrapping_add(1000); // 1 ms, crossing 2³² on the third step
        let dt = clock.interval(now).unwrap();
        assert!((dt - 1e-3).abs() < 1e-15, "{dt}");
    }
    assert!(now < start, "the counter must have wrapped");
    // A counter that did not move, or moved back, is refused; the next good tick is fine.
    assert_eq!(clock.interval(now), Err(StepError::TimeNotIncreasing));
    assert_eq!(
        clock.interval(now.wrapping_sub(5)),
        Err(StepError::TimeNotIncreasing)
    );
    let dt = clock.interval(now.wrapping_add(995)).unwrap();
    assert!((dt - 1e-3).abs() < 1e-15);
    clock.reset();
    assert_eq!(clock.interval(7), Ok(0.0));
}

#[test]
fn switch_hands_over_at_the_singularity() {
    // ϑ̂_a = 0: det(Y_aᵀϑ̂_a) = 0 exactly; u must be finite and all sliding-mode.
    let mut p = paper();
    p.init.theta_a_hat_0 = SMatrix::zeros();
    let mut c = Controller::new(p).unwrap();
    let o = c.step(&input(0.0)).unwrap();
    assert_eq!(o.det, 0.0);
    assert_eq!(o.switch, 0.0);
    assert_eq!(o.u_a, Vector3::zeros());
    assert!(o.u.iter().all(|x| x.is_finite()) && o.u.norm() > 0.0);

    // Approach the singularity: ϑ̂_a = λ ϑ_a with λ → 0 (det ∝ λ³); ϱ u_a → 0.
    let truth: SMatrix<f64, 6, 3> = RobotModel::paper().theta_a();
    let mut last = f64::INFINITY;
    for k in 1..10 {
        let lam = 10f64.powi(-k);
        let mut p = paper();
        p.init.theta_a_hat_0 = truth * lam;
        let o = Controller::new(p).unwrap().step(&input(0.0)).unwrap();
        let n = o.u_a.norm();
        assert!(n.is_finite() && n < last, "λ={lam}: |ϱu_a|={n}");
        last = n;
    }
    assert!(last < 1e-12, "{last}");
    // With the true ϑ_a, det ≈ 3.99 ≫ w: the adaptive law is in charge.
    let mut p = paper();
    p.init.theta_a_hat_0 = truth;
    let o = Controller::new(p).unwrap().step(&input(0.0)).unwrap();
    assert!(o.switch > 0.999 && o.u_s.norm() < 1e-3 * o.u_a.norm());
}

#[test]
fn outputs_stay_finite_outside_the_funnel() {
    let mut c = Controller::new(paper()).unwrap();
    let mut i = input(0.0);
    i.xi = Vector3::new(3.0, -2.0, 1.0); // far outside ρ = 0.5
    let o = c.step(&i).unwrap();
    assert!(o.funnel_violated);
    assert!(o.u.iter().all(|x| x.is_finite()) && o.u.amax() <= 12.0 + 1e-9);
    // Back inside: the flag clears.
    let o = c.step(&input(1e-3)).unwrap();
    assert!(!o.funnel_violated);
}

/// f32 and f64 agree on a short closed-loop run (both fed the same plant trajectory).
/// Tolerance 1 mV: an f32 ulp at 12 V is ~1e-6 V, and the step amplifies rounding
/// through G⁻¹ (≈ 6 at the start), the sliding-mode gain (≤ 1/g_o = 10) and 500 steps of
/// integrated estimates, allowing ~10³ ulp. Measured: 1.0e-5 V. A wrong term or sign in
/// either instantiation gives errors of order volts.
#[test]
fn f32_and_f64_agree_on_a_short_run() {
    let mut c64 = PaperController::<f64>::new(PaperParams::paper(PaperCase::Case1)).unwrap();
    let mut c32 = PaperController::<f32>::new(PaperParams::paper(PaperCase::Case1)).unwrap();
    let plant = bed::Plant::default();
    let (mut xi, mut xd) = (Vector3::from(bed::PAPER_XI0), Vector3::zeros());
    let mut worst: f64 = 0.0;
    for k in 0..500 {
        let r = bed::circle(k as f64 * 1e-3);
        let o64 = c64.step(&bed::input(1e-3, &xi, &xd, &r)).unwrap();
        let o32 = c32.step(&bed::input::<f32>(1e-3, &xi, &xd, &r)).unwrap();
        worst = worst.max((o64.u - o32.u.cast::<f64>()).amax());
        plant.advance(&mut xi, &mut xd, &o64.u, &Vector3::zeros(), 1e-3);
    }
    eprintln!("max |u64 - u32| = {worst:e} V");
    assert!(worst < 1e-3, "max |u64 - u32| = {worst} V");
}

#[test]
fn recommended_preset_is_built_from_the_model() {
    let model = RobotModel::<f64>::paper();
    let p = PaperParams::recommended(PaperCase::Case2, &model).unwrap();
    let paper2 = PaperParams::<f64>::paper(PaperCase::Case2);
    // The paper's funnel and adaptation gains.
    assert_eq!(p.funnel, paper2.funnel);
    assert_eq!(
        (
            p.adapt.gamma_1,
            p.adapt.gamma_2,
            p.adapt.sigma_1,
            p.adapt.beta
        ),
        (1.0, 1.0, 0.1, 1.0)
    );
    // The prior: start at it, leak toward it, project onto a box around it that keeps the
    // six structural entries positive and the rest at zero.
    let th = model.theta_a();
    assert_eq!(p.adapt.leak, Leak::Prior);
    assert_eq!(p.prior.theta_a_prior, th);
    assert_eq!(p.init.theta_a_hat_0, th);
    assert!(p.init.theta_b_hat_0.iter().all(|&x| x == 0.0));
    for (k, &x) in th.iter().enumerate() {
        let (lo, hi) = (p.prior.theta_a_min[k], p.prior.theta_a_max[k]);
        if x == 0.0 {
            assert_eq!((lo, hi), (0.0, 0.0));
        } else {
            assert!(0.0 < lo && lo < x && x < hi, "{lo} {x} {hi}");
        }
    }
    assert_eq!(p.prior.eta_inv_mass, model.inv_mass());
    assert_eq!(p.prior.eta_rim_damping, model.rim_damping());
    // Gains and bounds from the model: g_o ≤ λ_min ≤ λ_max ≤ b_max of ½(BH + HᵀBᵀ)
    // (0.437 and 6.16 for Section 4's robot, docs/derivation.md §4), w = det B/4.
    assert!(p.law.g_o > 0.1 && p.law.g_o < 0.437, "{}", p.law.g_o);
    assert!(p.law.b_max > 6.16 && p.law.b_max < 8.1, "{}", p.law.b_max);
    assert!((p.law.w - model.det_input_gain() / 4.0).abs() < 1e-12);
    assert_eq!(
        (p.law.lambda_s, p.law.k_s),
        (RECOMMENDED_BANDWIDTH, RECOMMENDED_BANDWIDTH)
    );
    assert!(Controller::new(p).is_ok());
    // Another robot gives another prior.
    let heavy = RobotModel { m: 15.0, ..model };
    let q = PaperParams::recommended(PaperCase::Case1, &heavy).unwrap();
    assert!(q.prior.theta_a_prior[(0, 0)] < th[(0, 0)]);
}

#[test]
fn an_initial_estimate_outside_the_projection_box_is_refused() {
    let mut p = PaperParams::recommended(PaperCase::Case1, &RobotModel::paper()).unwrap();
    p.init.theta_a_hat_0[(1, 0)] = 0.3; // an off-structure entry, whose box is [0, 0]
    assert_eq!(Controller::new(p).unwrap_err().field, "theta_a_hat_0");
    let mut p = PaperParams::recommended(PaperCase::Case1, &RobotModel::paper()).unwrap();
    p.prior.theta_a_min[(2, 2)] = 1.0;
    p.prior.theta_a_max[(2, 2)] = 0.5;
    assert_eq!(Controller::new(p).unwrap_err().field, "theta_a_max");
    p.prior.theta_a_max[(2, 2)] = f64::NAN;
    assert_eq!(Controller::new(p).unwrap_err().field, "theta_a_max");
}

#[test]
fn params_cast_to_f32_rounds_every_field() {
    let p = PaperParams::<f64>::recommended(PaperCase::Case1, &RobotModel::paper()).unwrap();
    let q = p.cast::<f32>();
    assert_eq!(q.law.k_s, p.law.k_s as f32);
    assert_eq!(q.prior.theta_a_max, p.prior.theta_a_max.cast::<f32>());
    assert_eq!(
        q.fls.position.widths,
        p.fls.position.widths.map(|x| x as f32)
    );
    assert_eq!(q.init.theta_b_hat_0, p.init.theta_b_hat_0.cast::<f32>());
    assert_eq!(q.adapt.leak, p.adapt.leak);
    assert!(Controller::new(q).is_ok());
}

/// A snapshot corrupted in storage (a bit flipped anywhere) changes its checksum, even
/// where the corrupted state is still finite and so passes `restore`'s validation.
#[test]
fn a_flipped_bit_anywhere_changes_the_checksum() {
    let mut c = PaperController::<f32>::new(PaperParams::paper(PaperCase::Case1)).unwrap();
    for k in 0..20 {
        let i = input(k as f64 * 1e-3);
        c.step(&Input {
            dt: 1e-3,
            xi: i.xi.cast(),
            xi_dot: i.xi_dot.cast(),
            xi_d: i.xi_d.cast(),
            xi_d_dot: i.xi_d_dot.cast(),
            xi_d_ddot: i.xi_d_ddot.cast(),
        })
        .unwrap();
    }
    let s = c.snapshot();
    let sum = s.checksum();
    let mut still_finite = 0;
    let n = s.est.theta_b_hat.len();
    for k in 0..n {
        for bit in [0, 7, 22, 31] {
            let mut bad = s;
            let x = &mut bad.est.theta_b_hat.as_mut_slice()[k];
            *x = f32::from_bits(x.to_bits() ^ (1 << bit));
            assert_ne!(bad.checksum(), sum, "entry {k}, bit {bit}");
            still_finite += bad.est.theta_b_hat.iter().all(|v| v.is_finite()) as usize;
        }
    }
    assert!(
        still_finite > n,
        "the test must include corruptions validation cannot see"
    );
    let mut bad = s;
    bad.steps ^= 1 << 40;
    assert_ne!(bad.checksum(), sum);
    // The checksum is of the values, not of their type: widened to f64 it is the same.
    let wide = omrctl_core::State::<f64, 45> {
        est: omrctl_core::Estimates {
            theta_a_hat: s.est.theta_a_hat.cast(),
            theta_b_hat: s.est.theta_b_hat.cast(),
            s_hat: s.est.s_hat.cast(),
        },
        u_prev: s.u_prev.cast(),
        q_u_a_prev: s.q_u_a_prev.cast(),
        elapsed: s.elapsed.into(),
        steps: s.steps,
    };
    assert_eq!(wide.checksum(), sum);
}

/// A state whose ϑ̂_a lies outside the projection box is refused: the adaptation cannot
/// produce it, and steps that do not adapt (frozen, recovering) would keep it there.
#[test]
fn restore_refuses_an_estimate_outside_the_projection_box() {
    let p = PaperParams::<f64>::recommended(PaperCase::Case1, &RobotModel::paper()).unwrap();
    let mut c = Controller::new(p).unwrap();
    c.step(&input(0.0)).unwrap();
    let good = c.snapshot();
    let mut s = good;
    s.est.theta_a_hat[(0, 0)] = 10.0 * p.prior.theta_a_max[(0, 0)];
    assert_eq!(c.restore(s).unwrap_err().field, "state.theta_a_hat");
    assert_eq!(c.snapshot(), good);
    // The paper preset has no box: any finite estimate is restored.
    let mut c = Controller::new(paper()).unwrap();
    let mut s = c.snapshot();
    s.est.theta_a_hat[(0, 0)] = 1e5;
    assert!(c.restore(s).is_ok());
}
