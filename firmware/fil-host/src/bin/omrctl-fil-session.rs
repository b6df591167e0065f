//! `omrctl-fil-session OUT.bin [--periods N] [--case 1|2] [--fix-every K] [--faults] [--impl I] [--traj]`:
//! a closed-loop firmware-in-the-loop session on the host, written as a wire log (the
//! format the host side records). The loop (this crate's, as the firmware runs it) drives
//! the test bed's plant of eq (11) (Section 4's robot and h, f64, RK4) on the paper's
//! circle at 1 kHz, through sensor frames built as a robot's would be: three cumulative
//! encoder counters (2048 counts a revolution) from the integrated wheel angles, the yaw
//! rate, a pose fix every K periods (0: none). `--faults` injects 1 % dropped SENSOR
//! frames, a corrupted byte every 97 periods, a 200-period stall at 40 % of the run and a
//! reset at 70 %. `--impl 1` records the HELLO frames a C build writes (impl 1; the
//! default 0 is the Rust one's), for the C loop's measurement. `--traj` sends SENSOR_TRAJ
//! frames instead: the reference is Section 4's circle as the firmware computes it, and the
//! robot starts on it (the estimator, which starts at the origin, finds it through the
//! fixes; the true error leaves the funnel: a test of the link's bytes, not of the control).
//! Prints the verdict on the plant's true error: `max |e_i|/ρ_i`.
//!
//! The firmware's measurement build replays such a log on the Cortex-M4F and compares
//! its bytes with the log's (scripts/fil-check).
use omrctl_core::kinematics::h_matrix;
use omrctl_fil::snap::Retained;
use omrctl_fil::wire::{
    self, parse_actuator, sensor_payload, sensor_traj_payload, tick_payload, Sensor, SensorTraj,
};
use omrctl_fil::{boot_device, volts_of, Config, Tx};
use omrctl_fil_host::case_of;
use omrctl_fw_ctl::Vector3;
use omrctl_testbed::{circle, Plant};
use std::process::ExitCode;

struct Log(Vec<u8>);

impl Log {
    fn rec(&mut self, t: u8, b: &[u8]) {
        self.0.push(t);
        self.0.extend_from_slice(&(b.len() as u32).to_le_bytes());
        self.0.extend_from_slice(b);
    }
}

fn framed(p: &[u8]) -> Vec<u8> {
    let mut f = [0u8; wire::MAX_FRAME];
    let n = wire::frame(p, &mut f);
    f[..n].to_vec()
}

fn run() -> Result<String, String> {
    let mut a = std::env::args().skip(1);
    let out = a.next().ok_or(
        "usage: omrctl-fil-session OUT.bin [--periods N] [--case 1|2] [--fix-every K] [--faults] [--impl I] [--traj]",
    )?;
    let (mut periods, mut case, mut fix_every, mut faults, mut imp) =
        (2000u32, 1u8, 20u32, false, 0u8);
    let mut traj = false;
    while let Some(k) = a.next() {
        let mut num = |name: &str| -> Result<u32, String> {
            a.next()
                .and_then(|v| v.parse().ok())
                .ok_or(format!("{name} needs a whole number"))
        };
        match k.as_str() {
            "--periods" => periods = num("--periods")?,
            "--case" => case = num("--case")? as u8,
            "--fix-every" => fix_every = num("--fix-every")?,
            "--faults" => faults = true,
            "--impl" => imp = num("--impl")? as u8,
            "--traj" => traj = true,
            _ => return Err(format!("unknown argument {k:?}")),
        }
    }
    let pc = case_of(case).ok_or("--case must be 1 or 2")?;
    let cfg = Config {
        watchdog: true,
        imp,
        case,
    };
    let plant = Plant::default();
    let (r, l) = (plant.model.r, plant.model.l);
    let quantum = 2.0 * std::f64::consts::PI / 2048.0;
    let dt = 1e-3;
    let mut kept = Retained::EMPTY;
    let mut tx = Tx::new();
    let mut log = Log(Vec::new());
    let mut dev = boot_device(pc, cfg, &kept, &mut tx).map_err(|e| e.to_string())?;
    log.rec(1, tx.bytes());
    // With --traj the robot starts on the circle the firmware computes.
    let mut xi = if traj {
        circle(0.0).0
    } else {
        Vector3::zeros()
    };
    let mut xd = Vector3::zeros();
    let mut phi = Vector3::<f64>::zeros();
    let mut rng = 0x2545_F491u32;
    let mut worst = 0.0f64;
    let mut frames = 0u32;
    let fun = omrctl_fil::params(pc).map_err(|e| e.to_string())?.funnel;
    let rho = |t: f64, i: usize| {
        let (r0, ri, a) = (
            f64::from(fun.rho_0[i]),
            f64::from(fun.rho_inf[i]),
            f64::from(fun.alpha_0[i]),
        );
        (r0 - ri) * (-a * t).exp() + ri
    };
    let mut worst_all = 0.0f64;
    let mut tail = 0.0f64;
    let stall = (periods * 4 / 10)..(periods * 4 / 10 + 200);
    for k in 0..periods {
        let t = f64::from(k) * dt;
        // The paper's circle moved to start where the robot and its estimator start (the
        // origin), so that the run starts inside the funnel.
        let (q0, dq, ddq) = circle(t);
        let q = if traj { q0 } else { q0 - circle(0.0).0 };
        let f = |v: Vector3<f64>| [v[0] as f32, v[1] as f32, v[2] as f32];
        let s = Sensor {
            seq: k as u16,
            enc: [0, 1, 2].map(|i| (phi[i] / quantum).floor() as i64 as i32),
            gyro: xd[2] as f32,
            fix: (fix_every > 0 && k.is_multiple_of(fix_every)).then(|| f(xi)),
            q_d: f(q),
            dq_d: f(dq),
            ddq_d: f(ddq),
        };
        let mut p = [0u8; 96];
        let n = if traj {
            let st = SensorTraj {
                seq: s.seq,
                enc: s.enc,
                gyro: s.gyro,
                fix: s.fix,
                traj: omrctl_fil::traj::TRAJ_CIRCLE,
                k,
            };
            sensor_traj_payload(&st, &mut p)
        } else {
            sensor_payload(&s, &mut p)
        };
        let mut bytes = framed(&p[..n]);
        rng ^= rng << 13;
        rng ^= rng >> 17;
        rng ^= rng << 5;
        if faults {
            if stall.contains(&k) || rng.is_multiple_of(100) {
                bytes.clear();
            } else if k % 97 == 50 {
                let i = (rng as usize) % (bytes.len() - 1);
                bytes[i] ^= 0xA5;
            }
            if k == periods * 7 / 10 {
                log.rec(2, &[0]);
                dev = boot_device(pc, cfg, &kept, &mut tx).map_err(|e| e.to_string())?;
                log.rec(1, tx.bytes());
            }
        }
        bytes.push(0);
        let n = tick_payload(k as u16, None, &mut p);
        bytes.extend(framed(&p[..n]));
        log.rec(0, &bytes);
        let mut got = Vec::new();
        for &b in &bytes {
            if dev.push(b, &mut kept, &mut tx) {
                got.extend_from_slice(tx.bytes());
            }
        }
        log.rec(1, &got);
        let mut pl = [0u8; 96];
        let m = omrctl_fil::cobs::decode(&got[..got.len() - 1], &mut pl).ok_or("bad frame")?;
        let act = parse_actuator(&pl[..m])
            .map_err(|e| format!("{e:?}"))?
            .ok_or("no ACTUATOR")?;
        frames += 1;
        let u = Vector3::from(act.duty.map(|d| f64::from(volts_of(d, 12.0))));
        // The verdict on the plant's true error (not the estimate): max |e_i|/ρ_i(t) over
        // the run (< 1: inside the funnel), and against ρ_∞ after the first 5 s.
        let e = xi - q;
        for i in 0..3 {
            worst_all = worst_all.max(e[i].abs() / rho(t, i));
            if t > 5.0 {
                worst = worst.max(e[i].abs() / rho(1e9, i));
            }
            if k + 2000 >= periods {
                tail = tail.max(e[i].abs() / rho(1e9, i));
            }
        }
        plant.advance(&mut xi, &mut xd, &u, &Vector3::zeros(), dt);
        let w = h_matrix(xi[2], l) * xd / r;
        phi += w * dt;
    }
    std::fs::write(&out, &log.0).map_err(|e| format!("{out}: {e}"))?;
    Ok(format!(
        "periods={periods} frames={frames} case={case} faults={faults} traj={traj} max_true_e_over_rho={worst_all:.3} max_true_e_over_rho_inf_after_5s={worst:.3} last_2s={tail:.3} bytes={}",
        log.0.len()
    ))
}

fn main() -> ExitCode {
    match run() {
        Ok(s) => {
            println!("omrctl-fil-session: {s}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            println!("omrctl-fil-session: {e}");
            ExitCode::FAILURE
        }
    }
}
