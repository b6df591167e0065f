/*
 * The C loop's receiver (fil_receive: COBS decoded and the CRC summed as the bytes
 * arrive) against a whole-frame reference: a frame is accepted exactly when it is at
 * most FIL_MAX_ENCODED bytes, fil_cobs_decode accepts it into FIL_MAX_PAYLOAD bytes and
 * its CRC holds. On 20 000 TICK frames (valid, with a byte hit, random bytes, valid with
 * bytes added) the TICK and the frame_errors count must follow that verdict, and a
 * SENSOR frame with zeros in its fields (so with many COBS blocks) must land in the
 * pending slot field for field; the receiver's indices never leave its buffer. Prints
 * `rx ok accepted=N refused=M` and exits 0, or names the first difference and exits 1.
 * `fil-c-test-rx` (no arguments; scripts/fil-check builds and runs it).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fil.h"

static fil_loop lp;
static fil_retained kept;

static uint32_t seed = 0x12345678u;
static uint8_t next(void) {
  seed = seed * 1664525u + 1013904223u;
  return (uint8_t)(seed >> 24);
}

/* COBS of src[0..n) into dst (no delimiter): the encoded length. */
static size_t encode(const uint8_t *src, size_t n, uint8_t *dst) {
  size_t code_at = 0, o = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < n; i++) {
    if (src[i] == 0) {
      dst[code_at] = code;
      code_at = o++;
      code = 1;
    } else {
      dst[o++] = src[i];
      if (++code == 0xFF) {
        dst[code_at] = code;
        code_at = o++;
        code = 1;
      }
    }
  }
  dst[code_at] = code;
  return o;
}

static void put32(uint8_t *p, uint32_t x) {
  for (int i = 0; i < 4; i++) p[i] = (uint8_t)(x >> (8 * i));
}

static uint32_t le32(const uint8_t *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* The whole-frame verdict for a TICK: true when the frame is a valid TICK. */
static bool tick_by_reference(const uint8_t *enc, size_t n) {
  uint8_t d[FIL_MAX_PAYLOAD];
  if (n > FIL_MAX_ENCODED) return false;
  int m = fil_cobs_decode(enc, n, d, sizeof d);
  return m == 7 && d[0] == FIL_TICK && fil_crc32(d, 3) == le32(d + 3);
}

/* Feeds the frame and its delimiter: what fil_receive said at the delimiter. Exits if
 * the receiver's indices ever leave its buffer. */
static bool feed(const uint8_t *enc, size_t n, bool *early) {
  *early = false;
  for (size_t i = 0; i < n; i++) {
    *early |= fil_receive(&lp, enc[i], &kept);
    if (lp.rx_len > FIL_MAX_PAYLOAD || lp.rx_end > FIL_MAX_PAYLOAD) {
      printf("rx: the receiver's index left its buffer (len %u, end %u)\n", (unsigned)lp.rx_len, (unsigned)lp.rx_end);
      exit(1);
    }
  }
  return fil_receive(&lp, 0, &kept);
}

int main(void) {
  uint8_t hello[FIL_MAX_FRAME];
  size_t hn;
  if (fil_boot(&lp, 1, true, &kept, hello, &hn) != OMRCTL_OK) return 3;
  unsigned accepted = 0, refused = 0;
  for (unsigned round = 0; round < 20000; round++) {
    uint8_t raw[FIL_MAX_PAYLOAD], enc[400];
    size_t n;
    raw[0] = FIL_TICK;
    raw[1] = (uint8_t)round;
    raw[2] = (uint8_t)(round >> 8);
    put32(raw + 3, fil_crc32(raw, 3));
    n = encode(raw, 7, enc);
    switch (round % 4) {
    case 1: { /* one byte hit (a zero would be a delimiter on the wire) */
      size_t at = next() % n;
      uint8_t b = next();
      enc[at] = b ? b : 1;
      break;
    }
    case 2: /* random bytes */
      n = 1 + next() % 130;
      for (size_t i = 0; i < n; i++) enc[i] = (uint8_t)(1 + next() % 255);
      break;
    case 3: { /* bytes added, up to past a frame's length */
      size_t extra = 1 + next() % 120;
      for (size_t i = 0; i < extra; i++) enc[n++] = (uint8_t)(1 + next() % 255);
      break;
    }
    }
    bool want = tick_by_reference(enc, n), early;
    uint16_t errors = lp.frame_errors;
    bool got = feed(enc, n, &early);
    if (early || got != want || lp.frame_errors != errors + (want ? 0 : 1)) {
      printf("rx: round %u (%zu bytes): reference %d, receiver %d (early %d), frame_errors %u -> %u\n", round, n,
             want, got, early, errors, lp.frame_errors);
      return 1;
    }
    want ? accepted++ : refused++;
  }
  /* A SENSOR frame whose fields hold zeros: it must land in the pending slot. */
  const int32_t enc_counts[3] = {0, 256, -65536};
  const float fields[13] = {0.5f, 1.0f, 0.0f, -2.0f, 0.1f, 0.0f, 0.0f, 1e-30f, -0.0f, 3.0f, 0.0f, 5.0f, 6.0f};
  uint8_t raw[FIL_MAX_PAYLOAD], enc[400];
  size_t k = 0;
  raw[k++] = FIL_SENSOR;
  raw[k++] = 0x34;
  raw[k++] = 0x12;
  for (int i = 0; i < 3; i++, k += 4) put32(raw + k, (uint32_t)enc_counts[i]);
  uint32_t w;
  memcpy(&w, &fields[0], 4);
  put32(raw + k, w);
  k += 4;
  raw[k++] = 1; /* fix_valid */
  for (int i = 1; i < 13; i++, k += 4) {
    memcpy(&w, &fields[i], 4);
    put32(raw + k, w);
  }
  put32(raw + k, fil_crc32(raw, k));
  k += 4;
  bool early;
  lp.has_pending = false;
  if (feed(enc, encode(raw, k, enc), &early) || early || !lp.has_pending) {
    printf("rx: the SENSOR frame was not taken (pending %d)\n", lp.has_pending);
    return 1;
  }
  const fil_sensor *s = &lp.pending;
  bool same = s->seq == 0x1234 && s->has_fix && memcmp(s->enc, enc_counts, sizeof enc_counts) == 0 &&
              memcmp(&s->gyro, &fields[0], 4) == 0 && memcmp(s->fix, &fields[1], 12) == 0 &&
              memcmp(s->q_d, &fields[4], 12) == 0 && memcmp(s->dq_d, &fields[7], 12) == 0 &&
              memcmp(s->ddq_d, &fields[10], 12) == 0;
  if (!same) {
    printf("rx: the SENSOR frame's fields differ in the pending slot\n");
    return 1;
  }
  if (accepted < 4000 || refused < 10000) {
    printf("rx: too few of a kind: accepted=%u refused=%u\n", accepted, refused);
    return 1;
  }
  printf("rx ok accepted=%u refused=%u\n", accepted, refused);
  return 0;
}
