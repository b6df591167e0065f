/*
 * The C loop's measurement build (as the Rust one, firmware/fil-fw/src/measure.rs):
 * replays a session (a wire log written by omrctl-fil-session, embedded at build
 * time from FIL_SESSION) through the loop exactly as the LOCKSTEP firmware feeds
 * it its USART's bytes, compares every byte it writes with the log's firmware
 * bytes, and measures each period's handling (receive, COBS, CRC, parse,
 * estimator, step, duties, ACTUATOR frame):
 *
 * - instructions: SysTick on the processor clock under QEMU's -icount shift=0,
 *   ticks around each period's call minus an empty call of the same shape;
 * - stack: 8 KiB below SP painted before each period, the lowest word
 *   overwritten after it.
 *
 * The session is recorded with HELLO's impl = 1 (omrctl-fil-session --impl 1):
 * the bytes a C build must write, all of them compared. Prints one line over
 * semihosting and exits 0 only if every byte matched.
 */
#include <stdint.h>

#include "fil.h"
#include "semihosting.h"

__asm__(".section .session,\"a\"\n"
        ".global fil_session\nfil_session:\n"
        ".incbin \"" FIL_SESSION "\"\n"
        ".global fil_session_end\nfil_session_end:\n"
        ".previous\n");
extern const uint8_t fil_session[], fil_session_end[];

#define SYST_CSR ((volatile uint32_t *)0xE000E010)
#define SYST_RVR ((volatile uint32_t *)0xE000E014)
#define SYST_CVR ((volatile uint32_t *)0xE000E018)
#define PAINT_BYTES (8u * 1024u)
#define PAINT 0xC0FFEE55u
#define OUT_BYTES 64u

static fil_loop lp;
static fil_retained kept;

static inline uint32_t systick(void) { return *SYST_CVR; }
static inline uint32_t ticks(uint32_t a, uint32_t b) { return (a - b) & 0x00FFFFFFu; }

/* Marks a region boundary in QEMU's exec log. */
__attribute__((noinline)) void omrctl_fw_mark(void) { __asm__ volatile(""); }

/* One period's bytes into the loop, its output into out: what the firmware's
 * receive loop does with them. */
__attribute__((noinline)) static size_t feed(const uint8_t *bytes, size_t n, uint8_t *out) {
  uint8_t tx[FIL_MAX_FRAME];
  size_t k = 0;
  for (size_t i = 0; i < n; i++) {
    if (fil_receive(&lp, bytes[i], &kept)) {
      size_t m = fil_period(&lp, &kept, tx);
      for (size_t j = 0; j < m; j++, k++)
        if (k < OUT_BYTES) out[k] = tx[j];
    }
  }
  return k;
}

static inline uintptr_t sp(void) {
  uintptr_t s;
  __asm__ volatile("mov %0, sp" : "=r"(s));
  return s;
}

static uint32_t le32(const uint8_t *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint32_t limit_from_cmdline(void) {
  char buf[128];
  struct {
    char *p;
    uint32_t n;
  } blk = {buf, sizeof buf - 1};
  if (semihosting_call(0x15, &blk) != 0) return UINT32_MAX;
  buf[blk.n < sizeof buf ? blk.n : sizeof buf - 1] = 0;
  for (char *s = buf; *s; s++) {
    const char *key = "periods=";
    int i = 0;
    while (key[i] && s[i] == key[i]) i++;
    if (key[i]) continue;
    uint32_t v = 0;
    for (s += i; *s >= '0' && *s <= '9'; s++) v = v * 10 + (uint32_t)(*s - '0');
    return v;
  }
  return UINT32_MAX;
}

static char *put_u32(char *o, const char *key, uint32_t v) {
  while (*key) *o++ = *key++;
  char d[24];
  int n = 0;
  do d[n++] = (char)('0' + v % 10); while ((v /= 10) != 0);
  while (n) *o++ = d[--n];
  return o;
}

static int same(const uint8_t *a, const uint8_t *b, size_t n) {
  for (size_t i = 0; i < n; i++)
    if (a[i] != b[i]) return 0;
  return 1;
}

int main(void) {
  uint32_t limit = limit_from_cmdline();
  *SYST_RVR = 0x00FFFFFFu;
  *SYST_CVR = 0;
  *SYST_CSR = 0x5u;
  const uint8_t *s = fil_session, *end = fil_session_end;
  /* The case from the log's first HELLO (payload byte 6). */
  uint8_t produced[OUT_BYTES], out[OUT_BYTES];
  uint8_t paper_case = 1;
  if (end - s > 5 && s[0] == 1) {
    uint8_t p[FIL_MAX_PAYLOAD];
    size_t e = 0, n = le32(s + 1);
    while (e < n && s[5 + e] != 0) e++;
    if (fil_cobs_decode(s + 5, e, p, sizeof p) == 11 && p[0] == FIL_HELLO) paper_case = p[6];
  }
  size_t np = 0;
  if (fil_boot(&lp, paper_case, true, &kept, produced, &np) != OMRCTL_OK) {
    semihosting_write0("omrctl-fil-c-measure: the embedded parameters do not initialise\n");
    return 3;
  }
  /* 32 bits: 5 000 periods of 30 000 instructions are 0.9e9 ticks. */
  uint32_t periods = 0, mismatches = 0, first_bad = 0, resets = 0;
  uint32_t run_t = 0, empty_t = 0, max_t = 0, max_stack = 0;
  while (end - s >= 5) {
    uint8_t type = s[0];
    size_t len = le32(s + 1);
    const uint8_t *body = s + 5;
    if ((size_t)(end - body) < len) break;
    s = body + len;
    if (type == 0) {
      if (periods >= limit) break;
      omrctl_fw_mark();
      uint32_t t0 = systick();
      (void)feed(body, 0, out);
      uint32_t t1 = systick();
      omrctl_fw_mark();
      uintptr_t top = sp() & ~(uintptr_t)3, bottom = top - PAINT_BYTES;
      for (uintptr_t p = bottom; p < top; p += 4) *(volatile uint32_t *)p = PAINT;
      omrctl_fw_mark();
      uint32_t t2 = systick();
      size_t n = feed(body, len, out);
      uint32_t t3 = systick();
      omrctl_fw_mark();
      uintptr_t p = bottom;
      while (p < top && *(volatile uint32_t *)p == PAINT) p += 4;
      uint32_t e = ticks(t0, t1), r = ticks(t2, t3), stack = top - p;
      empty_t += e;
      run_t += r;
      if (r - (e < r ? e : r) > max_t) max_t = r - (e < r ? e : r);
      if (stack > max_stack) max_stack = stack;
      if (n > OUT_BYTES) n = OUT_BYTES;
      for (size_t i = 0; i < n && np < OUT_BYTES; i++) produced[np++] = out[i];
      periods++;
    } else if (type == 1) {
      if (len != np || !same(body, produced, np)) {
        if (mismatches++ == 0) first_bad = periods;
      }
      np = 0;
    } else if (type == 2) {
      resets++;
      if (fil_boot(&lp, paper_case, true, &kept, produced, &np) != OMRCTL_OK) return 3;
    } else {
      break;
    }
  }
  char line[320], *o = line;
  o = put_u32(o, "fil-c-measure: periods=", periods);
  o = put_u32(o, " resets=", resets);
  o = put_u32(o, " mismatches=", mismatches);
  o = put_u32(o, " first_mismatch=", first_bad);
  o = put_u32(o, " run_ticks=", run_t);
  o = put_u32(o, " empty_ticks=", empty_t);
  o = put_u32(o, " max_period_ticks=", max_t);
  o = put_u32(o, " stack_bytes=", max_stack);
  *o++ = '\n';
  *o = 0;
  semihosting_write0(line);
  return mismatches == 0 && periods > 0 && max_stack < PAINT_BYTES ? 0 : 1;
}
