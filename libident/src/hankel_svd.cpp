#include "spm/ident/hankel_svd.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <fmt/format.h>
#include <limits>
#include <random>

#include "fftw_planner_lock.h"
#include "spm/sim/errors.h"

namespace spm::ident {

namespace {

using detail::FftwPlanMutex;

/// The Hankel matrix H_ij = g(i + j) (rows x cols) as an FFT operator: H x is the linear
/// correlation of g with x, y_i = sum_j g(i + j) x_j = (g * reverse(x))(i + cols - 1), a circular
/// convolution of length L >= rows + cols - 1 (the wrapped terms land below index cols - 1, never
/// read). H^T is the cols x rows Hankel matrix of the same g. State: the FFTW plans, the spectrum
/// of g and the work buffers.
class HankelFft {
 public:
  HankelFft(const Eigen::VectorXd& g, int rows, int cols) : rows_(rows), cols_(cols) {
    len_ = 1;
    while (len_ < rows + cols - 1) len_ *= 2;
    bins_ = len_ / 2 + 1;
    real_ = fftw_alloc_real(len_);
    spec_ = fftw_alloc_complex(bins_);
    g_spec_.resize(bins_);
    {
      std::lock_guard<std::mutex> lock(FftwPlanMutex());
      forward_ = fftw_plan_dft_r2c_1d(len_, real_, spec_, FFTW_ESTIMATE);
      backward_ = fftw_plan_dft_c2r_1d(len_, spec_, real_, FFTW_ESTIMATE);
    }
    std::fill(real_, real_ + len_, 0.0);
    for (int k = 0; k < rows + cols - 1; ++k) real_[k] = g(k);
    fftw_execute(forward_);
    for (int k = 0; k < bins_; ++k) g_spec_[k] = std::complex<double>(spec_[k][0], spec_[k][1]) / double(len_);
  }
  HankelFft(const HankelFft&) = delete;
  HankelFft& operator=(const HankelFft&) = delete;
  ~HankelFft() {
    {
      std::lock_guard<std::mutex> lock(FftwPlanMutex());
      fftw_destroy_plan(forward_);
      fftw_destroy_plan(backward_);
    }
    fftw_free(real_);
    fftw_free(spec_);
  }

  /// y = H x (transpose = false: x of size cols, y of size rows) or y = H^T x.
  Eigen::VectorXd Apply(const Eigen::VectorXd& x, bool transpose) {
    const int in = transpose ? rows_ : cols_, out = transpose ? cols_ : rows_;
    std::fill(real_, real_ + len_, 0.0);
    for (int j = 0; j < in; ++j) real_[j] = x(in - 1 - j);
    fftw_execute(forward_);
    for (int k = 0; k < bins_; ++k) {
      const std::complex<double> p = g_spec_[k] * std::complex<double>(spec_[k][0], spec_[k][1]);
      spec_[k][0] = p.real();
      spec_[k][1] = p.imag();
    }
    fftw_execute(backward_);
    return Eigen::Map<const Eigen::VectorXd>(real_ + in - 1, out);
  }

  Eigen::MatrixXd Apply(const Eigen::MatrixXd& X, bool transpose) {
    Eigen::MatrixXd Y(transpose ? cols_ : rows_, X.cols());
    for (Eigen::Index j = 0; j < X.cols(); ++j) Y.col(j) = Apply(Eigen::VectorXd(X.col(j)), transpose);
    return Y;
  }

 private:
  int rows_, cols_, len_ = 0, bins_ = 0;
  double* real_ = nullptr;
  fftw_complex* spec_ = nullptr;
  std::vector<std::complex<double>> g_spec_;
  fftw_plan forward_ = nullptr, backward_ = nullptr;
};

void RequireHankelSizes(const Eigen::VectorXd& g, int rows, int cols) {
  Require(rows >= 1, "rows", rows, "rows >= 1");
  Require(cols >= 1, "cols", cols, "cols >= 1");
  Require(g.size() >= Eigen::Index(rows) + cols - 1, "g", g.size(), "g.size() >= rows + cols - 1");
}

/// x minus its projection on the orthonormal columns Q, by classical Gram-Schmidt twice
/// ("twice is enough": orthogonal to working precision).
void Reorthogonalize(const Eigen::Ref<const Eigen::MatrixXd>& Q, Eigen::VectorXd& x) {
  if (Q.cols() == 0) return;
  for (int pass = 0; pass < 2; ++pass) x.noalias() -= Q * (Q.transpose() * x);
}

/// A unit vector orthogonal to Q from the seeded generator (the start vector, and the restart
/// after a breakdown).
Eigen::VectorXd RandomOrthogonalUnit(const Eigen::Ref<const Eigen::MatrixXd>& Q, Eigen::Index size,
                                     std::mt19937_64& gen) {
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::VectorXd x(size);
  for (Eigen::Index i = 0; i < size; ++i) x(i) = nd(gen);
  Reorthogonalize(Q, x);
  return x / x.norm();
}

/// The Lanczos bases and the bidiagonal B_k (alpha on the diagonal, beta above it).
struct Bidiagonalization {
  Eigen::MatrixXd U, V;          // rows x kmax, cols x (kmax + 1)
  Eigen::VectorXd alpha, beta;   // kmax each
  int steps = 0;
  double scale = 0.0;            // max alpha, beta so far (~ sigma_1): the breakdown threshold's unit
};

/// One Golub-Kahan-Lanczos step j: u_j from H v_j, v_{j+1} from H^T u_j, fully reorthogonalized;
/// a coefficient at round-off (the Krylov space invariant) is set to 0 and the vector replaced
/// by a random one orthogonal to the basis.
void LanczosStep(HankelFft& op, Bidiagonalization& b, std::mt19937_64& gen) {
  const int j = b.steps;
  constexpr double kBreakdown = 64 * std::numeric_limits<double>::epsilon();
  Eigen::VectorXd u = op.Apply(Eigen::VectorXd(b.V.col(j)), false);
  if (j > 0) u -= b.beta(j - 1) * b.U.col(j - 1);
  Reorthogonalize(b.U.leftCols(j), u);
  b.alpha(j) = u.norm();
  b.scale = std::max(b.scale, b.alpha(j));
  if (b.alpha(j) <= kBreakdown * b.scale) {
    b.alpha(j) = 0.0;
    b.U.col(j) = RandomOrthogonalUnit(b.U.leftCols(j), b.U.rows(), gen);
  } else {
    b.U.col(j) = u / b.alpha(j);
  }
  Eigen::VectorXd v = op.Apply(Eigen::VectorXd(b.U.col(j)), true) - b.alpha(j) * b.V.col(j);
  Reorthogonalize(b.V.leftCols(j + 1), v);
  b.beta(j) = v.norm();
  b.scale = std::max(b.scale, b.beta(j));
  if (b.beta(j) <= kBreakdown * b.scale || j + 1 == b.V.rows()) {
    b.beta(j) = 0.0;  // the whole column space is spanned: H^T U_k = V_k B_k^T exactly
    if (j + 1 < b.V.rows()) b.V.col(j + 1) = RandomOrthogonalUnit(b.V.leftCols(j + 1), b.V.rows(), gen);
  } else {
    b.V.col(j + 1) = v / b.beta(j);
  }
  b.steps = j + 1;
}

/// Ritz triplets of the current bidiagonalization and their residual estimates beta_k |P(k, i)|.
struct RitzTriplets {
  Eigen::VectorXd sigma, estimate;
  Eigen::MatrixXd P, Q;
};

RitzTriplets Ritz(const Bidiagonalization& b, int count) {
  const int k = b.steps;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(k, k);
  for (int i = 0; i < k; ++i) {
    B(i, i) = b.alpha(i);
    if (i + 1 < k) B(i, i + 1) = b.beta(i);
  }
  Eigen::BDCSVD<Eigen::MatrixXd> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  RitzTriplets t;
  t.sigma = svd.singularValues().head(count);
  t.P = svd.matrixU().leftCols(count);
  t.Q = svd.matrixV().leftCols(count);
  t.estimate = std::abs(b.beta(k - 1)) * t.P.row(k - 1).transpose().cwiseAbs();
  return t;
}

/// max_i sqrt(|H v_i - s_i u_i|^2 + |H^T u_i - s_i v_i|^2) / s_1 by new Hankel products.
double ExplicitResidual(HankelFft& op, const PartialSvdResult& r) {
  const Eigen::MatrixXd rv = op.Apply(r.V, false) - r.U * r.sigma.asDiagonal();
  const Eigen::MatrixXd ru = op.Apply(r.U, true) - r.V * r.sigma.asDiagonal();
  const double s1 = r.sigma(0) > 0 ? r.sigma(0) : 1.0;
  return (rv.colwise().squaredNorm() + ru.colwise().squaredNorm()).cwiseSqrt().maxCoeff() / s1;
}

}  // namespace

Eigen::MatrixXd HankelTimes(const Eigen::VectorXd& g, int rows, int cols, const Eigen::MatrixXd& X, bool transpose) {
  RequireHankelSizes(g, rows, cols);
  Require(X.rows() == (transpose ? rows : cols), "X", X.rows(), transpose ? "X.rows() == rows" : "X.rows() == cols");
  HankelFft op(g, rows, cols);
  return op.Apply(X, transpose);
}

PartialSvdResult PartialHankelSvd(const Eigen::VectorXd& g, int rows, int cols, int count, double tol_rel,
                                  int max_steps) {
  RequireHankelSizes(g, rows, cols);
  const int dim = std::min(rows, cols);
  Require(count >= 1 && count <= dim, "count", count, "1 <= count <= min(rows, cols)");
  Require(tol_rel > 0.0 && tol_rel < 1.0, "tol_rel", tol_rel, "0 < tol_rel < 1");
  Require(max_steps >= count, "max_steps", max_steps, "max_steps >= count");
  Require(g.head(rows + cols - 1).allFinite(), "g", "non-finite", "finite Hankel entries");
  HankelFft op(g, rows, cols);
  const int kmax = std::min(max_steps, dim);
  Bidiagonalization b{Eigen::MatrixXd(rows, kmax), Eigen::MatrixXd(cols, kmax + 1), Eigen::VectorXd::Zero(kmax),
                      Eigen::VectorXd::Zero(kmax)};
  std::mt19937_64 gen(17);  // seeded: the same triplets on every run
  b.V.col(0) = RandomOrthogonalUnit(b.V.leftCols(0), cols, gen);
  PartialSvdResult res;
  int next_check = std::min(kmax, count + 8);
  while (true) {
    LanczosStep(op, b, gen);
    if (b.steps < next_check) continue;
    const RitzTriplets t = Ritz(b, count);
    const double s1 = t.sigma(0) > 0 ? t.sigma(0) : 1.0;
    const bool estimated = t.estimate.maxCoeff() <= tol_rel * s1;
    if (estimated || b.steps == kmax) {
      res.sigma = t.sigma;
      res.U = b.U.leftCols(b.steps) * t.P;
      res.V = b.V.leftCols(b.steps) * t.Q;
      res.lanczos_steps = b.steps;
      res.max_residual_rel = ExplicitResidual(op, res);
      if (res.max_residual_rel <= tol_rel) return res;
      if (b.steps == kmax) break;
    }
    next_check = std::min(kmax, b.steps + std::max(8, b.steps / 2));
  }
  res.status = PartialSvdStatus::kNotConverged;
  res.message = fmt::format("Lanczos bidiagonalization not converged in {} steps: residual {:.3g} sigma_1 > {:.3g}",
                            res.lanczos_steps, res.max_residual_rel, tol_rel);
  return res;
}

}  // namespace spm::ident
