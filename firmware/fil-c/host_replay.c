/*
 * The C loop on the host: replays a wire log (omrctl-fil-session) through it and
 * compares every byte it writes with the log's firmware bytes, record by record
 * (as the measurement build does on the Cortex-M4F, without the measuring).
 * Prints `identical records=N resets=R` or the first mismatch; exits 0 only if
 * every byte matched. `fil-c-host-replay LOG [--no-watchdog]`.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fil.h"

static fil_loop lp;
static fil_retained kept;

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s LOG [--no-watchdog]\n", argv[0]);
    return 2;
  }
  bool wd = !(argc > 2 && strcmp(argv[2], "--no-watchdog") == 0);
  FILE *f = fopen(argv[1], "rb");
  if (!f) return 2;
  static uint8_t log[1 << 26];
  size_t n = fread(log, 1, sizeof log, f);
  fclose(f);
  uint8_t paper_case = 1, p[FIL_MAX_PAYLOAD];
  if (n > 5 && log[0] == 1) {
    size_t e = 0;
    while (5 + e < n && log[5 + e] != 0) e++;
    if (fil_cobs_decode(log + 5, e, p, sizeof p) == 11 && p[0] == FIL_HELLO) paper_case = p[6];
  }
  static uint8_t produced[1 << 16];
  size_t np = 0, records = 0, resets = 0;
  if (fil_boot(&lp, paper_case, wd, &kept, produced, &np) != OMRCTL_OK) return 3;
  for (size_t i = 0; i + 5 <= n;) {
    uint8_t type = log[i];
    size_t len = (size_t)log[i + 1] | (size_t)log[i + 2] << 8 | (size_t)log[i + 3] << 16 | (size_t)log[i + 4] << 24;
    const uint8_t *body = log + i + 5;
    if (i + 5 + len > n) break;
    i += 5 + len;
    if (type == 0) {
      uint8_t tx[FIL_MAX_FRAME];
      for (size_t k = 0; k < len; k++)
        if (fil_receive(&lp, body[k], &kept)) {
          size_t m = fil_period(&lp, &kept, tx);
          if (np + m <= sizeof produced) memcpy(produced + np, tx, m);
          np += m;
        }
    } else if (type == 1) {
      if (len != np || memcmp(body, produced, np) != 0) {
        size_t k = 0;
        while (k < len && k < np && body[k] == produced[k]) k++;
        printf("mismatch at record %zu (byte %zu of %zu, C wrote %zu)\n", records, k, len, np);
        return 1;
      }
      records++;
      np = 0;
    } else if (type == 2) {
      resets++;
      if (fil_boot(&lp, paper_case, wd, &kept, produced, &np) != OMRCTL_OK) return 3;
    }
  }
  printf("identical records=%zu resets=%zu\n", records, resets);
  return 0;
}
