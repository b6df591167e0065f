//! The firmware-in-the-loop control loop, shared by the firmware (Rust on the Cortex-M4F)
//! and its host tools (the TCP stand-in `omrctl-fil-device`, the bit-identity replay
//! `omrctl-fil-replay`): one implementation, so the host replay computes the firmware's
//! bits.
//!
//! Per control period ([`Loop::period`]): take the period's SENSOR frame (the last valid
//! one received since the previous period) → estimator update (encoders, gyro, optional
//! pose fix, the voltage applied over the last period) → controller step (f32, the
//! recommended preset of [`robot`]) → duties in Q15 → one ACTUATOR frame. A watchdog holds
//! the outputs for [`HOLD_PERIODS`] periods without a valid frame, then ramps them to zero
//! over [`RAMP_PERIODS`] and holds the controller; the loop resumes with the next valid
//! frame. A snapshot ([`snap`]) is kept every [`SNAPSHOT_EVERY`] periods for a warm start.
//! The link (frames, status bits, timing) is specified in `docs/firmware.md`, "Firmware in
//! the loop".
//!
//! No allocation, no `unsafe`, no panicking operation on the period's path (indices go
//! through `get`, arithmetic on counters wraps or saturates).
#![no_std]
#![forbid(unsafe_code)]

pub mod cobs;
pub mod device;
pub mod snap;
pub mod traj;
pub mod wire;

pub use device::{Device, Rx, Tx};
use nalgebra::Vector3;
use omrctl_core::crc::Crc32;
use omrctl_core::{
    Estimator, EstimatorInput, EstimatorParams, EstimatorState, Input, Output, PaperCase,
    PaperParams, ParamError, PoseFix, RobotModel, TickClock,
};
pub use omrctl_fw_ctl::{Ctrl, CtrlState};
use snap::{Counters, Retained};
use wire::{status, Actuator, FrameError, HostFrame, Parsed, Sensor};

/// The estimator's history of past samples for delayed pose fixes: 8 periods (8 ms). The
/// link's pose fix carries no age (it is taken as measured at its period, age 0), so the
/// history is only used for the current sample; `omrctl_core::DefaultEstimator`'s 64 would put
/// 2 KiB more in the loop's state for nothing.
pub const HORIZON: usize = 8;
/// The estimator the loop runs.
pub type Est = Estimator<f32, HORIZON>;
/// Its runtime state.
pub type EstState = EstimatorState<f32, HORIZON>;

/// The control period (s): one TICK in lockstep, one timer interrupt on a board.
pub const PERIOD_S: f32 = 1e-3;
/// Periods without a valid sensor frame during which the last duties are held.
pub const HOLD_PERIODS: u32 = 20;
/// Periods over which the duties then ramp linearly to zero: exactly zero at
/// `HOLD_PERIODS + RAMP_PERIODS` = 50 periods after the last valid frame.
pub const RAMP_PERIODS: u32 = 30;
/// A snapshot is kept after every step of a period that is a multiple of this.
pub const SNAPSHOT_EVERY: u32 = 100;
/// Full scale of a Q15 duty.
pub const Q15: f32 = 32767.0;

/// The robot of the firmware-in-the-loop run: Section 4's robot
/// ([`RobotModel::paper`]) on the floor of the project's MuJoCo model, whose sliding
/// friction for a robot that never slips is `omrctl.world.mujoco.DEFAULT_FLOOR_MU` = 1.0. With a
/// finite `mu` the recommended preset has its traction limit.
pub fn robot<T: omrctl_core::Real>() -> RobotModel<T> {
    RobotModel {
        mu: T::one(),
        ..RobotModel::paper()
    }
}

/// The controller's parameters: `Params::recommended(case, robot())` computed in f64 and
/// rounded to f32, as the Python bindings' float32 controller does.
pub fn params(case: PaperCase) -> Result<PaperParams<f32>, ParamError> {
    omrctl_fw_ctl::recommended(case, &robot::<f64>())
}

/// Boots a [`Device`] with [`params`]`(case)`, [`robot`] and the estimator's default
/// parameters: what the host tools run. (The firmware builds the same parameters from
/// words generated on the host, bit for bit, to leave the f64 eigenvalue code out of its
/// flash.)
pub fn boot_device(
    case: PaperCase,
    cfg: Config,
    kept: &Retained,
    tx: &mut Tx,
) -> Result<Device, ParamError> {
    Device::boot(
        params(case)?,
        robot(),
        EstimatorParams::default(),
        cfg,
        kept,
        tx,
    )
}

/// What a build of the loop is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Config {
    /// `false` only for the ablation: no hold, no ramp, no trip.
    pub watchdog: bool,
    /// HELLO's `impl` (0 Rust, 1 C).
    pub imp: u8,
    /// The paper case (1 or 2), reported in HELLO.
    pub case: u8,
}

/// Duty in Q15 of voltage `u`: `trunc(clamp(u / u_max, −1, 1) · 32767)`, 0 for NaN.
pub fn duty_of(u: f32, u_max: f32) -> i16 {
    let r = u / u_max;
    if r.is_nan() {
        return 0;
    }
    (r.clamp(-1.0, 1.0) * Q15) as i16
}

/// The voltage the host applies for duty `d`: `d · u_max / 32767`.
pub fn volts_of(d: i16, u_max: f32) -> f32 {
    f32::from(d) * u_max / Q15
}

/// The estimator's input of a period: the frame's encoders, gyro and fix (taken as
/// measured at the period, age 0), and the voltages of the duties applied since the
/// previous period (`dt` is set by `update_at_ticks`).
#[inline(always)]
pub fn est_input(s: &Sensor, duty: [i16; 3], u_max: f32) -> EstimatorInput<f32> {
    EstimatorInput {
        dt: 0.0,
        counts: s.enc.map(|e| e as u32),
        gyro_z: s.gyro,
        u: Some(Vector3::from(duty.map(|d| volts_of(d, u_max)))),
        pose_fix: s.fix.map(|xi| PoseFix {
            xi: Vector3::from(xi),
            age: 0.0,
        }),
    }
}

/// The loop: controller, estimator, watchdog, counters.
pub struct Loop {
    ctrl: Ctrl,
    clock: TickClock<f32>,
    est: Est,
    u_max: f32,
    cfg: Config,
    n: Counters,
    pending: Option<Sensor>,
    /// The step's output, filled in place by [`Ctrl::step_into`] (not copied out of a
    /// result); read only after an accepted step.
    out: Output<f32>,
    since_valid: u32,
    tripped: bool,
    anchor: bool,
    warm: bool,
    duty: [i16; 3],
    held: [i16; 3],
    last_seq: u16,
    tx_seq: u16,
}

impl Loop {
    /// Boots: warm from the newest valid snapshot in `kept` if there is one (and it
    /// restores), else cold.
    pub fn boot(
        params: PaperParams<f32>,
        model: RobotModel<f32>,
        est_params: EstimatorParams<f32>,
        cfg: Config,
        kept: &Retained,
    ) -> Result<Self, ParamError> {
        let u_max = params.law.u_max;
        let mut lp = Loop {
            ctrl: Ctrl::new(params)?,
            clock: TickClock::new(PERIOD_S),
            est: Est::new(est_params, model)?,
            u_max,
            cfg,
            n: Counters::default(),
            pending: None,
            out: Output::zeros(),
            since_valid: 0,
            tripped: false,
            anchor: false,
            warm: false,
            duty: [0; 3],
            held: [0; 3],
            last_seq: 0,
            tx_seq: 0,
        };
        let mut cs = lp.ctrl.snapshot();
        let mut es = *lp.est.state();
        let mut n = Counters::default();
        if kept.load(&mut cs, &mut es, &mut n) {
            if lp.ctrl.restore(cs).is_ok() && lp.est.restore(es).is_ok() {
                lp.n = n;
                lp.warm = true;
                lp.anchor = true;
            } else {
                lp.ctrl.reset();
                lp.est.reset();
            }
        }
        Ok(lp)
    }

    /// Whether this boot was warm.
    pub fn warm(&self) -> bool {
        self.warm
    }

    /// The controller (read only).
    pub fn ctrl(&self) -> &Ctrl {
        &self.ctrl
    }

    /// The estimator (read only).
    pub fn est(&self) -> &Est {
        &self.est
    }

    /// The HELLO payload of this boot into `buf`; its length.
    pub fn hello(&mut self, buf: &mut [u8]) -> usize {
        let seq = self.next_seq();
        wire::hello_payload(seq, self.warm, self.cfg.imp, self.cfg.case, buf)
    }

    fn next_seq(&mut self) -> u16 {
        let s = self.tx_seq;
        self.tx_seq = s.wrapping_add(1);
        s
    }

    /// Counts a dropped frame.
    pub fn frame_error(&mut self) {
        self.n.frame_errors = self.n.frame_errors.saturating_add(1);
    }

    /// Takes a decoded host frame: a SENSOR frame waits for the period, a COMMAND acts.
    /// `true` for a TICK (the caller runs [`Self::period`]).
    pub fn on_frame(&mut self, f: HostFrame, kept: &mut Retained) -> bool {
        match f {
            HostFrame::Sensor(s) => {
                self.pending = Some(s);
                false
            }
            HostFrame::Tick { .. } => true,
            HostFrame::Command { .. } => {
                kept.forget();
                false
            }
        }
    }

    /// [`Self::on_frame`] of a decoded payload and its CRC-32 (what the receiver hands
    /// over): a SENSOR frame is parsed into the pending slot where it lies. `Err` for a
    /// frame to drop (the caller counts it).
    #[inline(always)]
    pub fn on_payload(
        &mut self,
        p: &[u8],
        sum: Crc32,
        kept: &mut Retained,
    ) -> Result<bool, FrameError> {
        Ok(match wire::parse_host_into(p, sum, &mut self.pending)? {
            Parsed::Sensor => false,
            Parsed::Tick { .. } => true,
            Parsed::Command { .. } => {
                kept.forget();
                false
            }
        })
    }

    /// After a warm boot or a watchdog trip: the encoders' and the clock's reference
    /// become the pending frame's; no step. `true` if it took. Out of line, so that its
    /// copy of the estimator's state is not on the stack of the step's path.
    #[inline(never)]
    fn reanchor(&mut self, now: u32) -> bool {
        let Some(s) = &self.pending else {
            return false;
        };
        let mut es = *self.est.state();
        es.counts_prev = s.enc.map(|e| e as u32);
        es.ticks_prev = now;
        if self.est.restore(es).is_err() {
            return false;
        }
        self.clock.reset();
        let _ = self.clock.interval(now);
        self.anchor = false;
        self.last_seq = s.seq;
        true
    }

    /// Estimator update and controller step on the pending frame, read where it lies
    /// (not copied out); `true` if both accepted it (the duties are then the step's).
    #[inline(never)]
    fn step_on(&mut self, now: u32, kept: &mut Retained, st: &mut u16, ratio: &mut f32) -> bool {
        let Some(s) = &self.pending else {
            return false;
        };
        let inp = est_input(s, self.duty, self.u_max);
        let e = match self.est.update_at_ticks(now, PERIOD_S, &inp) {
            Ok(e) => e,
            Err(_) => {
                *st |= status::EST_REJECT;
                return false;
            }
        };
        let dt = self.clock.interval(now).unwrap_or(0.0);
        let input = Input {
            dt,
            xi: e.xi,
            xi_dot: e.xi_dot,
            xi_d: Vector3::from(s.q_d),
            xi_d_dot: Vector3::from(s.dq_d),
            xi_d_ddot: Vector3::from(s.ddq_d),
        };
        // Written in place, not moved out of a result (a copy of the whole output).
        if self.ctrl.step_into(&input, &mut self.out).is_err() {
            *st |= status::CTL_REJECT;
            return false;
        }
        let o = &self.out;
        for i in 0..3 {
            self.duty[i] = duty_of(o.u[i], self.u_max);
            let r = o.e[i].abs() / o.rho[i];
            if r > *ratio {
                *ratio = r;
            }
        }
        if o.traction_limited {
            *st |= status::TRACTION_LIMITED;
        }
        self.last_seq = s.seq;
        if now.is_multiple_of(SNAPSHOT_EVERY) {
            kept.save(self.ctrl.state(), self.est.state(), &self.n);
        }
        true
    }

    /// One control period: the ACTUATOR frame to write.
    pub fn period(&mut self, kept: &mut Retained) -> Actuator {
        self.n.period = self.n.period.wrapping_add(1);
        let now = self.n.period;
        let mut st = if self.warm { status::WARM } else { 0 };
        let mut ratio = 0.0f32;
        let mut fed = false;
        // The pending frame is used in place and then dropped (as `take` would).
        match &self.pending {
            None => st |= status::STALE,
            Some(_) if self.anchor && self.est.state().steps > 0 => {
                fed = self.reanchor(now);
                st |= status::EST_REJECT;
            }
            Some(_) => {
                self.anchor = false;
                fed = self.step_on(now, kept, &mut st, &mut ratio);
            }
        }
        self.pending = None;
        if fed {
            self.since_valid = 0;
            self.tripped = false;
        } else {
            self.since_valid = self.since_valid.saturating_add(1);
            if self.cfg.watchdog && self.since_valid > HOLD_PERIODS {
                if !self.tripped {
                    self.tripped = true;
                    self.anchor = true;
                    self.held = self.duty;
                    self.n.wd_trips = self.n.wd_trips.saturating_add(1);
                }
                st |= status::HOLD;
                let k = self.since_valid - HOLD_PERIODS;
                if k < RAMP_PERIODS {
                    st |= status::RAMP;
                    let left = (RAMP_PERIODS - k) as i32;
                    self.duty = self
                        .held
                        .map(|h| (i32::from(h) * left / RAMP_PERIODS as i32) as i16);
                } else {
                    self.duty = [0; 3];
                }
            }
        }
        Actuator {
            seq: self.next_seq(),
            seq_echo: self.last_seq,
            duty: self.duty,
            status: st,
            xi_ratio: ratio,
            frame_errors: self.n.frame_errors,
            wd_trips: self.n.wd_trips,
        }
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_traj;
