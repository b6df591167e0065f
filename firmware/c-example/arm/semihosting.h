/* Arm semihosting (BKPT 0xAB), as QEMU implements it with -semihosting-config enable=on. */
#ifndef OMRCTL_SEMIHOSTING_H
#define OMRCTL_SEMIHOSTING_H

#include <stdint.h>

static inline uint32_t semihosting_call(uint32_t op, const void *arg) {
  register uint32_t r0 __asm__("r0") = op;
  register const void *r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/* SYS_WRITE0: a NUL-terminated string to the debugger's console (QEMU's stderr). */
static inline void semihosting_write0(const char *s) { semihosting_call(0x04, s); }

/* SYS_EXIT_EXTENDED, ADP_Stopped_ApplicationExit with `code`: QEMU exits with it. */
__attribute__((noreturn)) static inline void semihosting_exit(int code) {
  const uint32_t block[2] = {0x20026, (uint32_t)code};
  semihosting_call(0x20, block);
  for (;;) {
  }
}

#endif
