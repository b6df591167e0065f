//! The warm-start snapshot: the controller's and the estimator's runtime state and the
//! loop's counters, as words with a CRC-32, in two slots written in turn (a reset during a
//! write leaves the other slot whole). The firmware keeps [`Retained`] in RAM that its
//! start-up code does not initialise, so it survives a reset (not a power cycle); the
//! host replay keeps it in memory across its resets.
//!
//! The estimator's history of past samples (for delayed pose fixes) is not kept: a warm
//! start begins with an empty history (`len = 0`), which only means that a fix measured
//! before the reset cannot be fused after it. That keeps the snapshot at 224 words.

use crate::{CtrlState, EstState};
use omrctl_core::crc::Crc32;

/// Words of one snapshot.
pub const WORDS: usize = 224;
/// Marks a slot that was written (with its CRC).
const MAGIC: u32 = 0x4F4D_5253; // "OMRS"

/// The loop's own counters kept beside the states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Counters {
    /// Periods since the first boot.
    pub period: u32,
    pub frame_errors: u16,
    pub wd_trips: u16,
}

/// One slot: the words and their CRC.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    pub words: [u32; WORDS],
    pub crc: u32,
}

/// What survives a reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Retained {
    pub slots: [Slot; 2],
    /// The slot the next snapshot goes to.
    pub next: u32,
}

impl Retained {
    /// Nothing kept (the first boot is cold).
    pub const EMPTY: Retained = Retained {
        slots: [Slot {
            words: [0; WORDS],
            crc: 0,
        }; 2],
        next: 0,
    };

    /// Forgets every snapshot.
    pub fn forget(&mut self) {
        for s in &mut self.slots {
            s.words[0] = 0;
            s.crc = !s.crc;
        }
    }

    /// Writes a snapshot into the next slot.
    pub fn save(&mut self, c: &CtrlState, e: &EstState, n: &Counters) {
        let i = (self.next & 1) as usize;
        if let Some(slot) = self.slots.get_mut(i) {
            let mut w = Put {
                buf: &mut slot.words,
                n: 0,
            };
            put_all(&mut w, c, e, n);
            slot.crc = crc(&slot.words);
        }
        self.next = (self.next + 1) & 1;
    }

    /// The newest valid snapshot, read back into `c`, `e` (whose history is cleared) and
    /// `n`: `false` (nothing changed but what the caller restores) if no slot is valid.
    pub fn load(&self, c: &mut CtrlState, e: &mut EstState, n: &mut Counters) -> bool {
        let valid = |s: &Slot| s.words[0] == MAGIC && crc(&s.words) == s.crc;
        let newest = match (valid(&self.slots[0]), valid(&self.slots[1])) {
            (true, true) => {
                // The later period wins (wrapping difference).
                let (a, b) = (self.slots[0].words[1], self.slots[1].words[1]);
                if b.wrapping_sub(a) as i32 > 0 {
                    1
                } else {
                    0
                }
            }
            (true, false) => 0,
            (false, true) => 1,
            (false, false) => return false,
        };
        let mut r = Get {
            buf: &self.slots[newest].words,
            n: 0,
        };
        get_all(&mut r, c, e, n);
        true
    }
}

fn crc(words: &[u32; WORDS]) -> u32 {
    let mut c = Crc32::new();
    for &w in words {
        c.push_u32(w);
    }
    c.finish()
}

struct Put<'a> {
    buf: &'a mut [u32],
    n: usize,
}

impl Put<'_> {
    fn w(&mut self, x: u32) {
        if let Some(s) = self.buf.get_mut(self.n) {
            *s = x;
        }
        self.n += 1;
    }
    fn f(&mut self, xs: &[f32]) {
        for x in xs {
            self.w(x.to_bits());
        }
    }
}

struct Get<'a> {
    buf: &'a [u32],
    n: usize,
}

impl Get<'_> {
    fn w(&mut self) -> u32 {
        let x = self.buf.get(self.n).copied().unwrap_or(0);
        self.n += 1;
        x
    }
    fn f(&mut self, xs: &mut [f32]) {
        for x in xs {
            *x = f32::from_bits(self.w());
        }
    }
}

fn put_all(w: &mut Put<'_>, c: &CtrlState, e: &EstState, n: &Counters) {
    w.w(MAGIC);
    w.w(n.period);
    w.f(c.est.theta_a_hat.as_slice());
    w.f(c.est.theta_b_hat.as_slice());
    w.f(c.est.s_hat.as_slice());
    w.f(c.u_prev.as_slice());
    w.f(c.q_u_a_prev.as_slice());
    w.f(&[c.elapsed]);
    w.w(c.steps as u32);
    w.w((c.steps >> 32) as u32);
    w.f(&e.x);
    for row in &e.p {
        w.f(row);
    }
    w.f(e.pose.as_slice());
    w.f(e.p_pose.as_slice());
    w.f(e.score.as_slice());
    w.f(e.offset.as_slice());
    for s in e.slipping {
        w.w(s as u32);
    }
    w.w(e.steps as u32);
    w.w((e.steps >> 32) as u32);
    for k in e.counts_prev {
        w.w(k);
    }
    w.w(e.rejections);
    w.w(e.ticks_prev);
    w.w(n.frame_errors as u32);
    w.w(n.wd_trips as u32);
    // Spare words (zero) up to WORDS.
    while w.n < WORDS {
        w.w(0);
    }
}

fn get_all(r: &mut Get<'_>, c: &mut CtrlState, e: &mut EstState, n: &mut Counters) {
    let _magic = r.w();
    n.period = r.w();
    r.f(c.est.theta_a_hat.as_mut_slice());
    r.f(c.est.theta_b_hat.as_mut_slice());
    r.f(c.est.s_hat.as_mut_slice());
    r.f(c.u_prev.as_mut_slice());
    r.f(c.q_u_a_prev.as_mut_slice());
    let mut el = [0.0f32];
    r.f(&mut el);
    c.elapsed = el[0];
    c.steps = u64::from(r.w()) | (u64::from(r.w()) << 32);
    r.f(&mut e.x);
    for row in &mut e.p {
        r.f(row);
    }
    r.f(e.pose.as_mut_slice());
    r.f(e.p_pose.as_mut_slice());
    r.f(e.score.as_mut_slice());
    r.f(e.offset.as_mut_slice());
    for s in &mut e.slipping {
        *s = r.w() != 0;
    }
    e.steps = u64::from(r.w()) | (u64::from(r.w()) << 32);
    for k in &mut e.counts_prev {
        *k = r.w();
    }
    e.rejections = r.w();
    e.ticks_prev = r.w();
    n.frame_errors = r.w() as u16;
    n.wd_trips = r.w() as u16;
    // The history is not kept: empty after a warm start.
    for h in &mut e.history {
        *h = [0.0; 10];
    }
    e.head = 0;
    e.len = 0;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_fills_the_words_exactly() {
        let c = crate::tests::ctrl_state();
        let e = crate::tests::est_state();
        let mut buf = [0u32; WORDS + 8];
        let mut w = Put {
            buf: &mut buf,
            n: 0,
        };
        put_all(&mut w, &c, &e, &Counters::default());
        assert_eq!(w.n, WORDS);
        assert_eq!(buf[WORDS..], [0; 8]);
    }
}
