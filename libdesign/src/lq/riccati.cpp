#include "spm/design/lq/riccati.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <vector>

#include "spm/sim/errors.h"
#include "spm/sim/observability.h"

namespace spm::design {

namespace {

using Complex = std::complex<double>;

// Ordered complex generalized Schur form of a real pencil (M, N): Z^H-side only (the left
// transformation is not accumulated). After Compute(), S and T are upper triangular with
// M Z = Q S, N Z = Q T for some unitary Q, and the first num_selected columns of Z span the
// deflating subspace of the selected eigenvalues.
struct OrderedQz {
  Eigen::MatrixXcd S, T, Z;
  int num_selected = 0;
  bool ok = true;

  // Unitary 2x2 [v1 -conj(v2); v2 conj(v1)] with first column v (|v| = 1).
  static Eigen::Matrix2cd Rotation(Complex v1, Complex v2) {
    const double nv = std::hypot(std::abs(v1), std::abs(v2));
    Eigen::Matrix2cd W;
    if (nv == 0.0) return Eigen::Matrix2cd::Identity();
    v1 /= nv;
    v2 /= nv;
    W << v1, -std::conj(v2), v2, std::conj(v1);
    return W;
  }

  // Right rotation W on columns (k, k+1) (rows 0..k+1 of S, T, all rows of Z), then the left
  // rotation that zeroes the (k+1, k) entries of both S and T (their first columns are parallel
  // after W when W's first column is an eigenvector of the 2x2 pencil).
  void ApplyAndTriangularize(int k, const Eigen::Matrix2cd& W) {
    const int n = static_cast<int>(S.rows());
    S.block(0, k, k + 2, 2) = S.block(0, k, k + 2, 2) * W;
    T.block(0, k, k + 2, 2) = T.block(0, k, k + 2, 2) * W;
    Z.middleCols(k, 2) = Z.middleCols(k, 2) * W;
    const Eigen::Vector2cd s = S.block(k, k, 2, 1), t = T.block(k, k, 2, 1);
    const Eigen::Vector2cd w = (s.norm() >= t.norm()) ? s : t;
    const Eigen::Matrix2cd G = Rotation(w(0), w(1));
    S.block(k, k, 2, n - k) = G.adjoint() * S.block(k, k, 2, n - k);
    T.block(k, k, 2, n - k) = G.adjoint() * T.block(k, k, 2, n - k);
    S(k + 1, k) = 0.0;
    T(k + 1, k) = 0.0;
  }

  // Moves the eigenvalue at k+1 to k (Van Dooren's direct swap of 1x1 blocks): the right
  // rotation's first column is the eigenvector of the 2x2 pencil for (S(k+1,k+1), T(k+1,k+1)).
  void Swap(int k) {
    const Complex a11 = S(k, k), a12 = S(k, k + 1), a22 = S(k + 1, k + 1);
    const Complex b11 = T(k, k), b12 = T(k, k + 1), b22 = T(k + 1, k + 1);
    const Complex m11 = b22 * a11 - a22 * b11, m12 = b22 * a12 - a22 * b12;
    if (std::abs(m11) + std::abs(m12) == 0.0) return;  // equal eigenvalues: nothing to swap
    ApplyAndTriangularize(k, Rotation(m12, -m11));
  }

  template <class Select>
  void Compute(const Eigen::MatrixXd& M, const Eigen::MatrixXd& N, Select select) {
    const int n = static_cast<int>(M.rows());
    Eigen::RealQZ<Eigen::MatrixXd> qz(n);
    qz.setMaxIterations(std::max(400, 40 * n));
    qz.compute(M, N, true);
    if (qz.info() != Eigen::Success) {
      ok = false;
      return;
    }
    // Eigen: M = Q S Z, N = Q T Z, so M Z^T = Q S.
    S = qz.matrixS().cast<Complex>();
    T = qz.matrixT().cast<Complex>();
    Z = qz.matrixZ().transpose().cast<Complex>();
    // Split the 2x2 blocks of the real quasi-triangular S into complex 1x1 blocks.
    for (int k = 0; k + 1 < n; ++k) {
      if (S(k + 1, k) == 0.0) continue;
      const Complex s11 = S(k, k), s12 = S(k, k + 1), s21 = S(k + 1, k), s22 = S(k + 1, k + 1);
      const Complex t11 = T(k, k), t12 = T(k, k + 1), t22 = T(k + 1, k + 1);
      // det(S_b - lambda T_b) = a lambda^2 + b lambda + c (T_b upper triangular).
      const Complex a = t11 * t22, b = -(s11 * t22 + s22 * t11 - s21 * t12), c = s11 * s22 - s12 * s21;
      Complex lambda;
      if (std::abs(a) == 0.0) {
        lambda = -c / b;
      } else {
        const Complex disc = std::sqrt(b * b - 4.0 * a * c);
        const Complex q = -0.5 * (b + (std::real(std::conj(b) * disc) >= 0.0 ? disc : -disc));
        lambda = q / a;  // the larger-modulus root, computed without cancellation
      }
      // Null vector of S_b - lambda T_b from its larger row.
      const Complex r11 = s11 - lambda * t11, r12 = s12 - lambda * t12, r21 = s21, r22 = s22 - lambda * t22;
      const bool first = std::abs(r11) + std::abs(r12) >= std::abs(r21) + std::abs(r22);
      const Complex p = first ? r11 : r21, q = first ? r12 : r22;
      ApplyAndTriangularize(k, Rotation(q, -p));
      ++k;  // the block is split; its second eigenvalue sits at k+1
    }
    // Bubble the selected eigenvalues to the top.
    std::vector<char> sel(n);
    for (int i = 0; i < n; ++i) sel[i] = select(S(i, i), T(i, i));
    int top = 0;
    for (int j = 0; j < n; ++j) {
      if (!sel[j]) continue;
      for (int i = j - 1; i >= top; --i) {
        Swap(i);
        std::swap(sel[i], sel[i + 1]);
      }
      ++top;
    }
    num_selected = top;
    // Selection re-checked on the reordered diagonal (a swap may perturb an eigenvalue that
    // sits on the boundary; then the count changes and the caller reports it).
    int count = 0;
    for (int i = 0; i < n; ++i) count += select(S(i, i), T(i, i)) ? 1 : 0;
    if (count != num_selected) num_selected = -1;
  }
};

sim::ComplexVector SortedEigenvalues(const Eigen::MatrixXd& A) {
  sim::ComplexVector ev;
  if (A.rows() == 0) return ev;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) ev.push_back(es.eigenvalues()(i));
  std::sort(ev.begin(), ev.end(), [](const Complex& a, const Complex& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return ev;
}

void CheckFinite(const Eigen::MatrixXd& M, const char* where) {
  if (!M.allFinite()) throw InputError("non-finite entry", where, "NaN or Inf");
}

void CheckSymmetric(const Eigen::MatrixXd& M, const char* where, bool definite) {
  const double scale = std::max(1e-300, M.norm());
  const double asym = (M - M.transpose()).norm();
  if (asym > 1e-10 * scale) throw InputError("matrix not symmetric", where, fmt::format("||M - M^T||_F = {:.3e}", asym));
  if (M.rows() == 0) return;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (M + M.transpose()), Eigen::EigenvaluesOnly);
  const double lmin = es.eigenvalues()(0);
  if (definite ? !(lmin > 0.0) : (lmin < -1e-12 * scale)) {
    throw InputError(definite ? "matrix not positive definite" : "matrix not positive semidefinite", where,
                     fmt::format("min eigenvalue {:.17g}", lmin));
  }
}

void CheckInputs(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                 const Eigen::MatrixXd& R, bool r_definite) {
  const auto n = A.rows();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != B.cols() ||
      R.cols() != B.cols() || n == 0 || B.cols() == 0) {
    throw InputError("inconsistent sizes", "Riccati(A, B, Q, R)",
                     fmt::format("A {}x{}, B {}x{}, Q {}x{}, R {}x{}", A.rows(), A.cols(), B.rows(), B.cols(),
                                 Q.rows(), Q.cols(), R.rows(), R.cols()));
  }
  CheckFinite(A, "Riccati A");
  CheckFinite(B, "Riccati B");
  CheckFinite(Q, "Riccati Q");
  CheckFinite(R, "Riccati R");
  CheckSymmetric(Q, "Riccati Q", false);
  CheckSymmetric(R, "Riccati R", r_definite);
}

void CheckPbh(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q, bool discrete,
              const RiccatiOptions& options) {
  if (!options.check_pbh) return;
  sim::Complex bad;
  if (!IsStabilizable(A, B, discrete, options, &bad)) {
    throw InputError("(A, B) not stabilizable (PBH test)", "Riccati(A, B)", fmt::format("mode {}{:+}i", bad.real(), bad.imag()));
  }
  if (!IsDetectable(A, Q, discrete, options, &bad)) {
    throw InputError("(Q, A) not detectable (PBH test)", "Riccati(Q, A)", fmt::format("mode {}{:+}i", bad.real(), bad.imag()));
  }
}

bool PbhFullRank(const Eigen::MatrixXd& A, const Eigen::MatrixXd& E, bool right, bool discrete,
                 const RiccatiOptions& options, sim::Complex* bad) {
  // right: [A - lambda I, E] (stabilizability), else [A - lambda I; E] (detectability); only the
  // modes on or beyond the stability boundary (within stability_margin) matter.
  const auto modes = right ? sim::UncontrollableModes(A, E, options.pbh_tol) : sim::UnobservableModes(A, E, options.pbh_tol);
  bool full_rank = true;
  for (const auto& m : modes) {
    const bool critical = discrete ? std::abs(m.lambda) >= 1.0 - options.stability_margin
                                   : m.lambda.real() >= -options.stability_margin;
    if (!critical) continue;
    // Report the one with the smallest real part, as in the order of SortedEigenvalues.
    if (bad && (full_rank || m.lambda.real() < bad->real())) *bad = m.lambda;
    full_rank = false;
  }
  return full_rank;
}

RiccatiResult Finish(RiccatiResult res, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                     const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R, bool discrete) {
  res.P = 0.5 * (res.P + res.P.transpose()).eval();
  if (discrete) {
    const Eigen::MatrixXd BtP = B.transpose() * res.P;
    const Eigen::MatrixXd W = R + BtP * B;
    res.K = W.ldlt().solve(BtP * A);
    res.residual = DareResidual(A, B, Q, R, res.P);
  } else {
    res.K = R.ldlt().solve(B.transpose() * res.P);
    res.residual = CareResidual(A, B, Q, R, res.P);
  }
  res.closed_loop_poles = SortedEigenvalues(A - B * res.K);
  for (const auto& p : res.closed_loop_poles) {
    const bool stable = discrete ? std::abs(p) < 1.0 : p.real() < 0.0;
    if (!stable) {
      res.status = RiccatiStatus::kNoStabilizingSolution;
      res.message = fmt::format("closed-loop pole {}{:+}i not stable", p.real(), p.imag());
      break;
    }
  }
  return res;
}

// Ordered-Schur Riccati solve on the compressed extended pencil (M_full, N_full), whose last m
// columns are [B; 0; R] and 0.
RiccatiResult SchurSolve(const Eigen::MatrixXd& M_full, const Eigen::MatrixXd& N_full, int n, int m,
                         bool discrete, double boundary_tol) {
  RiccatiResult res;
  const Eigen::MatrixXd v = M_full.rightCols(m);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(v);
  const Eigen::MatrixXd Qfull = qr.householderQ() * Eigen::MatrixXd::Identity(2 * n + m, 2 * n + m);
  const Eigen::MatrixXd W2 = Qfull.rightCols(2 * n);
  const Eigen::MatrixXd Mr = W2.transpose() * M_full.leftCols(2 * n);
  const Eigen::MatrixXd Nr = W2.transpose() * N_full.leftCols(2 * n);
  OrderedQz qz;
  if (discrete) {
    qz.Compute(Mr, Nr, [](Complex a, Complex b) { return std::abs(a) < std::abs(b); });
  } else {
    qz.Compute(Mr, Nr, [](Complex a, Complex b) { return std::abs(b) > 0.0 && std::real(a * std::conj(b)) < 0.0; });
  }
  if (!qz.ok) {
    res.status = RiccatiStatus::kQzFailed;
    res.message = "Eigen::RealQZ did not converge";
    return res;
  }
  for (int i = 0; i < 2 * n; ++i) {
    const Complex a = qz.S(i, i), b = qz.T(i, i);
    if (a == 0.0 && b == 0.0) continue;  // 0/0 (defective cluster): left to the count, rcond and residual checks
    const bool on_boundary = discrete ? std::abs(std::abs(a) - std::abs(b)) <= boundary_tol * std::abs(b)
                                      : std::abs(std::real(a * std::conj(b))) <=
                                            boundary_tol * std::max(std::abs(b), std::abs(a)) * std::abs(b);
    if (on_boundary) {
      const Complex lambda = a / b;
      res.status = RiccatiStatus::kNoStabilizingSolution;
      res.message = fmt::format("pencil eigenvalue {}{:+}i on the stability boundary", lambda.real(), lambda.imag());
      return res;
    }
  }
  if (qz.num_selected != n) {
    res.status = RiccatiStatus::kNoStabilizingSolution;
    res.message = fmt::format("{} of {} pencil eigenvalues stable (count mismatch)",
                              qz.num_selected, 2 * n);
    return res;
  }
  const Eigen::MatrixXcd U1 = qz.Z.topLeftCorner(n, n), U2 = qz.Z.block(n, 0, n, n);
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(U1.transpose());
  const double rcond = lu.rcond();
  if (!(rcond > 1e3 * std::numeric_limits<double>::epsilon())) {
    res.status = RiccatiStatus::kNoStabilizingSolution;
    res.message = fmt::format("stable deflating subspace not a graph (rcond(U1) = {:.3e})", rcond);
    return res;
  }
  const Eigen::MatrixXcd X = lu.solve(U2.transpose()).transpose();  // U2 U1^-1
  res.P = X.real();
  return res;
}

// Scaling for the Schur path (P and K unchanged): inputs u = S_u u~ with S_u = diag(1/||B_j||)
// (B~ = B S_u, R~ = S_u R S_u), then (Q, R~) -> sigma (Q, R~) with
// sigma = sqrt(||B~||_F^2 / (||R~||_F ||Q||_F)), which balances ||Q|| against ||B R^-1 B^T||
// (Gudmundsson, Kenney & Laub 1992). The pencil solution is sigma P.
struct Scaled {
  Eigen::MatrixXd B, Q, R;
  double sigma = 1.0;
};
Scaled ScaleForSchur(const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  Scaled sc;
  const auto m = B.cols();
  Eigen::VectorXd su(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const double nb = B.col(j).norm();
    su(j) = nb > 0.0 ? 1.0 / nb : 1.0;
  }
  sc.B = B * su.asDiagonal();
  sc.R = su.asDiagonal() * R * su.asDiagonal();
  const double nq = Q.norm(), nr = sc.R.norm(), nb2 = sc.B.squaredNorm();
  if (nq > 0.0 && nr > 0.0 && nb2 > 0.0) sc.sigma = std::sqrt(nb2 / (nr * nq));
  sc.Q = sc.sigma * Q;
  sc.R *= sc.sigma;
  return sc;
}

}  // namespace

const char* ToString(RiccatiStatus status) {
  switch (status) {
    case RiccatiStatus::kSuccess: return "success";
    case RiccatiStatus::kNoStabilizingSolution: return "no_stabilizing_solution";
    case RiccatiStatus::kNotConverged: return "not_converged";
    case RiccatiStatus::kQzFailed: return "qz_failed";
  }
  return "unknown";
}

sim::SolverReport RiccatiResult::Report() const {
  sim::SolverReport r;
  switch (status) {
    case RiccatiStatus::kSuccess: r.status = sim::SolverStatus::kConverged; break;
    case RiccatiStatus::kNoStabilizingSolution: r.status = sim::SolverStatus::kInfeasible; break;
    case RiccatiStatus::kNotConverged: r.status = sim::SolverStatus::kMaxIterations; break;
    case RiccatiStatus::kQzFailed: r.status = sim::SolverStatus::kNumericalFailure; break;
  }
  r.native_code = static_cast<int>(status);
  r.native_name = ToString(status);
  r.iterations = iterations;
  r.primal_residual = residual;
  r.message = message;
  return r;
}

void RiccatiOptions::Validate() const {
  Require(pbh_tol > 0.0 && pbh_tol <= 1e-3, "RiccatiOptions::pbh_tol", pbh_tol, "0 < pbh_tol <= 1e-3");
  Require(stability_margin >= 0.0 && stability_margin <= 1e-3, "RiccatiOptions::stability_margin",
          stability_margin, "0 <= stability_margin <= 1e-3");
  Require(boundary_tol >= 0.0 && boundary_tol <= 1e-4, "RiccatiOptions::boundary_tol", boundary_tol,
          "0 <= boundary_tol <= 1e-4");
  Require(sda_tol > 0.0 && sda_tol <= 1e-6, "RiccatiOptions::sda_tol", sda_tol, "0 < sda_tol <= 1e-6");
  Require(sda_max_iterations >= 1 && sda_max_iterations <= 1000, "RiccatiOptions::sda_max_iterations",
          sda_max_iterations, "1 <= sda_max_iterations <= 1000");
}

double DareResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                    const Eigen::MatrixXd& R, const Eigen::MatrixXd& P) {
  assert(A.rows() == P.rows() && B.rows() == A.rows());
  const Eigen::MatrixXd AtPA = A.transpose() * P * A;
  const Eigen::MatrixXd BtPA = B.transpose() * P * A;
  const Eigen::MatrixXd W = R + B.transpose() * P * B;
  const Eigen::MatrixXd G = BtPA.transpose() * W.ldlt().solve(BtPA);
  const double num = (AtPA - P - G + Q).norm();
  const double den = AtPA.norm() + P.norm() + G.norm() + Q.norm();
  return den > 0.0 ? num / den : num;
}

double CareResidual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                    const Eigen::MatrixXd& R, const Eigen::MatrixXd& P) {
  const Eigen::MatrixXd AtP = A.transpose() * P;
  const Eigen::MatrixXd BtP = B.transpose() * P;
  const Eigen::MatrixXd G = BtP.transpose() * R.ldlt().solve(BtP);
  const double num = (AtP + AtP.transpose() - G + Q).norm();
  const double den = 2.0 * AtP.norm() + G.norm() + Q.norm();
  return den > 0.0 ? num / den : num;
}

bool IsStabilizable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool discrete,
                    const RiccatiOptions& options, sim::Complex* bad) {
  return PbhFullRank(A, B, true, discrete, options, bad);
}

bool IsDetectable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, bool discrete,
                  const RiccatiOptions& options, sim::Complex* bad) {
  return PbhFullRank(A, C, false, discrete, options, bad);
}

RiccatiResult SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, const RiccatiOptions& options, RiccatiMethod method) {
  options.Validate();
  CheckInputs(A, B, Q, R, method == RiccatiMethod::kDoubling);
  CheckPbh(A, B, Q, true, options);
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  RiccatiResult res;
  if (method == RiccatiMethod::kSchur) {
    // Extended pencil lambda N - M, v = [x; mu; u] (mu = P x: costate):
    //   M = [A 0 B; -Q I 0; 0 0 R],  N = [I 0 0; 0 A^T 0; 0 -B^T 0].
    const Scaled sc = ScaleForSchur(B, Q, R);
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2 * n + m, 2 * n + m), N = M;
    M.block(0, 0, n, n) = A;
    M.block(0, 2 * n, n, m) = sc.B;
    M.block(n, 0, n, n) = -sc.Q;
    M.block(n, n, n, n).setIdentity();
    M.block(2 * n, 2 * n, m, m) = sc.R;
    N.block(0, 0, n, n).setIdentity();
    N.block(n, n, n, n) = A.transpose();
    N.block(2 * n, n, m, n) = -sc.B.transpose();
    res = SchurSolve(M, N, n, m, true, options.boundary_tol);
    if (res.Ok()) res.P /= sc.sigma;
  } else {
    // SDA-1: A_{k+1} = A_k W^-1 A_k, G_{k+1} = G_k + A_k W^-1 G_k A_k^T,
    // H_{k+1} = H_k + A_k^T H_k W^-1 A_k, W = I + G_k H_k; H_k -> P.
    Eigen::MatrixXd Ak = A, Gk = B * R.ldlt().solve(B.transpose()), Hk = Q;
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    res.status = RiccatiStatus::kNotConverged;
    for (int it = 1; it <= options.sda_max_iterations; ++it) {
      Eigen::PartialPivLU<Eigen::MatrixXd> lu(I + Gk * Hk);
      const Eigen::MatrixXd WA = lu.solve(Ak);         // W^-1 A_k
      const Eigen::MatrixXd WG = lu.solve(Gk);         // W^-1 G_k
      const Eigen::MatrixXd A1 = Ak * WA;
      const Eigen::MatrixXd G1 = Gk + Ak * WG * Ak.transpose();
      const Eigen::MatrixXd H1 = Hk + Ak.transpose() * Hk * WA;
      const double change = (H1 - Hk).norm(), size = H1.norm();
      Ak = A1;
      Gk = 0.5 * (G1 + G1.transpose());
      Hk = 0.5 * (H1 + H1.transpose());
      res.iterations = it;
      if (!Hk.allFinite()) break;
      if (change <= options.sda_tol * size) {
        res.status = RiccatiStatus::kSuccess;
        break;
      }
    }
    if (res.status != RiccatiStatus::kSuccess) {
      res.message = fmt::format("doubling not converged in {} iterations", res.iterations);
      return res;
    }
    res.P = Hk;
  }
  res.method_used = method == RiccatiMethod::kSchur ? "schur" : "doubling";
  if (res.Ok()) res = Finish(std::move(res), A, B, Q, R, true);
  // Fallback: when the Schur path fails for a reason other than a boundary eigenvalue (graph
  // condition of U1, residual), the doubling path (R > 0 needed) is tried and the better kept.
  constexpr double kFallbackResidual = 1e-10;
  if (method == RiccatiMethod::kSchur && (!res.Ok() || res.residual > kFallbackResidual) &&
      res.message.find("boundary") == std::string::npos) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> er(R, Eigen::EigenvaluesOnly);
    if (er.eigenvalues()(0) > 0.0) {
      RiccatiOptions o = options;
      o.check_pbh = false;
      RiccatiResult alt = SolveDare(A, B, Q, R, o, RiccatiMethod::kDoubling);
      if (alt.Ok() && (!res.Ok() || alt.residual < res.residual)) {
        alt.message = "Schur path: " + (res.Ok() ? fmt::format("residual {:.3e}", res.residual) : res.message) +
                      "; doubling path used";
        return alt;
      }
    }
  }
  return res;
}

RiccatiResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R, const RiccatiOptions& options) {
  options.Validate();
  CheckInputs(A, B, Q, R, true);
  CheckPbh(A, B, Q, false, options);
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  // lambda N - M with M = [A 0 B; -Q -A^T 0; 0 B^T R], N = diag(I, I, 0).
  const Scaled sc = ScaleForSchur(B, Q, R);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2 * n + m, 2 * n + m), N = M;
  M.block(0, 0, n, n) = A;
  M.block(0, 2 * n, n, m) = sc.B;
  M.block(n, 0, n, n) = -sc.Q;
  M.block(n, n, n, n) = -A.transpose();
  M.block(2 * n, n, m, n) = sc.B.transpose();
  M.block(2 * n, 2 * n, m, m) = sc.R;
  N.block(0, 0, 2 * n, 2 * n).setIdentity();
  RiccatiResult res = SchurSolve(M, N, n, m, false, options.boundary_tol);
  if (!res.Ok()) return res;
  res.P /= sc.sigma;
  return Finish(std::move(res), A, B, Q, R, false);
}

RiccatiResult Dlqr(const sim::StateSpace& sys, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                   const RiccatiOptions& options) {
  Require(sys.IsDiscrete(), "Dlqr(sys)", sys.ts_s, "discrete model (ts_s > 0)");
  Require(sys.input_delay_samples == 0, "Dlqr(sys)", sys.input_delay_samples,
          "input_delay_samples == 0 (append delay states first)");
  return SolveDare(sys.A, sys.B, Q, R, options);
}

}  // namespace spm::design
