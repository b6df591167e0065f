/*
 * The firmware-in-the-loop loop in C99 (see fil.h and docs/firmware.md,
 * "Firmware in the loop"). Build with -ffp-contract=off: the C interface's
 * float results are the Rust loop's only if the few float operations here
 * (volts, duties, ratios, the on-board circle) are not fused either.
 */
#include "fil.h"

#include "fil_params.h" /* generated: fil_params_case1, _case2, fil_est_params, fil_robot */

#define SNAP_MAGIC 0x4F4D5253u /* "OMRS" */

/* ---- CRC-32 and COBS ------------------------------------------------------ */

static uint32_t crc_table[256];

static void crc_init(void) {
  for (uint32_t i = 0; i < 256; i++) {
    uint32_t c = i;
    for (int k = 0; k < 8; k++) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    crc_table[i] = c;
  }
}

static uint32_t crc_update(uint32_t c, const uint8_t *p, size_t n) {
  for (size_t i = 0; i < n; i++) c = crc_table[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
  return c;
}

uint32_t fil_crc32(const uint8_t *p, size_t n) {
  return ~crc_update(0xFFFFFFFFu, p, n);
}

int fil_cobs_decode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap) {
  size_t i = 0, out = 0;
  while (i < n) {
    uint8_t code = src[i++];
    if (code == 0) return -1;
    for (uint8_t k = 1; k < code; k++) {
      if (i >= n) return -1;
      uint8_t b = src[i++];
      if (b == 0 || out >= cap) return -1;
      dst[out++] = b;
    }
    if (code != 0xFF && i < n) {
      if (out >= cap) return -1;
      dst[out++] = 0;
    }
  }
  return (int)out;
}

/* COBS(payload) and the delimiter into out (FIL_MAX_FRAME bytes): the length. */
static size_t cobs_frame(const uint8_t *src, size_t n, uint8_t *out) {
  size_t code_at = 0, o = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < n; i++) {
    if (src[i] == 0) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
    } else {
      out[o++] = src[i];
      if (++code == 0xFF) {
        out[code_at] = code;
        code_at = o++;
        code = 1;
      }
    }
  }
  out[code_at] = code;
  out[o] = 0;
  return o + 1;
}

/* ---- little-endian fields ------------------------------------------------- */

static uint16_t le16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }

static uint32_t le32(const uint8_t *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static float f32_of(uint32_t w) {
  union {
    uint32_t w;
    float f;
  } u = {w};
  return u.f;
}

static uint32_t bits_of(float f) {
  union {
    float f;
    uint32_t w;
  } u = {f};
  return u.w;
}

static void f3(const uint8_t *p, float v[3]) {
  for (int i = 0; i < 3; i++) v[i] = f32_of(le32(p + 4 * i));
}

static uint8_t *put16(uint8_t *p, uint16_t x) {
  p[0] = (uint8_t)x;
  p[1] = (uint8_t)(x >> 8);
  return p + 2;
}

static uint8_t *put32(uint8_t *p, uint32_t x) {
  p = put16(p, (uint16_t)x);
  return put16(p, (uint16_t)(x >> 16));
}

/* Appends the CRC of p[0..n) and frames the payload into out: the frame's length. */
static size_t finish(uint8_t *p, size_t n, uint8_t *out) {
  put32(p + n, fil_crc32(p, n));
  return cobs_frame(p, n + 4, out);
}

/* ---- the on-board reference ----------------------------------------------- */

/* Trajectory traj at period k (t = k / 1000 s): Section 4's circle
 * 0.5 [cos 0.4t, sin 0.4t, 0] and its derivatives; false for an unknown choice. */
static bool reference(uint8_t traj, uint32_t k, fil_sensor *s) {
  if (traj != FIL_TRAJ_CIRCLE) return false;
  const float r = 0.5f, w = 0.4f;
  float t = (float)k / 1000.0f, sn, cs;
  omrctl_sin_cos_f32(w * t, &sn, &cs);
  float rw = r * w, rw2 = rw * w;
  s->q_d[0] = r * cs;
  s->q_d[1] = r * sn;
  s->dq_d[0] = -rw * sn;
  s->dq_d[1] = rw * cs;
  s->ddq_d[0] = -rw2 * cs;
  s->ddq_d[1] = -rw2 * sn;
  s->q_d[2] = s->dq_d[2] = s->ddq_d[2] = 0.0f;
  return true;
}

/* ---- frames in ------------------------------------------------------------ */

enum { FRAME_BAD, FRAME_SENSOR, FRAME_TICK, FRAME_FORGET };

/* fil_crc32 of any bytes followed by the little-endian bytes of their own CRC: a
 * frame data | crc(data) is checked by the CRC of all its bytes. */
#define CRC_RESIDUE 0x2144DF1Cu

/* Parses one decoded payload (host -> firmware), given sum, the CRC-32 of all its
 * len bytes; a sensor frame into *s, which is written only when the frame is a valid
 * sensor frame (so *s may be the pending one). */
static int parse_host(const uint8_t *p, size_t len, uint32_t sum, fil_sensor *s) {
  if (len < 7) return FRAME_BAD;
  size_t n = len - 4, body = n - 3;
  if (sum != CRC_RESIDUE) return FRAME_BAD;
  const uint8_t *b = p + 3;
  uint8_t kind = p[0];
  if ((kind == FIL_SENSOR && body == 65) || (kind == FIL_SENSOR_TRAJ && (body == 34 || body == 22))) {
    bool with_fix = kind == FIL_SENSOR ? b[16] == 1 : body == 34;
    if (b[16] != (with_fix ? 1 : 0)) return FRAME_BAD;
    if (kind == FIL_SENSOR_TRAJ) {
      /* First: it refuses an unknown trajectory before writing anything. */
      const uint8_t *at = b + (with_fix ? 29 : 17);
      if (!reference(at[0], le32(at + 1), s)) return FRAME_BAD;
    }
    s->seq = le16(p + 1);
    for (int i = 0; i < 3; i++) s->enc[i] = (int32_t)le32(b + 4 * i);
    s->gyro = f32_of(le32(b + 12));
    s->has_fix = with_fix;
    if (with_fix) f3(b + 17, s->fix);
    if (kind == FIL_SENSOR) {
      f3(b + 29, s->q_d);
      f3(b + 41, s->dq_d);
      f3(b + 53, s->ddq_d);
    }
    return FRAME_SENSOR;
  }
  if (kind == FIL_TICK && body == 0) return FRAME_TICK;
  if (kind == FIL_COMMAND && body == 1 && b[0] == FIL_OP_FORGET) return FRAME_FORGET;
  return FRAME_BAD;
}

/* ---- the snapshot --------------------------------------------------------- */

static uint32_t slot_crc(const uint32_t *w) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < FIL_SNAP_WORDS; i++) {
    uint8_t b[4] = {(uint8_t)w[i], (uint8_t)(w[i] >> 8), (uint8_t)(w[i] >> 16), (uint8_t)(w[i] >> 24)};
    c = crc_update(c, b, 4);
  }
  return ~c;
}

/* The snapshot's layout (docs/firmware.md, "Warm start"): magic, period, the
 * controller's state, the estimator's without its history, the counters, zeros.
 * Both C structs begin with their floats back to back, in the snapshot's order,
 * and the estimator's ends with its counters and ticks (checked below), so each
 * run is one copy (a float's bits are its word). */
#define CTRL_FLOATS (OMRCTL_THETA_A_LEN + OMRCTL_THETA_B_LEN + 3 + 3 + 3 + 1)
#define EST_FLOATS (4 + 16 + 3 + 9 + 3 + 3)
#define EST_TAIL 5 /* counts_prev[3], rejections, ticks_prev */
#define LAYOUT(ok) ((void)sizeof(char[(ok) ? 1 : -1]))

/* The loop's counters kept beside the states. */
typedef struct {
  uint32_t period;
  uint16_t frame_errors, wd_trips;
} counters;

static void snap_put(uint32_t *w, const omrctl_state *c, const omrctl_estimator_state *e, const counters *n) {
  LAYOUT(offsetof(omrctl_state, elapsed) == (CTRL_FLOATS - 1) * 4);
  LAYOUT(offsetof(omrctl_estimator_state, offset) == (EST_FLOATS - 3) * 4);
  LAYOUT(offsetof(omrctl_estimator_state, ticks_prev) == offsetof(omrctl_estimator_state, counts_prev) + 16);
  w[0] = SNAP_MAGIC;
  w[1] = n->period;
  __builtin_memcpy(w + 2, c, CTRL_FLOATS * 4);
  uint32_t *o = w + 2 + CTRL_FLOATS;
  *o++ = (uint32_t)c->steps;
  *o++ = (uint32_t)(c->steps >> 32);
  __builtin_memcpy(o, e, EST_FLOATS * 4);
  o += EST_FLOATS;
  for (int i = 0; i < 3; i++) *o++ = e->slipping[i] ? 1u : 0u;
  *o++ = (uint32_t)e->steps;
  *o++ = (uint32_t)(e->steps >> 32);
  __builtin_memcpy(o, e->counts_prev, EST_TAIL * 4);
  o += EST_TAIL;
  *o++ = n->frame_errors;
  *o++ = n->wd_trips;
  while (o < w + FIL_SNAP_WORDS) *o++ = 0;
}

static void snap_get(const uint32_t *w, omrctl_state *c, omrctl_estimator_state *e, counters *n) {
  n->period = w[1];
  __builtin_memcpy(c, w + 2, CTRL_FLOATS * 4);
  w += 2 + CTRL_FLOATS;
  c->steps = w[0] | (uint64_t)w[1] << 32;
  w += 2;
  __builtin_memcpy(e, w, EST_FLOATS * 4);
  w += EST_FLOATS;
  for (int i = 0; i < 3; i++) e->slipping[i] = *w++ != 0;
  e->steps = w[0] | (uint64_t)w[1] << 32;
  w += 2;
  __builtin_memcpy(e->counts_prev, w, EST_TAIL * 4);
  w += EST_TAIL;
  n->frame_errors = (uint16_t)w[0];
  n->wd_trips = (uint16_t)w[1];
}

static bool slot_valid(const fil_slot *s) { return s->words[0] == SNAP_MAGIC && slot_crc(s->words) == s->crc; }

/* Keeps the loop's state in the next slot (out of line: its copies stay off the
 * step's stack). */
__attribute__((noinline)) static void save(fil_loop *lp, fil_retained *kept) {
  omrctl_state c;
  omrctl_estimator_state e;
  if (omrctl_snapshot(&lp->ctrl, &c) != OMRCTL_OK || omrctl_estimator8_snapshot(&lp->est, &e) != OMRCTL_OK) return;
  fil_slot *s = &kept->slots[kept->next & 1u];
  counters n = {lp->period, lp->frame_errors, lp->wd_trips};
  snap_put(s->words, &c, &e, &n);
  s->crc = slot_crc(s->words);
  kept->next = (kept->next + 1u) & 1u;
}

static void forget(fil_retained *kept) {
  for (int i = 0; i < 2; i++) {
    kept->slots[i].words[0] = 0;
    kept->slots[i].crc = ~kept->slots[i].crc;
  }
}

/* The controller and the estimator in their initial states. */
static omrctl_status init(fil_loop *lp, const omrctl_params *p) {
  omrctl_status st = omrctl_init_params(&lp->ctrl, p);
  if (st == OMRCTL_OK) st = omrctl_estimator8_init(&lp->est, &fil_est_params, &fil_robot, FIL_PERIOD_S);
  return st;
}

/* Warm start from the newest valid slot, if it restores; else both are reset. */
static void load(fil_loop *lp, const fil_retained *kept, const omrctl_params *params) {
  bool v0 = slot_valid(&kept->slots[0]), v1 = slot_valid(&kept->slots[1]);
  if (!v0 && !v1) return;
  int newest = v0 && v1 ? ((int32_t)(kept->slots[1].words[1] - kept->slots[0].words[1]) > 0) : v1;
  omrctl_state c; /* every field from the slot */
  omrctl_estimator_state e;
  counters n;
  snap_get(kept->slots[newest].words, &c, &e, &n);
  if (omrctl_restore(&lp->ctrl, &c, n.period) == OMRCTL_OK && omrctl_estimator8_restore(&lp->est, &e) == OMRCTL_OK) {
    lp->period = n.period;
    lp->frame_errors = n.frame_errors;
    lp->wd_trips = n.wd_trips;
    lp->warm = lp->anchor = true;
  } else {
    /* Cold after all: the initial states (as a reset gives them). */
    init(lp, params);
  }
}

/* ---- the loop ------------------------------------------------------------- */

omrctl_status fil_boot(fil_loop *lp, uint8_t paper_case, bool watchdog, const fil_retained *kept, uint8_t *out,
                       size_t *out_len) {
#ifdef FIL_CASE
  /* A build for one case embeds that case's parameters only. */
  if (paper_case != FIL_CASE) return OMRCTL_ERR_CASE;
  const uint8_t c = FIL_CASE;
#else
  const uint8_t c = paper_case == 2 ? 2 : 1;
#endif
  crc_init();
  const omrctl_params *p = c == 2 ? &fil_params_case2 : &fil_params_case1;
  omrctl_status st = init(lp, p);
  if (st != OMRCTL_OK) return st;
  /* Everything after the estimator starts at zero (false, no frame pending), but the
   * receiver's empty CRC. */
  __builtin_memset(&lp->pending, 0, sizeof *lp - offsetof(fil_loop, pending));
  lp->rx_crc = 0xFFFFFFFFu;
  lp->u_max = p->u_max;
  lp->watchdog = watchdog;
  lp->paper_case = c;
  load(lp, kept, p);
  uint8_t h[FIL_MAX_PAYLOAD];
  h[0] = FIL_HELLO;
  put16(h + 1, lp->tx_seq++);
  h[3] = lp->warm ? 1 : 0;
  h[4] = FIL_VERSION;
  h[5] = FIL_IMPL_C;
  h[6] = c;
  *out_len = finish(h, 7, out);
  return OMRCTL_OK;
}

/* A delimiter ended a frame: check and parse it and act on it; true for a TICK. */
__attribute__((noinline)) static bool delimited(fil_loop *lp, fil_retained *kept) {
  uint32_t len = lp->rx_len, crc = lp->rx_crc;
  /* Refused: the payload too long, or its last block incomplete. */
  bool bad = lp->rx_over || len != lp->rx_end;
  lp->rx_len = lp->rx_end = 0;
  lp->rx_zero = lp->rx_over = false;
  lp->rx_crc = 0xFFFFFFFFu;
  /* Parsed into place (not copied): only a valid sensor frame writes it. */
  int f = bad ? FRAME_BAD : parse_host(lp->rx, len, ~crc, &lp->pending);
  switch (f) {
  case FRAME_SENSOR:
    lp->has_pending = true;
    return false;
  case FRAME_TICK:
    return true;
  case FRAME_FORGET:
    forget(kept);
    return false;
  default:
    if (lp->frame_errors != 0xFFFFu) lp->frame_errors++;
    return false;
  }
}

/* A COBS code byte b: the zero the previous block ended with, then a block of b - 1
 * bytes. (A frame is accepted exactly when fil_cobs_decode accepts it into
 * FIL_MAX_PAYLOAD bytes, with the same bytes; one longer than FIL_MAX_ENCODED never is.) */
static void rx_code(fil_loop *lp, uint8_t b) {
  if (lp->rx_zero) {
    uint32_t n = lp->rx_len;
    if (n < FIL_MAX_PAYLOAD) {
      lp->rx[n] = 0;
      lp->rx_len = n + 1;
      lp->rx_crc = crc_table[lp->rx_crc & 0xFFu] ^ (lp->rx_crc >> 8);
    } else {
      lp->rx_over = true;
    }
  }
  lp->rx_zero = b != 0xFF;
  uint32_t end = lp->rx_len + b - 1u;
  if (end > FIL_MAX_PAYLOAD) {
    /* Refused; what follows is read as codes until the delimiter. */
    lp->rx_over = true;
    lp->rx_end = lp->rx_len;
  } else {
    lp->rx_end = end;
  }
}

bool fil_receive(fil_loop *lp, uint8_t b, fil_retained *kept) {
  if (b != 0) {
    uint32_t n = lp->rx_len;
    if (n < lp->rx_end) { /* data: n < rx_end <= FIL_MAX_PAYLOAD */
      lp->rx[n] = b;
      lp->rx_len = n + 1;
      lp->rx_crc = crc_table[(lp->rx_crc ^ b) & 0xFFu] ^ (lp->rx_crc >> 8);
    } else {
      rx_code(lp, b);
    }
    return false;
  }
  /* Any byte since the last delimiter left one of these set. */
  if (lp->rx_len == 0 && lp->rx_end == 0 && !lp->rx_zero && !lp->rx_over) return false;
  return delimited(lp, kept);
}

/* The controller's clock reference becomes now, its state unchanged. */
static bool clock_to(fil_loop *lp, uint32_t now) {
  omrctl_state c;
  return omrctl_snapshot(&lp->ctrl, &c) == OMRCTL_OK && omrctl_restore(&lp->ctrl, &c, now) == OMRCTL_OK;
}

static bool est_has_stepped(const fil_loop *lp) {
  omrctl_estimator_state e;
  return omrctl_estimator8_snapshot(&lp->est, &e) == OMRCTL_OK && e.steps > 0;
}

/* After a warm boot or a watchdog trip: the encoders' and the clocks' reference
 * become this frame's; no step. true if it took. */
__attribute__((noinline)) static bool reanchor(fil_loop *lp, const fil_sensor *s, uint32_t now) {
  omrctl_estimator_input in = {0};
  in.ticks = now;
  for (int i = 0; i < 3; i++) in.counts[i] = (uint32_t)s->enc[i];
  if (omrctl_estimator8_reanchor(&lp->est, &in) != OMRCTL_OK) return false;
  clock_to(lp, now);
  lp->anchor = false;
  lp->last_seq = s->seq;
  return true;
}

static int16_t duty_of(float u, float u_max) {
  float r = u / u_max;
  if (r != r) return 0;
  if (r < -1.0f) r = -1.0f;
  if (r > 1.0f) r = 1.0f;
  return (int16_t)(r * 32767.0f);
}

/* Estimator update and controller step on s; true if both accepted it. */
__attribute__((noinline)) static bool step_on(fil_loop *lp, const fil_sensor *s, uint32_t now, fil_retained *kept,
                                              uint16_t *st, float *ratio) {
  omrctl_estimator_input in;
  in.ticks = now;
  for (int i = 0; i < 3; i++) {
    in.counts[i] = (uint32_t)s->enc[i];
    in.u[i] = (float)lp->duty[i] * lp->u_max / 32767.0f;
    in.fix[i] = s->fix[i]; /* read only with has_fix */
  }
  in.gyro_z = s->gyro;
  in.fix_age = 0.0f;
  in.has_u = true;
  in.has_fix = s->has_fix;
  omrctl_estimator_output e;
  if (omrctl_estimator8_update(&lp->est, &in, &e) != OMRCTL_OK) {
    *st |= FIL_ST_EST_REJECT;
    return false;
  }
  omrctl_input ci;
  ci.ticks = now;
  for (int i = 0; i < 3; i++) {
    ci.xi[i] = e.xi[i];
    ci.xi_dot[i] = e.xi_dot[i];
    ci.xi_d[i] = s->q_d[i];
    ci.xi_d_dot[i] = s->dq_d[i];
    ci.xi_d_ddot[i] = s->ddq_d[i];
  }
  omrctl_output o;
  omrctl_status r = omrctl_step(&lp->ctrl, &ci, &o);
  if (r != OMRCTL_OK) {
    /* The loop's clock reads every sample it steps on, accepted or not: the C
     * interface keeps the previous reference after refused data. */
    if (r == OMRCTL_ERR_NON_FINITE || r == OMRCTL_ERR_OVERFLOW) clock_to(lp, now);
    *st |= FIL_ST_CTL_REJECT;
    return false;
  }
  for (int i = 0; i < 3; i++) {
    lp->duty[i] = duty_of(o.u[i], lp->u_max);
    float ae = o.e[i] < 0.0f ? -o.e[i] : o.e[i];
    float q = ae / o.rho[i];
    if (q > *ratio) *ratio = q;
  }
  if (o.traction_limited) *st |= FIL_ST_TRACTION_LIMITED;
  lp->last_seq = s->seq;
  if (now % FIL_SNAPSHOT_EVERY == 0) save(lp, kept);
  return true;
}

size_t fil_period(fil_loop *lp, fil_retained *kept, uint8_t *out) {
  uint32_t now = ++lp->period;
  uint16_t st = lp->warm ? FIL_ST_WARM : 0;
  float ratio = 0.0f;
  bool fed = false;
  if (!lp->has_pending) {
    st |= FIL_ST_STALE;
  } else {
    lp->has_pending = false;
    if (lp->anchor && est_has_stepped(lp)) {
      fed = reanchor(lp, &lp->pending, now);
      st |= FIL_ST_EST_REJECT;
    } else {
      lp->anchor = false;
      fed = step_on(lp, &lp->pending, now, kept, &st, &ratio);
    }
  }
  if (fed) {
    lp->since_valid = 0;
    lp->tripped = false;
  } else {
    if (lp->since_valid != 0xFFFFFFFFu) lp->since_valid++;
    if (lp->watchdog && lp->since_valid > FIL_HOLD_PERIODS) {
      if (!lp->tripped) {
        lp->tripped = lp->anchor = true;
        for (int i = 0; i < 3; i++) lp->held[i] = lp->duty[i];
        if (lp->wd_trips != 0xFFFFu) lp->wd_trips++;
      }
      st |= FIL_ST_HOLD;
      uint32_t k = lp->since_valid - FIL_HOLD_PERIODS;
      if (k < FIL_RAMP_PERIODS) {
        st |= FIL_ST_RAMP;
        int32_t left = (int32_t)(FIL_RAMP_PERIODS - k);
        for (int i = 0; i < 3; i++) lp->duty[i] = (int16_t)((int32_t)lp->held[i] * left / (int32_t)FIL_RAMP_PERIODS);
      } else {
        for (int i = 0; i < 3; i++) lp->duty[i] = 0;
      }
    }
  }
  uint8_t a[FIL_MAX_PAYLOAD], *p = a;
  *p++ = FIL_ACTUATOR;
  p = put16(p, lp->tx_seq++);
  p = put16(p, lp->last_seq);
  for (int i = 0; i < 3; i++) p = put16(p, (uint16_t)lp->duty[i]);
  p = put16(p, st);
  p = put32(p, bits_of(ratio));
  p = put16(p, lp->frame_errors);
  p = put16(p, lp->wd_trips);
  return finish(a, (size_t)(p - a), out);
}
