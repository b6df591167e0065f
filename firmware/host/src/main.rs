//! Records the trace the firmware replays.
//!
//! `omrctl-fw-host gen OUT [STEPS] [RATE_HZ] [CASE]` runs the f32 paper
//! controller in closed loop with the Section 4 plant (eq 11, f64, RK4 under a
//! zero-order hold) on the paper's circle, records every step's input, then
//! replays those inputs through a fresh controller and stores the replay's
//! outputs as the expected ones (refusing to write if the replay differs from
//! the closed loop in any bit). The controller comes from omrctl-fw-ctl, i.e.
//! omrctl-core with default-features = false: libm maths, as on the firmware.
//!
//! `omrctl-fw-host info TRACE` prints a trace's header and size.
use nalgebra::{Matrix3, Vector3};
use omrctl_fw_ctl::{self as ctl, Input, PaperCase, Record, Trace};
use std::process::ExitCode;

/// Section 4's physical constants (m, J, r, l, I_a, I_b).
struct Plant {
    m: f64,
    j: f64,
    r: f64,
    l: f64,
    a: [f64; 3],
    b: [f64; 3],
}

const PLANT: Plant = Plant { m: 10.0, j: 0.5, r: 0.05, l: 0.4, a: [0.2, 0.3, 0.4], b: [0.01, 0.015, 0.02] };

/// Section 4's unknown nonlinearity h(ζ, ζ̇).
fn h_unknown(z: &Vector3<f64>, zd: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        z[1] * z[2] * (z[0] + zd[0] + zd[1] * z[2]).cos(),
        (z[0] + 2.0).sin() * z[1] + z[2] * (z[1] + zd[0]).cos() + zd[1] * z[2],
        z[0] * zd[1] * z[2] / (2.0 + (z[0] * zd[1] + z[2] + 2.0).sin()),
    )
}

/// H(θ) of eq (6), wheels at 0, ±2π/3.
fn h_matrix(theta: f64, l: f64) -> Matrix3<f64> {
    let phi = [0.0, 2.0 * std::f64::consts::FRAC_PI_3, -2.0 * std::f64::consts::FRAC_PI_3];
    let mut h = Matrix3::zeros();
    for (i, p) in phi.iter().enumerate() {
        h[(i, 0)] = -(theta + p).sin();
        h[(i, 1)] = (theta + p).cos();
        h[(i, 2)] = l;
    }
    h
}

impl Plant {
    /// ξ̈ from eq (11): M ξ̈ = r⁻¹ Hᵀ I_a u + h − r⁻² Hᵀ I_b H ξ̇.
    fn accel(&self, xi: &Vector3<f64>, xd: &Vector3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
        let h = h_matrix(xi[2], self.l);
        let ia = Matrix3::from_diagonal(&Vector3::from(self.a));
        let ib = Matrix3::from_diagonal(&Vector3::from(self.b));
        let f = h.transpose() * ia * u / self.r + h_unknown(xi, xd) - h.transpose() * ib * h * xd / (self.r * self.r);
        Vector3::new(f[0] / self.m, f[1] / self.m, f[2] / self.j)
    }

    /// Advance by `dt` with `u` held: RK4, sub-steps of at most 1 ms.
    fn advance(&self, xi: &mut Vector3<f64>, xd: &mut Vector3<f64>, u: &Vector3<f64>, dt: f64) {
        let n = (dt / 1e-3).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let (x0, v0) = (*xi, *xd);
            let k1v = self.accel(&x0, &v0, u);
            let k2x = v0 + k1v * (h / 2.0);
            let k2v = self.accel(&(x0 + v0 * (h / 2.0)), &k2x, u);
            let k3x = v0 + k2v * (h / 2.0);
            let k3v = self.accel(&(x0 + k2x * (h / 2.0)), &k3x, u);
            let k4x = v0 + k3v * h;
            let k4v = self.accel(&(x0 + k3x * h), &k4x, u);
            *xi = x0 + (v0 + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
            *xd = v0 + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
    }
}

/// The paper's circle ζ_d = 0.5 [cos 0.4t, sin 0.4t, 0] and its derivatives.
fn circle(t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (s, c) = (0.4 * t).sin_cos();
    (Vector3::new(0.5 * c, 0.5 * s, 0.0), Vector3::new(-0.2 * s, 0.2 * c, 0.0), Vector3::new(-0.08 * c, -0.08 * s, 0.0))
}

fn f32v(v: &Vector3<f64>) -> Vector3<f32> {
    v.map(|x| x as f32)
}

fn bits(v: &Vector3<f32>) -> [u32; 3] {
    [v[0].to_bits(), v[1].to_bits(), v[2].to_bits()]
}

fn gen(out: &str, steps: usize, rate: f64, case: PaperCase) -> Result<(), String> {
    let mut ctrl = ctl::controller(case).map_err(|e| format!("params: {e}"))?;
    let (mut xi, mut xd) = (Vector3::new(0.1, 0.1, 0.1), Vector3::zeros());
    let dt = 1.0 / rate;
    let mut recs = Vec::with_capacity(steps);
    let (mut max_u, mut max_e, mut saturated) = (0.0f32, 0.0f64, 0usize);
    for k in 0..steps {
        let t = k as f64 * dt;
        let (r, rd, rdd) = circle(t);
        let input = Input { t: t as f32, xi: f32v(&xi), xi_dot: f32v(&xd), xi_d: f32v(&r), xi_d_dot: f32v(&rd), xi_d_ddot: f32v(&rdd) };
        let o = ctrl.step(&input).map_err(|e| format!("closed loop, step {k}: {e}"))?;
        max_u = max_u.max(o.u.amax());
        saturated += o.saturated as usize;
        if t >= steps as f64 * dt / 2.0 {
            max_e = max_e.max((xi - r).amax());
        }
        recs.push(Record { input, u: o.u });
        plant_advance(&mut xi, &mut xd, &o.u.map(f64::from), dt);
        if !xi.iter().chain(xd.iter()).all(|x| x.is_finite()) {
            return Err(format!("plant diverged at step {k}"));
        }
    }
    // Replay the recorded inputs through a fresh controller: that is exactly
    // what the firmware does, so its outputs are the expected ones.
    let mut replay = ctl::controller(case).map_err(|e| format!("params: {e}"))?;
    for (k, rec) in recs.iter_mut().enumerate() {
        let o = replay.step(&rec.input).map_err(|e| format!("replay, step {k}: {e}"))?;
        if bits(&o.u) != bits(&rec.u) {
            return Err(format!("replay differs from the closed loop at step {k}: {:?} vs {:?}", o.u, rec.u));
        }
        rec.u = o.u;
    }
    let mut bytes = Vec::with_capacity(ctl::HEADER_BYTES + steps * ctl::RECORD_BYTES);
    bytes.extend_from_slice(&ctl::header(steps as u32, case));
    for rec in &recs {
        let mut b = [0u8; ctl::RECORD_BYTES];
        rec.write_le(&mut b);
        bytes.extend_from_slice(&b);
    }
    Trace::parse(&bytes).map_err(|e| format!("own trace does not parse: {e:?}"))?;
    std::fs::write(out, &bytes).map_err(|e| format!("{out}: {e}"))?;
    eprintln!(
        "trace: {out}: steps={steps} rate_hz={rate} case={case:?} bytes={} max_abs_u={max_u} saturated_steps={saturated} max_abs_e_second_half={max_e:.4}",
        bytes.len()
    );
    Ok(())
}

fn plant_advance(xi: &mut Vector3<f64>, xd: &mut Vector3<f64>, u: &Vector3<f64>, dt: f64) {
    PLANT.advance(xi, xd, u, dt);
}

fn info(path: &str) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let tr = Trace::parse(&bytes).map_err(|e| format!("{path}: {e:?}"))?;
    println!("{path}: case={:?} steps={} bytes={}", tr.case, tr.len(), bytes.len());
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: omrctl-fw-host gen OUT [STEPS=2000] [RATE_HZ=200] [CASE=1]\n       omrctl-fw-host info TRACE";
    let res = match args.first().map(String::as_str) {
        Some("gen") if args.len() >= 2 => {
            let num = |i: usize, d: f64| args.get(i).map_or(Ok(d), |s| s.parse::<f64>().map_err(|e| format!("{s}: {e}")));
            (|| {
                let steps = num(2, 2000.0)? as usize;
                let rate = num(3, 200.0)?;
                let case = match num(4, 1.0)? as u32 {
                    1 => PaperCase::Case1,
                    2 => PaperCase::Case2,
                    c => return Err(format!("case must be 1 or 2, not {c}")),
                };
                gen(&args[1], steps, rate, case)
            })()
        }
        Some("info") if args.len() == 2 => info(&args[1]),
        _ => Err(usage.to_string()),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("omrctl-fw-host: {e}");
            ExitCode::FAILURE
        }
    }
}
