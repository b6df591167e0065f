/*
 * The omrctl C interface on a Cortex-M4F (QEMU mps2-an386), from C: replays the
 * firmware's trace (embedded at build time, -DOMRCTL_TRACE="path") through
 * omrctl_step, compares every u bit for bit with the Rust host's, and measures
 * the stack and instructions of each omrctl_step call as firmware/app does
 * (painted stack; SysTick under QEMU's -icount shift=0, 40 instructions a tick).
 *
 * Prints, through semihosting,
 *   omrctl-c-fw: steps=N errors=N mismatches=N stack_bytes=N instructions_total=N
 * and exits 0 only if every step succeeded and matched.
 */
#include <stdint.h>

#include "omrctl.h"
#include "semihosting.h"

#ifndef OMRCTL_TRACE
#error "build with -DOMRCTL_TRACE=\"path/to/trace.bin\""
#endif

__asm__(".section .trace,\"a\"\n"
        ".balign 4\n"
        "trace_start:\n"
        ".incbin \"" OMRCTL_TRACE "\"\n"
        "trace_end:\n"
        ".previous\n");
extern const uint8_t trace_start[], trace_end[];

#define SYST_CSR ((volatile uint32_t *)0xE000E010)
#define SYST_RVR ((volatile uint32_t *)0xE000E014)
#define SYST_CVR ((volatile uint32_t *)0xE000E018)
#define PAINT_WORDS 2048u /* 8 KiB */
#define PAINT 0xC0FFEE55u

static omrctl_controller ctrl;

static uint32_t le32(const uint8_t *p) {
  return p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void put_u(uint64_t v) {
  char buf[24];
  char *p = buf + sizeof buf;
  *--p = 0;
  do {
    *--p = (char)('0' + v % 10); /* 64-bit division: __aeabi_uldivmod from libgcc */
    v /= 10;
  } while (v);
  semihosting_write0(p);
}

static void put_field(const char *name, uint64_t v) {
  semihosting_write0(name);
  put_u(v);
}

/* Out of line, so that the stack and instructions measured are the call's. */
__attribute__((noinline)) static omrctl_status step_once(const omrctl_input *in, omrctl_output *out) {
  return omrctl_step(&ctrl, in, out);
}

__attribute__((noinline)) static omrctl_status empty_once(const omrctl_input *in, omrctl_output *out) {
  (void)in;
  (void)out;
  __asm__ volatile("" ::: "memory");
  return OMRCTL_ERR_TIME_NOT_INCREASING;
}

static uint32_t ticks(uint32_t a, uint32_t b) { return (a - b) & 0x00FFFFFFu; }

int main(void) {
  if (OMRCTL_ABI_CHECK() != OMRCTL_OK) {
    semihosting_write0("omrctl-c-fw: header and library do not match\n");
    return 2;
  }
  const uint8_t *tr = trace_start;
  uint32_t n = le32(tr + 8), pc = le32(tr + 12);
  if (le32(tr) != le32((const uint8_t *)"OMRT") || (uint32_t)(trace_end - trace_start) != 16 + n * 76) {
    semihosting_write0("omrctl-c-fw: bad trace\n");
    return 3;
  }
  if (omrctl_init(&ctrl, pc) != OMRCTL_OK) {
    semihosting_write0("omrctl-c-fw: init failed\n");
    return 4;
  }
  *SYST_RVR = 0x00FFFFFF;
  *SYST_CVR = 0;
  *SYST_CSR = 5; /* enable, processor clock, no interrupt */

  uint32_t errors = 0, mismatches = 0, max_stack = 0;
  uint64_t step_ticks = 0, empty_ticks = 0;
  for (uint32_t k = 0; k < n; k++) {
    const uint8_t *rec = tr + 16 + 76 * k;
    union {
      uint32_t w[19];
      float f[19];
    } r;
    for (int i = 0; i < 19; i++) r.w[i] = le32(rec + 4 * i);
    omrctl_input in;
    in.t = r.f[0];
    for (int i = 0; i < 3; i++) {
      in.xi[i] = r.f[1 + i];
      in.xi_dot[i] = r.f[4 + i];
      in.xi_d[i] = r.f[7 + i];
      in.xi_d_dot[i] = r.f[10 + i];
      in.xi_d_ddot[i] = r.f[13 + i];
    }
    omrctl_output out;

    uint32_t t0 = *SYST_CVR;
    (void)empty_once(&in, &out);
    uint32_t t1 = *SYST_CVR;
    empty_ticks += ticks(t0, t1);

    /* Paint the 8 KiB below SP, step, find the lowest word overwritten. */
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    volatile uint32_t *top = (volatile uint32_t *)(sp & ~3u), *bottom = top - PAINT_WORDS;
    for (volatile uint32_t *p = bottom; p < top; p++) *p = PAINT;
    t0 = *SYST_CVR;
    omrctl_status st = step_once(&in, &out);
    t1 = *SYST_CVR;
    step_ticks += ticks(t0, t1);
    volatile uint32_t *p = bottom;
    while (p < top && *p == PAINT) p++;
    uint32_t used = (uint32_t)((top - p) * 4);
    if (used > max_stack) max_stack = used;

    if (st != OMRCTL_OK) {
      errors++;
      continue;
    }
    for (int i = 0; i < 3; i++) {
      union {
        float f;
        uint32_t w;
      } u = {out.u[i]};
      mismatches += u.w != r.w[16 + i];
    }
  }
  uint64_t insns = (step_ticks - empty_ticks) * 40;
  put_field("omrctl-c-fw: steps=", n);
  put_field(" errors=", errors);
  put_field(" mismatches=", mismatches);
  put_field(" stack_bytes=", max_stack);
  put_field(" instructions_total=", insns);
  semihosting_write0("\n");
  return errors || mismatches || max_stack >= PAINT_WORDS * 4 ? 1 : 0;
}
