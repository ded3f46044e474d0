#include "spm/ident/era.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <mutex>
#include <numbers>

#include "fftw_planner_lock.h"
#include "spm/ident/hankel_svd.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace spm::ident {

void EraOptions::Validate() const {
  Require(hankel_rows >= 1, "EraOptions::hankel_rows", hankel_rows, "hankel_rows >= 1");
  Require(hankel_cols >= 1, "EraOptions::hankel_cols", hankel_cols, "hankel_cols >= 1");
  Require(order >= 0, "EraOptions::order", order, "order >= 0");
  Require(energy_fraction > 0.0 && energy_fraction <= 1.0, "EraOptions::energy_fraction", energy_fraction,
          "0 < energy_fraction <= 1");
  Require(max_order >= 1, "EraOptions::max_order", max_order, "max_order >= 1");
  Require(rank_tol > 0.0 && rank_tol < 1.0, "EraOptions::rank_tol", rank_tol, "0 < rank_tol < 1");
  Require(fft_length == 0 || (fft_length >= 2 * (hankel_rows + hankel_cols + 1) && fft_length % 2 == 0),
          "EraOptions::fft_length", fft_length,
          "fft_length = 0 or even and >= 2 (hankel_rows + hankel_cols + 1)");
  Require(partial_svd_tol > 0.0 && partial_svd_tol <= 1e-6, "EraOptions::partial_svd_tol", partial_svd_tol,
          "0 < partial_svd_tol <= 1e-6");
  Require(svd != EraSvd::kPartial || order > 0 || order_criterion == EraOrderCriterion::kGap, "EraOptions::svd",
          "partial", "svd = \"partial\" needs order > 0 or order_criterion = \"gap\" (\"energy\" needs all sigma)");
}

namespace {

using detail::FftwPlanMutex;

int FftLength(const EraOptions& o) {
  if (o.fft_length > 0) return o.fft_length;
  const int need = std::max(4096, 2 * (o.hankel_rows + o.hankel_cols + 1));
  int n = 1;
  while (n < need) n *= 2;
  return n;
}

}  // namespace

Eigen::VectorXd MarkovFromFrf(const FrfData& data, double ts_s, const EraOptions& options) {
  options.Validate();
  Require(std::isfinite(ts_s) && ts_s > 0.0, "ts_s", ts_s, "ts_s > 0 and finite");
  Validate(data);
  const Eigen::Index m = data.freq_hz.size();
  const double nyquist = 0.5 / ts_s;
  if (data.freq_hz(m - 1) > nyquist * (1.0 + 1e-12)) {
    throw InputError("FRF frequency above Nyquist", fmt::format("{} index {}", data.source, m - 1),
                     fmt::format("{} Hz > {} Hz", data.freq_hz(m - 1), nyquist));
  }
  const int N = FftLength(options);
  const bool mag_phase = options.interpolation == FrfInterpolation::kMagPhase;
  // Interpolation nodes.
  Eigen::VectorXd a(m), b(m);  // (log|G|, phase) or (re, im)
  if (mag_phase) {
    const Eigen::VectorXd ph = spm::sim::UnwrappedPhaseDeg(data.response) * (std::numbers::pi / 180.0);
    for (Eigen::Index i = 0; i < m; ++i) {
      a(i) = std::log(std::max(std::abs(data.response(i)), 1e-300));
      b(i) = ph(i);
    }
  } else {
    a = data.response.real();
    b = data.response.imag();
  }
  auto value = [&](double va, double vb) {
    return mag_phase ? std::polar(std::exp(va), vb) : std::complex<double>(va, vb);
  };
  // Roll-off slope of log|G| against log f over the top octave of the data (>= 2 points).
  double slope = 0.0;
  if (m >= 2) {
    const double f_top = data.freq_hz(m - 1);
    Eigen::Index i0 = m - 2;
    while (i0 > 0 && data.freq_hz(i0 - 1) >= 0.5 * f_top) --i0;
    double s1 = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (Eigen::Index i = i0; i < m; ++i) {
      if (data.freq_hz(i) <= 0) continue;
      const double x = std::log(data.freq_hz(i)), y = std::log(std::max(std::abs(data.response(i)), 1e-300));
      s1 += 1; sx += x; sy += y; sxx += x * x; sxy += x * y;
    }
    const double det = s1 * sxx - sx * sx;
    if (s1 >= 2 && det > 0) slope = std::min(0.0, (s1 * sxy - sx * sy) / det);
  }
  const int K = N / 2 + 1;
  fftw_complex* in = fftw_alloc_complex(K);
  double* out = fftw_alloc_real(N);
  Eigen::Index i = 0;
  for (int k = 0; k < K; ++k) {
    const double f = static_cast<double>(k) / (N * ts_s);
    std::complex<double> g;
    if (f <= data.freq_hz(0)) {
      g = data.response(0);
    } else if (f > data.freq_hz(m - 1)) {
      if (options.beyond_data == FrfBeyondData::kZero) {
        g = 0.0;
      } else {
        const double mag = std::abs(data.response(m - 1)) * std::pow(f / data.freq_hz(m - 1), slope);
        g = std::polar(mag, mag_phase ? b(m - 1) : std::arg(data.response(m - 1)));
      }
    } else {
      while (i + 1 < m && data.freq_hz(i + 1) < f) ++i;
      const Eigen::Index j = std::min(i + 1, m - 1);
      const double t = (j == i) ? 0.0 : (f - data.freq_hz(i)) / (data.freq_hz(j) - data.freq_hz(i));
      g = value(a(i) + t * (a(j) - a(i)), b(i) + t * (b(j) - b(i)));
    }
    in[k][0] = g.real();
    in[k][1] = g.imag();
  }
  fftw_plan plan;
  {
    std::lock_guard<std::mutex> lock(FftwPlanMutex());
    plan = fftw_plan_dft_c2r_1d(N, in, out, FFTW_ESTIMATE);
  }
  fftw_execute(plan);
  Eigen::VectorXd h = Eigen::Map<Eigen::VectorXd>(out, N) / static_cast<double>(N);
  {
    std::lock_guard<std::mutex> lock(FftwPlanMutex());
    fftw_destroy_plan(plan);
  }
  fftw_free(in);
  fftw_free(out);
  return h;
}

namespace {

/// Input checks of EraFromMarkov (options validated by the caller).
void RequireMarkov(const Eigen::VectorXd& markov, double ts_s, int delay_samples, const EraOptions& options) {
  Require(std::isfinite(ts_s) && ts_s > 0.0, "ts_s", ts_s, "ts_s > 0 and finite");
  Require(delay_samples >= 0, "delay_samples", delay_samples, "delay_samples >= 0");
  const int r = options.hankel_rows, c = options.hankel_cols;
  if (markov.size() < r + c + 1) {
    throw InputError("Hankel matrix larger than the Markov parameters can fill (need rows + cols + 1)",
                     "EraOptions::hankel_rows/hankel_cols",
                     fmt::format("{} x {} needs {} Markov parameters, have {}", r, c, r + c + 1, markov.size()));
  }
  for (Eigen::Index k = 0; k < r + c + 1; ++k) {
    if (!std::isfinite(markov(k))) {
      throw InputError("non-finite Markov parameter", fmt::format("markov[{}]", k), ErrorValue(markov(k)));
    }
  }
}

/// The computed singular values and leading vectors of H(0).
struct HankelFactors {
  Eigen::VectorXd sigma;  // descending: all (full) or the leading ones (partial)
  Eigen::MatrixXd U, V;   // their singular vectors (thin)
  EraSvdReport report;
};

bool UsePartialSvd(const EraOptions& o) {
  const bool allowed = o.order > 0 || o.order_criterion == EraOrderCriterion::kGap;
  if (o.svd == EraSvd::kPartial) return true;  // Validate() has checked `allowed`
  return o.svd == EraSvd::kAuto && allowed && std::min(o.hankel_rows, o.hankel_cols) >= kPartialSvdMinSize;
}

/// H(0)_ij = h_{1+i+j} (r x c) as a dense matrix (offset 1) or H(1) (offset 2).
Eigen::MatrixXd DenseHankel(const Eigen::VectorXd& markov, int offset, int r, int c) {
  Eigen::MatrixXd H(r, c);
  for (int j = 0; j < c; ++j) H.col(j) = markov.segment(offset + j, r);
  return H;
}

HankelFactors FullHankelSvd(const Eigen::VectorXd& markov, const EraOptions& o, std::string note) {
  Eigen::BDCSVD<Eigen::MatrixXd> svd(DenseHankel(markov, 1, o.hankel_rows, o.hankel_cols),
                                     Eigen::ComputeThinU | Eigen::ComputeThinV);
  HankelFactors f{svd.singularValues(), svd.matrixU(), svd.matrixV(), EraSvdReport{}};
  f.report.note = std::move(note);
  return f;
}

/// The leading order + 1 (given order) or max_order + 1 (gap criterion) triplets by
/// PartialHankelSvd; the full SVD when they do not converge (said in report.note).
HankelFactors HankelSvd(const Eigen::VectorXd& markov, const EraOptions& o) {
  if (!UsePartialSvd(o)) return FullHankelSvd(markov, o, "");
  const int r = o.hankel_rows, c = o.hankel_cols, dim = std::min(r, c);
  const int count = std::min(dim, (o.order > 0 ? o.order : o.max_order) + 1);
  // Krylov dimension cap: well-separated leading values converge in a few times `count` steps.
  const int max_steps = std::min(dim, std::max(4 * count, count + 200));
  PartialSvdResult p = PartialHankelSvd(markov.segment(1, r + c - 1), r, c, count, o.partial_svd_tol, max_steps);
  if (!p.Ok()) return FullHankelSvd(markov, o, p.message + "; full SVD used");
  HankelFactors f{std::move(p.sigma), std::move(p.U), std::move(p.V), EraSvdReport{}};
  f.report.method = EraSvd::kPartial;
  f.report.lanczos_steps = p.lanczos_steps;
  f.report.max_residual_rel = p.max_residual_rel;
  return f;
}

/// Numerical rank, order and its reason into res (from the computed sigma).
void ChooseOrder(const Eigen::VectorXd& sigma, const EraOptions& options, EraResult& res) {
  const int kmax = static_cast<int>(sigma.size());
  int rank = 0;
  if (sigma(0) > 0) {
    while (rank < kmax && sigma(rank) > options.rank_tol * sigma(0)) ++rank;
  }
  res.numerical_rank = rank;
  if (rank == 0) throw InputError("Hankel matrix is zero (no impulse response)", "markov", ErrorValue(sigma(0)));
  int n = options.order;
  if (n > 0) {
    if (n > rank) {
      throw InputError(fmt::format("order above the numerical rank of the Hankel matrix ({} singular values > "
                                   "{} sigma_1)", rank, options.rank_tol),
                       "EraOptions::order", ErrorValue(n));
    }
    res.order_reason = "given";
  } else if (options.order_criterion == EraOrderCriterion::kGap) {
    // Ratios sigma_k / sigma_{k+1} for k = 1 .. min(max_order, size - 1), including the gap at the
    // numerical rank (to a singular value below rank_tol, possibly 0: ratio infinite); never above
    // the rank. (The partial SVD computes max_order + 1 values: the same ratios.)
    const int top = std::min(options.max_order, kmax - 1);
    n = std::min(rank, options.max_order);
    double best = 0.0;
    for (int k = 1; k <= std::min(top, rank); ++k) {
      const double ratio = sigma(k) > 0 ? sigma(k - 1) / sigma(k) : std::numeric_limits<double>::infinity();
      if (ratio > best) { best = ratio; n = k; }
    }
    res.order_reason = top >= 1 ? fmt::format("largest gap sigma_{}/sigma_{} = {:.4g}", n, n + 1, best)
                                : "numerical rank";
  } else {
    const double total = sigma.head(rank).sum();
    double acc = 0.0;
    n = std::min(options.max_order, rank);
    for (int k = 0; k < rank; ++k) {
      acc += sigma(k);
      if (acc >= options.energy_fraction * total) { n = std::min(k + 1, options.max_order); break; }
    }
    res.order_reason = fmt::format("energy fraction {:.6g} of sum sigma reached at {}",
                                   sigma.head(n).sum() / total, n);
  }
  res.order = n;
}

/// G_1: A = S1^-1/2 U1^T H(1) V1 S1^-1/2, B = S1^1/2 V1^T e_1, C = e_1^T U1 S1^1/2, D = h_0 or 0.
spm::sim::StateSpace BalancedRealization(const Eigen::VectorXd& markov, const HankelFactors& f, int n,
                                         double ts_s, const EraOptions& options) {
  const int r = options.hankel_rows, c = options.hankel_cols;
  const Eigen::VectorXd s_sqrt = f.sigma.head(n).cwiseSqrt();
  const Eigen::VectorXd s_isqrt = s_sqrt.cwiseInverse();
  const Eigen::MatrixXd U1 = f.U.leftCols(n);
  const Eigen::MatrixXd V1 = f.V.leftCols(n);
  // U1^T H(1) V1: dense with the full SVD (as before), H(1) V1 by FFT with the partial one (no
  // r x c matrix formed).
  const Eigen::MatrixXd projected = f.report.method == EraSvd::kFull
                                        ? Eigen::MatrixXd(U1.transpose() * DenseHankel(markov, 2, r, c) * V1)
                                        : Eigen::MatrixXd(U1.transpose() * HankelTimes(markov.segment(2, r + c - 1), r, c, V1));
  spm::sim::StateSpace g1;
  g1.A = s_isqrt.asDiagonal() * projected * s_isqrt.asDiagonal();
  g1.B = (s_sqrt.asDiagonal() * V1.row(0).transpose());
  g1.C = U1.row(0) * s_sqrt.asDiagonal();
  g1.D = Eigen::MatrixXd::Constant(1, 1, options.estimate_feedthrough ? markov(0) : 0.0);
  g1.ts_s = ts_s;
  g1.input_delay_samples = 0;
  return g1;
}

}  // namespace

EraResult EraFromMarkov(const Eigen::VectorXd& markov, double ts_s, int delay_samples,
                        const EraOptions& options) {
  options.Validate();
  RequireMarkov(markov, ts_s, delay_samples, options);
  const HankelFactors f = HankelSvd(markov, options);
  EraResult res;
  res.hankel_singular_values = f.sigma;
  res.svd = f.report;
  res.delay_samples = delay_samples;
  ChooseOrder(f.sigma, options, res);
  res.g1 = BalancedRealization(markov, f, res.order, ts_s, options);
  spm::sim::StateSpace delayed = res.g1;
  delayed.input_delay_samples = delay_samples;
  res.g2 = spm::sim::AppendDelayStates(delayed);
  res.markov = markov;
  return res;
}

EraResult EraFromFrf(const FrfData& delay_free, double ts_s, int delay_samples, const EraOptions& options) {
  return EraFromMarkov(MarkovFromFrf(delay_free, ts_s, options), ts_s, delay_samples, options);
}

}  // namespace spm::ident
