//! What both builds share: the CMSDK UART, the retained snapshot, the embedded
//! parameters and the device's boot.
use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicU8, AtomicUsize, Ordering};
use omrctl_core::EstimatorParams;
use omrctl_fil::snap::Retained;
use omrctl_fil::{robot, Config, Device, Tx};
use omrctl_fw_ctl::codec::{params_from_words, PARAM_WORDS};

/// USART1 of the STM32F405, QEMU's first `-serial` on netduinoplus2 (on a real board:
/// whichever U(S)ART your pins use; only these four functions change).
const USART1: usize = 0x4001_1000;
const SR: *mut u32 = USART1 as *mut u32;
const DR: *mut u32 = (USART1 + 0x04) as *mut u32;
const BRR: *mut u32 = (USART1 + 0x08) as *mut u32;
const CR1: *mut u32 = (USART1 + 0x0C) as *mut u32;
const SR_RXNE: u32 = 1 << 5;
const SR_TXE: u32 = 1 << 7;
const CR1_UE: u32 = 1 << 13;
const CR1_TE: u32 = 1 << 3;
const CR1_RE: u32 = 1 << 2;

/// Enables the transmitter and the receiver. BRR for 921 600 baud from an 84 MHz APB2
/// clock (QEMU ignores the rate; on a board set the clocks and the pins first).
pub fn uart_init() {
    // SAFETY: MMIO registers of USART1, used by this program only.
    unsafe {
        write_volatile(BRR, 0x5B);
        write_volatile(CR1, CR1_UE | CR1_TE | CR1_RE);
    }
}

/// A received byte, if one is waiting.
#[inline(always)]
pub fn uart_read() -> Option<u8> {
    // SAFETY: MMIO reads of USART1.
    unsafe {
        if read_volatile(SR) & SR_RXNE != 0 {
            Some(read_volatile(DR) as u8)
        } else {
            None
        }
    }
}

/// The USART1 interrupt (STM32F405 position 37) and the receive ring it fills.
pub const USART1_IRQ: i16 = 37;
const CR1_RXNEIE: u32 = 1 << 5;
const NVIC_ISER1: *mut u32 = 0xE000_E104 as *mut u32;
const RING: usize = 256;

/// Bytes received by the interrupt, not yet taken by the main loop: a single-producer
/// (the interrupt), single-consumer (the main loop) ring of atomics, so no `unsafe` and
/// no lock.
pub struct Ring {
    buf: [AtomicU8; RING],
    head: AtomicUsize,
    tail: AtomicUsize,
}

#[allow(clippy::declare_interior_mutable_const)]
const ZERO: AtomicU8 = AtomicU8::new(0);

/// The receive ring of USART1.
pub static RX: Ring = Ring {
    buf: [ZERO; RING],
    head: AtomicUsize::new(0),
    tail: AtomicUsize::new(0),
};

impl Ring {
    /// In the interrupt: moves the waiting byte into the ring (reading DR clears RXNE
    /// and with it the interrupt). A full ring drops the byte: the frame it was in fails
    /// its CRC (the host never has more than a period's ~90 bytes in flight).
    pub fn fill(&self) {
        while let Some(b) = uart_read() {
            let h = self.head.load(Ordering::Relaxed);
            if h.wrapping_sub(self.tail.load(Ordering::Acquire)) < RING {
                self.buf[h % RING].store(b, Ordering::Relaxed);
                self.head.store(h.wrapping_add(1), Ordering::Release);
            }
        }
    }

    /// In the main loop: the next byte, if any.
    pub fn take(&self) -> Option<u8> {
        let t = self.tail.load(Ordering::Relaxed);
        if t == self.head.load(Ordering::Acquire) {
            return None;
        }
        let b = self.buf[t % RING].load(Ordering::Relaxed);
        self.tail.store(t.wrapping_add(1), Ordering::Release);
        Some(b)
    }

    /// Waits (`WFI`) until the ring holds a byte, without the race of an interrupt
    /// arriving between the check and the sleep: interrupts are masked around both, and
    /// `WFI` wakes on a pending interrupt even while masked.
    pub fn wait(&self) {
        // SAFETY: CPSID/WFI/CPSIE only mask, sleep and unmask interrupts.
        unsafe {
            core::arch::asm!("cpsid i", options(nomem, nostack, preserves_flags));
            if self.tail.load(Ordering::Relaxed) == self.head.load(Ordering::Acquire) {
                core::arch::asm!("wfi", options(nomem, nostack, preserves_flags));
            }
            core::arch::asm!("cpsie i", options(nomem, nostack, preserves_flags));
        }
    }
}

/// Enables USART1's receive interrupt (after [`uart_init`]).
pub fn uart_rx_interrupt() {
    // SAFETY: MMIO registers of USART1 and the NVIC, used by this program only.
    unsafe {
        write_volatile(CR1, CR1_UE | CR1_TE | CR1_RE | CR1_RXNEIE);
        write_volatile(NVIC_ISER1, 1 << (USART1_IRQ - 32));
    }
}

/// Writes `bytes`, waiting while the transmit register is full.
pub fn uart_write(bytes: &[u8]) {
    for &b in bytes {
        // SAFETY: MMIO accesses of USART1.
        unsafe {
            while read_volatile(SR) & SR_TXE == 0 {}
            write_volatile(DR, u32::from(b));
        }
    }
}

extern "C" {
    /// The first byte past RAM (memory.x): the retained snapshot.
    static mut _fil_retained: u32;
}

/// The snapshot kept across resets, in RAM no start-up code or ELF segment touches.
pub fn retained() -> &'static mut Retained {
    const _: () = assert!(core::mem::size_of::<Retained>() <= 16 * 1024);
    // SAFETY: `_fil_retained` is the start of 16 KiB of RAM reserved in memory.x and used
    // for nothing else; every bit pattern is a valid `Retained` (plain integers), so
    // whatever a power-on left there is a value, which `Retained::load` checks by CRC.
    // Called once, so the reference is unique.
    unsafe { &mut *core::ptr::addr_of_mut!(_fil_retained).cast::<Retained>() }
}

#[link_section = ".rodata.params"]
static PARAMS: [[u8; 4 * PARAM_WORDS]; 2] = [
    *include_bytes!(concat!(env!("OUT_DIR"), "/params1.bin")),
    *include_bytes!(concat!(env!("OUT_DIR"), "/params2.bin")),
];

/// Boots the device for paper case `case` (1 or 2) with the embedded parameters; `tx` gets
/// HELLO. `None` if the parameters do not decode (they always do: the host wrote them).
pub fn boot(case: u8, watchdog: bool, imp: u8, kept: &Retained, tx: &mut Tx) -> Option<Device> {
    let bytes = PARAMS.get(usize::from(case.clamp(1, 2) - 1))?;
    let mut w = [0u32; PARAM_WORDS];
    for (k, c) in w.iter_mut().zip(bytes.chunks_exact(4)) {
        *k = u32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    }
    let p = params_from_words(&w).ok()?;
    let cfg = Config {
        watchdog,
        imp,
        case: case.clamp(1, 2),
    };
    Device::boot(p, robot(), EstimatorParams::default(), cfg, kept, tx).ok()
}
