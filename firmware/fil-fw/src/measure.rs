//! The measurement build: replays a session (a wire log written by `omrctl-fil-session`,
//! embedded at build time) through the device exactly as the LOCKSTEP firmware feeds it
//! its USART's bytes, compares every byte it writes with the log's (bit identity of the
//! Cortex-M4F with the host), and measures each period's handling: all bytes of the
//! period (receive, COBS decode, CRC, parse), the estimator, the controller step, the
//! duties and the ACTUATOR frame's encoding.
//!
//! - instructions: SysTick on the processor clock under QEMU's `-icount shift=0` (one
//!   instruction = 1 ns of virtual time), ticks around each period's call minus an empty
//!   call of the same shape; `omrctl_fw_mark` brackets the same regions for the exact
//!   count from QEMU's exec log (as the trace firmware does, same 4-mark pattern);
//! - stack: 8 KiB below SP painted before each period, the lowest overwritten word after.
//!
//! Prints one line over semihosting and exits 0 only if every byte matched.
#![no_std]
#![no_main]

#[allow(dead_code)]
mod hw;
#[path = "../../app/src/semihosting.rs"]
#[allow(dead_code)]
mod semihosting;
mod session;

use core::arch::asm;
use core::panic::PanicInfo;
use core::ptr::{read_volatile, write_volatile};
use cortex_m_rt::entry;
use omrctl_fil::snap::Retained;
use omrctl_fil::{Device, Tx};
use semihosting::Line;
use session::{limit_from_cmdline, records, systick, ticks, SESSION, SYST_CSR, SYST_CVR, SYST_RVR};

const PAINT_BYTES: usize = 8 * 1024;
const PAINT: u32 = 0xC0FF_EE55;

#[inline(always)]
fn sp() -> usize {
    let sp: usize;
    // SAFETY: reads SP only.
    unsafe { asm!("mov {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags)) };
    sp
}

/// Marks a region boundary in QEMU's exec log.
#[no_mangle]
#[inline(never)]
pub extern "C" fn omrctl_fw_mark() {
    // SAFETY: an empty asm block, only to keep the function from being merged.
    unsafe { asm!("", options(nomem, nostack, preserves_flags)) };
}

/// One period's bytes into the device, its output into `out`: what the firmware's
/// receive loop does with them (with one `Tx` kept across periods, as the firmware's).
#[inline(never)]
fn feed(
    dev: &mut Device,
    kept: &mut Retained,
    bytes: &[u8],
    tx: &mut Tx,
    out: &mut [u8; 64],
) -> usize {
    let mut n = 0;
    for &b in bytes {
        if dev.push(b, kept, tx) {
            for &x in tx.bytes() {
                if let Some(o) = out.get_mut(n) {
                    *o = x;
                }
                n += 1;
            }
        }
    }
    n
}

/// Paints `PAINT_BYTES` below the current SP; the painted area's bottom.
#[inline(always)]
fn paint() -> (usize, usize) {
    let top = sp() & !3;
    let bottom = top - PAINT_BYTES;
    let mut p = bottom;
    while p < top {
        // SAFETY: RAM below SP, unused (no interrupts enabled, nothing else runs).
        unsafe { write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
    (bottom, top)
}

/// Bytes of the painted area overwritten since [`paint`].
#[inline(always)]
fn used((bottom, top): (usize, usize)) -> usize {
    let mut p = bottom;
    // SAFETY: as above.
    while p < top && unsafe { read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

#[entry]
fn main() -> ! {
    let limit = limit_from_cmdline();
    // SAFETY: SysTick registers; no interrupt is enabled (TICKINT = 0).
    unsafe {
        write_volatile(SYST_RVR, 0x00ff_ffff);
        write_volatile(SYST_CVR, 0);
        write_volatile(SYST_CSR, 0b101);
    }
    let mut kept = Retained::EMPTY;
    let mut out = [0u8; 64];
    let mut tx = Tx::new();
    let case = SESSION.get(5..).and_then(|h| hello_case(h)).unwrap_or(1);
    let Some(mut dev) = hw::boot(case, true, 0, &kept, &mut tx) else {
        semihosting::write(b"omrctl-fil-fw-measure: the embedded parameters do not decode\n");
        semihosting::exit(3);
    };
    let mut produced = [0u8; 64];
    let mut np = tx.len;
    produced[..np].copy_from_slice(tx.bytes());
    let (mut periods, mut mismatches, mut first_bad) = (0u64, 0u64, u64::MAX);
    let (mut run_t, mut empty_t, mut max_t, mut max_stack, mut resets) =
        (0u64, 0u64, 0u64, 0usize, 0u64);
    let mut ftx = Tx::new();
    for (kind, body) in records() {
        match kind {
            0 => {
                if periods >= limit {
                    break;
                }
                omrctl_fw_mark();
                let t0 = systick();
                let _ = feed(&mut dev, &mut kept, &[], &mut ftx, &mut out);
                let t1 = systick();
                omrctl_fw_mark();
                let area = paint();
                omrctl_fw_mark();
                let t2 = systick();
                let n = feed(&mut dev, &mut kept, body, &mut ftx, &mut out);
                let t3 = systick();
                omrctl_fw_mark();
                let stack = used(area);
                let (e, r) = (ticks(t0, t1), ticks(t2, t3));
                empty_t += e;
                run_t += r;
                max_t = max_t.max(r.saturating_sub(e));
                max_stack = max_stack.max(stack);
                let n = n.min(64);
                let room = produced.len() - np;
                let k = n.min(room);
                produced[np..np + k].copy_from_slice(&out[..k]);
                np += k;
                periods += 1;
            }
            1 => {
                if body != &produced[..np] {
                    mismatches += 1;
                    if first_bad == u64::MAX {
                        first_bad = periods;
                    }
                }
                np = 0;
            }
            2 => {
                resets += 1;
                match hw::boot(case, true, 0, &kept, &mut tx) {
                    Some(d) => dev = d,
                    None => semihosting::exit(3),
                }
                np = tx.len;
                produced[..np].copy_from_slice(tx.bytes());
            }
            _ => break,
        }
    }
    Line::new()
        .str("fil-measure: periods=")
        .u64(periods)
        .str(" resets=")
        .u64(resets)
        .str(" mismatches=")
        .u64(mismatches)
        .str(" first_mismatch=")
        .u64(if first_bad == u64::MAX { 0 } else { first_bad })
        .str(" run_ticks=")
        .u64(run_t)
        .str(" empty_ticks=")
        .u64(empty_t)
        .str(" max_period_ticks=")
        .u64(max_t)
        .str(" stack_bytes=")
        .u64(max_stack as u64)
        .str("\n")
        .emit();
    semihosting::exit(
        if mismatches == 0 && periods > 0 && max_stack < PAINT_BYTES {
            0
        } else {
            1
        },
    );
}

/// The case byte of the log's first record, if it is the HELLO frame (COBS-encoded; its
/// 11 payload bytes hold no zero but the boot flag, so the case is at a fixed place only
/// after decoding).
fn hello_case(rec: &[u8]) -> Option<u8> {
    let end = rec.iter().position(|&b| b == 0)?;
    let mut p = [0u8; 96];
    let n = omrctl_fil::cobs::decode(rec.get(..end)?, &mut p)?;
    (n == 11 && p[0] == omrctl_fil::wire::HELLO).then_some(p[6])
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    semihosting::write(b"omrctl-fil-fw-measure: panic\n");
    semihosting::exit(101);
}
