/*
 * Bare-metal start-up for the C firmware-in-the-loop builds on QEMU's
 * netduinoplus2 (STM32F405, Cortex-M4F): vector table (with USART1's interrupt,
 * position 37, for the LOCKSTEP build), .data/.bss set-up, FPU on, main(), then
 * exit through semihosting with main's return value as QEMU's exit status.
 */
#include <stdint.h>

#include "semihosting.h"

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _stack_top[];
int main(void);

/* USART1's receive interrupt (a weak default: the measurement build has none). */
void fil_usart1_irq(void) __attribute__((weak, alias("fil_default_irq")));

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
  semihosting_write0("fil-c: fault\n");
  semihosting_exit(99);
}

void fil_default_irq(void) {}

/* Initial SP, reset, the 14 system exceptions, then the 38 interrupts up to USART1. */
__attribute__((section(".vector_table"), used)) static const void *const vectors[16 + 38] = {
    [0] = _stack_top,
    [1] = (void *)reset_handler,
    [2] = (void *)fault_handler,
    [3] = (void *)fault_handler,
    [4] = (void *)fault_handler,
    [5] = (void *)fault_handler,
    [6] = (void *)fault_handler,
    [11] = (void *)fil_default_irq,
    [14] = (void *)fil_default_irq,
    [15] = (void *)fil_default_irq,
    [16 + 37] = (void *)fil_usart1_irq,
};
