//! The firmware-in-the-loop firmware, LOCKSTEP mode (what the host's MuJoCo run drives):
//! USART1's receive interrupt fills a ring, the main loop sleeps (`WFI`) while it is
//! empty; every TICK frame from the host is one control period, answered with one
//! ACTUATOR frame. The paper case comes from QEMU's `-append "case=N"` (semihosting's
//! command line; default 1). See docs/firmware.md, "Firmware in the loop".
#![no_std]
#![no_main]

mod hw;
#[path = "../../app/src/semihosting.rs"]
#[allow(dead_code)]
mod semihosting;

use core::panic::PanicInfo;
use cortex_m_rt::{entry, exception};
use omrctl_fil::Tx;

/// `case=2` on the command line selects paper Case 2; anything else Case 1.
fn case_from_cmdline() -> u8 {
    let mut buf = [0u8; 128];
    let line = semihosting::cmdline(&mut buf);
    if line.windows(6).any(|w| w == b"case=2") {
        2
    } else {
        1
    }
}

#[entry]
fn main() -> ! {
    hw::uart_init();
    let case = case_from_cmdline();
    let kept = hw::retained();
    let mut tx = Tx::new();
    let Some(mut dev) = hw::boot(case, true, 0, kept, &mut tx) else {
        semihosting::write(b"omrctl-fil-fw: the embedded parameters do not decode\n");
        semihosting::exit(3);
    };
    hw::uart_write(tx.bytes());
    hw::uart_rx_interrupt();
    loop {
        match hw::RX.take() {
            Some(b) => {
                if dev.push(b, kept, &mut tx) {
                    hw::uart_write(tx.bytes());
                }
            }
            None => hw::RX.wait(),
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
    semihosting::write(b"omrctl-fil-fw: panic\n");
    semihosting::exit(101);
}
