//! Host tests of the SENSOR_TRAJ kind in the loop: the same actuator bytes as SENSOR
//! frames carrying the on-board reference explicitly (so the kind is only a shorter
//! encoding of them), a pose error driven on the circle, and one frame lost per
//! corrupted byte.
extern crate std;
use std::vec::Vec;

use crate::snap::Retained;
use crate::tests::{boot, feed};
use crate::traj::{reference, TRAJ_CIRCLE};
use crate::wire::{
    self, sensor_payload, sensor_traj_payload, status, tick_payload, Actuator, Sensor, SensorTraj,
};

/// Period `k`'s host bytes: a SENSOR_TRAJ frame (or, `explicit`, the SENSOR frame with
/// the same reference bits), an extra 0x00, TICK.
fn period(k: u32, explicit: bool) -> Vec<u8> {
    let st = SensorTraj {
        seq: k as u16,
        enc: [k as i32, -(k as i32), 2 * k as i32],
        gyro: 0.001 * k as f32,
        fix: k.is_multiple_of(20).then_some([0.01, -0.02, 0.03]),
        traj: TRAJ_CIRCLE,
        k,
    };
    let mut p = [0u8; 96];
    let n = if explicit {
        let [q_d, dq_d, ddq_d] = reference(TRAJ_CIRCLE, k).unwrap();
        let s = Sensor {
            seq: st.seq,
            enc: st.enc,
            gyro: st.gyro,
            fix: st.fix,
            q_d,
            dq_d,
            ddq_d,
        };
        sensor_payload(&s, &mut p)
    } else {
        sensor_traj_payload(&st, &mut p)
    };
    let mut f = [0u8; wire::MAX_FRAME];
    let m = wire::frame(&p[..n], &mut f);
    let mut out = f[..m].to_vec();
    out.push(0);
    let n = tick_payload(k as u16, None, &mut p);
    let m = wire::frame(&p[..n], &mut f);
    out.extend_from_slice(&f[..m]);
    out
}

fn run(periods: u32, explicit: bool) -> (Vec<Actuator>, usize) {
    let mut kept = Retained::EMPTY;
    let (mut d, _) = boot(&kept, true);
    let mut out = Vec::new();
    let mut bytes = 0;
    for k in 0..periods {
        let b = period(k, explicit);
        bytes += b.len();
        out.extend(feed(&mut d, &mut kept, &b));
    }
    (out, bytes)
}

#[test]
fn sensor_traj_steps_as_the_explicit_reference_does_bit_for_bit() {
    let (traj, n_traj) = run(300, false);
    let (expl, n_expl) = run(300, true);
    assert_eq!(traj.len(), 300);
    assert_eq!(traj, expl);
    assert!(traj.iter().all(|a| a.status & status::STALE == 0));
    // The robot at rest at the origin, the circle starting at (0.5, 0): the wheels turn.
    assert!(traj[299].duty.iter().any(|&x| x != 0));
    // 31 bytes fewer a period, 12 more without a fix (285 of the 300 periods).
    assert_eq!(n_expl - n_traj, 300 * 31 + 285 * 12);
}

#[test]
fn every_corrupted_byte_of_a_sensor_traj_frame_costs_exactly_that_frame() {
    // Period 5 has no fix (22-byte body), period 20 one (34 bytes).
    for at in [5u32, 20] {
        let clean = period(at, false);
        let len = clean.iter().position(|&b| b == 0).unwrap();
        for i in 0..=len {
            for v in [0x00u8, 0xFF, 0x01] {
                if clean[i] == v {
                    continue;
                }
                let mut kept = Retained::EMPTY;
                let (mut d, _) = boot(&kept, true);
                for k in 0..at {
                    feed(&mut d, &mut kept, &period(k, false));
                }
                let mut bad = clean.clone();
                bad[i] = v;
                let out = feed(&mut d, &mut kept, &bad);
                assert_eq!(out.len(), 1, "{at}: byte {i} = {v:#x}: the TICK survives");
                assert_ne!(out[0].status & status::STALE, 0, "{at}: byte {i} = {v:#x}");
                let next = feed(&mut d, &mut kept, &period(at + 1, false));
                assert_eq!(next[0].status & status::STALE, 0, "the next frame is whole");
            }
        }
    }
}
