//! The controller the firmware runs, and the trace it replays.
//!
//! Both the firmware (thumbv7em-none-eabihf) and the host tool link this crate
//! with `omrctl-core` built `default-features = false`, so `sin`, `exp`, …
//! come from the `libm` crate on both sides and outputs can be compared bit for
//! bit. Everything target-specific stays out of here.
//!
//! # Trace format (little-endian)
//!
//! ```text
//! header, 16 bytes:
//!   magic  "OMRT"
//!   u16    version (1)
//!   u16    floats per record (19)
//!   u32    number of records N
//!   u32    paper case (1 or 2)
//! N records of 19 f32:
//!   t, xi[3], xi_dot[3], xi_d[3], xi_d_dot[3], xi_d_ddot[3],  <- the Input
//!   u[3]                                                      <- expected output
//! ```
#![no_std]

pub use nalgebra::Vector3;
pub use omrctl_core::{Input, Output, PaperCase, ParamError, StepError};

/// The controller the firmware runs: the paper's (per-axis FLS, 45 rules) in f32.
pub type Ctrl = omrctl_core::PaperController<f32>;
/// Its runtime state (what a warm start would save).
pub type CtrlState = omrctl_core::State<f32, 45>;

/// The controller for `case`, in its initial state.
pub fn controller(case: PaperCase) -> Result<Ctrl, ParamError> {
    Ctrl::new(omrctl_core::PaperParams::<f32>::paper(case))
}

pub const MAGIC: [u8; 4] = *b"OMRT";
pub const VERSION: u16 = 1;
pub const HEADER_BYTES: usize = 16;
pub const FLOATS: usize = 19;
pub const RECORD_BYTES: usize = FLOATS * 4;

/// A trace header was not what this code reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TraceError {
    Magic,
    Version,
    RecordLen,
    Length,
    Case,
}

/// One recorded step: the input and the output the host computed for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    pub input: Input<f32>,
    pub u: Vector3<f32>,
}

impl Record {
    pub fn to_floats(&self) -> [f32; FLOATS] {
        let i = &self.input;
        let mut f = [0.0f32; FLOATS];
        f[0] = i.t;
        for (k, v) in [&i.xi, &i.xi_dot, &i.xi_d, &i.xi_d_dot, &i.xi_d_ddot, &self.u].iter().enumerate() {
            f[1 + 3 * k..4 + 3 * k].copy_from_slice(v.as_slice());
        }
        f
    }

    pub fn from_floats(f: &[f32; FLOATS]) -> Self {
        let v = |k: usize| Vector3::new(f[1 + 3 * k], f[2 + 3 * k], f[3 + 3 * k]);
        Record {
            input: Input { t: f[0], xi: v(0), xi_dot: v(1), xi_d: v(2), xi_d_dot: v(3), xi_d_ddot: v(4) },
            u: v(5),
        }
    }

    pub fn write_le(&self, out: &mut [u8; RECORD_BYTES]) {
        for (chunk, x) in out.chunks_exact_mut(4).zip(self.to_floats()) {
            chunk.copy_from_slice(&x.to_le_bytes());
        }
    }
}

/// A trace in memory (e.g. `include_bytes!`): checked header, records on demand.
#[derive(Clone, Copy)]
pub struct Trace<'a> {
    pub case: PaperCase,
    body: &'a [u8],
}

impl<'a> Trace<'a> {
    pub fn parse(bytes: &'a [u8]) -> Result<Self, TraceError> {
        if bytes.len() < HEADER_BYTES || bytes[..4] != MAGIC {
            return Err(TraceError::Magic);
        }
        let u16_at = |o: usize| u16::from_le_bytes([bytes[o], bytes[o + 1]]);
        let u32_at = |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        if u16_at(4) != VERSION {
            return Err(TraceError::Version);
        }
        if u16_at(6) as usize != FLOATS {
            return Err(TraceError::RecordLen);
        }
        let n = u32_at(8) as usize;
        let case = match u32_at(12) {
            1 => PaperCase::Case1,
            2 => PaperCase::Case2,
            _ => return Err(TraceError::Case),
        };
        let body = &bytes[HEADER_BYTES..];
        if body.len() != n * RECORD_BYTES {
            return Err(TraceError::Length);
        }
        Ok(Trace { case, body })
    }

    pub fn len(&self) -> usize {
        self.body.len() / RECORD_BYTES
    }

    pub fn is_empty(&self) -> bool {
        self.body.is_empty()
    }

    pub fn records(&self) -> impl Iterator<Item = Record> + 'a {
        self.body.chunks_exact(RECORD_BYTES).map(|c| {
            let mut f = [0.0f32; FLOATS];
            for (x, b) in f.iter_mut().zip(c.chunks_exact(4)) {
                *x = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            }
            Record::from_floats(&f)
        })
    }
}

/// The header for `n` records of `case`.
pub fn header(n: u32, case: PaperCase) -> [u8; HEADER_BYTES] {
    let mut h = [0u8; HEADER_BYTES];
    h[..4].copy_from_slice(&MAGIC);
    h[4..6].copy_from_slice(&VERSION.to_le_bytes());
    h[6..8].copy_from_slice(&(FLOATS as u16).to_le_bytes());
    h[8..12].copy_from_slice(&n.to_le_bytes());
    let c: u32 = match case {
        PaperCase::Case1 => 1,
        PaperCase::Case2 => 2,
    };
    h[12..16].copy_from_slice(&c.to_le_bytes());
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_round_trips_bit_for_bit() {
        let rec = Record {
            input: Input {
                t: 0.005,
                xi: Vector3::new(0.1, -0.0, f32::MIN_POSITIVE / 2.0),
                xi_dot: Vector3::new(1.0, 2.0, 3.0),
                xi_d: Vector3::new(0.5, 0.0, 0.0),
                xi_d_dot: Vector3::new(0.0, 0.2, 0.0),
                xi_d_ddot: Vector3::new(-0.08, 0.0, 0.0),
            },
            u: Vector3::new(12.0, -11.5, 1e-30),
        };
        let mut bytes = [0u8; HEADER_BYTES + 2 * RECORD_BYTES];
        bytes[..HEADER_BYTES].copy_from_slice(&header(2, PaperCase::Case2));
        let mut r = [0u8; RECORD_BYTES];
        rec.write_le(&mut r);
        bytes[HEADER_BYTES..HEADER_BYTES + RECORD_BYTES].copy_from_slice(&r);
        bytes[HEADER_BYTES + RECORD_BYTES..].copy_from_slice(&r);
        let tr = Trace::parse(&bytes).unwrap();
        assert_eq!(tr.case, PaperCase::Case2);
        assert_eq!(tr.len(), 2);
        for got in tr.records() {
            assert_eq!(got.to_floats().map(f32::to_bits), rec.to_floats().map(f32::to_bits));
        }
        assert_eq!(Trace::parse(&bytes[..bytes.len() - 1]).err(), Some(TraceError::Length));
        let mut bad = bytes;
        bad[0] = b'X';
        assert_eq!(Trace::parse(&bad).err(), Some(TraceError::Magic));
    }

    #[test]
    fn paper_controller_steps_on_the_host() {
        let mut c = controller(PaperCase::Case1).unwrap();
        let out = c
            .step(&Input {
                t: 0.0,
                xi: Vector3::new(0.1, 0.1, 0.1),
                xi_dot: Vector3::zeros(),
                xi_d: Vector3::new(0.5, 0.0, 0.0),
                xi_d_dot: Vector3::new(0.0, 0.2, 0.0),
                xi_d_ddot: Vector3::new(-0.08, 0.0, 0.0),
            })
            .unwrap();
        assert!(out.u.iter().all(|u| u.is_finite() && u.abs() <= 12.0));
    }
}
