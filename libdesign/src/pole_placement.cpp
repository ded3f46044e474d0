#include "spm/design/pole_placement.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <fmt/format.h>
#include <numbers>

#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/observability.h"

namespace spm::design {

namespace {

// Relative rank tolerance of the controllability (PBH) check on the balanced pair, as
// sim::UnobservableModes reads it: sigma_min([A - lambda I, b]) <= tol max(1, ||[A b]||_F).
constexpr double kPlacementPbhTol = 1e-11;

using Complex = std::complex<double>;
using Eigen::MatrixXd;
using Eigen::VectorXd;

bool LessComplex(const Complex& a, const Complex& b) {
  return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
}

std::string Fmt(const Complex& z) { return fmt::format("{}{:+}i", z.real(), z.imag()); }

// A requested eigenvalue block: one real value or a pair (value with Im > 0 and its conjugate).
struct Block {
  Complex lambda;
  bool pair;
};

std::vector<Block> PairUp(const sim::ComplexVector& poles, double tol, const char* where) {
  std::vector<Block> blocks;
  std::vector<Complex> pos, neg;
  for (const auto& p : poles) {
    if (!std::isfinite(p.real()) || !std::isfinite(p.imag())) throw InputError("non-finite pole", where, Fmt(p));
    const double scale = std::max(1.0, std::abs(p));
    if (std::abs(p.imag()) <= tol * scale) {
      blocks.push_back({Complex(p.real(), 0.0), false});
    } else if (p.imag() > 0) {
      pos.push_back(p);
    } else {
      neg.push_back(p);
    }
  }
  std::vector<bool> used(neg.size(), false);
  for (const auto& p : pos) {
    size_t best = neg.size();
    double dist = 1e300;
    for (size_t j = 0; j < neg.size(); ++j) {
      if (!used[j] && std::abs(std::conj(neg[j]) - p) < dist) {
        dist = std::abs(std::conj(neg[j]) - p);
        best = j;
      }
    }
    if (best == neg.size() || dist > 1e-9 * std::max(1.0, std::abs(p))) {
      throw InputError("complex pole without its conjugate", where, Fmt(p));
    }
    used[best] = true;
    blocks.push_back({0.5 * (p + std::conj(neg[best])), true});
  }
  for (size_t j = 0; j < neg.size(); ++j) {
    if (!used[j]) throw InputError("complex pole without its conjugate", where, Fmt(neg[j]));
  }
  return blocks;
}

// Full orthogonal matrix whose first columns span the columns of X (n x k, full column rank),
// and R (k x k) with X = Z(:, 0:k-1) R.
void OrthogonalCompletion(const MatrixXd& X, MatrixXd& Z, MatrixXd& R) {
  const auto n = X.rows(), k = X.cols();
  Eigen::HouseholderQR<MatrixXd> qr(X);
  Z = qr.householderQ() * MatrixXd::Identity(n, n);
  R = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
}

// Recursive deflation (see the header). Returns the gain f (1 x n) with eig(A - b f) = blocks.
Eigen::RowVectorXd Deflate(const MatrixXd& A, const VectorXd& b, const std::vector<Block>& blocks, size_t first) {
  const auto n = A.rows();
  if (n == 0) return Eigen::RowVectorXd(0);
  assert(first < blocks.size());
  // Householder H with H b = beta e_1 (H symmetric orthogonal).
  Eigen::HouseholderQR<MatrixXd> qb(b);
  const MatrixXd H = qb.householderQ() * MatrixXd::Identity(n, n);  // H^T b = beta e_1
  const double beta = qb.matrixQR()(0, 0);
  const MatrixXd Ab = H.transpose() * A * H;  // A_bar; f_bar = f H
  const Block& blk = blocks[first];
  const int k = blk.pair ? 2 : 1;
  // Null vector x of rows 1..n-1 of (A_bar - lambda I): the last column of the Q of QR(M^H).
  Eigen::MatrixXcd M = Ab.bottomRows(n - 1).cast<Complex>();
  for (Eigen::Index i = 1; i < n; ++i) M(i - 1, i) -= blk.lambda;
  Eigen::VectorXcd x;
  if (n == 1) {
    x = Eigen::VectorXcd::Ones(1);
  } else {
    Eigen::HouseholderQR<Eigen::MatrixXcd> qr(M.adjoint());
    x = (qr.householderQ() * Eigen::MatrixXcd::Identity(n, n)).col(n - 1);
  }
  // c = f_bar x from row 0: (A_bar x)_0 - beta c = lambda x_0.
  const Eigen::VectorXcd Ax = Ab.cast<Complex>() * x;
  const Complex c = (Ax(0) - blk.lambda * x(0)) / beta;
  MatrixXd X(n, k);
  Eigen::RowVectorXd fx(k);
  if (blk.pair) {
    X.col(0) = x.real();
    X.col(1) = x.imag();
    fx << c.real(), c.imag();
  } else {
    // x is real up to a unimodular factor: rotate it onto the real axis.
    Eigen::Index imax;
    x.cwiseAbs().maxCoeff(&imax);
    const Complex phase = x(imax) / std::abs(x(imax));
    X.col(0) = (x / phase).real();
    fx << (c / phase).real();
  }
  MatrixXd Z, R;
  OrthogonalCompletion(X, Z, R);
  // f_bar Z(:, 0:k-1) = fx R^-1.
  const Eigen::RowVectorXd g = R.transpose().triangularView<Eigen::Lower>().solve(fx.transpose()).transpose();
  const MatrixXd Ap = Z.transpose() * Ab * Z;
  const VectorXd bp = Z.transpose() * (beta * VectorXd::Unit(n, 0));
  Eigen::RowVectorXd fz(n);
  fz.head(k) = g;
  if (n > k) fz.tail(n - k) = Deflate(Ap.bottomRightCorner(n - k, n - k), bp.tail(n - k), blocks, first + 1);
  const Eigen::RowVectorXd f_bar = fz * Z.transpose();
  return f_bar * H.transpose();
}

// Diagonal balancing (Parlett & Reinsch / EISPACK balanc, radix 2, no permutations) of the
// pair (A, b): A <- D^-1 A D, b <- D^-1 b, with the row norms including b. Returns D.
Eigen::VectorXd Balance(MatrixXd& A, VectorXd& b) {
  const auto n = A.rows();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  constexpr double kRadix = 2.0, kRadix2 = 4.0;
  for (int sweep = 0; sweep < 200; ++sweep) {
    bool converged = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = A.col(i).cwiseAbs().sum() - std::abs(A(i, i));
      double r = A.row(i).cwiseAbs().sum() - std::abs(A(i, i)) + std::abs(b(i));
      if (c == 0.0 || r == 0.0) continue;
      double g = r / kRadix, f = 1.0;
      const double s = c + r;
      while (c < g) { f *= kRadix; c *= kRadix2; }
      g = r * kRadix;
      while (c >= g) { f /= kRadix; c /= kRadix2; }
      if ((c + r) / f < 0.95 * s) {
        converged = false;
        d(i) *= f;
        A.row(i) /= f;
        b(i) /= f;
        A.col(i) *= f;
      }
    }
    if (converged) break;
  }
  return d;
}

}  // namespace

PolePlacementResult PlacePoles(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const sim::ComplexVector& poles) {
  const auto n = A.rows();
  if (A.cols() != n || B.rows() != n || n == 0) {
    throw InputError("inconsistent sizes", "PlacePoles(A, B)", fmt::format("A {}x{}, B {}x{}", A.rows(), A.cols(), B.rows(), B.cols()));
  }
  Require(B.cols() == 1, "PlacePoles(B)", B.cols(), "single input (B has one column)");
  if (!A.allFinite() || !B.allFinite()) throw InputError("non-finite entry", "PlacePoles(A, B)", "NaN or Inf");
  Require(static_cast<Eigen::Index>(poles.size()) == n, "PlacePoles(poles)", poles.size(), "one pole per state");
  const auto blocks = PairUp(poles, 1e-12, "PlacePoles(poles)");
  // Balance first (placement and PBH on D^-1 A D, D^-1 b; K = K_bal D^-1): models whose gain
  // sits in C (ZPK cascades in rad/s) have entries spanning many decades.
  MatrixXd Ab = A;
  VectorXd bb = B.col(0);
  const VectorXd dbal = Balance(Ab, bb);
  // Controllability (PBH) at every eigenvalue of A.
  if (const auto modes = sim::UncontrollableModes(Ab, bb, kPlacementPbhTol); !modes.empty()) {
    throw InputError("(A, B) not controllable (PBH test)", "PlacePoles(A, B)", "mode " + Fmt(modes.front().lambda));
  }
  PolePlacementResult res;
  const Eigen::RowVectorXd K_bal = Deflate(Ab, bb, blocks, 0);
  res.K = K_bal * dbal.cwiseInverse().asDiagonal();
  res.gain_norm = res.K.norm();
  res.requested = poles;
  std::sort(res.requested.begin(), res.requested.end(), LessComplex);
  // eig(A - B K) computed on the balanced similar matrix D^-1 (A - B K) D = A_bal - b_bal K_bal
  // (what a balancing eigensolver does; Eigen's EigenSolver does not balance).
  const MatrixXd Acl = Ab - bb * K_bal;
  Eigen::EigenSolver<MatrixXd> es(Acl, true);
  sim::ComplexVector ach(es.eigenvalues().data(), es.eigenvalues().data() + n);
  // Match achieved to requested (greedy nearest, each once), in requested order.
  std::vector<bool> used(n, false);
  res.achieved.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index best = -1;
    double dist = 1e300;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!used[j] && std::abs(ach[j] - res.requested[i]) < dist) {
        dist = std::abs(ach[j] - res.requested[i]);
        best = j;
      }
    }
    used[best] = true;
    res.achieved[i] = ach[best];
    res.max_relative_error = std::max(res.max_relative_error, dist / std::max(1.0, std::abs(res.requested[i])));
  }
  Eigen::MatrixXcd V = es.eigenvectors();
  for (Eigen::Index j = 0; j < n; ++j) V.col(j).normalize();
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(V);
  const auto& sv = svd.singularValues();
  res.eigenvector_condition = sv(n - 1) > 0 ? sv(0) / sv(n - 1) : std::numeric_limits<double>::infinity();
  return res;
}

void PoleRecipeOptions::Validate() const {
  Require(sample_time_s > 0.0 && std::isfinite(sample_time_s), "PoleRecipeOptions::sample_time_s", sample_time_s, "sample_time_s > 0");
  Require(damping > 0.0 && damping < 1.0, "PoleRecipeOptions::damping", damping, "0 < damping < 1");
  Require(slow_frequency_factor > 0.0 && std::isfinite(slow_frequency_factor), "PoleRecipeOptions::slow_frequency_factor",
          slow_frequency_factor, "slow_frequency_factor > 0");
  Require(num_slow_pairs >= 0, "PoleRecipeOptions::num_slow_pairs", num_slow_pairs, "num_slow_pairs >= 0");
  Require(delay_radius >= 0.0 && delay_radius < 1.0, "PoleRecipeOptions::delay_radius", delay_radius, "0 <= delay_radius < 1");
  Require(num_delay_on_circle >= 0, "PoleRecipeOptions::num_delay_on_circle", num_delay_on_circle, "num_delay_on_circle >= 0");
  Require(std::isfinite(delay_phase_rad), "PoleRecipeOptions::delay_phase_rad", delay_phase_rad, "finite");
  Require(real_tol > 0.0 && real_tol <= 1e-3, "PoleRecipeOptions::real_tol", real_tol, "0 < real_tol <= 1e-3");
}

std::vector<RecipePole> BrakerPaoPoleRecipe(const sim::ComplexVector& plant_poles, const sim::ComplexVector& plant_zeros,
                                            int delay_samples, const PoleRecipeOptions& options) {
  options.Validate();
  Require(delay_samples >= 0, "BrakerPaoPoleRecipe(delay_samples)", delay_samples, "delay_samples >= 0");
  Require(options.num_delay_on_circle <= delay_samples, "PoleRecipeOptions::num_delay_on_circle",
          options.num_delay_on_circle, "num_delay_on_circle <= delay samples");
  const double ts = options.sample_time_s;
  const auto blocks = PairUp(plant_poles, options.real_tol, "BrakerPaoPoleRecipe(plant_poles)");
  std::vector<RecipePole> out;
  // Complex pairs: natural frequency and damping of s = ln(z) / ts.
  struct Pair { Complex z; double wn; };
  std::vector<Pair> pairs;
  std::vector<double> reals;
  for (const auto& b : blocks) {
    if (b.pair) {
      if (std::abs(b.lambda) >= 1.0 || std::abs(b.lambda) == 0.0) {
        throw InputError("complex plant pole outside the open unit disc (no damping defined)",
                         "BrakerPaoPoleRecipe(plant_poles)", Fmt(b.lambda));
      }
      pairs.push_back({b.lambda, std::abs(std::log(b.lambda)) / ts});
    } else {
      reals.push_back(b.lambda.real());
    }
  }
  std::vector<size_t> order(pairs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return pairs[a].wn < pairs[b].wn; });
  const double zeta = options.damping, wd = std::sqrt(1.0 - zeta * zeta);
  for (size_t r = 0; r < order.size(); ++r) {
    const Pair& p = pairs[order[r]];
    const bool slow = static_cast<int>(r) < options.num_slow_pairs;
    const double wn = p.wn * (slow ? options.slow_frequency_factor : 1.0);
    const Complex s(-zeta * wn, wn * wd);
    const Complex z = std::exp(s * ts);
    const std::string rule = slow ? "damped_slow_x" : "damped";
    out.push_back({p.z, z, rule});
    out.push_back({std::conj(p.z), std::conj(z), rule});
  }
  // Real poles of G_3: the integrator (z = 1) first, then the plant's.
  std::vector<double> g3_reals = {1.0};
  g3_reals.insert(g3_reals.end(), reals.begin(), reals.end());
  auto slowness = [](double z) { return z <= 0.0 ? 1e300 : std::abs(std::log(std::abs(z))); };
  size_t slowest = 0;
  for (size_t i = 1; i < g3_reals.size(); ++i) {
    if (slowness(g3_reals[i]) < slowness(g3_reals[slowest])) slowest = i;
  }
  for (size_t i = 0; i < g3_reals.size(); ++i) {
    const double z = g3_reals[i];
    if (i == slowest && options.cancel_slowest_real_pole) {
      double best = 0.0, dist = 1e300;
      bool found = false;
      for (const auto& q : plant_zeros) {
        if (std::abs(q.imag()) > options.real_tol * std::max(1.0, std::abs(q)) || std::abs(q.real()) >= 1.0) continue;
        if (std::abs(q.real() - z) < dist) {
          dist = std::abs(q.real() - z);
          best = q.real();
          found = true;
        }
      }
      if (found) {
        out.push_back({Complex(z, 0.0), Complex(best, 0.0), "cancel_zero"});
        continue;
      }
    }
    out.push_back({Complex(z, 0.0), Complex(z, 0.0), "kept_real"});
  }
  for (int k = 0; k < delay_samples; ++k) {
    if (k < options.num_delay_on_circle) {
      const double ang = options.delay_phase_rad + 2.0 * std::numbers::pi * k / options.num_delay_on_circle;
      Complex z = std::polar(options.delay_radius, ang);
      if (std::abs(z.imag()) < 1e-15) z.imag(0.0);
      out.push_back({Complex(0.0, 0.0), z, "delay_circle"});
    } else {
      out.push_back({Complex(0.0, 0.0), Complex(0.0, 0.0), "delay_origin"});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const RecipePole& a, const RecipePole& b) { return LessComplex(a.closed_loop, b.closed_loop); });
  return out;
}

sim::ComplexVector RecipePoles(const std::vector<RecipePole>& recipe) {
  sim::ComplexVector p;
  for (const auto& r : recipe) p.push_back(r.closed_loop);
  return p;
}

std::vector<RecipePole> BrakerPaoPoleRecipe(const sim::StateSpace& g1, const PoleRecipeOptions& options) {
  sim::Validate(g1, "BrakerPaoPoleRecipe(G_1)");
  Require(g1.IsDiscrete(), "BrakerPaoPoleRecipe(G_1)", g1.ts_s, "discrete model");
  Require(g1.NumInputs() == 1 && g1.NumOutputs() == 1, "BrakerPaoPoleRecipe(G_1)", g1.NumInputs(), "SISO model");
  // sim::TransmissionZeros detects relative degrees with a Markov-parameter threshold relative to
  // ||B||; ZOH models of high continuous relative degree have tiny but nonzero C A^k B and may be
  // reported "identically zero". The QZ path on the Rosenbrock pencil is used then.
  sim::ComplexVector zeros;
  try {
    zeros = sim::TransmissionZeros(g1);
  } catch (const InputError&) {
    zeros = sim::TransmissionZerosQz(g1);
  }
  return BrakerPaoPoleRecipe(sim::Poles(g1), zeros, g1.input_delay_samples, options);
}

}  // namespace spm::design
