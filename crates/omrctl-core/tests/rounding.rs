//! The step's speed work (docs/BENCHMARKS.md, "Levers") changed how some quantities are
//! rounded: the one-exponential basis of a uniform grid, one reciprocal per
//! normalisation, `1/ρ` and `1/g` once per axis, atanh through one log1p, the f32
//! sin_cos. These tests bound what that does to the closed loop of Section 4's cases on
//! the test bed (`omrctl_testbed::Scenario::paper`, 20 s): the tail error (max |e| over
//! the last 5 s), the IAE, the largest |e_i|/ρ_i and the final det(Y_aᵀϑ̂_a), a summary
//! of the adapted estimates.
//!
//! Tolerances (relative):
//! - f64: 1e-9 (measured: at most 2e-14, Case 2 at 1 kHz's tail);
//! - f32: 1e-4 for the tail and the IAE, 1e-6 for the ratio, 1e-3 for det (an f32 ulp
//!   is 1.2e-7 and the loop amplifies it; measured at most 1.4e-5 and 1.2e-5);
//! - where the loop amplifies rounding, i.e. one ulp of a single initial weight ϑ̂_b(0)
//!   moves a figure by more than a tenth of that tolerance (measured here, six
//!   weights): ten times that sensitivity, at most 3e-2. That is Case 2 at 200 Hz,
//!   where one ulp moves the f64 tail by up to 1e-2 and det by 7e-3, and the changes
//!   moved them by 5.5e-3 and 5.6e-3.
//!
//! The reference figures were recorded with the same loop on the law without those
//! changes (the core of commit c73f52f with fls.rs, funnel.rs, kinematics.rs and
//! scalar.rs as they were there). A change to the law itself (not its rounding) moves
//! them; re-record them then (`cargo test -p omrctl-core --test rounding -- --nocapture`
//! prints the current ones).
//!
//! The IAE is the trapezoidal rule over the samples (`omrctl_testbed::Integrals`, the
//! definition of `omrctl.loop.metrics`); it was a left Riemann sum when the figures were first
//! recorded. Its column was re-recorded from the same runs: the cores of c73f52f (the
//! paper preset) and ba91a50 (the recommended preset) driven by this test bed's loop with
//! the trapezoidal IAE; the other three figures of those runs equal the recorded ones to
//! the bit.

use nalgebra::SMatrix;
use omrctl_core::{PaperCase, PaperParams, Real};
use omrctl_testbed::Scenario;

/// `(case, rate_hz, [tail_max_e, iae, max_ratio, final_det])` before the changes, f64.
const REF_F64: [(PaperCase, f64, [f64; 4]); 6] = [
    (
        PaperCase::Case1,
        200.0,
        [
            0.009612205430272108,
            0.6601579790164644,
            0.8030004114966769,
            0.3171576469024982,
        ],
    ),
    (
        PaperCase::Case1,
        1000.0,
        [
            0.0018929118879889573,
            0.5143225069098388,
            0.8022351003399903,
            0.020642619798163918,
        ],
    ),
    (
        PaperCase::Case1,
        10000.0,
        [
            0.00018883732117946916,
            0.488449182207598,
            0.8022384005428987,
            0.0007320404318624618,
        ],
    ),
    (
        PaperCase::Case2,
        200.0,
        [
            0.00909441071702205,
            0.5344637799816332,
            0.8125885052593381,
            0.719738345591451,
        ],
    ),
    (
        PaperCase::Case2,
        1000.0,
        [
            0.0020688412887136937,
            0.3995011873300199,
            0.81028573141148,
            0.45328026572533653,
        ],
    ),
    (
        PaperCase::Case2,
        10000.0,
        [
            0.00018947478905984028,
            0.36834988087813214,
            0.8102846129752928,
            0.009866502762852775,
        ],
    ),
];

/// The same, f32 controller.
const REF_F32: [(PaperCase, f64, [f64; 4]); 6] = [
    (
        PaperCase::Case1,
        200.0,
        [
            0.009612192755079962,
            0.6601576609196599,
            0.8030003884815221,
            0.3171735107898712,
        ],
    ),
    (
        PaperCase::Case1,
        1000.0,
        [
            0.0018929188980959244,
            0.5143224263684325,
            0.802235079819444,
            0.020625220611691475,
        ],
    ),
    (
        PaperCase::Case1,
        10000.0,
        [
            0.0001888411164430448,
            0.48844911690897236,
            0.8022384104470961,
            0.0007287038024514914,
        ],
    ),
    (
        PaperCase::Case2,
        200.0,
        [
            0.009168987376987264,
            0.5365721598871955,
            0.812588491149514,
            0.746374249458313,
        ],
    ),
    (
        PaperCase::Case2,
        1000.0,
        [
            0.0020686483972574277,
            0.3995043172262489,
            0.8102857197152303,
            0.4531812071800232,
        ],
    ),
    (
        PaperCase::Case2,
        10000.0,
        [
            0.0001894748926180856,
            0.36834972830751384,
            0.8102845411041638,
            0.009819543920457363,
        ],
    ),
];

const DURATION: f64 = 20.0;

/// The figures compared, by name.
const NAMES: [&str; 4] = ["tail", "iae", "ratio", "det"];

/// `(tail_max_e, iae, max_ratio, final_det)` of the closed loop; panics on any failed step.
fn figures<T: Real>(p: PaperParams<T>, rate: f64) -> [f64; 4] {
    let r = Scenario::paper(rate, DURATION).run(p);
    assert!(
        r.all_finite && r.errors == 0 && r.funnel_flags == 0,
        "{r:?}"
    );
    [r.tail_max_e, r.iae, r.max_ratio, r.final_det]
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

/// The largest relative change of each figure when one initial weight ϑ̂_b(0) moves by
/// one ulp (six weights, one at a time).
fn one_ulp_sensitivity<T: Real>(case: PaperCase, rate: f64, base: [f64; 4]) -> [f64; 4] {
    let mut worst = [0.0f64; 4];
    for k in 0..6 {
        let mut p = PaperParams::<T>::paper(case);
        let x = &mut p.init.theta_b_hat_0[(7 * k, k % 3)];
        // About one ulp up (the weights are positive).
        let up = *x + *x * T::default_epsilon();
        assert!(up != *x);
        *x = up;
        let f = figures(p, rate);
        for q in 0..4 {
            worst[q] = worst[q].max(rel(f[q], base[q]));
        }
    }
    worst
}

fn check<T: Real>(reference: &[(PaperCase, f64, [f64; 4]); 6], tol: [f64; 4], name: &str) {
    for &(case, rate, want) in reference {
        let got = figures(PaperParams::<T>::paper(case), rate);
        let sens = one_ulp_sensitivity::<T>(case, rate, got);
        println!("{name} (PaperCase::{case:?}, {rate:.1}, {got:?}), one-ulp sensitivity {sens:?}");
        for q in 0..4 {
            // Ten times the loop's own sensitivity where that is the larger, capped.
            let t = tol[q].max(10.0 * sens[q]).min(MAX_TOL);
            let d = rel(got[q], want[q]);
            assert!(
                d <= t,
                "{name} {case:?} {rate} Hz: {} {} vs {} before: {d:e} > {t:e}",
                NAMES[q],
                got[q],
                want[q]
            );
        }
    }
}

/// The widest tolerance a sensitive case may get.
const MAX_TOL: f64 = 3e-2;

#[test]
fn closed_loop_figures_move_within_tolerance_f64() {
    check::<f64>(&REF_F64, [1e-9; 4], "f64");
}

#[test]
fn closed_loop_figures_move_within_tolerance_f32() {
    check::<f32>(&REF_F32, [1e-4, 1e-4, 1e-6, 1e-3], "f32");
}

/// The same memberships through the general (log-sum-exp) path: centres in decreasing
/// order are not taken as a uniform grid. Reversing both sets reverses the order of the
/// 15 rules within each axis block of Y_b, so ϑ̂_b(0)'s rows are reversed to match and
/// the controller is the same one, computed the other way.
fn through_general_path<T: Real>(mut p: PaperParams<T>) -> PaperParams<T> {
    p.fls.position.centres.reverse();
    p.fls.velocity.centres.reverse();
    let th = p.init.theta_b_hat_0;
    p.init.theta_b_hat_0 = SMatrix::from_fn(|r, c| th[(15 * (r / 15) + 14 - r % 15, c)]);
    p
}

/// The ablation of the one-exponential basis in closed loop: against the general path,
/// the same figures within the tolerances above, Case 1 and 2 at 1 kHz.
#[test]
fn one_exponential_basis_against_the_general_path_in_closed_loop() {
    for case in [PaperCase::Case1, PaperCase::Case2] {
        let fast = figures(PaperParams::<f64>::paper(case), 1000.0);
        let slow = figures(
            through_general_path(PaperParams::<f64>::paper(case)),
            1000.0,
        );
        let fast32 = figures(PaperParams::<f32>::paper(case), 1000.0);
        let slow32 = figures(
            through_general_path(PaperParams::<f32>::paper(case)),
            1000.0,
        );
        println!("{case:?} f64 {fast:?} vs {slow:?}; f32 {fast32:?} vs {slow32:?}");
        for (q, tol32) in [1e-4, 1e-4, 1e-6, 1e-3].into_iter().enumerate() {
            assert!(
                rel(fast[q], slow[q]) <= 1e-9,
                "{case:?} f64 {q}: {fast:?} vs {slow:?}"
            );
            assert!(
                rel(fast32[q], slow32[q]) <= tol32,
                "{case:?} f32 {q}: {fast32:?} vs {slow32:?}"
            );
        }
    }
}

/// The recommended preset (the nominal-model prior, D9), where the adaptive law carries
/// the control: its figures recorded on the core of `ba91a50`, before the
/// structural rewrite of the adaptation (one read and one write of ϑ̂_b, the diagonal solve, the sparse
/// `Y_aᵀ`), Case 1 and 2 at 200 Hz and 1 kHz, `(case, rate, f64 figures, f32 figures)`.
const REF_RECOMMENDED: [(PaperCase, f64, [f64; 4], [f64; 4]); 4] = [
    (
        PaperCase::Case1,
        200.0,
        [
            2.3159753638006846e-6,
            0.09741409633314861,
            0.8022674439744626,
            3.8863559721810184,
        ],
        [
            2.3161647351043723e-6,
            0.09741411278510677,
            0.8022674152240087,
            3.8868236541748047,
        ],
    ),
    (
        PaperCase::Case1,
        1000.0,
        [
            5.645574951418375e-7,
            0.09729336853078843,
            0.8023270516001243,
            3.8660494600469786,
        ],
        [
            5.637620699161516e-7,
            0.09729339882774506,
            0.8023270310207735,
            3.8637704849243164,
        ],
    ),
    (
        PaperCase::Case2,
        200.0,
        [
            2.3235282548576302e-6,
            0.09713382307945535,
            0.8105076338676032,
            3.8820890177007614,
        ],
        [
            2.323325019235786e-6,
            0.0971338237053174,
            0.8105076483374108,
            3.882479667663574,
        ],
    ),
    (
        PaperCase::Case2,
        1000.0,
        [
            4.6667900596520853e-7,
            0.09686719347304774,
            0.8105805899849023,
            3.8290025925310474,
        ],
        [
            4.657683249934869e-7,
            0.09686719775497689,
            0.8105805782166595,
            3.826829195022583,
        ],
    ),
];

/// The recommended preset as these figures were taken: without the traction limit
/// (`f_max = ∞`, which must leave the step bit for bit as it was) and with g_o and b_max
/// from the eigenvalues of `½(BH + HᵀBᵀ)` (halved and ×1.3), as the preset derived them
/// then.
fn recommended<T: Real>(case: PaperCase) -> PaperParams<T> {
    let model = omrctl_core::RobotModel::<T>::paper();
    let mut p = PaperParams::<T>::recommended(case, &model).unwrap();
    let bh = model.input_gain(T::zero()) * omrctl_core::kinematics::h_matrix(T::zero(), model.l);
    let ev = ((bh + bh.transpose()) * nalgebra::convert::<f64, T>(0.5)).symmetric_eigenvalues();
    p.law.g_o = ev.min() * nalgebra::convert::<f64, T>(0.5);
    p.law.b_max = ev.max() * nalgebra::convert::<f64, T>(1.3);
    p.law.f_max = T::one() / T::zero();
    p
}

/// The figures with the initial pose moved by `dx`.
fn figures_from<T: Real>(p: PaperParams<T>, rate: f64, dx: [f64; 3]) -> [f64; 4] {
    let mut sc = Scenario::paper(rate, DURATION);
    for (x, d) in sc.xi0.iter_mut().zip(dx) {
        *x += d;
    }
    let r = sc.run(p);
    assert!(r.all_finite && r.errors == 0, "{r:?}");
    [r.tail_max_e, r.iae, r.max_ratio, r.final_det]
}

/// The largest relative change of each figure when one coordinate of ξ(0) moves by one
/// ulp of the controller's scalar (the recommended preset starts from ϑ̂_b(0) = 0, so the
/// weights cannot be nudged as above).
fn one_ulp_sensitivity_pose<T: Real>(case: PaperCase, rate: f64, base: [f64; 4]) -> [f64; 4] {
    let ulp: f64 = T::default_epsilon().to_subset().unwrap_or(f64::EPSILON) * 0.1;
    let mut worst = [0.0f64; 4];
    for k in 0..3 {
        let mut dx = [0.0; 3];
        dx[k] = ulp;
        let f = figures_from(recommended::<T>(case), rate, dx);
        for q in 0..4 {
            worst[q] = worst[q].max(rel(f[q], base[q]));
        }
    }
    worst
}

/// Tolerances (relative): f64 1e-9 for every figure (measured: at most 1.6e-12); f32
/// 1e-4 for the IAE, 1e-6 for the ratio, 1e-3 for det, as for the paper preset (measured:
/// at most 3.5e-7, 0 and 7.5e-5), and 1e-2
/// for the tail. The f32 tails are 0.5–2.3 µm, 4–20 ulps of the 1 m pose: the rounding of
/// the step moves them by hundredths of an ulp (measured: 2.3e-3 relative on Case 2 at
/// 1 kHz, 1.1e-9 m), so 1e-2 is 0.04 ulp there. Ten times the sensitivity to one ulp of
/// ξ(0) where that is larger (it is not: at most 2e-4), capped at 3e-2 as above.
#[test]
fn recommended_preset_figures_move_within_tolerance() {
    fn check_one<T: Real>(
        case: PaperCase,
        rate: f64,
        want: [f64; 4],
        base_tol: [f64; 4],
        name: &str,
    ) {
        let got = figures_from(recommended::<T>(case), rate, [0.0; 3]);
        let sens = one_ulp_sensitivity_pose::<T>(case, rate, got);
        println!("recommended {name} ({case:?}, {rate:.1}, {got:?}), one-ulp sensitivity {sens:?}");
        for q in 0..4 {
            let tol = base_tol[q].max(10.0 * sens[q]).min(MAX_TOL);
            let d = rel(got[q], want[q]);
            assert!(
                d <= tol,
                "recommended {name} {case:?} {rate} Hz: {} {} vs {} before: {d:e} > {tol:e}",
                NAMES[q],
                got[q],
                want[q]
            );
        }
    }
    for &(case, rate, want64, want32) in &REF_RECOMMENDED {
        check_one::<f64>(case, rate, want64, [1e-9; 4], "f64");
        check_one::<f32>(case, rate, want32, [1e-2, 1e-4, 1e-6, 1e-3], "f32");
    }
}
