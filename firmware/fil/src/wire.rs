//! The frames of the link: `payload = header | body | crc`, little endian, where
//! `header = kind u8, seq u16` and `crc` is CRC-32/IEEE (zlib's) of header | body. On the
//! wire every frame is `COBS(payload)` followed by one 0x00 ([`crate::cobs`]).

use crate::cobs;
use omrctl_core::crc::Crc32;

/// host → firmware: one period's sensor readings and reference.
pub const SENSOR: u8 = 0x01;
/// host → firmware: one period's sensor readings and a trajectory choice with the
/// period index since its start; the firmware computes the reference ([`crate::traj`]).
pub const SENSOR_TRAJ: u8 = 0x02;
/// host → firmware: the control period's timer interrupt in lockstep mode.
pub const TICK: u8 = 0x03;
/// host → firmware: a command (`op`).
pub const COMMAND: u8 = 0x04;
/// firmware → host: one period's outputs.
pub const ACTUATOR: u8 = 0x81;
/// firmware → host: sent once after every boot.
pub const HELLO: u8 = 0x82;

/// Bytes of the header (kind, seq).
pub const HEADER: usize = 3;
/// Bytes of the CRC.
pub const CRC: usize = 4;
/// Body bytes of a SENSOR frame.
pub const SENSOR_BODY: usize = 65;
/// Body bytes of a SENSOR_TRAJ frame with a fix: enc, gyro, fix_valid = 1, fix, traj u8,
/// k u32.
pub const SENSOR_TRAJ_BODY: usize = 34;
/// Body bytes of a SENSOR_TRAJ frame without a fix: enc, gyro, fix_valid = 0, traj, k.
pub const SENSOR_TRAJ_BODY_NO_FIX: usize = 22;
/// Body bytes of an ACTUATOR frame.
pub const ACTUATOR_BODY: usize = 18;
/// Body bytes of a HELLO frame (boot, version, impl, case).
pub const HELLO_BODY: usize = 4;
/// Body bytes of a COMMAND frame.
pub const COMMAND_BODY: usize = 1;
/// COMMAND op: forget the kept snapshot (the next boot is cold).
pub const OP_FORGET: u8 = 1;
/// The link version HELLO reports: 2 since SENSOR_TRAJ (a version-1 firmware drops it).
pub const VERSION: u8 = 2;
/// The largest encoded frame, delimiter included.
pub const MAX_FRAME: usize = cobs::MAX_ENCODED + 1;

/// Status bits of an ACTUATOR frame.
pub mod status {
    /// Watchdog: the controller is held (no step).
    pub const HOLD: u16 = 1 << 0;
    /// The outputs are ramping to zero.
    pub const RAMP: u16 = 1 << 1;
    /// The traction limit scaled this step's forces.
    pub const TRACTION_LIMITED: u16 = 1 << 2;
    /// The estimator refused this frame's data (or only re-anchored on it).
    pub const EST_REJECT: u16 = 1 << 3;
    /// The step was refused; outputs held.
    pub const CTL_REJECT: u16 = 1 << 4;
    /// Booted warm (from the kept snapshot).
    pub const WARM: u16 = 1 << 5;
    /// No valid sensor frame this period.
    pub const STALE: u16 = 1 << 6;
}

/// One SENSOR frame's contents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensor {
    /// The frame's sequence number.
    pub seq: u16,
    /// Cumulative encoder counts, wheels 1..3.
    pub enc: [i32; 3],
    /// Yaw rate (rad/s).
    pub gyro: f32,
    /// A pose fix (x, y, θ), if the frame carries one.
    pub fix: Option<[f32; 3]>,
    /// The reference ξ_d, ξ̇_d, ξ̈_d at this period's time.
    pub q_d: [f32; 3],
    pub dq_d: [f32; 3],
    pub ddq_d: [f32; 3],
}

/// One SENSOR_TRAJ frame's contents (the host's side; the firmware parses it into a
/// [`Sensor`] with the reference computed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorTraj {
    pub seq: u16,
    pub enc: [i32; 3],
    pub gyro: f32,
    pub fix: Option<[f32; 3]>,
    /// The trajectory choice ([`crate::traj::TRAJ_CIRCLE`]).
    pub traj: u8,
    /// Periods since the trajectory's start: t = k · 1 ms.
    pub k: u32,
}

/// One ACTUATOR frame's contents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator {
    pub seq: u16,
    /// seq of the last valid SENSOR frame used.
    pub seq_echo: u16,
    /// Duties in Q15: `u_i = duty_i · u_max / 32767`.
    pub duty: [i16; 3],
    /// [`status`] bits.
    pub status: u16,
    /// `max_i |e_i| / ρ_i` of this step, 0 when no step was taken.
    pub xi_ratio: f32,
    /// Frames dropped so far (saturating).
    pub frame_errors: u16,
    /// Watchdog trips so far.
    pub wd_trips: u16,
}

/// A decoded host → firmware frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HostFrame {
    Sensor(Sensor),
    Tick { seq: u16 },
    Command { seq: u16, op: u8 },
}

/// Why a frame was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Longer than a frame can be.
    TooLong,
    /// The COBS decode failed.
    Cobs,
    /// The CRC does not match.
    Crc,
    /// Unknown kind, or a length that is wrong for the kind.
    Kind,
    /// A field holds no value of it (fix_valid not 0/1, unknown op).
    Field,
}

// Inlined, so that at the constant offsets into a payload of known length the checks fold.
#[inline(always)]
fn le16(b: &[u8], at: usize) -> u16 {
    match b.get(at..at + 2) {
        Some(&[x, y]) => u16::from_le_bytes([x, y]),
        _ => 0,
    }
}

#[inline(always)]
fn le32(b: &[u8], at: usize) -> u32 {
    match b.get(at..at + 4) {
        Some(&[a, x, y, z]) => u32::from_le_bytes([a, x, y, z]),
        _ => 0,
    }
}

#[inline(always)]
fn f3(b: &[u8], at: usize) -> [f32; 3] {
    [0, 1, 2].map(|i| f32::from_bits(le32(b, at + 4 * i)))
}

/// CRC-32 of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut c = Crc32::new();
    c.update(bytes);
    c.finish()
}

/// The optional pose fix of a SENSOR or SENSOR_TRAJ body at `b`.
#[inline(always)]
fn fix_of(p: &[u8], b: usize) -> Result<Option<[f32; 3]>, FrameError> {
    match p.get(b + 16).copied() {
        Some(0) => Ok(None),
        Some(1) => Ok(Some(f3(p, b + 17))),
        _ => Err(FrameError::Field),
    }
}

/// Parses one COBS-decoded payload (host → firmware).
pub fn parse_host(p: &[u8]) -> Result<HostFrame, FrameError> {
    let mut sum = Crc32::new();
    sum.update(p);
    parse_host_summed(p, sum)
}

/// What a host frame is, once parsed by [`parse_host_into`] (a SENSOR frame's fields are
/// in the slot it was given).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parsed {
    Sensor,
    Tick { seq: u16 },
    Command { seq: u16, op: u8 },
}

/// [`parse_host`] of `p`, given `sum`, a CRC-32 run over all of `p` (the receiver's
/// decode computes it as it goes): the CRC holds exactly when the sum of the payload
/// with its own CRC is the residue ([`omrctl_core::crc::RESIDUE`]).
pub fn parse_host_summed(p: &[u8], sum: Crc32) -> Result<HostFrame, FrameError> {
    let mut slot = None;
    match parse_host_into(p, sum, &mut slot)? {
        Parsed::Sensor => slot.map(HostFrame::Sensor).ok_or(FrameError::Kind),
        Parsed::Tick { seq } => Ok(HostFrame::Tick { seq }),
        Parsed::Command { seq, op } => Ok(HostFrame::Command { seq, op }),
    }
}

/// [`parse_host_summed`] with a SENSOR frame's fields written into `slot` where it lies
/// (the loop's pending frame: no copy of the frame on its way there). `slot` is written
/// only when the frame is a valid SENSOR or SENSOR_TRAJ frame.
#[inline(always)]
pub fn parse_host_into(
    p: &[u8],
    sum: Crc32,
    slot: &mut Option<Sensor>,
) -> Result<Parsed, FrameError> {
    if p.len() < HEADER + CRC {
        return Err(FrameError::Kind);
    }
    let n = p.len() - CRC;
    if sum.finish() != omrctl_core::crc::RESIDUE {
        return Err(FrameError::Crc);
    }
    let kind = p.first().copied().unwrap_or(0);
    let seq = le16(p, 1);
    let body = n - HEADER;
    let b = HEADER;
    match (kind, body) {
        (SENSOR, SENSOR_BODY) => {
            // As an array: its length is then known where the fields are read.
            let Ok(p) = <&[u8; HEADER + SENSOR_BODY + CRC]>::try_from(p) else {
                return Err(FrameError::Kind);
            };
            let fix = fix_of(p, b)?;
            *slot = Some(Sensor {
                seq,
                enc: [0, 1, 2].map(|i| le32(p, b + 4 * i) as i32),
                gyro: f32::from_bits(le32(p, b + 12)),
                fix,
                q_d: f3(p, b + 29),
                dq_d: f3(p, b + 41),
                ddq_d: f3(p, b + 53),
            });
            Ok(Parsed::Sensor)
        }
        (SENSOR_TRAJ, SENSOR_TRAJ_BODY | SENSOR_TRAJ_BODY_NO_FIX) => {
            // The fix's 12 bytes are there exactly when fix_valid = 1.
            let with_fix = body == SENSOR_TRAJ_BODY;
            let fix = match (p.get(b + 16).copied(), with_fix) {
                (Some(0), false) => None,
                (Some(1), true) => Some(f3(p, b + 17)),
                _ => return Err(FrameError::Field),
            };
            let at = if with_fix { b + 29 } else { b + 17 };
            let traj = p.get(at).copied().unwrap_or(0);
            let Some([q_d, dq_d, ddq_d]) = crate::traj::reference(traj, le32(p, at + 1)) else {
                return Err(FrameError::Field);
            };
            *slot = Some(Sensor {
                seq,
                enc: [0, 1, 2].map(|i| le32(p, b + 4 * i) as i32),
                gyro: f32::from_bits(le32(p, b + 12)),
                fix,
                q_d,
                dq_d,
                ddq_d,
            });
            Ok(Parsed::Sensor)
        }
        (TICK, 0) => Ok(Parsed::Tick { seq }),
        (COMMAND, COMMAND_BODY) => match p.get(b).copied() {
            Some(OP_FORGET) => Ok(Parsed::Command { seq, op: OP_FORGET }),
            _ => Err(FrameError::Field),
        },
        _ => Err(FrameError::Kind),
    }
}

/// A payload being written.
struct Put<'a> {
    buf: &'a mut [u8],
    n: usize,
}

impl Put<'_> {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            if let Some(s) = self.buf.get_mut(self.n) {
                *s = x;
            }
            self.n += 1;
        }
    }
    fn finish(mut self) -> usize {
        let c = crc32(self.buf.get(..self.n).unwrap_or(&[]));
        self.bytes(&c.to_le_bytes());
        self.n
    }
}

/// COBS-encodes `payload` into `out` with the delimiter; the bytes written (0 if `out` is
/// too short).
pub fn frame(payload: &[u8], out: &mut [u8]) -> usize {
    match cobs::encode(payload, out) {
        Some(n) => match out.get_mut(n) {
            Some(d) => {
                *d = 0;
                n + 1
            }
            None => 0,
        },
        None => 0,
    }
}

/// Bytes of an ACTUATOR payload (header, body, CRC).
pub const ACTUATOR_PAYLOAD: usize = HEADER + ACTUATOR_BODY + CRC;

/// `bytes` into `p` at `at` (constant offsets into a fixed array: after inlining, stores
/// without checks, and every byte of the payload written once).
#[inline(always)]
fn put_at<const N: usize>(p: &mut [u8; ACTUATOR_PAYLOAD], at: usize, bytes: [u8; N]) {
    for (i, b) in bytes.into_iter().enumerate() {
        if let Some(x) = p.get_mut(at + i) {
            *x = b;
        }
    }
}

/// The payload of an ACTUATOR frame: what the loop writes every period, built at fixed
/// offsets (no zero-filled buffer, no per-byte cursor).
pub fn actuator_bytes(a: &Actuator) -> [u8; ACTUATOR_PAYLOAD] {
    let mut p = [0u8; ACTUATOR_PAYLOAD];
    put_at(&mut p, 0, [ACTUATOR]);
    put_at(&mut p, 1, a.seq.to_le_bytes());
    put_at(&mut p, 3, a.seq_echo.to_le_bytes());
    put_at(&mut p, 5, a.duty[0].to_le_bytes());
    put_at(&mut p, 7, a.duty[1].to_le_bytes());
    put_at(&mut p, 9, a.duty[2].to_le_bytes());
    put_at(&mut p, 11, a.status.to_le_bytes());
    put_at(&mut p, 13, a.xi_ratio.to_bits().to_le_bytes());
    put_at(&mut p, 17, a.frame_errors.to_le_bytes());
    put_at(&mut p, 19, a.wd_trips.to_le_bytes());
    let c = crc32(p.get(..HEADER + ACTUATOR_BODY).unwrap_or(&[]));
    put_at(&mut p, HEADER + ACTUATOR_BODY, c.to_le_bytes());
    p
}

/// The payload of an ACTUATOR frame into `buf` ([`actuator_bytes`]); its length (0 if
/// `buf` is too short).
pub fn actuator_payload(a: &Actuator, buf: &mut [u8]) -> usize {
    match buf.get_mut(..ACTUATOR_PAYLOAD) {
        Some(b) => {
            b.copy_from_slice(&actuator_bytes(a));
            ACTUATOR_PAYLOAD
        }
        None => 0,
    }
}

/// The payload of a HELLO frame into `buf`; its length.
pub fn hello_payload(seq: u16, warm: bool, imp: u8, case: u8, buf: &mut [u8]) -> usize {
    let mut w = Put { buf, n: 0 };
    w.bytes(&[HELLO]);
    w.bytes(&seq.to_le_bytes());
    w.bytes(&[warm as u8, VERSION, imp, case]);
    w.finish()
}

/// The payload of a SENSOR frame into `buf`; its length (the host's side, for tools and
/// tests).
pub fn sensor_payload(s: &Sensor, buf: &mut [u8]) -> usize {
    let mut w = Put { buf, n: 0 };
    w.bytes(&[SENSOR]);
    w.bytes(&s.seq.to_le_bytes());
    for e in s.enc {
        w.bytes(&e.to_le_bytes());
    }
    w.bytes(&s.gyro.to_bits().to_le_bytes());
    w.bytes(&[s.fix.is_some() as u8]);
    for v in [s.fix.unwrap_or([0.0; 3]), s.q_d, s.dq_d, s.ddq_d] {
        for x in v {
            w.bytes(&x.to_bits().to_le_bytes());
        }
    }
    w.finish()
}

/// The payload of a SENSOR_TRAJ frame into `buf`; its length (the host's side).
pub fn sensor_traj_payload(s: &SensorTraj, buf: &mut [u8]) -> usize {
    let mut w = Put { buf, n: 0 };
    w.bytes(&[SENSOR_TRAJ]);
    w.bytes(&s.seq.to_le_bytes());
    for e in s.enc {
        w.bytes(&e.to_le_bytes());
    }
    w.bytes(&s.gyro.to_bits().to_le_bytes());
    w.bytes(&[s.fix.is_some() as u8]);
    for x in s.fix.iter().flatten() {
        w.bytes(&x.to_bits().to_le_bytes());
    }
    w.bytes(&[s.traj]);
    w.bytes(&s.k.to_le_bytes());
    w.finish()
}

/// The payload of a TICK or COMMAND frame (`op` = None for TICK); its length.
pub fn tick_payload(seq: u16, op: Option<u8>, buf: &mut [u8]) -> usize {
    let mut w = Put { buf, n: 0 };
    match op {
        None => w.bytes(&[TICK]),
        Some(o) => {
            w.bytes(&[COMMAND]);
            w.bytes(&seq.to_le_bytes());
            w.bytes(&[o]);
            return w.finish();
        }
    }
    w.bytes(&seq.to_le_bytes());
    w.finish()
}

/// Parses a firmware → host payload: `Ok(Some(a))` for ACTUATOR, `Ok(None)` for a valid
/// HELLO (the host's side, for tools and tests).
pub fn parse_actuator(p: &[u8]) -> Result<Option<Actuator>, FrameError> {
    if p.len() < HEADER + CRC {
        return Err(FrameError::Kind);
    }
    let n = p.len() - CRC;
    if crc32(p.get(..n).unwrap_or(&[])) != le32(p, n) {
        return Err(FrameError::Crc);
    }
    let b = HEADER;
    match (p.first().copied(), n - HEADER) {
        (Some(ACTUATOR), ACTUATOR_BODY) => Ok(Some(Actuator {
            seq: le16(p, 1),
            seq_echo: le16(p, b),
            duty: [0, 1, 2].map(|i| le16(p, b + 2 + 2 * i) as i16),
            status: le16(p, b + 8),
            xi_ratio: f32::from_bits(le32(p, b + 10)),
            frame_errors: le16(p, b + 14),
            wd_trips: le16(p, b + 16),
        })),
        (Some(HELLO), HELLO_BODY) => Ok(None),
        _ => Err(FrameError::Kind),
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    fn sensor() -> Sensor {
        Sensor {
            seq: 0xBEEF,
            enc: [1, -2, i32::MIN],
            gyro: -0.25,
            fix: Some([1.0, 2.0, -3.0]),
            q_d: [0.1, 0.2, 0.3],
            dq_d: [0.0, -0.0, 1e-30],
            ddq_d: [5.0, 6.0, 7.0],
        }
    }

    #[test]
    fn crc_is_zlibs() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn sensor_frames_round_trip_with_their_lengths() {
        let mut buf = [0u8; 96];
        let n = sensor_payload(&sensor(), &mut buf);
        assert_eq!(n, HEADER + SENSOR_BODY + CRC);
        assert_eq!(parse_host(&buf[..n]), Ok(HostFrame::Sensor(sensor())));
        let s = Sensor {
            fix: None,
            ..sensor()
        };
        let n = sensor_payload(&s, &mut buf);
        assert_eq!(parse_host(&buf[..n]), Ok(HostFrame::Sensor(s)));
        let n = tick_payload(7, None, &mut buf);
        assert_eq!(n, 7);
        assert_eq!(parse_host(&buf[..n]), Ok(HostFrame::Tick { seq: 7 }));
        let n = tick_payload(8, Some(OP_FORGET), &mut buf);
        assert_eq!(
            parse_host(&buf[..n]),
            Ok(HostFrame::Command { seq: 8, op: 1 })
        );
        let n = tick_payload(8, Some(9), &mut buf);
        assert_eq!(parse_host(&buf[..n]), Err(FrameError::Field), "unknown op");
    }

    /// The pending slot is written only by a valid SENSOR frame: a TICK, a frame with a
    /// bad CRC and one with a bad field leave what it held.
    #[test]
    fn the_slot_is_written_only_by_a_valid_sensor_frame() {
        let summed = |p: &[u8]| {
            let mut c = Crc32::new();
            c.update(p);
            c
        };
        let held = Sensor {
            seq: 99,
            fix: None,
            ..sensor()
        };
        let new = sensor();
        let mut buf = [0u8; 96];
        let mut slot = Some(held);
        let n = tick_payload(7, None, &mut buf);
        assert_eq!(
            parse_host_into(&buf[..n], summed(&buf[..n]), &mut slot),
            Ok(Parsed::Tick { seq: 7 })
        );
        assert_eq!(slot, Some(held));
        let n = sensor_payload(&new, &mut buf);
        buf[HEADER + 5] ^= 0x10;
        assert_eq!(
            parse_host_into(&buf[..n], summed(&buf[..n]), &mut slot),
            Err(FrameError::Crc)
        );
        assert_eq!(slot, Some(held));
        let n = sensor_payload(&new, &mut buf);
        buf[HEADER + 16] = 2; // fix_valid neither 0 nor 1, under a valid CRC
        let c = crc32(&buf[..n - CRC]);
        buf[n - CRC..n].copy_from_slice(&c.to_le_bytes());
        assert_eq!(
            parse_host_into(&buf[..n], summed(&buf[..n]), &mut slot),
            Err(FrameError::Field)
        );
        assert_eq!(slot, Some(held));
        let n = sensor_payload(&new, &mut buf);
        assert_eq!(
            parse_host_into(&buf[..n], summed(&buf[..n]), &mut slot),
            Ok(Parsed::Sensor)
        );
        assert_eq!(slot, Some(new));
    }

    fn traj() -> SensorTraj {
        SensorTraj {
            seq: 0x0102,
            enc: [7, -8, 9],
            gyro: 0.5,
            fix: Some([1.0, 2.0, -3.0]),
            traj: crate::traj::TRAJ_CIRCLE,
            k: 1234,
        }
    }

    /// A fixed vector of the kind (the Python codec's test holds the same bytes), its
    /// parse into the reference computed on board, and the refusals.
    #[test]
    fn sensor_traj_frames_carry_the_choice_and_its_time() {
        let mut buf = [0u8; 96];
        let n = sensor_traj_payload(&traj(), &mut buf);
        assert_eq!(n, HEADER + SENSOR_TRAJ_BODY + CRC);
        let mut f = [0u8; MAX_FRAME];
        let m = frame(&buf[..n], &mut f);
        let hex: std::string::String = f[..m].iter().map(|b| std::format!("{b:02x}")).collect();
        assert_eq!(hex, SENSOR_TRAJ_VECTOR);
        let [q_d, dq_d, ddq_d] = crate::traj::reference(1, 1234).unwrap();
        let want = Sensor {
            seq: 0x0102,
            enc: [7, -8, 9],
            gyro: 0.5,
            fix: Some([1.0, 2.0, -3.0]),
            q_d,
            dq_d,
            ddq_d,
        };
        assert_eq!(parse_host(&buf[..n]), Ok(HostFrame::Sensor(want)));
        for t in [0u8, 2, 0xFF] {
            let n = sensor_traj_payload(&SensorTraj { traj: t, ..traj() }, &mut buf);
            assert_eq!(parse_host(&buf[..n]), Err(FrameError::Field), "traj {t}");
        }
        // fix_valid must match the body's length: 34 with a fix, 22 without.
        let none = SensorTraj {
            fix: None,
            ..traj()
        };
        let n = sensor_traj_payload(&none, &mut buf);
        assert_eq!(n, HEADER + SENSOR_TRAJ_BODY_NO_FIX + CRC);
        let [q_d, dq_d, ddq_d] = crate::traj::reference(1, 1234).unwrap();
        let want_none = Sensor {
            seq: 0x0102,
            enc: [7, -8, 9],
            gyro: 0.5,
            fix: None,
            q_d,
            dq_d,
            ddq_d,
        };
        assert_eq!(parse_host(&buf[..n]), Ok(HostFrame::Sensor(want_none)));
        for (s, bad_fix) in [(traj(), 0u8), (traj(), 2), (none, 1), (none, 0xFF)] {
            let n = sensor_traj_payload(&s, &mut buf);
            buf[HEADER + 16] = bad_fix;
            let c = crc32(&buf[..n - CRC]);
            buf[n - CRC..n].copy_from_slice(&c.to_le_bytes());
            assert_eq!(parse_host(&buf[..n]), Err(FrameError::Field), "{bad_fix}");
        }
        for i in 0..n {
            for bit in 0..8 {
                let n = sensor_traj_payload(&traj(), &mut buf);
                buf[i] ^= 1 << bit;
                assert!(parse_host(&buf[..n]).is_err(), "byte {i} bit {bit}");
            }
        }
    }

    /// The wire bytes of [`traj`]'s frame, COBS and delimiter included.
    pub(crate) const SENSOR_TRAJ_VECTOR: &str =
        "0502020107010106f8ffffff090101010101033f010103803f01010240010640c001d2040105b84a8f9000";

    #[test]
    fn every_single_bit_flip_is_caught() {
        let mut buf = [0u8; 96];
        let n = sensor_payload(&sensor(), &mut buf);
        for i in 0..n {
            for bit in 0..8 {
                let mut b = buf;
                b[i] ^= 1 << bit;
                assert!(parse_host(&b[..n]).is_err(), "byte {i} bit {bit}");
            }
        }
    }

    #[test]
    fn wrong_lengths_and_kinds_are_refused() {
        let mut buf = [0u8; 96];
        let n = sensor_payload(&sensor(), &mut buf);
        // Re-CRC a truncated sensor frame: valid CRC, wrong length for its kind.
        let m = n - CRC - 1;
        let c = crc32(&buf[..m]);
        buf[m..m + 4].copy_from_slice(&c.to_le_bytes());
        assert_eq!(parse_host(&buf[..m + 4]), Err(FrameError::Kind));
        // An ACTUATOR is no host frame.
        let a = Actuator {
            seq: 1,
            seq_echo: 2,
            duty: [3, -4, 32767],
            status: 5,
            xi_ratio: 0.5,
            frame_errors: 6,
            wd_trips: 7,
        };
        let n = actuator_payload(&a, &mut buf);
        assert_eq!(n, HEADER + ACTUATOR_BODY + CRC);
        assert_eq!(parse_host(&buf[..n]), Err(FrameError::Kind));
        assert_eq!(parse_actuator(&buf[..n]), Ok(Some(a)));
    }
}
