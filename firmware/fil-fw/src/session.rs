//! What the measurement builds share: the embedded session, SysTick, the command line.

use crate::semihosting;
use core::ptr::read_volatile;

#[link_section = ".session"]
pub static SESSION: [u8; include_bytes!(concat!(env!("OUT_DIR"), "/session.bin")).len()] =
    *include_bytes!(concat!(env!("OUT_DIR"), "/session.bin"));

pub const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
pub const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
pub const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;
#[inline(always)]
pub fn systick() -> u32 {
    // SAFETY: read of a SysTick register.
    unsafe { read_volatile(SYST_CVR) }
}

#[inline(always)]
pub fn ticks(a: u32, b: u32) -> u64 {
    u64::from(a.wrapping_sub(b) & 0x00ff_ffff)
}

/// `periods=N` of the command line (`u64::MAX` without it).
pub fn limit_from_cmdline() -> u64 {
    let mut buf = [0u8; 128];
    let line = semihosting::cmdline(&mut buf);
    let key = b"periods=";
    let Some(i) = line.windows(key.len()).position(|w| w == key) else {
        return u64::MAX;
    };
    let mut v = 0u64;
    for &c in &line[i + key.len()..] {
        if !c.is_ascii_digit() {
            break;
        }
        v = v * 10 + u64::from(c - b'0');
    }
    v
}

/// The session's records in order: `(kind, body)` (0 the host's bytes of a period, 1 the
/// firmware's bytes, 2 a reset), up to the first truncated one.
pub fn records() -> impl Iterator<Item = (u8, &'static [u8])> {
    let mut i = 0usize;
    core::iter::from_fn(move || {
        let h = SESSION.get(i..i + 5)?;
        let len = u32::from_le_bytes([h[1], h[2], h[3], h[4]]) as usize;
        let body = SESSION.get(i + 5..i + 5 + len)?;
        i += 5 + len;
        Some((h[0], body))
    })
}
