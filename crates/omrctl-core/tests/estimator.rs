//! The estimator on synthetic sensor streams: exact kinematics integrated finely, wheel
//! angles quantised into wrapping counters, a gyro with bias. Properties: wrap handling,
//! a rejected update leaves the state untouched, snapshot/restore is bitwise, every
//! output finite on arbitrary input, and each mechanism's ablation shows.

use nalgebra::Vector3;
use omrctl_core::DEFAULT_HORIZON;
use omrctl_core::{
    DefaultEstimator, EstimateError, Estimator, EstimatorInput, EstimatorParams, PoseFix,
    RobotModel,
};
use proptest::prelude::*;

/// A robot moving with body velocity `nu(t)` from the origin, its wheel angles and the
/// sensors' readings at 1 kHz.
struct World {
    t: f64,
    pose: Vector3<f64>,
    angle: Vector3<f64>,
    counts0: u32,
    cpr: f64,
    bias: f64,
    model: RobotModel<f64>,
}

fn nu_of(t: f64) -> Vector3<f64> {
    Vector3::new(
        0.3 * (0.7 * t).sin(),
        0.2 * (0.4 * t).cos(),
        0.5 * (0.3 * t).sin(),
    )
}

impl World {
    fn new(counts0: u32, bias: f64) -> Self {
        Self {
            t: 0.0,
            pose: Vector3::zeros(),
            angle: Vector3::zeros(),
            counts0,
            cpr: 2048.0,
            bias,
            model: RobotModel::paper(),
        }
    }

    /// Advance by `dt`, with `stall` wheel held still (it slides over the floor).
    fn advance(&mut self, dt: f64, stall: Option<usize>) {
        let n = 20;
        let h = dt / n as f64;
        let h0 = omrctl_core::kinematics::h_matrix(0.0, self.model.l);
        for _ in 0..n {
            let nu = nu_of(self.t + 0.5 * h);
            let th = self.pose[2] + 0.5 * h * nu[2];
            let (s, c) = th.sin_cos();
            self.pose += Vector3::new(c * nu[0] - s * nu[1], s * nu[0] + c * nu[1], nu[2]) * h;
            let mut w = h0 * nu / self.model.r;
            if let Some(i) = stall {
                w[i] = 0.0;
            }
            self.angle += w * h;
            self.t += h;
        }
    }

    /// The voltages that produce `nu_of` on the model: `G u = ν̇ + D ν − (ω ν_y, −ω ν_x, 0)`
    /// (E2) solved for `u`, at the middle of the next interval.
    fn u_exact(&self) -> Vector3<f64> {
        let m = &self.model;
        let t = self.t + 5e-4;
        let nu = nu_of(t);
        let nu_dot = (nu_of(t + 1e-6) - nu_of(t - 1e-6)) / 2e-6;
        let h0 = omrctl_core::kinematics::h_matrix(0.0, m.l);
        let minv = nalgebra::Matrix3::from_diagonal(&m.inv_mass());
        let g = minv * h0.transpose() * nalgebra::Matrix3::from_diagonal(&m.a) / m.r;
        let d = minv * h0.transpose() * nalgebra::Matrix3::from_diagonal(&m.b) * h0 / (m.r * m.r);
        let cor = Vector3::new(nu[2] * nu[1], -nu[2] * nu[0], 0.0);
        g.try_inverse().unwrap() * (nu_dot + d * nu - cor)
    }

    fn counts(&self) -> [u32; 3] {
        let q = std::f64::consts::TAU / self.cpr;
        let mut out = [0u32; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let k = (self.angle[i] / q).floor() as i64;
            *o = self.counts0.wrapping_add(k as u32);
        }
        out
    }

    fn input(&self, dt: f64, fix: Option<PoseFix<f64>>) -> EstimatorInput<f64> {
        EstimatorInput {
            dt,
            counts: self.counts(),
            gyro_z: nu_of(self.t)[2] + self.bias,
            u: Some(self.u_exact()),
            pose_fix: fix,
        }
    }
}

fn run(
    p: EstimatorParams<f64>,
    seconds: f64,
    counts0: u32,
    bias: f64,
    stall: Option<(usize, f64, f64)>,
) -> (DefaultEstimator<f64>, World, f64) {
    let mut e = Estimator::new(p, RobotModel::paper()).unwrap();
    let mut w = World::new(counts0, bias);
    let dt = 1e-3;
    let mut worst_v = 0.0f64;
    let steps = (seconds / dt) as usize;
    for k in 0..steps {
        let o = e.update(&w.input(dt, None)).unwrap();
        if k > 500 {
            let nu = nu_of(w.t);
            worst_v = worst_v.max((o.nu.xy() - nu.xy()).norm());
        }
        let st = stall.and_then(|(i, a, b)| (w.t >= a && w.t < b).then_some(i));
        w.advance(dt, st);
    }
    (e, w, worst_v)
}

#[test]
fn tracks_a_curved_path_through_counter_wraps() {
    // The counters start 100 counts below the wrap, so each wheel's counter wraps.
    let p = EstimatorParams::<f64>::default();
    let (e, w, worst) = run(p, 10.0, u32::MAX - 100, 0.0, None);
    let err = e.state().pose - w.pose;
    assert!(err.xy().norm() < 0.02, "position drift {err}");
    assert!(err[2].abs() < 0.01, "heading drift {err}");
    assert!(worst < 0.05, "velocity error {worst}");
}

#[test]
fn the_gyro_bias_is_estimated_from_the_wheels() {
    let p = EstimatorParams::<f64>::default();
    let (e, w, _) = run(p, 20.0, 0, 0.01, None);
    let b = e.state().x[3];
    assert!((b - 0.01).abs() < 0.002, "bias estimate {b}");
    assert!((e.state().pose[2] - w.pose[2]).abs() < 0.02);
}

#[test]
fn a_stalled_wheel_is_flagged_and_left_out() {
    let p = EstimatorParams::<f64>::default();
    let mut e = DefaultEstimator::new(p, RobotModel::paper()).unwrap();
    let mut w = World::new(7, 0.0);
    let dt = 1e-3;
    let mut first_flag = None;
    let mut worst_on = 0.0f64;
    for k in 0..3000 {
        let o = e.update(&w.input(dt, None)).unwrap();
        if (1000..2000).contains(&k) {
            if o.slipping[1] && first_flag.is_none() {
                first_flag = Some(k - 1000);
            }
            worst_on = worst_on.max((o.nu.xy() - nu_of(w.t).xy()).norm());
        }
        if k < 1000 {
            assert!(!o.slipping.iter().any(|f| *f), "false slip flag at {k}");
        }
        let st = (1000..2000).contains(&(k + 1)).then_some(1);
        w.advance(dt, st);
    }
    let f = first_flag.expect("the stalled wheel was never flagged");
    assert!(f <= 20, "flagged after {f} ms");
    // Ablation: without the detector the stalled wheel corrupts the velocity.
    let off = EstimatorParams::<f64> {
        slip_detector: false,
        ..p
    };
    let (_, _, worst_off) = run(off, 3.0, 7, 0.0, Some((1, 1.0, 2.0)));
    assert!(
        worst_on < 0.05,
        "velocity error with the detector {worst_on}"
    );
    assert!(
        worst_off > 2.0 * worst_on,
        "without {worst_off}, with {worst_on}"
    );
}

#[test]
fn a_delayed_fix_is_fused_at_its_time() {
    // A heading error of 0.05 rad at the start; fixes 20 ms old at 50 Hz correct it.
    for (comp, bound) in [(true, 2e-3), (false, f64::INFINITY)] {
        let p = EstimatorParams::<f64> {
            pose_0: Vector3::new(0.0, 0.0, 0.05),
            pose_sigma_0: Vector3::repeat(0.1),
            latency_compensation: comp,
            ..Default::default()
        };
        let mut e = DefaultEstimator::new(p, RobotModel::paper()).unwrap();
        let mut w = World::new(0, 0.0);
        let mut past = std::collections::VecDeque::new();
        let mut worst = 0.0f64;
        for k in 0..3000 {
            past.push_back(w.pose);
            if past.len() > 21 {
                past.pop_front();
            }
            let fix = (k % 20 == 0 && past.len() == 21).then(|| PoseFix {
                xi: past[0],
                age: 0.02,
            });
            let o = e.update(&w.input(1e-3, fix)).unwrap();
            if k > 1000 {
                worst = worst.max((o.xi - w.pose).xy().norm());
            }
            w.advance(1e-3, None);
        }
        if comp {
            assert!(worst < bound, "with compensation: {worst}");
        } else {
            // Fused as if now, a 20 ms old fix pulls the estimate 20 ms back along the path.
            assert!(worst > 3e-3, "without compensation: {worst}");
        }
    }
}

#[test]
fn an_outlier_fix_is_rejected_and_changes_nothing() {
    let mut e = DefaultEstimator::new(EstimatorParams::default(), RobotModel::paper()).unwrap();
    let w = World::new(0, 0.0);
    e.update(&w.input(1e-3, None)).unwrap();
    let mut without = e.clone();
    let mut inp = w.input(1e-3, None);
    without.update(&inp).unwrap();
    inp.pose_fix = Some(PoseFix {
        xi: Vector3::new(2.0, 0.0, 0.0),
        age: 0.0,
    });
    let o = e.update(&inp).unwrap();
    assert!(o.fix_rejected && !o.fix_accepted && o.fix_distance > 16.27);
    // Nothing but the count of refusals in a row moved.
    let mut refused = e.snapshot();
    assert_eq!(refused.rejections, 1);
    refused.rejections = 0;
    assert_eq!(refused, without.snapshot());
    // After `fix_reset_after` refusals in a row the next fix resets the pose (E9').
    let mut r = e.clone();
    let mut last = None;
    for _ in 0..10 {
        last = Some(r.update(&inp).unwrap());
    }
    let o = last.unwrap();
    assert!(o.fix_reset && o.fix_accepted);
    assert!((r.state().pose[0] - 2.0).abs() < 1e-9);
    let never = EstimatorParams::<f64> {
        fix_reset_after: 0.0,
        ..Default::default()
    };
    let mut n = DefaultEstimator::new(never, RobotModel::paper()).unwrap();
    n.update(&w.input(1e-3, None)).unwrap();
    for _ in 0..20 {
        assert!(n.update(&inp).unwrap().fix_rejected);
    }
    // The same fix, consistent with the estimate, is accepted and moves it.
    inp.pose_fix = Some(PoseFix {
        xi: Vector3::new(0.001, 0.0, 0.0),
        age: 0.0,
    });
    let mut a = without.clone();
    let o = a.update(&inp).unwrap();
    assert!(o.fix_accepted && !o.fix_rejected);
    assert_ne!(a.state().pose, without.state().pose);
}

#[test]
fn rejected_updates_leave_the_state_untouched() {
    let mut e = DefaultEstimator::new(EstimatorParams::default(), RobotModel::paper()).unwrap();
    let mut w = World::new(5, 0.0);
    for _ in 0..50 {
        e.update(&w.input(1e-3, None)).unwrap();
        w.advance(1e-3, None);
    }
    let s = e.snapshot();
    let good = w.input(1e-3, None);
    let cases: [(EstimatorInput<f64>, EstimateError); 6] = [
        (
            EstimatorInput {
                gyro_z: f64::NAN,
                ..good
            },
            EstimateError::NonFinite { field: "gyro_z" },
        ),
        (
            EstimatorInput { dt: 0.0, ..good },
            EstimateError::IntervalNotPositive,
        ),
        (
            EstimatorInput { dt: 1.0, ..good },
            EstimateError::IntervalTooLong,
        ),
        (
            EstimatorInput {
                u: Some(Vector3::new(0.0, f64::INFINITY, 0.0)),
                ..good
            },
            EstimateError::NonFinite { field: "u[1]" },
        ),
        (
            EstimatorInput {
                pose_fix: Some(PoseFix {
                    xi: Vector3::zeros(),
                    age: -1.0,
                }),
                ..good
            },
            EstimateError::OutOfRange {
                field: "pose_fix.age",
                reason: "must be >= 0",
            },
        ),
        (
            EstimatorInput {
                counts: [
                    good.counts[0],
                    good.counts[1].wrapping_add(1 << 20),
                    good.counts[2],
                ],
                ..good
            },
            EstimateError::OutOfRange {
                field: "counts[1]",
                reason: "implies a wheel faster than omega_max since the previous update",
            },
        ),
    ];
    for (inp, err) in cases {
        assert_eq!(e.update(&inp), Err(err));
        assert_eq!(e.snapshot(), s);
        assert!(!err.to_string().is_empty());
    }
}

#[test]
fn snapshot_and_restore_continue_bitwise() {
    let p = EstimatorParams::<f32>::default();
    let mut a = Estimator::<f32, DEFAULT_HORIZON>::new(p, RobotModel::paper()).unwrap();
    let mut w = World::new(9, 0.003);
    let inp = |w: &World, k: usize| {
        let i = w.input(1e-3, None);
        EstimatorInput {
            dt: 1e-3f32,
            counts: i.counts,
            gyro_z: i.gyro_z as f32,
            u: Some(Vector3::new(1.0, -0.5, 0.2)),
            pose_fix: k.is_multiple_of(20).then(|| PoseFix {
                xi: w.pose.cast(),
                age: 0.0,
            }),
        }
    };
    for k in 0..500 {
        a.update(&inp(&w, k)).unwrap();
        w.advance(1e-3, None);
    }
    let snap = a.snapshot();
    let sum = snap.checksum();
    let mut b = Estimator::<f32, DEFAULT_HORIZON>::new(p, RobotModel::paper()).unwrap();
    b.restore(snap).unwrap();
    assert_eq!(b.snapshot().checksum(), sum);
    for k in 500..1000 {
        let i = inp(&w, k);
        assert_eq!(a.update(&i).unwrap(), b.update(&i).unwrap());
        w.advance(1e-3, None);
    }
    // A flipped bit changes the checksum; a non-finite state is refused.
    let mut bad = a.snapshot();
    bad.x[0] = f32::from_bits(bad.x[0].to_bits() ^ 1);
    assert_ne!(bad.checksum(), a.snapshot().checksum());
    bad.x[0] = f32::NAN;
    assert_eq!(b.restore(bad).unwrap_err().field, "state");
    bad = a.snapshot();
    bad.head = DEFAULT_HORIZON as u32;
    assert!(b.restore(bad).is_err());
}

#[test]
fn parameters_are_validated_by_name() {
    let m = RobotModel::<f64>::paper();
    let bad = |f: fn(&mut EstimatorParams<f64>)| {
        let mut p = EstimatorParams::default();
        f(&mut p);
        DefaultEstimator::new(p, m).unwrap_err().field
    };
    assert_eq!(bad(|p| p.counts_per_rev = 10.5), "counts_per_rev");
    assert_eq!(bad(|p| p.gyro_noise = 0.0), "gyro_noise");
    assert_eq!(bad(|p| p.fix_noise[2] = f64::NAN), "fix_noise[2]");
    assert_eq!(bad(|p| p.dt_max = -1.0), "dt_max");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    /// Arbitrary input never panics, and an accepted update's outputs are finite.
    #[test]
    fn never_panics_and_outputs_are_finite(
        seq in proptest::collection::vec((
            -1e3f64..1e3, any::<[u32; 3]>(), any::<f64>(), any::<Option<[f64; 3]>>(),
            any::<Option<([f64; 3], f64)>>(),
        ), 1..40),
        model_predictor in any::<bool>(),
    ) {
        let p = EstimatorParams { model_predictor, omega_max: 1e6, ..Default::default() };
        let mut e = DefaultEstimator::<f64>::new(p, RobotModel::paper()).unwrap();
        let mut ef = Estimator::<f32, 8>::new(p.cast(), RobotModel::paper()).unwrap();
        for (dt, counts, g, u, fix) in seq {
            let inp = EstimatorInput {
                dt: dt * 1e-4,
                counts,
                gyro_z: g,
                u: u.map(|u| Vector3::new(u[0], u[1], u[2])),
                pose_fix: fix.map(|(x, a)| PoseFix { xi: Vector3::new(x[0], x[1], x[2]), age: a }),
            };
            if let Ok(o) = e.update(&inp) {
                prop_assert!(o.xi.iter().chain(o.xi_dot.iter()).all(|v| v.is_finite()));
                prop_assert!(o.gyro_bias.is_finite() && o.fix_distance.is_finite());
            }
            let inf = EstimatorInput {
                dt: inp.dt as f32,
                counts,
                gyro_z: g as f32,
                u: inp.u.map(|u| u.cast()),
                pose_fix: inp.pose_fix.map(|f| PoseFix { xi: f.xi.cast(), age: f.age as f32 }),
            };
            if let Ok(o) = ef.update(&inf) {
                prop_assert!(o.xi.iter().chain(o.xi_dot.iter()).all(|v| v.is_finite()));
            }
        }
    }

    /// The increment of a wrapping counter does not depend on where it wraps.
    #[test]
    fn wrap_position_does_not_matter(offset in any::<u32>()) {
        let p = EstimatorParams::<f64>::default();
        let (a, _, _) = run(p, 0.3, 0, 0.0, None);
        let (b, _, _) = run(p, 0.3, offset, 0.0, None);
        prop_assert_eq!(a.state().x, b.state().x);
        prop_assert_eq!(a.state().pose, b.state().pose);
    }
}

#[test]
fn a_tick_counter_times_the_updates_across_its_wrap() {
    let p = EstimatorParams::<f64>::default();
    let mut a = DefaultEstimator::new(p, RobotModel::paper()).unwrap();
    let mut b = DefaultEstimator::new(p, RobotModel::paper()).unwrap();
    let mut w = World::new(3, 0.0);
    // 1 kHz from a 1 MHz timer started 200 ms before its wrap.
    let mut ticks = u32::MAX - 200_000;
    for _ in 0..500 {
        let i = w.input(1e-3, None);
        let oa = a.update(&i).unwrap();
        let ob = b
            .update_at_ticks(ticks, 1e-6, &EstimatorInput { dt: 99.0, ..i })
            .unwrap();
        assert!((oa.xi - ob.xi).norm() < 1e-9 && (oa.xi_dot - ob.xi_dot).norm() < 1e-6);
        w.advance(1e-3, None);
        ticks = ticks.wrapping_add(1000);
    }
    let s = b.snapshot();
    let i = w.input(1e-3, None);
    let stale = ticks.wrapping_sub(1000);
    assert_eq!(
        b.update_at_ticks(stale, 1e-6, &i),
        Err(EstimateError::IntervalNotPositive)
    );
    assert_eq!(b.snapshot(), s);
    // A rejected sample does not move the reference: the next interval covers both.
    let bad = EstimatorInput {
        gyro_z: f64::NAN,
        ..i
    };
    assert!(b.update_at_ticks(ticks, 1e-6, &bad).is_err());
    w.advance(1e-3, None);
    let o = b
        .update_at_ticks(ticks.wrapping_add(1000), 1e-6, &w.input(1e-3, None))
        .unwrap();
    assert!((o.dt - 2e-3).abs() < 1e-12);
}

/// Finite inputs whose arithmetic overflows (f32 voltages near `f32::MAX` through the model
/// predictor) are refused after the filter has run on its working copy: the state, history
/// included, is bit for bit what it was, and a good update afterwards is the same as on an
/// estimator that never saw the bad one.
#[test]
fn an_overflowing_update_is_refused_and_changes_nothing() {
    let mk = || Estimator::<f32, 8>::new(EstimatorParams::default(), RobotModel::paper()).unwrap();
    let (mut e, mut twin) = (mk(), mk());
    let inp = |k: u32, u: f32| EstimatorInput {
        dt: 1e-3f32,
        counts: [k * 3, 0u32.wrapping_sub(k), k],
        gyro_z: 0.01,
        u: Some(Vector3::new(u, -u, u)),
        pose_fix: None,
    };
    for k in 0..20 {
        e.update(&inp(k, 1.0)).unwrap();
        twin.update(&inp(k, 1.0)).unwrap();
    }
    let before = e.snapshot();
    assert_eq!(
        e.update(&inp(20, 3.0e38)),
        Err(EstimateError::Overflow { field: "nu" })
    );
    assert_eq!(e.snapshot().checksum(), before.checksum());
    assert_eq!(e.snapshot(), before);
    assert_eq!(e.update(&inp(20, 1.0)), twin.update(&inp(20, 1.0)));
    assert_eq!(e.snapshot().checksum(), twin.snapshot().checksum());
}
