//! The byte-level device: a receiver that cuts the incoming bytes into frames at each
//! 0x00, and the loop behind it. The firmware feeds it its UART's bytes, the TCP stand-in
//! its socket's, the replay a wire log's; each writes out what [`Tx`] holds.

use crate::cobs::MAX_PAYLOAD;
use crate::snap::Retained;
use crate::wire::{self, FrameError, HostFrame, MAX_FRAME};
use crate::{Config, Loop};
use omrctl_core::crc::Crc32;
use omrctl_core::{EstimatorParams, PaperParams, ParamError, RobotModel};

/// The frame being received, decoded as its bytes arrive: each byte is either a COBS
/// code, which starts a block (after the zero the previous block ended with), or data,
/// stored where its block puts it, and the CRC-32 summed as it goes. A delimiter finds
/// the payload decoded and summed.
///
/// It accepts exactly the frames [`crate::cobs::decode`] accepts into a
/// [`MAX_PAYLOAD`]-byte buffer, with the same bytes: every block must be complete at the
/// delimiter and the payload at most [`MAX_PAYLOAD`] bytes. (A frame longer than
/// [`crate::cobs::MAX_ENCODED`] is refused by both: a valid encoding of at most
/// [`MAX_PAYLOAD`] bytes has one code byte more than it decodes to, since a 0xFF code's
/// 254 bytes are too many.)
pub struct Rx {
    buf: [u8; MAX_PAYLOAD],
    /// Bytes decoded so far.
    len: usize,
    /// Where the current block's data ends in `buf` (≤ [`MAX_PAYLOAD`]; `len == end`:
    /// the next byte is a code).
    end: usize,
    /// The current block's code was below 0xFF: a zero comes before the next block.
    zero_next: bool,
    /// The payload ran past [`MAX_PAYLOAD`]: the frame is refused at its delimiter.
    over: bool,
    /// The CRC-32 of the bytes decoded so far.
    crc: Crc32,
}

impl Default for Rx {
    fn default() -> Self {
        Self::new()
    }
}

impl Rx {
    pub const fn new() -> Self {
        Rx {
            buf: [0; MAX_PAYLOAD],
            len: 0,
            end: 0,
            zero_next: false,
            over: false,
            crc: Crc32::new(),
        }
    }

    /// Takes one byte: `true` when it is a delimiter that ends a non-empty frame (then
    /// [`Self::frame`] parses it). A data byte costs a compare, a store and a CRC-32 step.
    #[inline(always)]
    pub fn push(&mut self, b: u8) -> bool {
        if b == 0 {
            // Any byte since the last delimiter left one of these set: a code sets
            // `zero_next` or a non-zero `end`, data a non-zero `len`.
            return self.len != 0 || self.end != 0 || self.zero_next || self.over;
        }
        let n = self.len;
        if n < self.end {
            if let Some(s) = self.buf.get_mut(n) {
                *s = b;
                self.len = n + 1;
                self.crc.push(b);
            }
            return false;
        }
        self.code(b);
        false
    }

    /// A code byte `b`: the previous block's zero, then a block of `b - 1` bytes.
    #[inline(always)]
    fn code(&mut self, b: u8) {
        if self.zero_next {
            let n = self.len;
            match self.buf.get_mut(n) {
                Some(s) => {
                    *s = 0;
                    self.len = n + 1;
                    self.crc.push(0);
                }
                None => self.over = true,
            }
        }
        self.zero_next = b != 0xFF;
        let end = self.len + usize::from(b) - 1;
        if end > MAX_PAYLOAD {
            // Refused; what follows is read as codes until the delimiter.
            self.over = true;
            self.end = self.len;
        } else {
            self.end = end;
        }
    }

    /// The payload the last delimiter ended and the CRC-32 of its bytes (`Err` if the
    /// payload is too long or its last block incomplete); the receiver is then empty.
    pub fn take(&mut self) -> Result<(&[u8], Crc32), FrameError> {
        let err = if self.over {
            Some(FrameError::TooLong)
        } else if self.len != self.end {
            Some(FrameError::Cobs)
        } else {
            None
        };
        let (n, sum) = (self.len, self.crc);
        self.len = 0;
        self.end = 0;
        self.zero_next = false;
        self.over = false;
        self.crc = Crc32::new();
        if let Some(e) = err {
            return Err(e);
        }
        Ok((self.buf.get(..n).unwrap_or(&[]), sum))
    }

    /// The frame the last delimiter ended, parsed (`Err` if it is dropped); the receiver
    /// is then empty.
    pub fn frame(&mut self) -> Result<HostFrame, FrameError> {
        let (p, sum) = self.take()?;
        wire::parse_host_summed(p, sum)
    }
}

/// Bytes to write: at most one ACTUATOR (or HELLO) frame.
pub struct Tx {
    pub buf: [u8; MAX_FRAME],
    pub len: usize,
}

impl Default for Tx {
    fn default() -> Self {
        Self::new()
    }
}

impl Tx {
    pub const fn new() -> Self {
        Tx {
            buf: [0; MAX_FRAME],
            len: 0,
        }
    }

    /// The bytes to write.
    pub fn bytes(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or(&[])
    }

    fn put(&mut self, payload: &[u8]) {
        self.len = wire::frame(payload, &mut self.buf);
    }
}

/// Receiver and loop.
pub struct Device {
    pub rx: Rx,
    pub lp: Loop,
}

impl Device {
    /// Boots (warm if `kept` holds a valid snapshot); `tx` gets the HELLO frame.
    pub fn boot(
        params: PaperParams<f32>,
        model: RobotModel<f32>,
        est_params: EstimatorParams<f32>,
        cfg: Config,
        kept: &Retained,
        tx: &mut Tx,
    ) -> Result<Self, ParamError> {
        let mut lp = Loop::boot(params, model, est_params, cfg, kept)?;
        let mut p = [0u8; MAX_PAYLOAD];
        let n = lp.hello(&mut p);
        tx.put(p.get(..n).unwrap_or(&[]));
        Ok(Device { rx: Rx::new(), lp })
    }

    /// Takes one received byte; `tx` gets the ACTUATOR frame when the byte ended a TICK
    /// (and is left as it was otherwise). `true` when a period ran. (LOCKSTEP: the TICK is the
    /// period.)
    #[inline(always)]
    pub fn push(&mut self, b: u8, kept: &mut Retained, tx: &mut Tx) -> bool {
        if !self.receive(b, kept) {
            return false;
        }
        self.period(kept, tx);
        true
    }

    /// Takes one received byte without running a period: `true` when it ended a TICK.
    /// (BOARD: a timer paces [`Self::period`] and TICK frames are only counted here.)
    #[inline(always)]
    pub fn receive(&mut self, b: u8, kept: &mut Retained) -> bool {
        if !self.rx.push(b) {
            return false;
        }
        self.delimited(kept)
    }

    /// A delimiter ended a frame: decode it and hand it to the loop.
    #[inline(never)]
    fn delimited(&mut self, kept: &mut Retained) -> bool {
        let r = match self.rx.take() {
            Ok((p, sum)) => self.lp.on_payload(p, sum, kept),
            Err(e) => Err(e),
        };
        r.unwrap_or_else(|_| {
            self.lp.frame_error();
            false
        })
    }

    /// One control period; `tx` gets its ACTUATOR frame.
    pub fn period(&mut self, kept: &mut Retained, tx: &mut Tx) {
        let a = self.lp.period(kept);
        tx.put(&wire::actuator_bytes(&a));
    }
}
