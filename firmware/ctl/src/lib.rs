//! The controller the firmware runs, its presets, and the trace it replays.
//!
//! Both the firmware (thumbv7em-none-eabihf) and the host tool link this crate
//! with `omrctl-core` built `default-features = false`, so `sin`, `exp`, …
//! come from the `libm` crate on both sides and outputs can be compared bit for
//! bit. Everything target-specific stays out of here.
//!
//! # Trace format (little-endian)
//!
//! A trace is one or more runs back to back; each run is replayed by a fresh
//! controller of its preset and case, timed by a fresh [`TickClock`].
//!
//! ```text
//! run header, 28 bytes:
//!   magic  "OMRT"
//!   u16    version (2)
//!   u16    words per record (19)
//!   u32    number of records N
//!   u32    paper case (1 or 2)
//!   u32    preset (0 = Params::paper, 1 = Params::recommended on RobotModel::paper)
//!   f32    tick period (s)
//!   u32    parameter words P (265)
//! P words: the run's parameters, every field of the core's table in its order
//!   (codec::params_to_words: f32 bits, flags 0/1, enums as the C codes)
//! N records of 19 words:
//!   u32    ticks: a free-running counter (wraps at 2^32) read at the sample
//!   f32    xi[3], xi_dot[3], xi_d[3], xi_d_dot[3], xi_d_ddot[3]  <- the Input but dt
//!   f32    u[3]                                                  <- expected output
//! ```
//!
//! The replay takes each record's `dt` from [`TickClock::interval`] on its ticks,
//! exactly as firmware reading a hardware timer would. The parameters are stored so
//! that a replay need not build every preset itself: the recommended one needs f64
//! eigenvalues, about 13 KiB of soft-float code on a Cortex-M4F.
#![no_std]

pub mod codec;

pub use nalgebra::Vector3;
pub use omrctl_core::PaperParams;
pub use omrctl_core::{Input, Output, PaperCase, ParamError, RobotModel, StepError, TickClock};

/// Length of the paper's fuzzy basis `Y_b` (45 rules).
pub const NB: usize = 45;

/// The controller the firmware runs: the paper's (per-axis FLS, 45 rules) in f32.
pub type Ctrl = omrctl_core::PaperController<f32>;
/// Its runtime state (what a warm start would save).
pub type CtrlState = omrctl_core::State<f32, 45>;

/// Which parameter set a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// `Params::paper(case)`: the paper's law (no prior, no projection).
    Paper,
    /// `Params::recommended(case, &RobotModel::paper())`: the prior, the projection box
    /// and the known damping term (deviation D9).
    Recommended,
}

impl Preset {
    /// The preset's code in a trace header.
    pub fn code(self) -> u32 {
        match self {
            Preset::Paper => 0,
            Preset::Recommended => 1,
        }
    }

    /// The preset of a trace header's code.
    pub fn from_code(code: u32) -> Option<Self> {
        match code {
            0 => Some(Preset::Paper),
            1 => Some(Preset::Recommended),
            _ => None,
        }
    }

    /// Its name, as the tools print it.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Recommended => "recommended",
        }
    }
}

/// The recommended parameters for `case` on `model`, in f32: computed in f64 and
/// rounded (`Params::cast`), as the Python bindings do for a `float32` controller, so
/// that C, Rust firmware and Python agree on every parameter bit.
/// A robot the preset cannot serve is refused with the error naming its property.
pub fn recommended(
    case: PaperCase,
    model: &RobotModel<f64>,
) -> Result<PaperParams<f32>, omrctl_core::ParamError> {
    Ok(PaperParams::<f64>::recommended(case, model)?.cast::<f32>())
}

/// The parameters of `preset` for `case`, in f32. The paper's are built in f32
/// directly: the same bits as the f64 values rounded (every value is one rounded
/// constant or one rounded f64 draw; a host test checks it).
pub fn params(preset: Preset, case: PaperCase) -> PaperParams<f32> {
    match preset {
        Preset::Paper => PaperParams::<f32>::paper(case),
        Preset::Recommended => match recommended(case, &RobotModel::paper()) {
            Ok(p) => p,
            // Section 4's robot is served (a host test runs it); the paper's preset is
            // the fallback the type asks for.
            Err(_) => PaperParams::<f32>::paper(case),
        },
    }
}

/// The controller of `preset` for `case`, in its initial state.
pub fn controller(preset: Preset, case: PaperCase) -> Result<Ctrl, ParamError> {
    Ctrl::new(params(preset, case))
}

/// The paper case's number (1 or 2), as headers and the C interface write it.
pub fn case_number(case: PaperCase) -> u32 {
    match case {
        PaperCase::Case1 => 1,
        PaperCase::Case2 => 2,
    }
}

pub const MAGIC: [u8; 4] = *b"OMRT";
pub const VERSION: u16 = 2;
pub const HEADER_BYTES: usize = 28;
pub const WORDS: usize = 19;
pub const RECORD_BYTES: usize = WORDS * 4;

/// A trace header was not what this code reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TraceError {
    Magic,
    Version,
    RecordLen,
    Length,
    Case,
    Preset,
    Period,
    /// The parameter block has another length, or a word that is no value of its field.
    Params,
}

/// One recorded step: the counter at the sample, the input without its interval (the
/// replay derives it from the ticks) and the output the host computed for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    pub ticks: u32,
    pub input: Input<f32>,
    pub u: Vector3<f32>,
}

impl Record {
    pub fn to_words(&self) -> [u32; WORDS] {
        let i = &self.input;
        let mut w = [0u32; WORDS];
        w[0] = self.ticks;
        for (k, v) in [
            &i.xi,
            &i.xi_dot,
            &i.xi_d,
            &i.xi_d_dot,
            &i.xi_d_ddot,
            &self.u,
        ]
        .iter()
        .enumerate()
        {
            for (j, x) in v.iter().enumerate() {
                w[1 + 3 * k + j] = x.to_bits();
            }
        }
        w
    }

    /// The record of `w`; `input.dt` is 0 until the replay's clock sets it.
    pub fn from_words(w: &[u32; WORDS]) -> Self {
        let v = |k: usize| {
            Vector3::new(
                f32::from_bits(w[1 + 3 * k]),
                f32::from_bits(w[2 + 3 * k]),
                f32::from_bits(w[3 + 3 * k]),
            )
        };
        Record {
            ticks: w[0],
            input: Input {
                dt: 0.0,
                xi: v(0),
                xi_dot: v(1),
                xi_d: v(2),
                xi_d_dot: v(3),
                xi_d_ddot: v(4),
            },
            u: v(5),
        }
    }

    pub fn write_le(&self, out: &mut [u8; RECORD_BYTES]) {
        for (chunk, x) in out.chunks_exact_mut(4).zip(self.to_words()) {
            chunk.copy_from_slice(&x.to_le_bytes());
        }
    }
}

/// The header of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Header {
    pub records: u32,
    pub case: PaperCase,
    pub preset: Preset,
    /// Seconds per tick of the records' counter.
    pub tick_period: f32,
}

impl Header {
    pub fn to_bytes(&self) -> [u8; HEADER_BYTES] {
        let mut h = [0u8; HEADER_BYTES];
        h[..4].copy_from_slice(&MAGIC);
        h[4..6].copy_from_slice(&VERSION.to_le_bytes());
        h[6..8].copy_from_slice(&(WORDS as u16).to_le_bytes());
        h[8..12].copy_from_slice(&self.records.to_le_bytes());
        h[12..16].copy_from_slice(&case_number(self.case).to_le_bytes());
        h[16..20].copy_from_slice(&self.preset.code().to_le_bytes());
        h[20..24].copy_from_slice(&self.tick_period.to_le_bytes());
        h[24..28].copy_from_slice(&(codec::PARAM_WORDS as u32).to_le_bytes());
        h
    }
}

/// The bytes of a run's parameter block.
pub fn params_bytes(p: &PaperParams<f32>) -> [u8; PARAM_BYTES] {
    let mut b = [0u8; PARAM_BYTES];
    for (chunk, w) in b.chunks_exact_mut(4).zip(codec::params_to_words(p)) {
        chunk.copy_from_slice(&w.to_le_bytes());
    }
    b
}

/// Bytes of a run's parameter block.
pub const PARAM_BYTES: usize = codec::PARAM_WORDS * 4;

/// One run of a trace in memory (e.g. `include_bytes!`): checked header, records on
/// demand.
#[derive(Clone, Copy)]
pub struct Trace<'a> {
    pub header: Header,
    params: &'a [u8],
    body: &'a [u8],
}

impl<'a> Trace<'a> {
    /// The first run of `bytes` and what follows it (the next runs).
    pub fn parse(bytes: &'a [u8]) -> Result<(Self, &'a [u8]), TraceError> {
        if bytes.len() < HEADER_BYTES || bytes[..4] != MAGIC {
            return Err(TraceError::Magic);
        }
        let u16_at = |o: usize| u16::from_le_bytes([bytes[o], bytes[o + 1]]);
        let u32_at =
            |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        if u16_at(4) != VERSION {
            return Err(TraceError::Version);
        }
        if u16_at(6) as usize != WORDS {
            return Err(TraceError::RecordLen);
        }
        let n = u32_at(8);
        let case = match u32_at(12) {
            1 => PaperCase::Case1,
            2 => PaperCase::Case2,
            _ => return Err(TraceError::Case),
        };
        let preset = Preset::from_code(u32_at(16)).ok_or(TraceError::Preset)?;
        let tick_period = f32::from_bits(u32_at(20));
        if !(tick_period.is_finite() && tick_period > 0.0) {
            return Err(TraceError::Period);
        }
        if u32_at(24) as usize != codec::PARAM_WORDS {
            return Err(TraceError::Params);
        }
        let rest = &bytes[HEADER_BYTES..];
        if rest.len() < PARAM_BYTES {
            return Err(TraceError::Length);
        }
        let (params, rest) = rest.split_at(PARAM_BYTES);
        let len = (n as usize)
            .checked_mul(RECORD_BYTES)
            .ok_or(TraceError::Length)?;
        if rest.len() < len {
            return Err(TraceError::Length);
        }
        let (body, rest) = rest.split_at(len);
        Ok((
            Trace {
                header: Header {
                    records: n,
                    case,
                    preset,
                    tick_period,
                },
                params,
                body,
            },
            rest,
        ))
    }

    /// The run's parameters (not validated: `Controller::new` does that).
    pub fn params(&self) -> Result<PaperParams<f32>, TraceError> {
        let mut w = [0u32; codec::PARAM_WORDS];
        for (x, b) in w.iter_mut().zip(self.params.chunks_exact(4)) {
            *x = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
        codec::params_from_words(&w).map_err(|_| TraceError::Params)
    }

    pub fn len(&self) -> usize {
        self.body.len() / RECORD_BYTES
    }

    pub fn is_empty(&self) -> bool {
        self.body.is_empty()
    }

    pub fn records(&self) -> impl Iterator<Item = Record> + 'a {
        self.body.chunks_exact(RECORD_BYTES).map(|c| {
            let mut w = [0u32; WORDS];
            for (x, b) in w.iter_mut().zip(c.chunks_exact(4)) {
                *x = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            }
            Record::from_words(&w)
        })
    }
}

/// Every run of a trace, in order; stops at the first malformed one (yielding its error).
pub fn runs(bytes: &[u8]) -> impl Iterator<Item = Result<Trace<'_>, TraceError>> {
    let mut rest = Some(bytes);
    core::iter::from_fn(move || {
        let b = rest.take()?;
        if b.is_empty() {
            return None;
        }
        match Trace::parse(b) {
            Ok((t, r)) => {
                rest = Some(r);
                Some(Ok(t))
            }
            Err(e) => Some(Err(e)),
        }
    })
}

/// The replay of one run: a controller with the run's parameters, timed by a
/// [`TickClock`] of the run's period.
pub struct Replay {
    pub ctrl: Ctrl,
    pub clock: TickClock<f32>,
}

impl Replay {
    pub fn new(h: &Header, params: PaperParams<f32>) -> Result<Self, ParamError> {
        Ok(Replay {
            ctrl: Ctrl::new(params)?,
            clock: TickClock::new(h.tick_period),
        })
    }

    /// The record's input with its interval from the clock (`Err` if the counter did not
    /// advance).
    #[inline(always)]
    pub fn input(&mut self, rec: &Record) -> Result<Input<f32>, StepError> {
        let dt = self.clock.interval(rec.ticks)?;
        Ok(Input { dt, ..rec.input })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(ticks: u32) -> Record {
        Record {
            ticks,
            input: Input {
                dt: 0.0,
                xi: Vector3::new(0.1, -0.0, f32::MIN_POSITIVE / 2.0),
                xi_dot: Vector3::new(1.0, 2.0, 3.0),
                xi_d: Vector3::new(0.5, 0.0, 0.0),
                xi_d_dot: Vector3::new(0.0, 0.2, 0.0),
                xi_d_ddot: Vector3::new(-0.08, 0.0, 0.0),
            },
            u: Vector3::new(12.0, -11.5, 1e-30),
        }
    }

    fn run_bytes(h: Header, recs: &[Record], out: &mut [u8]) -> usize {
        out[..HEADER_BYTES].copy_from_slice(&h.to_bytes());
        out[HEADER_BYTES..HEADER_BYTES + PARAM_BYTES]
            .copy_from_slice(&params_bytes(&params(h.preset, h.case)));
        let mut o = HEADER_BYTES + PARAM_BYTES;
        for r in recs {
            let mut b = [0u8; RECORD_BYTES];
            r.write_le(&mut b);
            out[o..o + RECORD_BYTES].copy_from_slice(&b);
            o += RECORD_BYTES;
        }
        o
    }

    #[test]
    fn trace_round_trips_bit_for_bit_with_several_runs() {
        let h1 = Header {
            records: 2,
            case: PaperCase::Case2,
            preset: Preset::Paper,
            tick_period: 0.00125,
        };
        let h2 = Header {
            records: 1,
            case: PaperCase::Case1,
            preset: Preset::Recommended,
            tick_period: 1e-6,
        };
        let recs = [rec(u32::MAX), rec(3)];
        let mut bytes = [0u8; 2 * (HEADER_BYTES + PARAM_BYTES) + 3 * RECORD_BYTES];
        let n1 = run_bytes(h1, &recs, &mut bytes);
        let n2 = n1 + run_bytes(h2, &recs[1..], &mut bytes[n1..]);
        let all = &bytes[..n2];
        let got: [_; 2] = {
            let mut it = runs(all);
            let a = it.next().unwrap().unwrap();
            let b = it.next().unwrap().unwrap();
            assert!(it.next().is_none());
            [a, b]
        };
        assert_eq!((got[0].header, got[1].header), (h1, h2));
        assert_eq!(
            got[1].params().unwrap(),
            params(Preset::Recommended, PaperCase::Case1)
        );
        for (g, w) in got[0].records().zip(recs.iter()) {
            assert_eq!(g.to_words(), w.to_words());
        }
        assert_eq!(got[1].records().next().unwrap().ticks, 3);
        // A truncated second run is an error, after the first run parsed.
        let mut it = runs(&all[..n2 - 1]);
        assert!(it.next().unwrap().is_ok());
        assert_eq!(it.next().unwrap().err(), Some(TraceError::Length));
        let mut bad = [0u8; HEADER_BYTES + PARAM_BYTES + 2 * RECORD_BYTES];
        bad.copy_from_slice(&bytes[..n1]);
        bad[0] = b'X';
        assert_eq!(Trace::parse(&bad).err(), Some(TraceError::Magic));
        bad[0] = b'O';
        bad[16] = 7;
        assert_eq!(Trace::parse(&bad).err(), Some(TraceError::Preset));
        bad[16] = 0;
        bad[20..24].copy_from_slice(&0f32.to_le_bytes());
        assert_eq!(Trace::parse(&bad).err(), Some(TraceError::Period));
        bad[20..24].copy_from_slice(&0.00125f32.to_le_bytes());
        bad[24] = 1;
        assert_eq!(Trace::parse(&bad).err(), Some(TraceError::Params));
        bad[24..28].copy_from_slice(&(codec::PARAM_WORDS as u32).to_le_bytes());
        bad[HEADER_BYTES + 10 * 4] = 9; // prescribed_performance: neither 0 nor 1
        assert_eq!(
            Trace::parse(&bad).unwrap().0.params().err(),
            Some(TraceError::Params)
        );
    }

    #[test]
    fn replay_clock_crosses_the_counter_wrap() {
        let h = Header {
            records: 3,
            case: PaperCase::Case1,
            preset: Preset::Paper,
            tick_period: 0.00125,
        };
        let mut r = Replay::new(&h, params(h.preset, h.case)).unwrap();
        let first = r.input(&rec(u32::MAX - 1)).unwrap();
        assert_eq!(first.dt, 0.0);
        // 0xFFFF_FFFE -> 2 is 4 ticks across the wrap: 4 · 1.25 ms = 5 ms exactly.
        assert_eq!(r.input(&rec(2)).unwrap().dt.to_bits(), 0.005f32.to_bits());
        assert_eq!(r.input(&rec(2)), Err(StepError::TimeNotIncreasing));
    }

    #[test]
    fn the_paper_preset_in_f32_is_the_f64_one_rounded() {
        for case in [PaperCase::Case1, PaperCase::Case2] {
            assert_eq!(
                params(Preset::Paper, case),
                PaperParams::<f64>::paper(case).cast::<f32>()
            );
        }
    }

    #[test]
    fn both_presets_step_on_the_host() {
        for preset in [Preset::Paper, Preset::Recommended] {
            let mut c = controller(preset, PaperCase::Case1).unwrap();
            let out = c
                .step(&Input {
                    dt: 0.0,
                    xi: Vector3::new(0.1, 0.1, 0.1),
                    xi_dot: Vector3::zeros(),
                    xi_d: Vector3::new(0.5, 0.0, 0.0),
                    xi_d_dot: Vector3::new(0.0, 0.2, 0.0),
                    xi_d_ddot: Vector3::new(-0.08, 0.0, 0.0),
                })
                .unwrap();
            assert!(out.u.iter().all(|u| u.is_finite() && u.abs() <= 12.0));
        }
        // The presets differ where D9 does.
        let (p, r) = (
            params(Preset::Paper, PaperCase::Case1),
            params(Preset::Recommended, PaperCase::Case1),
        );
        assert_ne!(p.prior, r.prior);
        assert_ne!(p.adapt.leak, r.adapt.leak);
    }
}
