//! The estimator's update alone on the Cortex-M4F, on the inputs the loop gave it in a
//! recorded session (the one the measurement build embeds): a build of its own, so that
//! the measurement build's loop is compiled exactly as the LOCKSTEP firmware's (a second
//! use of the estimator there would change how LLVM inlines it into `Loop::step_on`).
//! SysTick under `-icount shift=0` around each update minus an empty reading of the same
//! shape; prints one line over semihosting.
#![no_std]
#![no_main]

#[allow(dead_code)]
mod hw;
#[path = "../../app/src/semihosting.rs"]
#[allow(dead_code)]
mod semihosting;
mod session;

use core::panic::PanicInfo;
use core::ptr::write_volatile;
use cortex_m_rt::entry;
use omrctl_fil::snap::Retained;
use omrctl_fil::Tx;
use semihosting::Line;
use session::{limit_from_cmdline, records, systick, ticks, SYST_CSR, SYST_CVR, SYST_RVR};

#[entry]
fn main() -> ! {
    let limit = limit_from_cmdline();
    // SAFETY: SysTick registers; no interrupt is enabled (TICKINT = 0).
    unsafe {
        write_volatile(SYST_RVR, 0x00ff_ffff);
        write_volatile(SYST_CVR, 0);
        write_volatile(SYST_CSR, 0b101);
    }
    // The loop's u_max: the controller's of the embedded Case 1 parameters (the
    // estimator's other inputs come from the log).
    let mut tx = Tx::new();
    let Some(dev) = hw::boot(1, true, 0, &Retained::EMPTY, &mut tx) else {
        semihosting::exit(3);
    };
    let u_max = dev.lp.ctrl().params().law.u_max;
    let est = estimator_alone(limit, u_max);
    Line::new()
        .str("fil-measure-est: samples=")
        .u64(est.samples)
        .str(" rejected=")
        .u64(est.rejected)
        .str(" run_ticks=")
        .u64(est.run)
        .str(" empty_ticks=")
        .u64(est.empty)
        .str(" max_sample_ticks=")
        .u64(est.max)
        .str("\n")
        .emit();
    semihosting::exit(if est.samples > 0 { 0 } else { 1 });
}

/// What [`estimator_alone`] measured.
#[derive(Default)]
struct EstTicks {
    samples: u64,
    rejected: u64,
    run: u64,
    empty: u64,
    max: u64,
}

/// The estimator's update alone, on the inputs the loop gave it in the session: a second
/// pass over the log, after the loop's, with an estimator of the loop's parameters. Each
/// period's host bytes go through a receiver; at its TICK the period's SENSOR frame (if
/// any) is one update at the period's tick count, with the voltages of the duties the
/// previous ACTUATOR frame of the log carried (what `Loop::step_on` passes). SysTick
/// around each update minus an empty reading of the same shape. A reset record starts a
/// fresh estimator (the loop's warm start is not reproduced: the figure is for the clean
/// session).
#[inline(never)]
fn estimator_alone(limit: u64, u_max: f32) -> EstTicks {
    use omrctl_core::EstimatorParams;
    use omrctl_fil::wire::{parse_actuator, HostFrame};
    let new = || omrctl_fil::Est::new(EstimatorParams::default(), omrctl_fil::robot());
    let Ok(mut est) = new() else {
        return EstTicks::default();
    };
    let mut m = EstTicks::default();
    let mut rx = omrctl_fil::Rx::new();
    let mut pending = None;
    let mut duty = [0i16; 3];
    let (mut now, mut periods) = (0u32, 0u64);
    for (kind, body) in records() {
        match kind {
            0 => {
                if periods >= limit {
                    break;
                }
                periods += 1;
                for &b in body {
                    if !rx.push(b) {
                        continue;
                    }
                    match rx.frame() {
                        Ok(HostFrame::Sensor(s)) => pending = Some(s),
                        Ok(HostFrame::Tick { .. }) => {
                            now = now.wrapping_add(1);
                            let Some(s) = pending.take() else { continue };
                            let inp = omrctl_fil::est_input(&s, duty, u_max);
                            let t0 = systick();
                            let t1 = systick();
                            let t2 = systick();
                            let r = est.update_at_ticks(now, omrctl_fil::PERIOD_S, &inp);
                            let t3 = systick();
                            let (e, run) = (ticks(t0, t1), ticks(t2, t3));
                            m.empty += e;
                            m.run += run;
                            m.max = m.max.max(run.saturating_sub(e));
                            m.samples += 1;
                            if r.is_err() {
                                m.rejected += 1;
                            }
                        }
                        _ => {}
                    }
                }
            }
            1 => {
                // The firmware's frames of the period: the last ACTUATOR's duties.
                for f in body.split(|&b| b == 0).filter(|f| !f.is_empty()) {
                    let mut p = [0u8; 96];
                    if let Some(n) = omrctl_fil::cobs::decode(f, &mut p) {
                        if let Ok(Some(a)) = parse_actuator(&p[..n]) {
                            duty = a.duty;
                        }
                    }
                }
            }
            2 => {
                if let Ok(e) = new() {
                    est = e;
                }
                duty = [0; 3];
            }
            _ => break,
        }
    }
    m
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    semihosting::write(b"omrctl-fil-fw-measure-est: panic\n");
    semihosting::exit(101);
}
