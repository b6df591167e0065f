/*
 * The firmware-in-the-loop control loop in C99, through the C interface
 * (include/omrctl.h): the same loop as the Rust crate omrctl-fil, written from
 * the link's specification (docs/firmware.md, "Firmware in the loop"), so that
 * for the same received bytes it writes the same ACTUATOR and HELLO bytes.
 *
 * Per control period (fil_period): take the period's SENSOR frame (the last
 * valid one received since the previous period), estimator update (encoders,
 * gyro, optional pose fix, the voltage of the duties written last period),
 * controller step (f32, the embedded recommended preset), duties in Q15, one
 * ACTUATOR frame. A watchdog holds the duties for FIL_HOLD_PERIODS periods
 * without a valid frame, then ramps them to zero over FIL_RAMP_PERIODS and
 * holds the controller. A snapshot goes into one of two CRC-checked slots
 * every FIL_SNAPSHOT_EVERY periods for a warm start.
 *
 * No allocation, no global state: the caller owns the fil_loop, the
 * fil_retained (in RAM the start-up code leaves alone) and the output buffer.
 */
#ifndef FIL_H
#define FIL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "omrctl.h"

#define FIL_PERIOD_S 1e-3f
#define FIL_HOLD_PERIODS 20u
#define FIL_RAMP_PERIODS 30u
#define FIL_SNAPSHOT_EVERY 100u
#define FIL_MAX_PAYLOAD 96u
#define FIL_MAX_ENCODED (FIL_MAX_PAYLOAD + FIL_MAX_PAYLOAD / 254u + 1u)
#define FIL_MAX_FRAME (FIL_MAX_ENCODED + 1u)
#define FIL_SNAP_WORDS 224u
/* HELLO's impl byte of this implementation (0 is the Rust one). */
#define FIL_IMPL_C 1u

/* The frames' kinds. */
#define FIL_SENSOR 0x01u
#define FIL_SENSOR_TRAJ 0x02u
#define FIL_TICK 0x03u
#define FIL_COMMAND 0x04u
#define FIL_ACTUATOR 0x81u
#define FIL_HELLO 0x82u
#define FIL_VERSION 2u
#define FIL_OP_FORGET 1u
#define FIL_TRAJ_CIRCLE 1u

/* ACTUATOR status bits. */
#define FIL_ST_HOLD (1u << 0)
#define FIL_ST_RAMP (1u << 1)
#define FIL_ST_TRACTION_LIMITED (1u << 2)
#define FIL_ST_EST_REJECT (1u << 3)
#define FIL_ST_CTL_REJECT (1u << 4)
#define FIL_ST_WARM (1u << 5)
#define FIL_ST_STALE (1u << 6)

/* One slot of the warm-start snapshot: FIL_SNAP_WORDS words and their CRC-32. */
typedef struct {
  uint32_t words[FIL_SNAP_WORDS];
  uint32_t crc;
} fil_slot;

/* What survives a reset: two slots written in turn. All zero: nothing kept. */
typedef struct {
  fil_slot slots[2];
  uint32_t next;
} fil_retained;

/* One SENSOR (or SENSOR_TRAJ, with its reference computed) frame. */
typedef struct {
  uint16_t seq;
  bool has_fix;
  int32_t enc[3];
  float gyro;
  float fix[3];
  float q_d[3], dq_d[3], ddq_d[3];
} fil_sensor;

/* The loop: controller, estimator, watchdog, counters, receiver. */
typedef struct {
  omrctl_controller ctrl;
  omrctl_estimator8 est;
  fil_sensor pending;
  float u_max;
  uint32_t period;
  uint32_t since_valid;
  uint16_t frame_errors, wd_trips;
  uint16_t last_seq, tx_seq;
  int16_t duty[3], held[3];
  bool has_pending, tripped, anchor, warm, watchdog;
  uint8_t paper_case;
  /* The frame being received, decoded as its bytes arrive (fil_receive): rx_len
   * bytes so far, the current COBS block's data ending at rx_end (rx_len == rx_end:
   * the next byte is a code), rx_zero when a zero comes before the next block,
   * rx_over when the payload ran past FIL_MAX_PAYLOAD, rx_crc the running CRC-32 of
   * the decoded bytes. */
  uint32_t rx_len, rx_end;
  bool rx_zero, rx_over;
  uint32_t rx_crc;
  uint8_t rx[FIL_MAX_PAYLOAD];
} fil_loop;

/* Boots for paper case 1 or 2 (warm from the newest valid snapshot in kept, else
 * cold); out gets the HELLO frame, *out_len its length. watchdog is false only
 * for the ablation. OMRCTL_OK or the C interface's error. */
omrctl_status fil_boot(fil_loop *lp, uint8_t paper_case, bool watchdog, const fil_retained *kept, uint8_t *out,
                       size_t *out_len);

/* Takes one received byte; true when it ended a TICK frame (LOCKSTEP: then run
 * fil_period). */
bool fil_receive(fil_loop *lp, uint8_t b, fil_retained *kept);

/* One control period: out (FIL_MAX_FRAME bytes) gets its ACTUATOR frame; its length. */
size_t fil_period(fil_loop *lp, fil_retained *kept, uint8_t *out);

/* Whether this boot was warm. */
static inline bool fil_warm(const fil_loop *lp) { return lp->warm; }

/* CRC-32/IEEE (zlib's) of n bytes. */
uint32_t fil_crc32(const uint8_t *p, size_t n);

/* COBS decoding of one frame without its delimiter into dst (cap bytes): the
 * decoded length, or -1 if src is no valid encoding or dst too short. */
int fil_cobs_decode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap);

#endif
