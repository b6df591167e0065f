//! Prints a closed-loop trace (exploration aid): `trace CASE RATE [fe] [every]`.
#[path = "../tests/common/mod.rs"]
mod common;
use nalgebra::Vector3;
use omrctl_core::{Controller, Input, PaperCase, PaperParams, Realisation};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let case = if a.get(1).map(|s| s.as_str()) == Some("2") {
        PaperCase::Case2
    } else {
        PaperCase::Case1
    };
    let rate: f64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000.0);
    let every: f64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.25);
    let mut p = PaperParams::<f64>::paper(case);
    if a.iter().any(|x| x == "fe") {
        p.realisation = Realisation::ForwardEuler;
    }
    for kv in a.iter().filter_map(|x| x.split_once('=')) {
        let v: f64 = kv.1.parse().unwrap();
        match kv.0 {
            "bl" => p.boundary_layer = v,
            "w" => p.w = v,
            "go" => p.g_o = v,
            "bmax" => p.b_max = v,
            "ks" => p.k_s = v,
            "g1" => p.gamma_1 = v,
            "g2" => p.gamma_2 = v,
            "s1" => p.sigma_1 = v,
            "beta" => p.beta = v,
            _ => panic!("{kv:?}"),
        }
    }
    let mut ctrl = Controller::new(p).unwrap();
    let plant = common::Plant::default();
    let (mut xi, mut xd) = (Vector3::new(0.1, 0.1, 0.1), Vector3::zeros());
    let dt = 1.0 / rate;
    let n = (20.0 * rate) as usize;
    let stride = ((every * rate) as usize).max(1);
    for k in 0..n {
        let t = k as f64 * dt;
        let (r, rd, rdd) = common::circle(t);
        let out = ctrl
            .step(&Input {
                t,
                xi,
                xi_dot: xd,
                xi_d: r,
                xi_d_dot: rd,
                xi_d_ddot: rdd,
            })
            .unwrap();
        if k % stride == 0 {
            let st = ctrl.state();
            println!("t={t:6.3} x={:+.3} {:+.3} {:+.3} q={:.3} det={:+.3e} u={:+6.2} {:+6.2} {:+6.2} ua={:.2e} us={:.2e} |s|={:.2e} |sh-s|={:.2e} |ta|={:.2e} |tb|={:.2e} sat={} viol={}",
                out.e[0]/out.rho[0], out.e[1]/out.rho[1], out.e[2]/out.rho[2], out.switch, out.det, out.u[0], out.u[1], out.u[2],
                out.u_a.norm(), out.u_s.norm(), out.s.norm(), (out.s-out.s_hat).norm(), st.est.theta_a_hat.norm(), st.est.theta_b_hat.norm(), out.saturated as u8, out.funnel_violated as u8);
        }
        plant.advance(&mut xi, &mut xd, &out.u, dt);
    }
}
