/*
 * Bare-metal start-up for the C example on QEMU's mps2-an386 (Cortex-M4F):
 * vector table, .data/.bss set-up, FPU on, main(), then exit through
 * semihosting with main's return value as QEMU's exit status.
 */
#include <stdint.h>

#include "semihosting.h"

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _stack_top[];
int main(void);

/* Integer code only until the FPU is on: -mfloat-abi=hard code may use FP registers. */
__attribute__((noreturn)) void reset_handler(void) {
  for (uint32_t *s = _sidata, *d = _sdata; d < _edata;) *d++ = *s++;
  for (uint32_t *d = _sbss; d < _ebss;) *d++ = 0;
  /* CPACR: full access to CP10 and CP11 (the FPU). */
  *(volatile uint32_t *)0xE000ED88 |= 0xFu << 20;
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  semihosting_exit(main());
}

__attribute__((noreturn)) static void fault_handler(void) {
  semihosting_write0("omrctl-c-fw: fault\n");
  semihosting_exit(99);
}

/* Initial SP, reset, then NMI, HardFault, MemManage, BusFault, UsageFault. */
__attribute__((section(".vector_table"), used)) static const void *const vectors[8] = {
    _stack_top, (void *)reset_handler, (void *)fault_handler, (void *)fault_handler,
    (void *)fault_handler, (void *)fault_handler, (void *)fault_handler, 0,
};
