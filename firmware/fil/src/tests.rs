//! Host tests of the loop: watchdog timing (and its ablation), resume, warm and cold
//! start, one frame lost per corrupted byte, no NaN or out-of-range duty under garbage.
extern crate std;
use std::vec::Vec;

use super::*;
use crate::device::{Device, Tx};
use crate::wire::{parse_actuator, sensor_payload, tick_payload};
use omrctl_core::PaperCase;

pub(crate) fn ctrl_state() -> CtrlState {
    Ctrl::new(params(PaperCase::Case1).unwrap())
        .unwrap()
        .snapshot()
}

pub(crate) fn est_state() -> EstState {
    *Est::new(EstimatorParams::default(), robot())
        .unwrap()
        .state()
}

pub(crate) fn boot(kept: &Retained, watchdog: bool) -> (Device, Vec<u8>) {
    let mut tx = Tx::new();
    let cfg = Config {
        watchdog,
        imp: 0,
        case: 1,
    };
    let d = Device::boot(
        params(PaperCase::Case1).unwrap(),
        robot(),
        EstimatorParams::default(),
        cfg,
        kept,
        &mut tx,
    )
    .unwrap();
    (d, tx.bytes().to_vec())
}

/// The host's bytes of one period: SENSOR (if `sensor`), an extra 0x00, TICK.
pub(crate) fn period_bytes(seq: u16, sensor: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let mut p = [0u8; 96];
    let mut f = [0u8; 110];
    if sensor {
        let s = Sensor {
            seq,
            enc: [0; 3],
            gyro: 0.0,
            fix: None,
            q_d: [0.05, -0.03, 0.02],
            dq_d: [0.0; 3],
            ddq_d: [0.0; 3],
        };
        let n = sensor_payload(&s, &mut p);
        let m = wire::frame(&p[..n], &mut f);
        out.extend_from_slice(&f[..m]);
    }
    out.push(0);
    let n = tick_payload(seq, None, &mut p);
    let m = wire::frame(&p[..n], &mut f);
    out.extend_from_slice(&f[..m]);
    out
}

/// Feeds `bytes`; the ACTUATOR frames written.
pub(crate) fn feed(d: &mut Device, kept: &mut Retained, bytes: &[u8]) -> Vec<Actuator> {
    let mut tx = Tx::new();
    let mut out = Vec::new();
    for &b in bytes {
        if d.push(b, kept, &mut tx) {
            let raw = tx.bytes();
            assert_eq!(*raw.last().unwrap(), 0);
            let mut p = [0u8; 96];
            let n = cobs::decode(&raw[..raw.len() - 1], &mut p).unwrap();
            out.push(parse_actuator(&p[..n]).unwrap().unwrap());
        }
    }
    out
}

fn run(
    d: &mut Device,
    kept: &mut Retained,
    seq0: u16,
    periods: u16,
    sensor: bool,
) -> Vec<Actuator> {
    let mut out = Vec::new();
    for k in 0..periods {
        out.extend(feed(d, kept, &period_bytes(seq0.wrapping_add(k), sensor)));
    }
    out
}

#[test]
fn hello_reports_a_cold_first_boot() {
    let (_, hello) = boot(&Retained::EMPTY, true);
    let mut p = [0u8; 96];
    let n = cobs::decode(&hello[..hello.len() - 1], &mut p).unwrap();
    assert_eq!(&p[..7], &[wire::HELLO, 0, 0, 0, wire::VERSION, 0, 1]);
    assert_eq!(wire::VERSION, 2);
    assert_eq!(parse_actuator(&p[..n]), Ok(None));
}

#[test]
fn one_actuator_frame_per_tick_and_duties_follow_the_controller() {
    let mut kept = Retained::EMPTY;
    let (mut d, _) = boot(&kept, true);
    let out = run(&mut d, &mut kept, 0, 200, true);
    assert_eq!(out.len(), 200);
    assert!(out
        .iter()
        .all(|a| a.status & !status::TRACTION_LIMITED == 0));
    assert_eq!(out[199].seq_echo, 199);
    // A pose error drives the wheels.
    assert!(out[199].duty.iter().any(|&x| x != 0));
    assert!(out[199].xi_ratio > 0.0 && out[199].xi_ratio < 1.0);
}

#[test]
fn the_watchdog_zeroes_the_outputs_within_50_periods_and_the_ablation_does_not() {
    for watchdog in [true, false] {
        let mut kept = Retained::EMPTY;
        let (mut d, _) = boot(&kept, watchdog);
        let before = run(&mut d, &mut kept, 0, 300, true);
        let last = before.last().unwrap().duty;
        assert!(last.iter().any(|&x| x != 0));
        // A 200-period stall: ticks without sensor frames.
        let stall = run(&mut d, &mut kept, 300, 200, false);
        assert!(stall.iter().all(|a| a.status & status::STALE != 0));
        if watchdog {
            // Held for 20 periods, ramping until the 50th, zero from then on.
            for (k, a) in stall.iter().enumerate() {
                let since = k as u32 + 1;
                if since <= HOLD_PERIODS {
                    assert_eq!(a.duty, last, "held at {since}");
                    assert_eq!(a.status & status::HOLD, 0);
                } else {
                    assert_ne!(a.status & status::HOLD, 0, "held controller at {since}");
                }
                if since >= HOLD_PERIODS + RAMP_PERIODS {
                    assert_eq!(a.duty, [0; 3], "zero at {since}");
                } else if since > HOLD_PERIODS {
                    assert_ne!(a.status & status::RAMP, 0);
                    for (d, l) in a.duty.iter().zip(last) {
                        assert!(d.unsigned_abs() <= l.unsigned_abs());
                    }
                }
            }
            assert_eq!(stall.last().unwrap().wd_trips, 1);
        } else {
            assert!(
                stall.iter().all(|a| a.duty == last),
                "ablation: held for ever"
            );
            assert_eq!(stall.last().unwrap().wd_trips, 0);
        }
    }
}

#[test]
fn the_loop_resumes_when_frames_resume() {
    let mut kept = Retained::EMPTY;
    let (mut d, _) = boot(&kept, true);
    run(&mut d, &mut kept, 0, 300, true);
    let steps = d.lp.ctrl().state().steps;
    run(&mut d, &mut kept, 300, 200, false);
    assert_eq!(d.lp.ctrl().state().steps, steps, "controller held");
    let back = run(&mut d, &mut kept, 500, 50, true);
    // The first frame re-anchors the estimator and the clock, the second steps.
    assert_ne!(back[0].status & status::EST_REJECT, 0);
    assert_eq!(back[0].duty, [0; 3]);
    assert_eq!(back[1].status & !status::TRACTION_LIMITED, 0);
    assert!(back[49].duty.iter().any(|&x| x != 0));
    assert_eq!(d.lp.ctrl().state().steps, steps + 49);
    // dt of the first step after the stall is one period, not the stall.
    assert_eq!(back[49].seq_echo, 549);
}

#[test]
fn a_corrupted_byte_costs_one_frame() {
    let mut clean = Retained::EMPTY;
    let (mut a, _) = boot(&clean, true);
    let mut kept = Retained::EMPTY;
    let (mut b, _) = boot(&kept, true);
    let mut errors = 0;
    let mut prev = [0i16; 3];
    for k in 0..100u16 {
        let bytes = period_bytes(k, true);
        let ra = feed(&mut a, &mut clean, &bytes);
        let mut bad = bytes.clone();
        if k == 50 {
            bad[10] ^= 0x5A;
        }
        let rb = feed(&mut b, &mut kept, &bad);
        assert_eq!(rb.len(), 1, "the TICK is never lost");
        if k == 50 {
            assert_ne!(rb[0].status & status::STALE, 0);
            assert_eq!(rb[0].duty, prev, "held");
            errors = rb[0].frame_errors;
        } else if k < 50 {
            assert_eq!(rb, ra, "identical before the fault");
        }
        prev = rb[0].duty;
    }
    assert_eq!(errors, 1);
}

#[test]
fn every_corrupted_byte_of_a_sensor_frame_costs_exactly_that_frame() {
    let clean = period_bytes(5, true);
    let sensor_len = clean.iter().position(|&b| b == 0).unwrap();
    for i in 0..=sensor_len {
        for v in [0x00u8, 0xFF, 0x01] {
            let mut kept = Retained::EMPTY;
            let (mut d, _) = boot(&kept, true);
            run(&mut d, &mut kept, 0, 5, true);
            let mut bad = clean.clone();
            if bad[i] == v {
                continue;
            }
            bad[i] = v;
            let out = feed(&mut d, &mut kept, &bad);
            assert_eq!(out.len(), 1, "byte {i} = {v:#x}: the TICK survives");
            assert_ne!(out[0].status & status::STALE, 0, "byte {i} = {v:#x}");
            let next = run(&mut d, &mut kept, 6, 1, true);
            assert_eq!(next[0].status & status::STALE, 0, "the next frame is whole");
        }
    }
}

#[test]
fn warm_start_continues_from_the_snapshot_and_cold_start_from_the_preset() {
    let mut kept = Retained::EMPTY;
    let (mut d, _) = boot(&kept, true);
    run(&mut d, &mut kept, 0, 250, true);
    // Snapshots at periods 100 and 200.
    let saved = *d.lp.ctrl().state();
    assert!(saved.steps >= 200);
    let (mut w, hello) = boot(&kept, true);
    assert!(w.lp.warm());
    let mut p = [0u8; 96];
    cobs::decode(&hello[..hello.len() - 1], &mut p).unwrap();
    assert_eq!(p[3], 1, "HELLO says warm");
    assert_eq!(
        w.lp.ctrl().state().steps,
        200,
        "the newest snapshot: period 200"
    );
    assert_ne!(
        w.lp.ctrl().state().est,
        ctrl_state().est,
        "adapted estimates kept"
    );
    let out = run(&mut w, &mut kept, 250, 5, true);
    assert_ne!(out[0].status & status::EST_REJECT, 0, "re-anchors first");
    assert!(out.iter().all(|a| a.status & status::WARM != 0));
    assert_eq!(
        out[1].status & !(status::WARM | status::TRACTION_LIMITED),
        0
    );
    // Cold after COMMAND forget.
    let mut f = [0u8; 40];
    let n = tick_payload(9, Some(wire::OP_FORGET), &mut p);
    let m = wire::frame(&p[..n], &mut f);
    feed(&mut w, &mut kept, &f[..m]);
    let (c, _) = boot(&kept, true);
    assert!(!c.lp.warm());
    assert_eq!(*c.lp.ctrl().state(), ctrl_state());
}

#[test]
fn a_corrupted_snapshot_slot_falls_back_to_the_other_or_to_cold() {
    let mut kept = Retained::EMPTY;
    let (mut d, _) = boot(&kept, true);
    run(&mut d, &mut kept, 0, 250, true);
    let mut one = kept;
    // The newest slot (period 200) is slot 1; flip a bit in it.
    one.slots[1].words[40] ^= 1;
    let (w, _) = boot(&one, true);
    assert!(w.lp.warm());
    assert_eq!(w.lp.ctrl().state().steps, 100);
    one.slots[0].words[7] ^= 1 << 30;
    let (c, _) = boot(&one, true);
    assert!(!c.lp.warm());
}

/// xorshift32: the test's random bytes, reproducible.
fn rng(s: &mut u32) -> u32 {
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    *s
}

#[test]
fn garbage_never_puts_nan_or_out_of_range_duty_on_the_wire() {
    let mut s = 0x1234_5678u32;
    let mut kept = Retained::EMPTY;
    let (mut d, _) = boot(&kept, true);
    let mut frames = 0;
    for round in 0..400u16 {
        // Valid frames with random (often absurd) floats, random bytes, and ticks.
        let mut bytes = Vec::new();
        match rng(&mut s) % 4 {
            0 => {
                let f = |s: &mut u32| f32::from_bits(rng(s));
                let sen = Sensor {
                    seq: round,
                    enc: [rng(&mut s) as i32, 0, rng(&mut s) as i32 % 50],
                    gyro: f(&mut s),
                    fix: if rng(&mut s).is_multiple_of(2) {
                        Some([f(&mut s), 0.0, 0.1])
                    } else {
                        None
                    },
                    q_d: [f(&mut s), 0.01, 0.0],
                    dq_d: [0.0, f(&mut s), 0.0],
                    ddq_d: [0.0, 0.0, f(&mut s)],
                };
                let mut p = [0u8; 96];
                let mut fr = [0u8; 110];
                let n = sensor_payload(&sen, &mut p);
                let m = wire::frame(&p[..n], &mut fr);
                bytes.extend_from_slice(&fr[..m]);
            }
            1 => {
                for _ in 0..(rng(&mut s) % 200) {
                    bytes.push(rng(&mut s) as u8);
                }
            }
            _ => {}
        }
        bytes.extend(period_bytes(round, !rng(&mut s).is_multiple_of(3)));
        for a in feed(&mut d, &mut kept, &bytes) {
            frames += 1;
            assert!(a.xi_ratio.is_finite() && a.xi_ratio >= 0.0);
            assert!(a.duty.iter().all(|&x| (-32767..=32767).contains(&x)));
        }
    }
    assert!(frames >= 300, "{frames}");
}

#[test]
fn duty_conversion_truncates_clamps_and_zeroes_nan() {
    assert_eq!(duty_of(12.0, 12.0), 32767);
    assert_eq!(duty_of(-100.0, 12.0), -32767);
    assert_eq!(duty_of(f32::NAN, 12.0), 0);
    assert_eq!(duty_of(6.0, 12.0), 16383);
    assert_eq!(duty_of(-6.0, 12.0), -16383);
    assert_eq!(volts_of(32767, 12.0), 12.0);
}
