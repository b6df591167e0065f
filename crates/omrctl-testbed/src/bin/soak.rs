//! The long soak: the controller in closed loop with the test bed's plant for days of
//! simulated time at 1 kHz, with a push every hour and a reference change every few
//! minutes, reporting per simulated hour.
//!
//! ```text
//! cargo run --release -p omrctl-testbed --bin soak -- [--hours 168] [--dtype f32|f64]
//!     [--preset recommended|paper] [--rate 1000] [--out soak.json]
//! ```
//!
//! The reference cycles every 5 minutes through three paths (the paper's circle, a
//! figure-eight, the circle turned to θ_d = 0.5 rad), blended over 5 s by a quintic so it
//! stays C². At 30 min into every hour a push of 200 N for 0.2 s (its direction turning by
//! 110° each hour) throws the robot out of the funnel. Each hour's line says: the largest
//! |e|/ρ outside the 10 s after the push, the median and 99th percentile of max_i |e_i|
//! over the same samples, whether and how fast the error came back inside after the push,
//! the estimates' size, the share of time with ϱ > 0.5, and the rejected steps (any is a
//! failure: the loop applies the last voltage and counts it). Exits non-zero if a step was
//! rejected, a value stopped being finite, a push was not recovered within 5 s, or the
//! tracking drifted: the last day's median hourly p99 error more than 1.25 times the
//! first day's (runs of a day or more).

use nalgebra::Vector3;
use omrctl_core::{Controller, PaperCase, PaperParams, Real, RobotModel};
use omrctl_testbed::{circle, input, to_f64, Plant, PAPER_XI0};
use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

/// Seconds per path segment, and of the blend into the next.
const SEGMENT: f64 = 300.0;
const BLEND: f64 = 5.0;

type Ref = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

fn figure_eight(t: f64) -> Ref {
    let w = 0.4;
    let (s1, c1) = (w * t).sin_cos();
    let (s2, c2) = (2.0 * w * t).sin_cos();
    (
        Vector3::new(0.5 * s1, 0.25 * s2, 0.0),
        Vector3::new(0.5 * w * c1, 0.5 * w * c2, 0.0),
        Vector3::new(-0.5 * w * w * s1, -w * w * s2, 0.0),
    )
}

fn turned_circle(t: f64) -> Ref {
    let (p, v, a) = circle(t);
    (Vector3::new(p[0], p[1], 0.5), v, a)
}

const PATHS: [fn(f64) -> Ref; 3] = [circle, figure_eight, turned_circle];

/// The soak's reference at time `t`: the segment's path, blended into the next over the
/// last `BLEND` seconds of each segment with `b(τ) = 10τ³ − 15τ⁴ + 6τ⁵`.
fn reference(t: f64) -> Ref {
    let k = (t / SEGMENT).floor() as usize;
    let local = t - k as f64 * SEGMENT;
    let now = PATHS[k % 3](t);
    if local < SEGMENT - BLEND {
        return now;
    }
    let next = PATHS[(k + 1) % 3](t);
    let tau = (local - (SEGMENT - BLEND)) / BLEND;
    let b = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
    let bd = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / BLEND;
    let bdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (BLEND * BLEND);
    let d0 = next.0 - now.0;
    let d1 = next.1 - now.1;
    let d2 = next.2 - now.2;
    (
        now.0 + d0 * b,
        now.1 + d1 * b + d0 * bd,
        now.2 + d2 * b + d1 * (2.0 * bd) + d0 * bdd,
    )
}

/// The hourly push: 200 N for 0.2 s at 30 min into hour `h`, its direction turning by
/// 110° each hour.
fn push(t: f64) -> Vector3<f64> {
    let hour = (t / 3600.0).floor();
    let local = t - hour * 3600.0;
    if (1800.0..1800.2).contains(&local) {
        let a = (110.0f64).to_radians() * hour;
        Vector3::new(200.0 * a.cos(), 200.0 * a.sin(), 0.0)
    } else {
        Vector3::zeros()
    }
}

#[derive(Default)]
struct Hour {
    max_ratio: f64,
    /// max_i |e_i| of every settled sample of the hour (cleared when the hour closes).
    errs: Vec<f64>,
    p50: f64,
    p99: f64,
    left: bool,
    back_after: f64,
    last_outside: f64,
    q_on: usize,
    saturated: usize,
    samples: usize,
    rejected: usize,
    theta_a_dev: f64,
    theta_b: f64,
}

struct Opts {
    hours: f64,
    dtype: String,
    preset: String,
    rate: f64,
    out: Option<String>,
}

fn parse() -> Result<Opts, String> {
    let mut o = Opts {
        hours: 168.0,
        dtype: "f32".into(),
        preset: "recommended".into(),
        rate: 1000.0,
        out: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--hours" => o.hours = val()?.parse().map_err(|e| format!("--hours: {e}"))?,
            "--dtype" => o.dtype = val()?,
            "--preset" => o.preset = val()?,
            "--rate" => o.rate = val()?.parse().map_err(|e| format!("--rate: {e}"))?,
            "--out" => o.out = Some(val()?),
            "-h" | "--help" => {
                return Err(
                    "usage: soak [--hours H] [--dtype f32|f64] [--preset recommended|paper] \
                            [--rate HZ] [--out FILE.json]"
                        .into(),
                )
            }
            _ => return Err(format!("unknown argument {a}")),
        }
    }
    if o.hours.is_nan() || o.hours <= 0.0 || o.rate.is_nan() || o.rate <= 0.0 {
        return Err("--hours and --rate must be > 0".into());
    }
    if o.dtype != "f32" && o.dtype != "f64" {
        return Err("--dtype must be f32 or f64".into());
    }
    if o.preset != "recommended" && o.preset != "paper" {
        return Err("--preset must be recommended or paper".into());
    }
    Ok(o)
}

fn params<T: Real>(preset: &str) -> PaperParams<T> {
    if preset == "paper" {
        PaperParams::paper(PaperCase::Case1)
    } else {
        PaperParams::recommended(PaperCase::Case1, &RobotModel::paper()).unwrap()
    }
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// Runs the soak; returns the JSON report and whether every check passed.
fn soak<T: Real>(o: &Opts) -> (String, bool) {
    let p = params::<T>(&o.preset);
    let prior = p.prior.theta_a_prior;
    let mut ctrl = Controller::new(p).expect("valid preset");
    let plant = Plant::default();
    let (mut xi, mut xd) = (Vector3::from(PAPER_XI0), Vector3::zeros());
    let period = 1.0 / o.rate;
    let steps_per_hour = (3600.0 * o.rate).round() as u64;
    let total = (o.hours * 3600.0 * o.rate).round() as u64;
    let mut hours: Vec<Hour> = Vec::new();
    let mut h = Hour::default();
    let mut ok = true;
    let wall = Instant::now();
    let mut dt = 0.0;
    for k in 0..total {
        let t = k as f64 * period;
        let local = t % 3600.0;
        let r = reference(t);
        let u = match ctrl.step(&input::<T>(dt, &xi, &xd, &r)) {
            Ok(out) => {
                let e = xi - r.0;
                let ratio = (0..3)
                    .map(|i| e[i].abs() / to_f64(out.rho[i]))
                    .fold(0.0, f64::max);
                let settled = t >= 60.0 && !(1800.0..1810.0).contains(&local);
                if settled {
                    h.max_ratio = h.max_ratio.max(ratio);
                    h.errs.push(e.amax());
                }
                if local >= 1800.0 && ratio >= 1.0 {
                    h.left = true;
                    h.last_outside = local;
                }
                h.q_on += (to_f64(out.switch) > 0.5) as usize;
                h.saturated += out.saturated as usize;
                h.samples += 1;
                out.u.map(to_f64)
            }
            Err(_) => {
                h.rejected += 1;
                ok = false;
                ctrl.last_u().map(to_f64)
            }
        };
        plant.advance(&mut xi, &mut xd, &u, &push(t), period);
        dt = period;
        if !xi.iter().chain(xd.iter()).all(|x| x.is_finite()) {
            eprintln!("soak: plant state not finite at t = {t} s");
            ok = false;
            break;
        }
        if (k + 1) % steps_per_hour == 0 || k + 1 == total {
            let s = ctrl.state();
            h.theta_a_dev = (s.est.theta_a_hat - prior).map(to_f64).norm();
            h.theta_b = s.est.theta_b_hat.map(to_f64).norm();
            h.back_after = if h.left { h.last_outside - 1800.0 } else { 0.0 };
            h.p50 = percentile(&mut h.errs, 0.5);
            h.p99 = percentile(&mut h.errs, 0.99);
            h.errs = Vec::new();
            let done = hours.len() + 1;
            if done.is_multiple_of(24) || k + 1 == total {
                eprintln!(
                    "soak {} {}: {done} h simulated in {:.0} s",
                    o.preset,
                    o.dtype,
                    wall.elapsed().as_secs_f64()
                );
            }
            hours.push(std::mem::take(&mut h));
        }
    }
    // The report, and the checks.
    let mut json = String::new();
    let _ = write!(
        json,
        "{{\"preset\": \"{}\", \"dtype\": \"{}\", \"rate_hz\": {}, \"hours\": {}, \"steps\": {total}, \"wall_s\": {:.1}, \"per_hour\": [",
        o.preset,
        o.dtype,
        o.rate,
        hours.len(),
        wall.elapsed().as_secs_f64()
    );
    let mut p99s = Vec::new();
    for (i, hr) in hours.iter().enumerate() {
        let (p50, p99) = (hr.p50, hr.p99);
        p99s.push(p99);
        let recovered = !hr.left || hr.back_after < 5.0;
        ok &= recovered && hr.rejected == 0;
        let _ = write!(
            json,
            "{}{{\"hour\": {}, \"max_ratio\": {:.6}, \"p50_e\": {:.6e}, \"p99_e\": {:.6e}, \"left\": {}, \"back_after_s\": {:.3}, \"switch_share\": {:.6}, \"sat_share\": {:.6}, \"rejected\": {}, \"theta_a_dev\": {:.6e}, \"theta_b_norm\": {:.6e}}}",
            if i == 0 { "" } else { ", " },
            i + 1,
            hr.max_ratio,
            p50,
            p99,
            hr.left,
            hr.back_after,
            hr.q_on as f64 / hr.samples.max(1) as f64,
            hr.saturated as f64 / hr.samples.max(1) as f64,
            hr.rejected,
            hr.theta_a_dev,
            hr.theta_b
        );
    }
    let day = |d: usize| -> f64 {
        let mut v: Vec<f64> = p99s.iter().skip(24 * d).take(24).copied().collect();
        percentile(&mut v, 0.5)
    };
    let days = hours.len() / 24;
    let drift = if days >= 1 {
        day(days - 1) / day(0)
    } else {
        f64::NAN
    };
    if days >= 1 {
        ok &= drift <= 1.25;
    }
    let _ = write!(
        json,
        "], \"drift_last_over_first_day\": {drift:.4}, \"passed\": {ok}}}"
    );
    (json, ok)
}

fn main() -> ExitCode {
    let o = match parse() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("soak: {e}");
            return ExitCode::from(2);
        }
    };
    let (json, ok) = if o.dtype == "f32" {
        soak::<f32>(&o)
    } else {
        soak::<f64>(&o)
    };
    match &o.out {
        Some(path) => {
            if let Err(e) = std::fs::write(path, format!("{json}\n")) {
                eprintln!("soak: cannot write {path}: {e}");
                return ExitCode::from(2);
            }
        }
        None => println!("{json}"),
    }
    eprintln!("soak: {}", if ok { "passed" } else { "FAILED" });
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
