/*
 * The C loop's LOCKSTEP firmware on QEMU netduinoplus2 (as the Rust one,
 * firmware/fil-fw/src/main.rs): USART1's receive interrupt fills a ring, the
 * main loop sleeps (WFI) while it is empty; every TICK frame from the host is
 * one control period, answered with one ACTUATOR frame. The paper case is the
 * build's (-DFIL_CASE=N: only that case's parameters are embedded) or, without
 * it, QEMU's -append "case=N" (semihosting's command line; default 1). The
 * snapshot lives at _fil_retained (link.ld), which resets leave alone.
 */
#include <stdint.h>

#include "fil.h"
#include "semihosting.h"

/* USART1 of the STM32F405, QEMU's first -serial (on a board: your U(S)ART). */
#define USART1 0x40011000u
#define SR (*(volatile uint32_t *)(USART1 + 0x00))
#define DR (*(volatile uint32_t *)(USART1 + 0x04))
#define BRR (*(volatile uint32_t *)(USART1 + 0x08))
#define CR1 (*(volatile uint32_t *)(USART1 + 0x0C))
#define SR_RXNE (1u << 5)
#define SR_TXE (1u << 7)
#define CR1_RE (1u << 2)
#define CR1_TE (1u << 3)
#define CR1_RXNEIE (1u << 5)
#define CR1_UE (1u << 13)
#define NVIC_ISER1 (*(volatile uint32_t *)0xE000E104u)
#define USART1_IRQ 37u
#define RING 256u

extern fil_retained _fil_retained;
static fil_loop lp;

/* The receive ring: written by the interrupt (head), read by the main loop (tail). */
static volatile uint8_t ring[RING];
static volatile uint32_t head, tail;

void fil_usart1_irq(void) {
  while (SR & SR_RXNE) {
    uint8_t b = (uint8_t)DR;
    if (head - tail < RING) {
      ring[head % RING] = b;
      head++;
    }
  }
}

static void uart_write(const uint8_t *p, size_t n) {
  for (size_t i = 0; i < n; i++) {
    while (!(SR & SR_TXE)) {
    }
    DR = p[i];
  }
}

/* Waits (WFI) until the ring holds a byte: interrupts masked around the check
 * and the sleep, and WFI wakes on a pending interrupt even while masked. */
static void wait(void) {
  __asm__ volatile("cpsid i" ::: "memory");
  if (tail == head) __asm__ volatile("wfi" ::: "memory");
  __asm__ volatile("cpsie i" ::: "memory");
}

__attribute__((unused)) static uint8_t case_from_cmdline(void) {
  char buf[128];
  struct {
    char *p;
    uint32_t n;
  } blk = {buf, sizeof buf - 1};
  if (semihosting_call(0x15, &blk) != 0) return 1;
  for (uint32_t i = 0; i + 6 <= blk.n && i + 6 < sizeof buf; i++)
    if (buf[i] == 'c' && buf[i + 1] == 'a' && buf[i + 2] == 's' && buf[i + 3] == 'e' && buf[i + 4] == '=' &&
        buf[i + 5] == '2')
      return 2;
  return 1;
}

int main(void) {
  BRR = 0x5B; /* 921 600 baud from 84 MHz (QEMU ignores it) */
  CR1 = CR1_UE | CR1_TE | CR1_RE;
  uint8_t tx[FIL_MAX_FRAME];
  size_t n;
#ifdef FIL_CASE
  const uint8_t paper_case = FIL_CASE;
#else
  const uint8_t paper_case = case_from_cmdline();
#endif
  if (fil_boot(&lp, paper_case, true, &_fil_retained, tx, &n) != OMRCTL_OK) {
    semihosting_write0("fil-c: boot failed\n");
    return 3;
  }
  uart_write(tx, n);
  CR1 = CR1_UE | CR1_TE | CR1_RE | CR1_RXNEIE;
  NVIC_ISER1 = 1u << (USART1_IRQ - 32u);
  for (;;) {
    if (tail == head) {
      wait();
      continue;
    }
    uint8_t b = ring[tail % RING];
    tail++;
    if (fil_receive(&lp, b, &_fil_retained)) uart_write(tx, fil_period(&lp, &_fil_retained, tx));
  }
}
