#include "spm/sim/conversions.h"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "spm/sim/errors.h"

namespace spm::sim {

namespace {

// Relative tolerance for matching a complex value with its conjugate (header: 1e-9 relative).
constexpr double kConjugateTol = 1e-9;
// A Markov-parameter row c_i A^(k-1) B counts as zero when its norm is below this fraction of
// ||c_i A^(k-1)|| ||B||: exact zeros come out at a few eps times that product.
constexpr double kMarkovZeroTol = 1e-10;
// The decoupling matrix of the zero dynamics must have reciprocal condition above this.
constexpr double kDecouplingRcond = 1e-12;
// QZ fallback: a generalized eigenvalue alpha/beta is infinite when |beta| * ||M|| <=
// kInfiniteTol * |alpha| * ||N||. Index-k infinite eigenvalues come out of QZ with
// |beta/alpha| ~ eps^(1/k), i.e. about 1.5e-8 for k = 2 and 6e-6 for k = 3, so 1e-4 separates
// them from finite zeros up to 1e4 ||[A B; C D]||.
constexpr double kInfiniteTol = 1e-4;

bool SortKey(const Complex& a, const Complex& b) {
  if (a.real() != b.real()) return a.real() < b.real();
  return a.imag() < b.imag();
}

void SortComplex(ComplexVector& v) { std::sort(v.begin(), v.end(), SortKey); }

// Splits a set of values into real values and complex pairs (stored as the member with
// positive imaginary part, the pair averaged so that it is exactly conjugate).
struct SplitValues {
  std::vector<double> reals;
  ComplexVector pairs;  // imag > 0
};

SplitValues SplitConjugatePairs(const ComplexVector& values, const std::string& where) {
  SplitValues out;
  ComplexVector pos, neg;
  for (size_t i = 0; i < values.size(); ++i) {
    const Complex v = values[i];
    if (!std::isfinite(v.real()) || !std::isfinite(v.imag())) {
      throw InputError("non-finite value", fmt::format("{}[{}]", where, i),
                       fmt::format("{}{:+}i", v.real(), v.imag()));
    }
    const double thr = kConjugateTol * std::max(1.0, std::abs(v));
    if (v.imag() > thr) {
      pos.push_back(v);
    } else if (v.imag() < -thr) {
      neg.push_back(v);
    } else {
      out.reals.push_back(v.real());
    }
  }
  std::vector<bool> used(neg.size(), false);
  for (const Complex& p : pos) {
    double best = std::numeric_limits<double>::infinity();
    size_t best_j = neg.size();
    for (size_t j = 0; j < neg.size(); ++j) {
      if (used[j]) continue;
      const double d = std::abs(p - std::conj(neg[j]));
      if (d < best) { best = d; best_j = j; }
    }
    if (best_j == neg.size() || best > kConjugateTol * std::max(1.0, std::abs(p))) {
      throw InputError("complex value without its conjugate (tolerance 1e-9 relative)", where,
                       fmt::format("{}{:+}i", p.real(), p.imag()));
    }
    used[best_j] = true;
    out.pairs.push_back(0.5 * (p + std::conj(neg[best_j])));
  }
  for (size_t j = 0; j < neg.size(); ++j) {
    if (!used[j]) {
      throw InputError("complex value without its conjugate (tolerance 1e-9 relative)", where,
                       fmt::format("{}{:+}i", neg[j].real(), neg[j].imag()));
    }
  }
  std::sort(out.reals.begin(), out.reals.end());
  SortComplex(out.pairs);
  return out;
}

// One real section of the cascade: denominator poles (1 real, 2 real, or a conjugate pair) and
// numerator zeros (at most as many as poles, real or a conjugate pair).
struct Section {
  bool complex_poles = false;
  Complex pole_pair;             // if complex_poles
  std::vector<double> real_poles;  // 1 or 2 if !complex_poles
  bool complex_zeros = false;
  Complex zero_pair;             // if complex_zeros
  std::vector<double> real_zeros;
  int Order() const { return complex_poles ? 2 : static_cast<int>(real_poles.size()); }
  int NumZeros() const { return complex_zeros ? 2 : static_cast<int>(real_zeros.size()); }
  Complex RepresentativePole() const {
    return complex_poles ? pole_pair : Complex(real_poles.front(), 0.0);
  }
};

// Realizes one section N(s)/D(s) (deg N <= deg D) in a well-conditioned real form:
//  - conjugate pair sigma +- j omega: A = [sigma omega; -omega sigma] (normal matrix);
//  - two real poles p1, p2: A = [p1 1; 0 p2] (also for p1 = p2);
//  - one real pole p: A = p.
// B = e_last, C from matching the numerator; then B and C are scaled to equal norms.
StateSpace RealizeSection(const Section& sec) {
  StateSpace ss;
  const int order = sec.Order();
  // Numerator coefficients b2 s^2 + b1 s + b0 (monic in its leading power).
  double b2 = 0, b1 = 0, b0 = 0;
  if (sec.complex_zeros) {
    b2 = 1; b1 = -2 * sec.zero_pair.real(); b0 = std::norm(sec.zero_pair);
  } else if (sec.real_zeros.size() == 2) {
    b2 = 1; b1 = -(sec.real_zeros[0] + sec.real_zeros[1]); b0 = sec.real_zeros[0] * sec.real_zeros[1];
  } else if (sec.real_zeros.size() == 1) {
    if (order == 2) { b1 = 1; b0 = -sec.real_zeros[0]; } else { b2 = 0; b1 = 1; b0 = -sec.real_zeros[0]; }
  } else {
    if (order == 2) { b0 = 1; } else { b0 = 1; }
  }
  if (order == 1) {
    // (b1 s + b0)/(s - p) = b1 + (b0 + b1 p)/(s - p).
    const double p = sec.real_poles[0];
    ss.A = Eigen::MatrixXd::Constant(1, 1, p);
    ss.B = Eigen::MatrixXd::Constant(1, 1, 1.0);
    ss.C = Eigen::MatrixXd::Constant(1, 1, b0 + b1 * p);
    ss.D = Eigen::MatrixXd::Constant(1, 1, b1);
  } else {
    double a1, a0;  // D(s) = s^2 + a1 s + a0
    ss.A.resize(2, 2);
    if (sec.complex_poles) {
      const double sigma = sec.pole_pair.real(), omega = sec.pole_pair.imag();
      ss.A << sigma, omega, -omega, sigma;
      a1 = -2 * sigma; a0 = sigma * sigma + omega * omega;
    } else {
      const double p1 = sec.real_poles[0], p2 = sec.real_poles[1];
      ss.A << p1, 1.0, 0.0, p2;
      a1 = -(p1 + p2); a0 = p1 * p2;
    }
    // Strictly proper part (e1 s + e0)/D(s), feedthrough b2.
    const double e1 = b1 - b2 * a1, e0 = b0 - b2 * a0;
    ss.B = Eigen::MatrixXd::Zero(2, 1);
    ss.B(1, 0) = 1.0;
    ss.C.resize(1, 2);
    if (sec.complex_poles) {
      // (sI - A)^-1 e2 = [omega; s - sigma] / D(s): C = [(e0 + e1 sigma)/omega, e1].
      const double sigma = sec.pole_pair.real(), omega = sec.pole_pair.imag();
      ss.C << (e0 + e1 * sigma) / omega, e1;
    } else {
      // (sI - A)^-1 e2 = [1; s - p1] / D(s): C = [e0 + e1 p1, e1].
      const double p1 = sec.real_poles[0];
      ss.C << e0 + e1 * p1, e1;
    }
    ss.D = Eigen::MatrixXd::Constant(1, 1, b2);
  }
  // State scaling x -> alpha x: B * alpha... equalize ||B|| and ||C||.
  const double nb = ss.B.norm(), nc = ss.C.norm();
  if (nb > 0 && nc > 0) {
    const double alpha = std::sqrt(nc / nb);
    ss.B *= alpha;
    ss.C /= alpha;
  }
  return ss;
}

// y = G2 (G1 u) for SISO continuous or discrete blocks without delay (internal, no checks).
StateSpace SeriesRaw(const StateSpace& g1, const StateSpace& g2) {
  const int n1 = g1.NumStates(), n2 = g2.NumStates();
  StateSpace out;
  out.ts_s = g1.ts_s;
  out.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  out.A.topLeftCorner(n1, n1) = g1.A;
  out.A.bottomRightCorner(n2, n2) = g2.A;
  out.A.bottomLeftCorner(n2, n1) = g2.B * g1.C;
  out.B.resize(n1 + n2, g1.NumInputs());
  out.B.topRows(n1) = g1.B;
  out.B.bottomRows(n2) = g2.B * g1.D;
  out.C.resize(g2.NumOutputs(), n1 + n2);
  out.C.leftCols(n1) = g2.D * g1.C;
  out.C.rightCols(n2) = g2.C;
  out.D = g2.D * g1.D;
  return out;
}

// Diagonal similarity balancing of A with powers of 2 (Parlett & Reinsch / LAPACK dgebal
// without permutation), applied to B and C. Exact in floating point (power-of-2 scaling).
void BalanceDiagonal(StateSpace& ss) {
  const int n = ss.NumStates();
  if (n < 2) return;
  constexpr double kRadix = 2.0;
  bool converged = false;
  for (int iter = 0; iter < 100 && !converged; ++iter) {
    converged = true;
    for (int i = 0; i < n; ++i) {
      double c = 0, r = 0;
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        c += std::abs(ss.A(j, i));
        r += std::abs(ss.A(i, j));
      }
      if (c == 0 || r == 0) continue;
      double g = r / kRadix, f = 1.0;
      const double s = c + r;
      while (c < g) { f *= kRadix; c *= kRadix * kRadix; }
      g = r * kRadix;
      while (c >= g) { f /= kRadix; c /= kRadix * kRadix; }
      if ((c + r) / f < 0.95 * s) {
        converged = false;
        // x_i -> x_i * f: row i / f, column i * f.
        ss.A.row(i) /= f;
        ss.A.col(i) *= f;
        ss.B.row(i) /= f;
        ss.C.col(i) *= f;
      }
    }
  }
}

double NormOrZero(const Eigen::MatrixXd& m) { return m.size() == 0 ? 0.0 : m.norm(); }

// Zero dynamics of a square model (Isidori normal form): per-output relative degrees r_i
// (first k with a nonzero row of the Markov parameter M_k, M_0 = D, M_k = C A^(k-1) B), the
// decoupling matrix Delta (rows (M_{r_i})_i), then the zeros are the eigenvalues of
// A - B Delta^-1 Gamma (rows c_i A^{r_i}) restricted to V = {x : c_i A^k x = 0, k < r_i}.
// Returns false when the decoupling matrix is singular (caller falls back to QZ), and sets
// `identically_zero` when some output row of G is identically zero.
struct ZeroDynamicsResult {
  bool ok = false;
  bool identically_zero = false;
  ComplexVector zeros;
  std::vector<int> relative_degrees;
};

ZeroDynamicsResult ZeroDynamics(const StateSpace& sys) {
  ZeroDynamicsResult res;
  const int n = sys.NumStates(), m = sys.NumInputs(), p = sys.NumOutputs();
  const double nb = NormOrZero(sys.B);
  Eigen::MatrixXd delta(p, m), gamma(p, n);
  std::vector<Eigen::RowVectorXd> constraint_rows;
  res.relative_degrees.assign(p, -1);
  for (int i = 0; i < p; ++i) {
    if (sys.D.row(i).cwiseAbs().maxCoeff() > 0.0) {
      res.relative_degrees[i] = 0;
      delta.row(i) = sys.D.row(i);
      gamma.row(i) = sys.C.row(i);
      continue;
    }
    // w = c_i A^(k-1), normalized each step (the span of the rows is what matters).
    Eigen::RowVectorXd w = sys.C.row(i);
    double scale = 1.0;  // w_true = scale * w
    for (int k = 1; k <= n; ++k) {
      const double nw = w.norm();
      if (nw == 0.0) break;
      w /= nw;
      scale *= nw;
      constraint_rows.push_back(w);  // c_i A^(k-1), k - 1 < r_i
      const Eigen::RowVectorXd mk = w * sys.B;
      if (mk.norm() > kMarkovZeroTol * nb) {
        res.relative_degrees[i] = k;
        // Row i of the decoupling matrix and of Gamma may be scaled together (the same
        // output scaling): use the normalized w.
        delta.row(i) = mk;
        gamma.row(i) = w * sys.A;
        break;
      }
      w = w * sys.A;
    }
    if (res.relative_degrees[i] < 0) {
      res.identically_zero = true;
      return res;
    }
  }
  if (m == 0) { res.ok = true; return res; }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(delta);
  const auto& sv = svd.singularValues();
  if (!(sv(sv.size() - 1) > kDecouplingRcond * sv(0))) return res;
  const int nv = n - static_cast<int>(constraint_rows.size());
  if (nv < 0) return res;
  Eigen::MatrixXd basis;  // n x nv orthonormal basis of V
  if (constraint_rows.empty()) {
    basis = Eigen::MatrixXd::Identity(n, n);
  } else {
    Eigen::MatrixXd R(constraint_rows.size(), n);
    for (size_t k = 0; k < constraint_rows.size(); ++k) R.row(k) = constraint_rows[k];
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(R.transpose());
    const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(n, n);
    basis = Q.rightCols(nv);
  }
  res.ok = true;
  if (nv == 0) return res;
  const Eigen::MatrixXd a_cl = sys.A - sys.B * delta.fullPivLu().solve(gamma);
  const Eigen::MatrixXd restricted = basis.transpose() * a_cl * basis;
  Eigen::EigenSolver<Eigen::MatrixXd> es(restricted, false);
  if (es.info() != Eigen::Success) {
    throw NumericalError("eigenvalue iteration did not converge", "TransmissionZeros",
                         fmt::format("{} states", nv));
  }
  for (Eigen::Index k = 0; k < es.eigenvalues().size(); ++k) res.zeros.push_back(es.eigenvalues()(k));
  SortComplex(res.zeros);
  return res;
}

void RequireSquare(const StateSpace& sys, const char* where) {
  if (sys.NumInputs() != sys.NumOutputs() || sys.NumInputs() == 0) {
    throw InputError("transmission zeros need a square model (as many inputs as outputs, >= 1)",
                     where, fmt::format("{} outputs x {} inputs", sys.NumOutputs(), sys.NumInputs()));
  }
}

}  // namespace

StateSpace ZpkToStateSpace(const Zpk& zpk) {
  if (!std::isfinite(zpk.gain)) throw InputError("non-finite gain", "zpk.gain", ErrorValue(zpk.gain));
  if (!std::isfinite(zpk.ts_s) || zpk.ts_s < 0) {
    throw InputError("Violated constraint: ts_s >= 0 and finite", "zpk.ts_s", ErrorValue(zpk.ts_s));
  }
  if (zpk.zeros.size() > zpk.poles.size()) {
    throw InputError("improper model: more zeros than poles", "zpk.zeros",
                     fmt::format("{} zeros, {} poles", zpk.zeros.size(), zpk.poles.size()));
  }
  const SplitValues poles = SplitConjugatePairs(zpk.poles, "zpk.poles");
  const SplitValues zeros = SplitConjugatePairs(zpk.zeros, "zpk.zeros");

  // Denominator sections: one per conjugate pole pair, one per real pole (real poles are paired
  // into second-order sections only when a complex zero pair needs one).
  std::vector<Section> sections;
  for (const Complex& p : poles.pairs) {
    Section s;
    s.complex_poles = true;
    s.pole_pair = p;
    sections.push_back(s);
  }
  std::vector<double> free_real_poles = poles.reals;  // sorted ascending
  // Complex zero pairs: nearest free second-order pole section, else two real poles.
  std::vector<bool> taken(sections.size(), false);
  for (const Complex& z : zeros.pairs) {
    double best = std::numeric_limits<double>::infinity();
    size_t best_k = sections.size();
    for (size_t k = 0; k < sections.size(); ++k) {
      if (taken[k]) continue;
      const double d = std::abs(z - sections[k].pole_pair);
      if (d < best) { best = d; best_k = k; }
    }
    if (best_k < sections.size()) {
      sections[best_k].complex_zeros = true;
      sections[best_k].zero_pair = z;
      taken[best_k] = true;
      continue;
    }
    // Pair the two real poles nearest to |z| (counting argument: #zeros <= #poles guarantees two
    // are left).
    assert(free_real_poles.size() >= 2);
    size_t best_i = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i + 1 < free_real_poles.size(); ++i) {
      const double d = std::abs(std::abs(free_real_poles[i]) - std::abs(z)) +
                       std::abs(std::abs(free_real_poles[i + 1]) - std::abs(z));
      if (d < best_d) { best_d = d; best_i = i; }
    }
    Section s;
    s.real_poles = {free_real_poles[best_i], free_real_poles[best_i + 1]};
    s.complex_zeros = true;
    s.zero_pair = z;
    free_real_poles.erase(free_real_poles.begin() + static_cast<long>(best_i),
                          free_real_poles.begin() + static_cast<long>(best_i) + 2);
    sections.push_back(s);
    taken.push_back(true);
  }
  for (double p : free_real_poles) {
    Section s;
    s.real_poles = {p};
    sections.push_back(s);
  }
  // Real zeros: the nearest section with spare capacity.
  for (double z : zeros.reals) {
    double best = std::numeric_limits<double>::infinity();
    size_t best_k = sections.size();
    for (size_t k = 0; k < sections.size(); ++k) {
      if (sections[k].NumZeros() >= sections[k].Order()) continue;
      const double d = std::abs(Complex(z, 0.0) - sections[k].RepresentativePole());
      if (d < best) { best = d; best_k = k; }
    }
    assert(best_k < sections.size());
    sections[best_k].real_zeros.push_back(z);
  }
  // Cascade in order of increasing pole magnitude.
  std::stable_sort(sections.begin(), sections.end(), [](const Section& a, const Section& b) {
    return std::abs(a.RepresentativePole()) < std::abs(b.RepresentativePole());
  });

  StateSpace out;
  out.ts_s = zpk.ts_s;
  out.A.resize(0, 0);
  out.B.resize(0, 1);
  out.C.resize(1, 0);
  out.D = Eigen::MatrixXd::Constant(1, 1, 1.0);
  for (const Section& sec : sections) {
    StateSpace s = RealizeSection(sec);
    s.ts_s = zpk.ts_s;
    out = SeriesRaw(out, s);
  }
  // Overall gain at the output.
  out.C *= zpk.gain;
  out.D *= zpk.gain;
  return out;
}

StateSpace TfToStateSpace(const TransferFunction& tf) {
  if (!std::isfinite(tf.ts_s) || tf.ts_s < 0) {
    throw InputError("Violated constraint: ts_s >= 0 and finite", "tf.ts_s", ErrorValue(tf.ts_s));
  }
  if (tf.num.size() == 0) throw InputError("empty numerator", "tf.num", "[]");
  if (tf.den.size() == 0) throw InputError("empty denominator", "tf.den", "[]");
  for (Eigen::Index i = 0; i < tf.num.size(); ++i) {
    if (!std::isfinite(tf.num(i))) {
      throw InputError("non-finite coefficient", fmt::format("tf.num[{}]", i), ErrorValue(tf.num(i)));
    }
  }
  for (Eigen::Index i = 0; i < tf.den.size(); ++i) {
    if (!std::isfinite(tf.den(i))) {
      throw InputError("non-finite coefficient", fmt::format("tf.den[{}]", i), ErrorValue(tf.den(i)));
    }
  }
  if (tf.den(0) == 0.0) {
    throw InputError("leading denominator coefficient is 0", "tf.den[0]", ErrorValue(tf.den(0)));
  }
  // Strip exact leading zeros of the numerator (keep at least one coefficient).
  Eigen::Index lead = 0;
  while (lead + 1 < tf.num.size() && tf.num(lead) == 0.0) ++lead;
  const Eigen::VectorXd num = tf.num.tail(tf.num.size() - lead);
  const int n = static_cast<int>(tf.den.size()) - 1;
  if (num.size() - 1 > n) {
    throw InputError("improper transfer function: numerator degree exceeds denominator degree",
                     "tf.num", fmt::format("degree {} > {}", num.size() - 1, n));
  }
  const Eigen::VectorXd a = tf.den / tf.den(0);  // monic: 1, a1, ..., an
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n + 1);
  b.tail(num.size()) = num / tf.den(0);
  StateSpace ss;
  ss.ts_s = tf.ts_s;
  ss.D = Eigen::MatrixXd::Constant(1, 1, b(0));
  ss.A = Eigen::MatrixXd::Zero(n, n);
  ss.B.resize(n, 1);
  ss.C = Eigen::MatrixXd::Zero(1, n);
  // Observer canonical form: A = [-a | I; 0], B_i = b_i - b_0 a_i, C = e_1^T.
  for (int i = 0; i < n; ++i) {
    ss.A(i, 0) = -a(i + 1);
    if (i + 1 < n) ss.A(i, i + 1) = 1.0;
    ss.B(i, 0) = b(i + 1) - b(0) * a(i + 1);
  }
  if (n > 0) ss.C(0, 0) = 1.0;
  BalanceDiagonal(ss);
  return ss;
}

ComplexVector Poles(const StateSpace& sys) {
  Validate(sys, "Poles(sys)");
  ComplexVector out;
  if (sys.NumStates() == 0) return out;
  Eigen::EigenSolver<Eigen::MatrixXd> es(sys.A, false);
  if (es.info() != Eigen::Success) {
    throw NumericalError("eigenvalue iteration did not converge", "Poles(sys)",
                         fmt::format("{} states", sys.NumStates()));
  }
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) out.push_back(es.eigenvalues()(i));
  SortComplex(out);
  return out;
}

ComplexVector TransmissionZerosQz(const StateSpace& sys) {
  Validate(sys, "TransmissionZerosQz(sys)");
  RequireSquare(sys, "TransmissionZerosQz(sys)");
  const int n = sys.NumStates(), m = sys.NumInputs();
  const int N = n + m;
  Eigen::MatrixXd M(N, N), E = Eigen::MatrixXd::Zero(N, N);
  M << sys.A, sys.B, sys.C, sys.D;
  E.topLeftCorner(n, n).setIdentity();
  ComplexVector out;
  if (n == 0) return out;
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> ges(M, E, false);
  if (ges.info() != Eigen::Success) {
    throw NumericalError("QZ iteration did not converge", "TransmissionZerosQz(sys)",
                         fmt::format("pencil of size {}", N));
  }
  const double norm_m = M.norm(), norm_e = E.norm();
  const Eigen::VectorXcd alphas = ges.alphas();
  const Eigen::VectorXd betas = ges.betas();
  for (Eigen::Index i = 0; i < alphas.size(); ++i) {
    const double ab = std::abs(betas(i)), aa = std::abs(alphas(i));
    if (ab * norm_m <= kInfiniteTol * aa * norm_e || ab == 0.0) continue;
    out.push_back(alphas(i) / betas(i));
  }
  SortComplex(out);
  return out;
}

ComplexVector TransmissionZeros(const StateSpace& sys) {
  Validate(sys, "TransmissionZeros(sys)");
  RequireSquare(sys, "TransmissionZeros(sys)");
  // Discrete models go straight to QZ: after ZOH sampling the Markov parameters C A^k B of a
  // model with a high continuous relative degree are tiny but nonzero, so the numerical relative
  // degree (and with it the zero count of the zero-dynamics path) is ill-determined there.
  if (sys.IsDiscrete()) return TransmissionZerosQz(sys);
  const ZeroDynamicsResult zd = ZeroDynamics(sys);
  if (zd.identically_zero) {
    throw InputError("the transfer matrix has an identically zero output row: every s is a zero",
                     "TransmissionZeros(sys)", "normal rank deficient");
  }
  if (zd.ok) return zd.zeros;
  return TransmissionZerosQz(sys);
}

Zpk StateSpaceToZpk(const StateSpace& sys) {
  Validate(sys, "StateSpaceToZpk(sys)");
  if (sys.NumInputs() != 1 || sys.NumOutputs() != 1) {
    throw InputError("StateSpaceToZpk needs a SISO model", "StateSpaceToZpk(sys)",
                     fmt::format("{} outputs x {} inputs", sys.NumOutputs(), sys.NumInputs()));
  }
  Zpk zpk;
  zpk.ts_s = sys.ts_s;
  zpk.poles = Poles(sys);
  const ZeroDynamicsResult zd = ZeroDynamics(sys);
  if (zd.identically_zero) {
    zpk.gain = 0.0;
    return zpk;
  }
  assert(zd.ok);  // SISO: the decoupling "matrix" is the first nonzero Markov parameter
  zpk.zeros = zd.zeros;
  const int r = zd.relative_degrees[0];
  if (r == 0) {
    zpk.gain = sys.D(0, 0);
  } else {
    Eigen::RowVectorXd w = sys.C.row(0);
    for (int k = 1; k < r; ++k) w = w * sys.A;
    zpk.gain = (w * sys.B)(0, 0);
  }
  return zpk;
}

Eigen::MatrixXd DcGain(const StateSpace& sys) {
  Validate(sys, "DcGain(sys)");
  const int n = sys.NumStates();
  if (n == 0) return sys.D;
  const Eigen::MatrixXd M = sys.IsDiscrete() ? Eigen::MatrixXd(Eigen::MatrixXd::Identity(n, n) - sys.A)
                                             : Eigen::MatrixXd(-sys.A);
  // Reciprocal condition below this: treat as a pole at s = 0 / z = 1 (exact integrators give
  // an exactly singular M; 1e-13 leaves room for a few eps of rounding in A).
  constexpr double kSingularRcond = 1e-13;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(M);
  const double rcond = lu.rcond();
  if (!(rcond > kSingularRcond)) {
    throw InputError(sys.IsDiscrete() ? "model has a pole at z = 1 (infinite DC gain)"
                                      : "model has a pole at s = 0 (infinite DC gain)",
                     "DcGain(sys)", fmt::format("reciprocal condition {}", rcond));
  }
  return sys.D + sys.C * lu.solve(sys.B);
}

StateSpace ParaConjugate(const StateSpace& sys) {
  Validate(sys, "ParaConjugate(sys)");
  if (sys.IsDiscrete()) {
    throw InputError("ParaConjugate is defined for continuous models only", "ParaConjugate(sys).ts_s",
                     ErrorValue(sys.ts_s));
  }
  StateSpace out;
  out.A = -sys.A.transpose();
  out.B = -sys.C.transpose();
  out.C = sys.B.transpose();
  out.D = sys.D.transpose();
  out.ts_s = 0.0;
  return out;
}

}  // namespace spm::sim
