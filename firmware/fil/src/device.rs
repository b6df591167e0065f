//! The byte-level device: a receiver that cuts the incoming bytes into frames at each
//! 0x00, and the loop behind it. The firmware feeds it its UART's bytes, the TCP stand-in
//! its socket's, the replay a wire log's; each writes out what [`Tx`] holds.

use crate::cobs::{self, MAX_ENCODED, MAX_PAYLOAD};
use crate::snap::Retained;
use crate::wire::{self, FrameError, HostFrame, MAX_FRAME};
use crate::{Config, Loop};
use omrctl_core::crc::Crc32;
use omrctl_core::{EstimatorParams, PaperParams, ParamError, RobotModel};

/// Bytes received since the last delimiter.
pub struct Rx {
    buf: [u8; MAX_ENCODED],
    len: usize,
    over: bool,
}

impl Default for Rx {
    fn default() -> Self {
        Self::new()
    }
}

impl Rx {
    pub const fn new() -> Self {
        Rx {
            buf: [0; MAX_ENCODED],
            len: 0,
            over: false,
        }
    }

    /// Takes one byte: `true` when it is a delimiter that ends a non-empty frame (then
    /// [`Self::frame`] decodes it). A byte costs a store and a compare; the frame is only
    /// decoded at its delimiter.
    #[inline(always)]
    pub fn push(&mut self, b: u8) -> bool {
        if b != 0 {
            match self.buf.get_mut(self.len) {
                Some(s) => {
                    *s = b;
                    self.len += 1;
                }
                None => self.over = true,
            }
            return false;
        }
        self.len != 0 || self.over
    }

    /// The frame the last delimiter ended, decoded (`Err` if it is dropped); the receiver
    /// is then empty.
    pub fn frame(&mut self) -> Result<HostFrame, FrameError> {
        let (len, over) = (self.len, self.over);
        self.len = 0;
        self.over = false;
        if over {
            return Err(FrameError::TooLong);
        }
        // Decoded in place, the CRC summed in the same pass.
        let mut sum = Crc32::new();
        let Some(n) = cobs::decode_in_place(&mut self.buf, len, &mut sum) else {
            return Err(FrameError::Cobs);
        };
        wire::parse_host_summed(self.buf.get(..n).unwrap_or(&[]), sum)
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
        match self.rx.frame() {
            Err(_) => {
                self.lp.frame_error();
                false
            }
            Ok(f) => self.lp.on_frame(f, kept),
        }
    }

    /// One control period; `tx` gets its ACTUATOR frame.
    pub fn period(&mut self, kept: &mut Retained, tx: &mut Tx) {
        let a = self.lp.period(kept);
        tx.put(&wire::actuator_bytes(&a));
    }
}
