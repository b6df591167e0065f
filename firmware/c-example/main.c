/*
 * The omrctl C interface on the host: Case 1 of the paper (the circle) in closed
 * loop with the Section 4 plant, then the error paths, snapshot/restore and
 * reset; optionally a replay of the firmware's trace, compared bit for bit.
 *
 *   cc -std=c11 -Wall -Wextra -Werror -pedantic -I include \
 *      firmware/c-example/main.c firmware/target/release/libomrctl_c.a -lm -o omrctl-c-example
 *   ./omrctl-c-example [STEPS=2000] [TRACE]
 *
 * Exits 0 only if every check passed. scripts/firmware-check runs it.
 */
#include "omrctl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures;

#define CHECK(cond, ...)                                                  \
  do {                                                                    \
    if (!(cond)) {                                                        \
      fprintf(stderr, "omrctl-c-example: FAIL (%s:%d): ", __FILE__, __LINE__); \
      fprintf(stderr, __VA_ARGS__);                                       \
      fputc('\n', stderr);                                                \
      failures++;                                                         \
    }                                                                     \
  } while (0)

/* ---- The Section 4 plant, eq (11): M xi'' = r^-1 H^T I_a u + h - r^-2 H^T I_b H xi' ---- */

static const double PI = 3.14159265358979323846;
static const double M_ = 10.0, J_ = 0.5, R_ = 0.05, L_ = 0.4;
static const double IA[3] = {0.2, 0.3, 0.4}, IB[3] = {0.01, 0.015, 0.02};

/* The unknown nonlinearity h(z, z'). */
static void h_unknown(const double z[3], const double zd[3], double out[3]) {
  out[0] = z[1] * z[2] * cos(z[0] + zd[0] + zd[1] * z[2]);
  out[1] = sin(z[0] + 2.0) * z[1] + z[2] * cos(z[1] + zd[0]) + zd[1] * z[2];
  out[2] = z[0] * zd[1] * z[2] / (2.0 + sin(z[0] * zd[1] + z[2] + 2.0));
}

/* xi'' for pose x, velocity v, wheel voltages u. */
static void accel(const double x[3], const double v[3], const double u[3], double a[3]) {
  const double phi[3] = {0.0, 2.0 * PI / 3.0, -2.0 * PI / 3.0};
  double H[3][3], hv[3], f[3] = {0, 0, 0}, hk[3];
  for (int i = 0; i < 3; i++) {
    H[i][0] = -sin(x[2] + phi[i]);
    H[i][1] = cos(x[2] + phi[i]);
    H[i][2] = L_;
  }
  for (int i = 0; i < 3; i++) hv[i] = H[i][0] * v[0] + H[i][1] * v[1] + H[i][2] * v[2];
  for (int j = 0; j < 3; j++)
    for (int i = 0; i < 3; i++) f[j] += H[i][j] * (IA[i] * u[i] / R_ - IB[i] * hv[i] / (R_ * R_));
  h_unknown(x, v, hk);
  a[0] = (f[0] + hk[0]) / M_;
  a[1] = (f[1] + hk[1]) / M_;
  a[2] = (f[2] + hk[2]) / J_;
}

/* Advance by dt with u held: RK4 with sub-steps of at most 1 ms. */
static void plant_advance(double x[3], double v[3], const double u[3], double dt) {
  int n = (int)ceil(dt / 1e-3);
  if (n < 1) n = 1;
  double h = dt / n;
  for (int s = 0; s < n; s++) {
    double k1v[3], k2v[3], k3v[3], k4v[3], k2x[3], k3x[3], k4x[3], p[3];
    accel(x, v, u, k1v);
    for (int i = 0; i < 3; i++) { k2x[i] = v[i] + k1v[i] * h / 2; p[i] = x[i] + v[i] * h / 2; }
    accel(p, k2x, u, k2v);
    for (int i = 0; i < 3; i++) { k3x[i] = v[i] + k2v[i] * h / 2; p[i] = x[i] + k2x[i] * h / 2; }
    accel(p, k3x, u, k3v);
    for (int i = 0; i < 3; i++) { k4x[i] = v[i] + k3v[i] * h; p[i] = x[i] + k3x[i] * h; }
    accel(p, k4x, u, k4v);
    for (int i = 0; i < 3; i++) {
      x[i] += (v[i] + 2 * k2x[i] + 2 * k3x[i] + k4x[i]) * h / 6;
      v[i] += (k1v[i] + 2 * k2v[i] + 2 * k3v[i] + k4v[i]) * h / 6;
    }
  }
}

/* The paper's circle xi_d = 0.5 [cos 0.4t, sin 0.4t, 0], with the robot at (x, v). */
static omrctl_input circle_input(double t, const double x[3], const double v[3]) {
  double s = sin(0.4 * t), c = cos(0.4 * t);
  omrctl_input in = {
      .t = (float)t,
      .xi = {(float)x[0], (float)x[1], (float)x[2]},
      .xi_dot = {(float)v[0], (float)v[1], (float)v[2]},
      .xi_d = {(float)(0.5 * c), (float)(0.5 * s), 0.0f},
      .xi_d_dot = {(float)(-0.2 * s), (float)(0.2 * c), 0.0f},
      .xi_d_ddot = {(float)(-0.08 * c), (float)(-0.08 * s), 0.0f},
  };
  return in;
}

/* ---- The checks ---- */

/* Case 1 in closed loop: every step succeeds and the error stays inside the funnel. */
static void closed_loop(omrctl_controller *ctrl, int steps, double rate) {
  double x[3] = {0.1, 0.1, 0.1}, v[3] = {0, 0, 0}, max_e_late = 0;
  int violated = 0, saturated = 0;
  for (int k = 0; k < steps; k++) {
    double t = k / rate;
    omrctl_input in = circle_input(t, x, v);
    omrctl_output out;
    omrctl_status st = omrctl_step(ctrl, &in, &out);
    if (st != OMRCTL_OK) {
      CHECK(0, "closed loop, step %d: %s (%s)", k, omrctl_status_name(st), omrctl_error_field(ctrl));
      return;
    }
    violated += out.funnel_violated;
    saturated += out.saturated;
    for (int i = 0; i < 3; i++) {
      if (fabs(out.e[i]) >= out.rho[i]) violated++;
      if (k >= steps / 2 && fabs(out.e[i]) > max_e_late) max_e_late = fabs(out.e[i]);
    }
    if (k < 3 || k % (int)rate == 0 || k == steps - 1)
      printf("step %4d t=%6.3f u=[% .5f % .5f % .5f] e=[% .5f % .5f % .5f] rho=%.4f\n", k, t,
             out.u[0], out.u[1], out.u[2], out.e[0], out.e[1], out.e[2], out.rho[0]);
    double u[3] = {out.u[0], out.u[1], out.u[2]};
    plant_advance(x, v, u, 1.0 / rate);
  }
  printf("closed loop: %d steps at %.0f Hz, funnel violations %d, saturated steps %d, "
         "max |e| over the second half %.4f\n", steps, rate, violated, saturated, max_e_late);
  CHECK(violated == 0, "the error left the funnel %d times", violated);
  CHECK(max_e_late < 0.05, "max |e| over the second half %.4f >= rho_inf 0.05", max_e_late);
}

static void error_paths(void) {
  static omrctl_controller c; /* static storage is zeroed: "never initialised" */
  double x[3] = {0.1, 0.1, 0.1}, v[3] = {0, 0, 0};
  omrctl_input in = circle_input(0.0, x, v);
  omrctl_output out;

  CHECK(omrctl_step(&c, &in, &out) == OMRCTL_ERR_UNINITIALISED, "step before init");
  CHECK(omrctl_init(&c, 3) == OMRCTL_ERR_CASE, "case 3");
  CHECK(omrctl_init(NULL, OMRCTL_CASE_1) == OMRCTL_ERR_NULL, "init(NULL)");
  CHECK(omrctl_init(&c, OMRCTL_CASE_1) == OMRCTL_OK, "init");
  CHECK(omrctl_step(&c, NULL, &out) == OMRCTL_ERR_NULL, "step(NULL input)");
  CHECK(omrctl_step(&c, &in, NULL) == OMRCTL_ERR_NULL, "step(NULL output)");
  CHECK(omrctl_step(&c, &in, &out) == OMRCTL_OK, "first step");

  /* The same t again. */
  omrctl_status st = omrctl_step(&c, &in, &out);
  printf("same t again: %s\n", omrctl_status_name(st));
  CHECK(st == OMRCTL_ERR_TIME_NOT_INCREASING, "same t: %s", omrctl_status_name(st));

  /* A NaN velocity: the index into the input's 16 floats and the field's name. */
  omrctl_input bad = circle_input(0.005, x, v);
  bad.xi_dot[2] = NAN;
  st = omrctl_step(&c, &bad, &out);
  printf("NaN xi_dot[2]: %s, index %d, field \"%s\"\n", omrctl_status_name(st),
         (int)omrctl_error_index(&c), omrctl_error_field(&c));
  CHECK(st == OMRCTL_ERR_NON_FINITE && omrctl_error_index(&c) == 6 &&
            strcmp(omrctl_error_field(&c), "xi_dot[2]") == 0,
        "NaN xi_dot[2]");

  /* Invalid parameters name the field. */
  omrctl_params p;
  CHECK(omrctl_params_paper(OMRCTL_CASE_1, &p) == OMRCTL_OK, "params_paper");
  p.beta = 0.4f;
  static omrctl_controller c2;
  st = omrctl_init_params(&c2, &p);
  printf("beta = 0.4: %s, %s %s\n", omrctl_status_name(st), omrctl_error_field(&c2),
         omrctl_error_reason(&c2));
  CHECK(st == OMRCTL_ERR_PARAM && strcmp(omrctl_error_field(&c2), "beta") == 0, "beta");
}

/* Snapshot after some steps, restore into a second controller: both continue
 * with bit-identical outputs; reset brings back the initial state. */
static void snapshot_restore(void) {
  static omrctl_controller a, b, fresh;
  static omrctl_state s, s0, s_fresh;
  double x[3] = {0.1, 0.1, 0.1}, v[3] = {0, 0, 0};
  CHECK(omrctl_init(&a, OMRCTL_CASE_1) == OMRCTL_OK && omrctl_init(&b, OMRCTL_CASE_1) == OMRCTL_OK &&
            omrctl_init(&fresh, OMRCTL_CASE_1) == OMRCTL_OK,
        "init");
  omrctl_output oa, ob;
  for (int k = 0; k < 100; k++) {
    omrctl_input in = circle_input(k * 0.005, x, v);
    CHECK(omrctl_step(&a, &in, &oa) == OMRCTL_OK, "step %d", k);
    double u[3] = {oa.u[0], oa.u[1], oa.u[2]};
    plant_advance(x, v, u, 0.005);
  }
  CHECK(omrctl_snapshot(&a, &s) == OMRCTL_OK && s.steps == 100, "snapshot");
  CHECK(omrctl_restore(&b, &s) == OMRCTL_OK, "restore");
  int differ = 0;
  for (int k = 100; k < 150; k++) {
    omrctl_input in = circle_input(k * 0.005, x, v);
    CHECK(omrctl_step(&a, &in, &oa) == OMRCTL_OK && omrctl_step(&b, &in, &ob) == OMRCTL_OK, "step %d", k);
    differ += memcmp(oa.u, ob.u, sizeof oa.u) != 0;
    double u[3] = {oa.u[0], oa.u[1], oa.u[2]};
    plant_advance(x, v, u, 0.005);
  }
  printf("snapshot at step 100, restored: 50 more steps, %d outputs differ\n", differ);
  CHECK(differ == 0, "restored controller differs");

  s.theta_b_hat[7] = INFINITY;
  CHECK(omrctl_restore(&b, &s) == OMRCTL_ERR_STATE, "restore(inf)");
  CHECK(omrctl_reset(&b) == OMRCTL_OK, "reset");
  CHECK(omrctl_snapshot(&b, &s0) == OMRCTL_OK && omrctl_snapshot(&fresh, &s_fresh) == OMRCTL_OK, "snapshots");
  CHECK(memcmp(&s0, &s_fresh, sizeof s0) == 0, "reset is not the initial state");
}

/* Replays the firmware's trace (see docs/firmware.md: 16-byte header, 19 floats a
 * record: the input, then the expected u), comparing u bit for bit. */
static void replay(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) {
    CHECK(0, "cannot open %s", path);
    return;
  }
  unsigned char hdr[16];
  CHECK(fread(hdr, 1, 16, f) == 16 && memcmp(hdr, "OMRT", 4) == 0 && hdr[4] == 1 && hdr[6] == 19,
        "%s: not a version-1 trace", path);
  uint32_t n = hdr[8] | hdr[9] << 8 | (uint32_t)hdr[10] << 16 | (uint32_t)hdr[11] << 24;
  uint32_t pc = hdr[12] | hdr[13] << 8 | (uint32_t)hdr[14] << 16 | (uint32_t)hdr[15] << 24;
  static omrctl_controller c;
  CHECK(omrctl_init(&c, pc) == OMRCTL_OK, "init case %u", (unsigned)pc);
  uint32_t k, mismatches = 0;
  for (k = 0; k < n; k++) {
    float rec[19]; /* little-endian floats: this host is little-endian */
    if (fread(rec, sizeof rec, 1, f) != 1) break;
    omrctl_input in;
    memcpy(&in, rec, sizeof in);
    omrctl_output out;
    omrctl_status st = omrctl_step(&c, &in, &out);
    if (st != OMRCTL_OK) {
      CHECK(0, "replay step %u: %s", (unsigned)k, omrctl_status_name(st));
      break;
    }
    mismatches += memcmp(out.u, rec + 16, sizeof out.u) != 0;
  }
  fclose(f);
  printf("trace replay: %u of %u steps, %u outputs differ from the Rust host's\n", (unsigned)k,
         (unsigned)n, (unsigned)mismatches);
  CHECK(k == n && mismatches == 0, "trace replay");
}

int main(int argc, char **argv) {
  _Static_assert(sizeof(omrctl_input) == 16 * sizeof(float), "omrctl_input is 16 floats");
  if (OMRCTL_ABI_CHECK() != OMRCTL_OK) {
    fprintf(stderr, "omrctl-c-example: header and library do not match\n");
    return 2;
  }
  int steps = argc > 1 ? atoi(argv[1]) : 2000;
  static omrctl_controller ctrl;
  omrctl_status st = omrctl_init(&ctrl, OMRCTL_CASE_1);
  CHECK(st == OMRCTL_OK, "init: %s", omrctl_status_name(st));
  printf("omrctl C example: Case 1, controller storage %u bytes\n", (unsigned)sizeof ctrl);
  closed_loop(&ctrl, steps, 200.0);
  error_paths();
  snapshot_restore();
  if (argc > 2) replay(argv[2]);
  printf("omrctl-c-example: %s\n", failures ? "FAILED" : "ok");
  return failures ? 1 : 0;
}
