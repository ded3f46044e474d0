/* The closed loop of a pid_rc controller spm-rc exported (controllers.h of a run,
 * docs/CONTROLLERS.md) on the plant G_p exported beside it (rc_plant_*), as a real-time
 * implementation would run it. Built by tests/pipelines/test_controllers_c_loop.cpp as C99 and as
 * C++17, in double and (with SPM_CONTROLLERS_FLOAT) in float.
 * The law: -DSPM_LAW=rc_pid (default), rc_rc_<f>hz or rc_rc_leads_<f>hz (the header's prefix).
 * stdin: per sample r (V); stdout: per sample "y u" (V) printed %.17g. Per sample k, with
 * T = ts_s, D = N - m1 and the delay line s[k], ..., s[k - D] (docs/CONTROLLERS.md, pid_rc):
 *   c(k) = k_rc s(k - D + m2)   (0 without RC)
 *   y(k) = C_p x_p + D_p u(k - n_d)   (n_d = 0: the algebraic loop through D_p solved for y)
 *   e(k) = r(k) - y(k);  v(k) = e(k) + c(k)
 *   u(k) = kp v + ki_per_s (I + T v) + kd_s (v - v(k-1)) / T;  I <- I + T v
 *   s(k+1) = -q_b s(k) + q_a (s(k - D) + e(k))
 *   x_p <- A_p x_p + B_p u(k - n_d)  (the input delay as a ring buffer of n_d samples). */
#include <stdio.h>

#include "controllers.h"

#ifndef SPM_LAW
#define SPM_LAW rc_pid
#endif
#define SPM_CAT3(a, b, c) a##b##c
#define SPM_XCAT3(a, b, c) SPM_CAT3(a, b, c)
#define LAW(field) SPM_XCAT3(SPM_LAW, _, field)

enum {
  kNp = rc_plant_nx,
  kNd = rc_plant_input_delay_samples,
  kRing = kNd > 0 ? kNd : 1,
  kDelay = LAW(has_rc) ? LAW(n) - LAW(m1) : 0, /* D */
  kLine = kDelay + 1                           /* s(k), ..., s(k - D) */
};

int main(void) {
  spm_real_t xp[kNp > 0 ? kNp : 1], xp_next[kNp > 0 ? kNp : 1], ring[kRing], line[kLine];
  const spm_real_t ts = (spm_real_t)LAW(ts_s);
  const spm_real_t d_pid = LAW(kp) + LAW(ki_per_s) * ts + LAW(kd_s) / ts;
  spm_real_t integral = SPM_REAL(0), v_prev = SPM_REAL(0);
  int i, j, head = 0, s_head = 0; /* line[s_head] = s(k); line[(s_head + i) % kLine] = s(k - i) */
  for (i = 0; i < kNp; ++i) xp[i] = SPM_REAL(0);
  for (i = 0; i < kRing; ++i) ring[i] = SPM_REAL(0);
  for (i = 0; i < kLine; ++i) line[i] = SPM_REAL(0);
  for (;;) {
    double r_in = 0.0;
    spm_real_t r, y, e, v, u, c = SPM_REAL(0), u_delayed = SPM_REAL(0), s_next;
    if (scanf("%lf", &r_in) != 1) break;
    r = (spm_real_t)r_in;
    if (LAW(has_rc)) c = LAW(k_rc) * line[(s_head + kDelay - LAW(m2)) % kLine];
    y = SPM_REAL(0);
    for (i = 0; i < kNp; ++i) y += rc_plant_c[i] * xp[i];
    if (kNd > 0) {
      u_delayed = ring[head];
      y += rc_plant_d[0] * u_delayed;
    } else if (rc_plant_d[0] != SPM_REAL(0)) {
      /* y = C x + D_p u with u = d_pid (r - y + c) + ki I - (kd / T) v(k-1), solved for y. */
      const spm_real_t free_part = LAW(ki_per_s) * integral - LAW(kd_s) / ts * v_prev;
      y = (y + rc_plant_d[0] * (d_pid * (r + c) + free_part)) / (SPM_REAL(1) + rc_plant_d[0] * d_pid);
    }
    e = r - y;
    v = e + c;
    u = LAW(kp) * v + LAW(ki_per_s) * (integral + ts * v) + LAW(kd_s) * (v - v_prev) / ts;
    integral += ts * v;
    v_prev = v;
    if (LAW(has_rc)) {
      s_next = -LAW(q_b) * line[s_head] + LAW(q_a) * (line[(s_head + kDelay) % kLine] + e);
      s_head = (s_head + kLine - 1) % kLine; /* the slot of s(k - D) takes s(k + 1) */
      line[s_head] = s_next;
    }
    if (kNd > 0) {
      ring[head] = u;
      head = (head + 1) % kRing;
    } else {
      u_delayed = u;
    }
    for (i = 0; i < kNp; ++i) {
      spm_real_t s = rc_plant_b[i] * u_delayed;
      for (j = 0; j < kNp; ++j) s += rc_plant_a[i * kNp + j] * xp[j];
      xp_next[i] = s;
    }
    for (i = 0; i < kNp; ++i) xp[i] = xp_next[i];
    printf("%.17g %.17g\n", (double)y, (double)u);
  }
  return 0;
}
