//! Test-only plant of eq (11) with Section 4's physical values and unknown nonlinearity h,
//! integrated with RK4 under a zero-order hold on the voltage, and a closed-loop driver.
#![allow(dead_code, missing_docs)]

use nalgebra::{Matrix3, Vector3};
use omrctl_core::{kinematics::h_matrix, Controller, FuzzyBasis, Input, Params, Real};

/// Section 4's physical constants.
#[derive(Clone, Copy, Debug)]
pub struct Plant {
    pub m: f64,
    pub j: f64,
    pub r: f64,
    pub l: f64,
    pub a: [f64; 3],
    pub b: [f64; 3],
}

impl Default for Plant {
    fn default() -> Self {
        Plant {
            m: 10.0,
            j: 0.5,
            r: 0.05,
            l: 0.4,
            a: [0.2, 0.3, 0.4],
            b: [0.01, 0.015, 0.02],
        }
    }
}

/// Section 4's unknown nonlinearity h(ζ, ζ̇).
pub fn h_paper(z: &Vector3<f64>, zd: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        z[1] * z[2] * (z[0] + zd[0] + zd[1] * z[2]).cos(),
        (z[0] + 2.0).sin() * z[1] + z[2] * (z[1] + zd[0]).cos() + zd[1] * z[2],
        z[0] * zd[1] * z[2] / (2.0 + (z[0] * zd[1] + z[2] + 2.0).sin()),
    )
}

impl Plant {
    /// ξ̈ from eq (11): M ξ̈ = r⁻¹ Hᵀ I_a u + h − r⁻² Hᵀ I_b H ξ̇.
    pub fn accel(
        &self,
        xi: &Vector3<f64>,
        xi_dot: &Vector3<f64>,
        u: &Vector3<f64>,
    ) -> Vector3<f64> {
        self.accel_forced(xi, xi_dot, u, &Vector3::zeros())
    }

    /// As [`Plant::accel`] with an external world-frame force/torque `d` added to (11).
    pub fn accel_forced(
        &self,
        xi: &Vector3<f64>,
        xi_dot: &Vector3<f64>,
        u: &Vector3<f64>,
        d: &Vector3<f64>,
    ) -> Vector3<f64> {
        let h = h_matrix(xi[2], self.l);
        let ia = Matrix3::from_diagonal(&Vector3::from(self.a));
        let ib = Matrix3::from_diagonal(&Vector3::from(self.b));
        let f = d + h.transpose() * ia * u / self.r + h_paper(xi, xi_dot)
            - h.transpose() * ib * h * xi_dot / (self.r * self.r);
        Vector3::new(f[0] / self.m, f[1] / self.m, f[2] / self.j)
    }

    /// Advances (ξ, ξ̇) by `dt` with `u` held, RK4 with steps of at most 1 ms.
    pub fn advance(&self, xi: &mut Vector3<f64>, xd: &mut Vector3<f64>, u: &Vector3<f64>, dt: f64) {
        self.advance_forced(xi, xd, u, dt, &Vector3::zeros())
    }

    /// As [`Plant::advance`] with a constant external force `d` over the interval.
    pub fn advance_forced(
        &self,
        xi: &mut Vector3<f64>,
        xd: &mut Vector3<f64>,
        u: &Vector3<f64>,
        dt: f64,
        d: &Vector3<f64>,
    ) {
        let n = (dt / 1e-3).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let (x0, v0) = (*xi, *xd);
            let k1x = v0;
            let k1v = self.accel_forced(&x0, &v0, u, d);
            let k2x = v0 + k1v * (h / 2.0);
            let k2v = self.accel_forced(&(x0 + k1x * (h / 2.0)), &k2x, u, d);
            let k3x = v0 + k2v * (h / 2.0);
            let k3v = self.accel_forced(&(x0 + k2x * (h / 2.0)), &k3x, u, d);
            let k4x = v0 + k3v * h;
            let k4v = self.accel_forced(&(x0 + k3x * h), &k4x, u, d);
            *xi = x0 + (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
            *xd = v0 + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
    }
}

/// The paper's circle ζ_d = 0.5[cos 0.4t, sin 0.4t, 0] and its derivatives.
pub fn circle(t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (s, c) = (0.4 * t).sin_cos();
    (
        Vector3::new(0.5 * c, 0.5 * s, 0.0),
        Vector3::new(-0.2 * s, 0.2 * c, 0.0),
        Vector3::new(-0.08 * c, -0.08 * s, 0.0),
    )
}

/// What a closed-loop run measured.
#[derive(Clone, Debug)]
pub struct Run {
    pub steps: usize,
    /// max over samples of |e_i| / ρ_i.
    pub max_ratio: f64,
    /// max |e_i| over the last 5 s.
    pub tail_max_e: f64,
    pub max_u: f64,
    /// share of samples with ϱ > 0.5.
    pub switch_share: f64,
    pub saturated_share: f64,
    pub all_finite: bool,
    pub funnel_flags: usize,
    pub errors: usize,
    pub final_det: f64,
    pub min_rho_inf: f64,
}

/// Runs the closed loop for `duration` s at `rate_hz`, from ξ(0) = [0.1, 0.1, 0.1], ξ̇(0) = 0.
pub fn run_loop<T: Real, F: FuzzyBasis<T, NB>, const NB: usize>(
    params: Params<T, F, NB>,
    rate_hz: f64,
    duration: f64,
) -> Run {
    run_loop_jittered(params, rate_hz, duration, 0.0, 0)
}

/// As [`run_loop`], with each sampling interval drawn from `(1 ± jitter)/rate_hz`.
pub fn run_loop_jittered<T: Real, F: FuzzyBasis<T, NB>, const NB: usize>(
    params: Params<T, F, NB>,
    rate_hz: f64,
    duration: f64,
    jitter: f64,
    seed: u64,
) -> Run {
    let mut rng = omrctl_core::rng::SplitMix64::new(seed);
    let to = |v: &Vector3<f64>| v.map(|x| nalgebra::convert::<f64, T>(x));
    let min_rho_inf = params
        .rho_inf
        .iter()
        .map(|x| nalgebra::try_convert::<T, f64>(*x).unwrap())
        .fold(f64::INFINITY, f64::min);
    let mut ctrl = Controller::new(params).expect("valid params");
    let plant = Plant::default();
    let (mut xi, mut xd) = (Vector3::new(0.1, 0.1, 0.1), Vector3::zeros());
    let dt = 1.0 / rate_hz;
    let n = (duration * rate_hz).round() as usize;
    let mut run = Run {
        steps: n,
        max_ratio: 0.0,
        tail_max_e: 0.0,
        max_u: 0.0,
        switch_share: 0.0,
        saturated_share: 0.0,
        all_finite: true,
        funnel_flags: 0,
        errors: 0,
        final_det: 0.0,
        min_rho_inf,
    };
    let back = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap();
    let mut t = 0.0;
    for _ in 0..n {
        let (r, rd, rdd) = circle(t);
        let inp = Input {
            t: nalgebra::convert(t),
            xi: to(&xi),
            xi_dot: to(&xd),
            xi_d: to(&r),
            xi_d_dot: to(&rd),
            xi_d_ddot: to(&rdd),
        };
        let u = match ctrl.step(&inp) {
            Ok(out) => {
                let u = out.u.map(back);
                for i in 0..3 {
                    let e = (xi[i] - r[i]).abs();
                    let ratio = e / back(out.rho[i]);
                    run.max_ratio = run.max_ratio.max(ratio);
                    if t >= duration - 5.0 {
                        run.tail_max_e = run.tail_max_e.max(e);
                    }
                }
                run.max_u = run.max_u.max(u.amax());
                if back(out.switch) > 0.5 {
                    run.switch_share += 1.0 / n as f64;
                }
                if out.saturated {
                    run.saturated_share += 1.0 / n as f64;
                }
                run.funnel_flags += out.funnel_violated as usize;
                run.final_det = back(out.det);
                run.all_finite &= u.iter().all(|x| x.is_finite());
                u
            }
            Err(_) => {
                run.errors += 1;
                run.all_finite = false;
                Vector3::zeros()
            }
        };
        let h = dt * (1.0 + jitter * rng.uniform(-1.0, 1.0));
        plant.advance(&mut xi, &mut xd, &u, h);
        t += h;
        if !xi.iter().chain(xd.iter()).all(|x| x.is_finite()) {
            run.all_finite = false;
            break;
        }
    }
    run
}
