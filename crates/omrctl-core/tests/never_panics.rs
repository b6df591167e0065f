//! Property tests: for arbitrary finite and non-finite inputs, arbitrary intervals and states
//! restored from arbitrary snapshots, `step` never panics and never emits a non-finite
//! output; a rejected step changes nothing.

use nalgebra::Vector3;
use omrctl_core::{Controller, Input, PaperCase, PaperParams};
use proptest::prelude::*;

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0f64..2.0,
        2 => -1e3f64..1e3,
        1 => proptest::num::f64::ANY,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e308),
        1 => Just(0.0),
    ]
}

fn vec3() -> impl Strategy<Value = Vector3<f64>> {
    (any_f64(), any_f64(), any_f64()).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

fn input() -> impl Strategy<Value = Input<f64>> {
    (any_f64(), vec3(), vec3(), vec3(), vec3(), vec3()).prop_map(
        |(dt, xi, xi_dot, xi_d, xi_d_dot, xi_d_ddot)| Input {
            dt,
            xi,
            xi_dot,
            xi_d,
            xi_d_dot,
            xi_d_ddot,
        },
    )
}

fn all_finite(o: &omrctl_core::Output<f64>) -> bool {
    let v = [
        o.u, o.u_a, o.u_s, o.s, o.eps, o.e, o.rho, o.s_hat, o.eta_hat,
    ];
    v.iter().all(|x| x.iter().all(|y| y.is_finite()))
        && o.switch.is_finite()
        && o.det.is_finite()
        && o.dt.is_finite()
}

fn state_finite(s: &omrctl_core::State<f64, 45>) -> bool {
    let e = &s.est;
    e.theta_a_hat
        .iter()
        .chain(e.theta_b_hat.iter())
        .chain(e.s_hat.iter())
        .chain(s.u_prev.iter())
        .chain(s.q_u_a_prev.iter())
        .all(|x| x.is_finite())
        && s.elapsed.is_finite()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn step_never_panics_nor_emits_nan(inputs in proptest::collection::vec(input(), 1..40)) {
        let model = omrctl_core::RobotModel::paper();
        let dry = omrctl_core::RobotModel { mu: 1.0, ..model };
        for p in [
            PaperParams::<f64>::paper(PaperCase::Case1),
            PaperParams::<f64>::paper(PaperCase::Case2),
            PaperParams::<f64>::recommended(PaperCase::Case2, &model).unwrap(),
            PaperParams::<f64>::recommended(PaperCase::Case2, &dry).unwrap(),
        ] {
            let mut c = Controller::new(p).unwrap();
            for i in &inputs {
                let before = c.snapshot();
                match c.step(i) {
                    Ok(o) => {
                        prop_assert!(all_finite(&o), "{o:?}");
                        prop_assert!(state_finite(c.state()));
                        prop_assert!(o.u.amax() <= 12.0, "{:?}", o.u);
                        prop_assert!((0.0..=1.0).contains(&o.switch));
                    }
                    Err(_) => prop_assert_eq!(c.snapshot(), before),
                }
            }
        }
    }

    #[test]
    fn f32_step_never_panics_nor_emits_nan(inputs in proptest::collection::vec(input(), 1..40)) {
        let mut c = Controller::new(PaperParams::<f32>::paper(PaperCase::Case1)).unwrap();
        for i in &inputs {
            let i32 = Input { dt: i.dt as f32, xi: i.xi.cast(), xi_dot: i.xi_dot.cast(), xi_d: i.xi_d.cast(), xi_d_dot: i.xi_d_dot.cast(), xi_d_ddot: i.xi_d_ddot.cast() };
            let before = c.snapshot();
            match c.step(&i32) {
                Ok(o) => {
                    let v = [o.u, o.u_a, o.u_s, o.s, o.eps, o.e, o.rho, o.s_hat, o.eta_hat];
                    prop_assert!(v.iter().all(|x| x.iter().all(|y| y.is_finite())) && o.det.is_finite());
                }
                Err(_) => prop_assert_eq!(c.snapshot(), before),
            }
        }
    }

    /// Arbitrary (finite) restored states: step still never panics or emits NaN.
    #[test]
    fn restored_arbitrary_state_is_safe(
        scale in prop_oneof![Just(1.0f64), Just(1e3), Just(1e150), Just(1e306), Just(0.45 * f64::MAX)],
        seed in any::<u64>(),
        i in input(),
    ) {
        let mut c = Controller::new(PaperParams::<f64>::paper(PaperCase::Case1)).unwrap();
        let mut s = c.snapshot();
        let mut rng = omrctl_core::SplitMix64::new(seed);
        for x in s.est.theta_a_hat.iter_mut().chain(s.est.theta_b_hat.iter_mut()).chain(s.est.s_hat.iter_mut()) {
            *x = rng.uniform(-scale, scale);
        }
        s.u_prev = Vector3::new(rng.uniform(-12.0, 12.0), 3.0, -5.0);
        s.steps = seed % 3;
        s.elapsed = rng.uniform(0.0, 1e9);
        c.restore(s).unwrap();
        let before = c.snapshot();
        match c.step(&i) {
            Ok(o) => prop_assert!(all_finite(&o) && state_finite(c.state())),
            Err(_) => prop_assert_eq!(c.snapshot(), before),
        }
    }
}
