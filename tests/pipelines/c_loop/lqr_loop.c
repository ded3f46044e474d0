/* The closed loop of a controller spm-lqr exported (controllers.h of a run, docs/CONTROLLERS.md)
 * on the plant exported beside it, as a real-time implementation would run it. Built by
 * tests/pipelines/test_controllers_c_loop.cpp as C99 and as C++17, in double and (with
 * SPM_CONTROLLERS_FLOAT) in float.
 * The law: lqr_linear (inputs [r; y]) by default, lqr_tracking (inputs [r; y; u_ff]) with
 * -DSPM_LAW_TRACKING. stdin: per sample r (and u_ff) separated by blanks; stdout: per sample
 * "y u" printed %.17g. Per sample k (the order of the stage's own simulation):
 *   y = C_p x_p;  w = [r; y (; u_ff)];  u = C_c z + D_c w;  z <- A_c z + B_c w;
 *   x_p <- A_p x_p + B_p u(k - n_d)  (the input delay as a ring buffer of n_d samples). */
#include <stdio.h>

#include "controllers.h"

#ifdef SPM_LAW_TRACKING
#define LAW(field) lqr_tracking_##field
#else
#define LAW(field) lqr_linear_##field
#endif

enum { kNp = lqr_plant_nx, kNd = lqr_plant_input_delay_samples, kNc = LAW(nx), kNw = LAW(nu) };

int main(void) {
  spm_real_t xp[kNp], xp_next[kNp], z[kNc], z_next[kNc], w[kNw], ring[kNd > 0 ? kNd : 1];
  int i, j, head = 0;
  for (i = 0; i < kNp; ++i) xp[i] = SPM_REAL(0);
  for (i = 0; i < kNc; ++i) z[i] = LAW(x0)[i];
  for (i = 0; i < (kNd > 0 ? kNd : 1); ++i) ring[i] = SPM_REAL(0);
  for (;;) {
    double r = 0.0, u_ff = 0.0;
    spm_real_t y = SPM_REAL(0), u = SPM_REAL(0), u_delayed;
    if (scanf("%lf", &r) != 1) break;
    if (kNw > 2 && scanf("%lf", &u_ff) != 1) return 2;
    for (i = 0; i < kNp; ++i) y += lqr_plant_c[i] * xp[i];
    w[0] = (spm_real_t)r;
    w[1] = y;
    if (kNw > 2) w[kNw - 1] = (spm_real_t)u_ff;
    for (i = 0; i < kNc; ++i) u += LAW(c)[i] * z[i];
    for (j = 0; j < kNw; ++j) u += LAW(d)[j] * w[j];
    for (i = 0; i < kNc; ++i) {
      spm_real_t s = SPM_REAL(0);
      for (j = 0; j < kNc; ++j) s += LAW(a)[i * kNc + j] * z[j];
      for (j = 0; j < kNw; ++j) s += LAW(b)[i * kNw + j] * w[j];
      z_next[i] = s;
    }
    u_delayed = kNd > 0 ? ring[head] : u;
    if (kNd > 0) {
      ring[head] = u;
      head = (head + 1) % (kNd > 0 ? kNd : 1);
    }
    for (i = 0; i < kNp; ++i) {
      spm_real_t s = lqr_plant_b[i] * u_delayed;
      for (j = 0; j < kNp; ++j) s += lqr_plant_a[i * kNp + j] * xp[j];
      xp_next[i] = s;
    }
    for (i = 0; i < kNp; ++i) xp[i] = xp_next[i];
    for (i = 0; i < kNc; ++i) z[i] = z_next[i];
    printf("%.17g %.17g\n", (double)y, (double)u);
  }
  return 0;
}
