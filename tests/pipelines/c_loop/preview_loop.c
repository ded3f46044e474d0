/* The finite-preview inverse spm-preview exported (kind preview_inverse, controllers.h of an
 * analyze run, docs/CONTROLLERS.md) run as a real-time feedforward would run it. Built by
 * tests/pipelines/test_spm_preview_model_file.cpp as C99 and as C++17, in double and (with
 * SPM_CONTROLLERS_FLOAT) in float.
 * The controller: -DSPM_LAW=preview_preview_inverse_z (default; the header's prefix of the axis).
 * stdin: the reference r of one period of a periodic scan, one sample per line (the model's
 * output unit); stdout: u of one period, one sample per line, printed %.17g. Per sample k, with
 * the reference known n_p = preview_samples ahead (indices mod N, the reference is periodic):
 *   u(k) = sum_{i=0}^{n_p} fir_taps[i] r(k + i) + C z + D r(k);   z <- A z + B r(k)
 * (causal_a, _b, _c, _d), from z = 0, period after period, until one period's u changes by less
 * than kStop of its peak (the causal part's transient from the zero state has died out); the
 * last period is printed. */
#include <math.h>
#include <stdio.h>

#include "controllers.h"

#ifndef SPM_LAW
#define SPM_LAW preview_preview_inverse_z
#endif
#define SPM_CAT3(a, b, c) a##b##c
#define SPM_XCAT3(a, b, c) SPM_CAT3(a, b, c)
#define LAW(field) SPM_XCAT3(SPM_LAW, _, field)

enum {
  kTaps = LAW(n_taps),
  kNc = LAW(causal_nx),
  kNz = kNc > 0 ? kNc : 1,
  kMaxSamples = 1 << 16,
  kMaxPeriods = 2000
};

#ifdef SPM_CONTROLLERS_FLOAT
static const double kStop = 1e-6; /* float carries 24 bits: the change stalls near 1e-7 */
#else
static const double kStop = 1e-13;
#endif

static double r[kMaxSamples];
static spm_real_t u[kMaxSamples];

int main(void) {
  spm_real_t z[kNz], z_next[kNz];
  int n = 0, i, j, k, period;
  while (n < kMaxSamples && scanf("%lf", &r[n]) == 1) ++n;
  if (n == 0) return 2;
  for (i = 0; i < kNz; ++i) z[i] = SPM_REAL(0);
  for (period = 0; period < kMaxPeriods; ++period) {
    double change = 0.0, peak = 0.0;
    for (k = 0; k < n; ++k) {
      const spm_real_t rk = (spm_real_t)r[k];
      spm_real_t uk = LAW(causal_d)[0] * rk;
      for (i = 0; i < kNc; ++i) uk += LAW(causal_c)[i] * z[i];
      for (i = 0; i < kTaps; ++i) uk += LAW(fir_taps)[i] * (spm_real_t)r[(k + i) % n];
      for (i = 0; i < kNc; ++i) {
        spm_real_t s = LAW(causal_b)[i] * rk;
        for (j = 0; j < kNc; ++j) s += LAW(causal_a)[i * kNc + j] * z[j];
        z_next[i] = s;
      }
      for (i = 0; i < kNc; ++i) z[i] = z_next[i];
      if (fabs((double)uk - (double)u[k]) > change) change = fabs((double)uk - (double)u[k]);
      if (fabs((double)uk) > peak) peak = fabs((double)uk);
      u[k] = uk;
    }
    if (period > 0 && change < kStop * peak) break;
  }
  for (k = 0; k < n; ++k) printf("%.17g\n", (double)u[k]);
  return 0;
}
