//! The firmware-in-the-loop firmware, BOARD mode (what a robot runs): SysTick interrupts
//! at the control rate (1 kHz) pace the periods; USART1's receive interrupt fills a ring
//! that the main loop drains between periods (sleeping in `WFI` otherwise), and the last
//! valid SENSOR frame received before a period is that period's (TICK frames are decoded
//! and ignored). One ACTUATOR frame is written per period. No semihosting: on a board the
//! paper case is the build's (`OMRCTL_FIL_CASE`, default 1). An overrun (a period still
//! running when the next interrupt comes) skips the missed period and counts it.
#![no_std]
#![no_main]

mod hw;

use core::panic::PanicInfo;
use core::ptr::write_volatile;
use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m_rt::{entry, exception};
use omrctl_fil::Tx;

/// The processor clock: the STM32F405's 168 MHz (QEMU's netduinoplus2 runs SysTick on it).
const SYSCLK_HZ: u32 = 168_000_000;
/// The control rate.
const RATE_HZ: u32 = 1000;
const CASE: u8 = match option_env!("OMRCTL_FIL_CASE") {
    Some(s) if s.len() == 1 && s.as_bytes()[0] == b'2' => 2,
    _ => 1,
};

/// SysTick interrupts so far.
static TICKS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    TICKS.fetch_add(1, Ordering::Release);
}

fn systick_start() {
    // SAFETY: SysTick registers, configured once before anything else runs.
    unsafe {
        write_volatile(0xE000_E014 as *mut u32, SYSCLK_HZ / RATE_HZ - 1); // RVR
        write_volatile(0xE000_E018 as *mut u32, 0); // CVR
        write_volatile(0xE000_E010 as *mut u32, 0b111); // ENABLE, TICKINT, processor clock
    }
}

#[entry]
fn main() -> ! {
    hw::uart_init();
    let kept = hw::retained();
    let mut tx = Tx::new();
    let Some(mut dev) = hw::boot(CASE, true, 0, kept, &mut tx) else {
        panic!()
    };
    hw::uart_write(tx.bytes());
    hw::uart_rx_interrupt();
    systick_start();
    let mut done = TICKS.load(Ordering::Acquire);
    let mut overruns = 0u32;
    loop {
        while let Some(b) = hw::RX.take() {
            dev.receive(b, kept);
        }
        let now = TICKS.load(Ordering::Acquire);
        if now != done {
            overruns = overruns.wrapping_add(now.wrapping_sub(done) - 1);
            done = now;
            dev.period(kept, &mut tx);
            hw::uart_write(tx.bytes());
        } else {
            // Sleep until a byte or the next SysTick.
            hw::RX.wait();
        }
    }
}

/// Every interrupt without a handler of its own; USART1's fills the receive ring.
#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    if irqn == hw::USART1_IRQ {
        hw::RX.fill();
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}
