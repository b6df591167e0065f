//! `Controller::new`, `step`, `snapshot`, `restore` and `reset` make no heap allocation.
//! The dev-dependency `allocation-counter` installs a counting global allocator in the
//! test binaries; `measure` counts what the closure allocates on this thread.

use allocation_counter::measure;

use nalgebra::Vector3;
use omrctl_core::{Controller, FullGridFls, Input, PaperCase, PaperParams, Params};
fn input(k: usize) -> Input<f64> {
    let t = k as f64 * 1e-3;
    Input {
        dt: 1e-3,
        xi: Vector3::new(0.1 + 0.3 * t.sin(), 0.1, 0.1 * t.cos()),
        xi_dot: Vector3::new(0.2, -0.1, 0.05),
        xi_d: Vector3::new(0.5 * (0.4 * t).cos(), 0.5 * (0.4 * t).sin(), 0.0),
        xi_d_dot: Vector3::new(-0.2 * (0.4 * t).sin(), 0.2 * (0.4 * t).cos(), 0.0),
        xi_d_ddot: Vector3::new(-0.08 * (0.4 * t).cos(), -0.08 * (0.4 * t).sin(), 0.0),
    }
}

#[test]
fn step_does_not_allocate() {
    // The paper's law, and the recommended one (prior, projection, known damping term) for
    // a robot with a finite grip, so that the traction limit runs too.
    let p = PaperParams::<f64>::paper(PaperCase::Case1);
    let dry = omrctl_core::RobotModel {
        mu: 1.0,
        ..omrctl_core::RobotModel::paper()
    };
    let pf = PaperParams::<f32>::recommended(PaperCase::Case2, &dry).unwrap();
    assert!(pf.law.f_max.is_finite());
    // The counter itself must work: a Vec allocates.
    let probe = measure(|| drop(std::hint::black_box(Vec::<u8>::with_capacity(16))));
    assert_eq!(probe.count_total, 1, "counting allocator not active");

    let mut ok = 0usize;
    let info = measure(|| {
        let mut c = Controller::new(p).unwrap();
        let mut cf = Controller::new(pf).unwrap();
        for k in 0..5000 {
            let i = input(k);
            ok += c.step(&i).is_ok() as usize;
            let i32 = Input {
                dt: i.dt as f32,
                xi: i.xi.cast(),
                xi_dot: i.xi_dot.cast(),
                xi_d: i.xi_d.cast(),
                xi_d_dot: i.xi_d_dot.cast(),
                xi_d_ddot: i.xi_d_ddot.cast(),
            };
            ok += cf.step(&i32).is_ok() as usize;
            // A rejected step must not allocate either (error path).
            let mut bad = i;
            bad.xi[1] = f64::NAN;
            assert!(c.step(&bad).is_err());
            if k == 2500 {
                let s = c.snapshot();
                c.reset();
                c.restore(s).unwrap();
            }
        }
    });
    assert_eq!(ok, 10_000);
    assert_eq!(
        info.count_total, 0,
        "heap allocations in the control loop: {info:?}"
    );
}

#[test]
fn full_grid_step_does_not_allocate() {
    let base = PaperParams::<f64>::paper(PaperCase::Case1);
    let p: Params<f64, FullGridFls<f64, 5, 3>, 3375> =
        base.with_fls(FullGridFls::paper(), nalgebra::SMatrix::zeros());
    // 3375 rules: the controller is ~120 KB, so keep it in a Box, off the test thread's
    // stack; only the steps are measured.
    let mut c = Box::new(Controller::new(p).unwrap());
    let info = measure(|| {
        for k in 0..200 {
            c.step(&input(k)).unwrap();
        }
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}

#[test]
fn estimator_update_does_not_allocate() {
    use omrctl_core::{DefaultEstimator, EstimatorInput, EstimatorParams, PoseFix, RobotModel};
    let m = RobotModel::<f64>::paper();
    let info = measure(|| {
        let mut e = DefaultEstimator::new(EstimatorParams::default(), m).unwrap();
        let mut ef = DefaultEstimator::<f32>::new(EstimatorParams::default(), m.cast()).unwrap();
        for k in 0..3000u32 {
            let fix = k.is_multiple_of(20).then_some(PoseFix {
                xi: Vector3::new(0.0, 0.0, 0.0),
                age: 0.02,
            });
            let i = EstimatorInput {
                dt: 1e-3,
                counts: [k, k.wrapping_mul(2), u32::MAX - k],
                gyro_z: 0.01,
                u: Some(Vector3::new(1.0, 0.0, -1.0)),
                pose_fix: fix,
            };
            e.update(&i).unwrap();
            ef.update(&EstimatorInput {
                dt: 1e-3f32,
                counts: i.counts,
                gyro_z: 0.01,
                u: None,
                pose_fix: fix.map(|f| PoseFix {
                    xi: f.xi.cast(),
                    age: 0.02,
                }),
            })
            .unwrap();
            assert!(e
                .update(&EstimatorInput {
                    gyro_z: f64::NAN,
                    ..i
                })
                .is_err());
            if k == 1500 {
                let s = e.snapshot();
                e.reset();
                e.restore(s).unwrap();
            }
        }
    });
    assert_eq!(info.count_total, 0, "{info:?}");
}
