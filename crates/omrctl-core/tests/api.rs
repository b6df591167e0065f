//! The public contract of `Controller`: validated parameters, rejected steps that change
//! nothing, snapshots, reset, the singularity of the switch, and f32/f64 agreement.

mod common;
use nalgebra::{SMatrix, Vector3};
use omrctl_core::{Controller, Input, PaperCase, PaperController, PaperParams, StepError};

fn input(t: f64) -> Input<f64> {
    let (r, rd, rdd) = common::circle(t);
    Input {
        t,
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
            p1.lambda_s,
            p1.k_s,
            p1.gamma_1,
            p1.gamma_2,
            p1.sigma_1,
            p1.g_o
        ),
        (1.0, 1.0, 1.0, 1.0, 0.1, 0.1)
    );
    assert_eq!(
        (p1.rho_0, p1.rho_inf, p1.alpha_0),
        (
            Vector3::repeat(0.5),
            Vector3::repeat(0.05),
            Vector3::repeat(0.5)
        )
    );
    assert_eq!(
        (p2.rho_inf, p2.alpha_0),
        (Vector3::repeat(0.02), Vector3::repeat(1.0))
    );
    assert_eq!(p1.l, 0.4);
    assert!(p1
        .theta_a_hat_0
        .iter()
        .chain(p1.theta_b_hat_0.iter())
        .all(|&x| (0.0..0.2).contains(&x)));
    // Seeded: the same preset twice is identical, another seed differs.
    assert_eq!(p1, paper());
    assert_ne!(
        p1.with_random_estimates(5, 0.0, 0.2).theta_a_hat_0,
        p1.theta_a_hat_0
    );
}

#[test]
fn invalid_parameters_name_the_field() {
    type Mutation = Box<dyn Fn(&mut PaperParams<f64>)>;
    let cases: Vec<(&str, Mutation)> = vec![
        ("beta", Box::new(|p| p.beta = 0.5)),
        ("beta", Box::new(|p| p.beta = f64::NAN)),
        ("lambda_s", Box::new(|p| p.lambda_s = 0.0)),
        ("k_s", Box::new(|p| p.k_s = -1.0)),
        ("gamma_1", Box::new(|p| p.gamma_1 = f64::INFINITY)),
        ("gamma_2", Box::new(|p| p.gamma_2 = -0.1)),
        ("sigma_1", Box::new(|p| p.sigma_1 = f64::NAN)),
        ("g_o", Box::new(|p| p.g_o = 0.0)),
        ("b_max", Box::new(|p| p.b_max = f64::NAN)),
        ("w", Box::new(|p| p.w = -0.5)),
        ("rho_inf[1]", Box::new(|p| p.rho_inf[1] = 0.5)),
        ("rho_inf[2]", Box::new(|p| p.rho_inf[2] = 0.7)),
        ("rho_0[0]", Box::new(|p| p.rho_0[0] = f64::NAN)),
        ("alpha_0[2]", Box::new(|p| p.alpha_0[2] = 0.0)),
        ("l", Box::new(|p| p.l = 0.0)),
        ("boundary_layer", Box::new(|p| p.boundary_layer = -1e-3)),
        ("u_max", Box::new(|p| p.u_max = 0.0)),
        ("u_max", Box::new(|p| p.u_max = f64::NAN)),
        ("x_max", Box::new(|p| p.x_max = 1.0)),
        (
            "theta_a_hat_0",
            Box::new(|p| p.theta_a_hat_0[(3, 2)] = f64::NAN),
        ),
        (
            "theta_b_hat_0",
            Box::new(|p| p.theta_b_hat_0[(44, 0)] = f64::INFINITY),
        ),
        (
            "fls.position.widths",
            Box::new(|p| p.fls.position.widths[4] = 0.0),
        ),
        (
            "fls.velocity.centres",
            Box::new(|p| p.fls.velocity.centres[0] = f64::NAN),
        ),
        // Finite but so large (or small) that every step would overflow (found by the
        // Python property tests): rejected by name instead.
        ("alpha_0[0]", Box::new(|p| p.alpha_0[0] = 1e300)),
        ("lambda_s", Box::new(|p| p.lambda_s = 1e300)),
        ("gamma_2", Box::new(|p| p.gamma_2 = 1e7)),
        ("l", Box::new(|p| p.l = 1e300)),
        ("rho_inf[0]", Box::new(|p| p.rho_inf[0] = 1e-300)),
        (
            "fls.position.widths",
            Box::new(|p| p.fls.position.widths[0] = 1e-300),
        ),
        (
            "theta_b_hat_0",
            Box::new(|p| p.theta_b_hat_0[(0, 0)] = 1e300),
        ),
        (
            "theta_a_hat_0",
            Box::new(|p| p.theta_a_hat_0[(0, 0)] = -1e7),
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
    p.u_max = f64::INFINITY;
    p.b_max = f64::INFINITY;
    p.gamma_2 = 0.0;
    p.sigma_1 = 0.0;
    p.boundary_layer = 0.0;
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
    bad.t = f64::NAN;
    assert_eq!(c.step(&bad), Err(StepError::NonFinite { field: "t" }));
    bad = good;
    bad.t = 0.048; // before the last accepted step (t = 0.049)
    assert_eq!(c.step(&bad), Err(StepError::TimeNotIncreasing));
    bad.t = 0.049; // equal to it
    assert_eq!(c.step(&bad), Err(StepError::TimeNotIncreasing));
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
fn funnel_time_starts_at_the_first_step() {
    // A robot clock that starts at 1.7e9 s sees the same funnel as one that starts at 0.
    let mut a = Controller::new(paper()).unwrap();
    let mut b = Controller::new(paper()).unwrap();
    let i0 = input(0.0);
    let mut i1 = i0;
    i1.t = 1.7e9;
    let (oa, ob) = (a.step(&i0).unwrap(), b.step(&i1).unwrap());
    assert_eq!(oa.rho, ob.rho);
    assert_eq!(oa.rho, Vector3::repeat(0.5));
}

#[test]
fn switch_hands_over_at_the_singularity() {
    // ϑ̂_a = 0: det(Y_aᵀϑ̂_a) = 0 exactly; u must be finite and all sliding-mode.
    let mut p = paper();
    p.theta_a_hat_0 = SMatrix::zeros();
    let mut c = Controller::new(p).unwrap();
    let o = c.step(&input(0.0)).unwrap();
    assert_eq!(o.det, 0.0);
    assert_eq!(o.switch, 0.0);
    assert_eq!(o.u_a, Vector3::zeros());
    assert!(o.u.iter().all(|x| x.is_finite()) && o.u.norm() > 0.0);

    // Approach the singularity: ϑ̂_a = λ ϑ_a with λ → 0 (det ∝ λ³); ϱ u_a → 0.
    let (m, j, r) = (10.0, 0.5, 0.05);
    let a = [0.2, 0.3, 0.4];
    let mut truth = SMatrix::<f64, 6, 3>::zeros();
    for i in 0..3 {
        truth[(i, i)] = a[i] / (m * r);
        truth[(3 + i, i)] = a[i] / (j * r);
    }
    let mut last = f64::INFINITY;
    for k in 1..10 {
        let lam = 10f64.powi(-k);
        let mut p = paper();
        p.theta_a_hat_0 = truth * lam;
        let o = Controller::new(p).unwrap().step(&input(0.0)).unwrap();
        let n = o.u_a.norm();
        assert!(n.is_finite() && n < last, "λ={lam}: |ϱu_a|={n}");
        last = n;
    }
    assert!(last < 1e-12, "{last}");
    // With the true ϑ_a, det ≈ 3.99 ≫ w: the adaptive law is in charge.
    let mut p = paper();
    p.theta_a_hat_0 = truth;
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
    let plant = common::Plant::default();
    let (mut xi, mut xd) = (Vector3::new(0.1, 0.1, 0.1), Vector3::zeros());
    let mut worst: f64 = 0.0;
    for k in 0..500 {
        let t = k as f64 * 1e-3;
        let (r, rd, rdd) = common::circle(t);
        let i = Input {
            t,
            xi,
            xi_dot: xd,
            xi_d: r,
            xi_d_dot: rd,
            xi_d_ddot: rdd,
        };
        let o64 = c64.step(&i).unwrap();
        let i32 = Input {
            t: t as f32,
            xi: xi.cast(),
            xi_dot: xd.cast(),
            xi_d: r.cast(),
            xi_d_dot: rd.cast(),
            xi_d_ddot: rdd.cast(),
        };
        let o32 = c32.step(&i32).unwrap();
        worst = worst.max((o64.u - o32.u.cast::<f64>()).amax());
        plant.advance(&mut xi, &mut xd, &o64.u, 1e-3);
    }
    eprintln!("max |u64 - u32| = {worst:e} V");
    assert!(worst < 1e-3, "max |u64 - u32| = {worst} V");
}
