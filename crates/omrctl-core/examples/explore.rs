//! Closed-loop figures for the discrete-time variants that `docs/derivation.md` compares:
//! both paper cases, 20 s on the Section 4 plant, at 200 Hz, 1 kHz and 10 kHz.
//!
//! `cargo run --release -p omrctl-core --example explore`
use omrctl_core::{PaperCase, PaperParams, Realisation};
use omrctl_testbed::Scenario;

fn main() {
    recommended_ablations();
    type Variant = (&'static str, fn(&mut PaperParams<f64>));
    let variants: [Variant; 4] = [
        ("default (implicit, b_max=8, u_max=12)", |_| {}),
        ("forward Euler, b_max=8, u_max=12", |p| {
            p.adapt.realisation = Realisation::ForwardEuler
        }),
        ("implicit, paper SMC gain (b_max=inf), no recovery", |p| {
            p.law.b_max = f64::INFINITY;
            p.guard.recovery = false;
        }),
        (
            "literal (FE, b_max=inf, u_max=inf, phi=0, no recovery)",
            |p| {
                p.guard.recovery = false;
                p.adapt.realisation = Realisation::ForwardEuler;
                p.law.b_max = f64::INFINITY;
                p.law.u_max = f64::INFINITY;
                p.law.boundary_layer = 0.0;
            },
        ),
    ];
    println!("| variant | case | rate | max e/rho | tail max e | max u | sat share | rho>0.5 share | finite |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, f) in variants {
        for case in [PaperCase::Case1, PaperCase::Case2] {
            for rate in [200.0, 1000.0, 10000.0] {
                let mut p = PaperParams::<f64>::paper(case);
                f(&mut p);
                let r = Scenario::paper(rate, 20.0).run(p);
                println!(
                    "| {name} | {} | {rate} Hz | {:.3} | {:.2e} | {:.3e} | {:.3} | {:.3} | {} |",
                    if case == PaperCase::Case1 { 1 } else { 2 },
                    r.max_ratio,
                    r.tail_max_e,
                    r.max_u,
                    r.saturated_share,
                    r.switch_share,
                    r.all_finite
                );
            }
        }
    }

    println!();
    println!("Adaptation-gain margin (gamma_1 = gamma_2 = g), recovery off, default otherwise:");
    println!();
    println!("| g | realisation | case | rate | max e/rho | finite |");
    println!("|---|---|---|---|---|---|");
    for g in [1.0, 5.0, 20.0, 100.0] {
        for re in [Realisation::Implicit, Realisation::ForwardEuler] {
            for case in [PaperCase::Case1, PaperCase::Case2] {
                for rate in [200.0, 1000.0] {
                    let mut p = PaperParams::<f64>::paper(case);
                    p.adapt.realisation = re;
                    p.guard.recovery = false;
                    p.adapt.gamma_1 = g;
                    p.adapt.gamma_2 = g;
                    let r = Scenario::paper(rate, 20.0).run(p);
                    println!(
                        "| {g} | {re:?} | {} | {rate} Hz | {:.3} | {} |",
                        if case == PaperCase::Case1 { 1 } else { 2 },
                        r.max_ratio,
                        r.all_finite
                    );
                }
            }
        }
    }
}

/// The recommended preset (D9) and what each of its parts buys, on the off-model robot of
/// the test bed (20–30 % off the model the controller is given, ten times the paper's h).
fn recommended_ablations() {
    use omrctl_core::{Leak, RobotModel};
    use omrctl_testbed::Plant;
    type Variant = (&'static str, fn(&mut PaperParams<f64>));
    let variants: [Variant; 7] = [
        ("recommended", |_| {}),
        ("σ-leak toward zero (paper's)", |p| {
            p.adapt.leak = Leak::Zero
        }),
        ("no projection", |p| {
            p.prior.theta_a_min = nalgebra::SMatrix::repeat(f64::NEG_INFINITY);
            p.prior.theta_a_max = nalgebra::SMatrix::repeat(f64::INFINITY);
        }),
        ("no known damping term", |p| {
            p.prior.eta_inv_mass = nalgebra::Vector3::zeros();
            p.prior.eta_rim_damping = nalgebra::Vector3::zeros();
        }),
        ("constant basis (η̂ an adaptive bias)", |p| {
            p.fls.position.centres = [0.0; 5];
            p.fls.velocity.centres = [0.0; 3];
        }),
        ("adaptation off (γ₁ = 1e-6)", |p| p.adapt.gamma_1 = 1e-6),
        ("γ₂ = 0 (Lyapunov update only)", |p| {
            p.adapt.gamma_2 = 0.0
        }),
    ];
    println!();
    println!("Recommended preset on the off-model robot (Plant::off_model), 20 s:");
    println!();
    println!("| variant | case | rate | max e/rho | tail max e | IAE | rho>0.5 share | sat share | finite |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, f) in variants {
        for case in [PaperCase::Case1, PaperCase::Case2] {
            for rate in [200.0, 1000.0] {
                let mut p = PaperParams::<f64>::recommended(case, &RobotModel::paper()).unwrap();
                f(&mut p);
                let sc = Scenario {
                    plant: Plant::off_model(),
                    ..Scenario::paper(rate, 20.0)
                };
                let r = sc.run(p);
                println!(
                    "| {name} | {} | {rate} Hz | {:.3} | {:.2e} | {:.4} | {:.3} | {:.4} | {} |",
                    if case == PaperCase::Case1 { 1 } else { 2 },
                    r.max_ratio,
                    r.tail_max_e,
                    r.iae,
                    r.switch_share,
                    r.saturated_share,
                    r.all_finite
                );
            }
        }
    }
}
