#include "spm/design/lq/inverse_lqr.h"

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>
#include <nlopt.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "ipopt_report.h"
#include "spm/design/lq/riccati.h"
#include "spm/sim/nlopt_run.h"
#include "spm/sim/errors.h"

namespace spm::design {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Complex = std::complex<double>;

sim::ComplexVector SortedEig(const MatrixXd& M) {
  Eigen::EigenSolver<MatrixXd> es(M, false);
  sim::ComplexVector v(es.eigenvalues().data(), es.eigenvalues().data() + es.eigenvalues().size());
  std::sort(v.begin(), v.end(), [](const Complex& a, const Complex& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return v;
}

// vech index maps: L lower (a >= b), P and constraints upper (a <= b).
struct Vech {
  int n;
  std::vector<std::pair<int, int>> lower, upper;
  std::vector<int> lower_index;  // n*n -> index or -1
  explicit Vech(int n_) : n(n_), lower_index(n_ * n_, -1) {
    for (int b = 0; b < n; ++b)
      for (int a = b; a < n; ++a) {
        lower_index[a * n + b] = static_cast<int>(lower.size());
        lower.emplace_back(a, b);
      }
    for (int b = 0; b < n; ++b)
      for (int a = 0; a <= b; ++a) upper.emplace_back(a, b);
  }
  int size() const { return static_cast<int>(lower.size()); }
  MatrixXd LowerFrom(const double* x) const {
    MatrixXd L = MatrixXd::Zero(n, n);
    for (int i = 0; i < size(); ++i) L(lower[i].first, lower[i].second) = x[i];
    return L;
  }
  MatrixXd SymFromUpper(const double* x) const {
    MatrixXd P(n, n);
    for (int i = 0; i < size(); ++i) {
      P(upper[i].first, upper[i].second) = x[i];
      P(upper[i].second, upper[i].first) = x[i];
    }
    return P;
  }
};

// Ipopt TNLP of (37)-(38) with Q = L L^T, R fixed.
class InverseLqrTnlp : public Ipopt::TNLP {
 public:
  InverseLqrTnlp(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K, double r, double w, const VectorXd& x0)
      : A_(A), B_(B), K_(K), r_(r), w_(w), v_(static_cast<int>(A.rows())), x0_(x0) {
    n_ = static_cast<int>(A.rows());
    nv_ = v_.size();
    Acl_ = A - B * K;
    KRK_ = K.transpose() * r * K;
    // Constant Jacobian blocks with respect to vech(P).
    J37P_ = MatrixXd::Zero(nv_, nv_);
    J38P_ = MatrixXd::Zero(n_, nv_);
    for (int c = 0; c < nv_; ++c) {
      MatrixXd E = MatrixXd::Zero(n_, n_);
      E(v_.upper[c].first, v_.upper[c].second) = 1.0;
      E(v_.upper[c].second, v_.upper[c].first) = 1.0;
      const MatrixXd M37 = Acl_.transpose() * E * Acl_ - E;
      const MatrixXd M38 = B_.transpose() * E * Acl_;
      for (int rI = 0; rI < nv_; ++rI) J37P_(rI, c) = M37(v_.upper[rI].first, v_.upper[rI].second);
      J38P_.col(c) = M38.row(0).transpose();
    }
  }
  VectorXd x;  // final point
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = 2 * nv_;
    m = nv_ + n_;
    nnz_jac_g = m * n;
    nnz_h_lag = nv_ * (nv_ + 1) / 2;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    for (int i = 0; i < n; ++i) { x_l[i] = -1e20; x_u[i] = 1e20; }
    for (int i = 0; i < m; ++i) { g_l[i] = 0.0; g_u[i] = 0.0; }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    if (init_x) for (int i = 0; i < n; ++i) x[i] = x0_(i);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj) override {
    obj = 0.0;
    for (int i = 0; i < nv_; ++i) obj += w_ * x[i] * x[i];
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    for (int i = 0; i < n; ++i) g[i] = i < nv_ ? 2.0 * w_ * x[i] : 0.0;
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    const MatrixXd L = v_.LowerFrom(x), P = v_.SymFromUpper(x + nv_);
    const MatrixXd C37 = Acl_.transpose() * P * Acl_ - P + KRK_ + L * L.transpose();
    const MatrixXd C38 = B_.transpose() * P * Acl_ - r_ * K_;
    for (int i = 0; i < nv_; ++i) g[i] = C37(v_.upper[i].first, v_.upper[i].second);
    for (int j = 0; j < n_; ++j) g[nv_ + j] = C38(0, j);
    return true;
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (!values) {
      int k = 0;
      for (int rI = 0; rI < m; ++rI)
        for (int c = 0; c < n; ++c, ++k) { iRow[k] = rI; jCol[k] = c; }
      return true;
    }
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(values, m, n);
    J.setZero();
    const MatrixXd L = v_.LowerFrom(x);
    // d (L L^T)_ij / d L_ab = delta_ia L_jb + delta_ja L_ib.
    for (int rI = 0; rI < nv_; ++rI) {
      const int i = v_.upper[rI].first, j = v_.upper[rI].second;
      for (int b = 0; b <= i; ++b) J(rI, v_.lower_index[i * n_ + b]) += L(j, b);
      for (int b = 0; b <= j; ++b) J(rI, v_.lower_index[j * n_ + b]) += L(i, b);
    }
    J.block(0, nv_, nv_, nv_) = J37P_;
    J.block(nv_, nv_, n_, nv_) = J38P_;
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index, const Ipopt::Number* lambda,
              bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    // Lagrangian Hessian in the L block: 2 w sigma I + 2 Lt_ac delta_bd, with Lt the symmetric
    // multiplier matrix (Lt_ii = lambda_ii, Lt_ij = Lt_ji = lambda_ij / 2).
    int k = 0;
    if (!values) {
      for (int p = 0; p < nv_; ++p)
        for (int q = 0; q <= p; ++q, ++k) { iRow[k] = p; jCol[k] = q; }
      return true;
    }
    MatrixXd Lt = MatrixXd::Zero(n_, n_);
    for (int rI = 0; rI < nv_; ++rI) {
      const int i = v_.upper[rI].first, j = v_.upper[rI].second;
      if (i == j) Lt(i, i) = lambda[rI];
      else { Lt(i, j) = 0.5 * lambda[rI]; Lt(j, i) = 0.5 * lambda[rI]; }
    }
    for (int p = 0; p < nv_; ++p) {
      const auto [a, b] = v_.lower[p];
      for (int q = 0; q <= p; ++q, ++k) {
        const auto [c, d] = v_.lower[q];
        double h = (b == d) ? 2.0 * Lt(a, c) : 0.0;
        if (p == q) h += 2.0 * w_ * obj_factor;
        values[k] = h;
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* xs, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Index, const Ipopt::Number* g, const Ipopt::Number*, Ipopt::Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x = Eigen::Map<const VectorXd>(xs, n);
    double viol = 0.0;
    for (int i = 0; i < nv_ + n_; ++i) viol = std::max(viol, std::abs(g[i]));
    constraint_violation = viol;
  }
  double constraint_violation = 0.0;
  const Vech& vech() const { return v_; }

 private:
  MatrixXd A_, B_, K_, Acl_, KRK_, J37P_, J38P_;
  double r_, w_;
  Vech v_;
  VectorXd x0_;
  int n_ = 0, nv_ = 0;
};

// Fills K, residual and poles of a path from its Q.
void EvaluatePath(InverseLqrPath& p, const MatrixXd& A, const MatrixXd& B, const MatrixXd& K_lqr, double r) {
  p.R = MatrixXd::Constant(1, 1, r);
  RiccatiOptions ro;
  ro.check_pbh = false;
  const auto dare = SolveDare(A, B, 0.5 * (p.Q + p.Q.transpose()), p.R, ro);
  if (!dare.Ok()) {
    p.k_residual_rel = std::numeric_limits<double>::infinity();
    return;
  }
  p.K = dare.K;
  p.k_residual_rel = (dare.K - K_lqr).norm() / K_lqr.norm();
  p.poles = dare.closed_loop_poles;
}

struct NloptData {
  const MatrixXd *A = nullptr, *B = nullptr, *K = nullptr;
  double r = 1.0, knorm2 = 1.0;
  const Vech* v = nullptr;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_x;
  int evaluations = 0;
};

double NloptObjective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* d = static_cast<NloptData*>(data);
  ++d->evaluations;
  const MatrixXd L = d->v->LowerFrom(x.data());
  const MatrixXd Q = L * L.transpose();
  RiccatiOptions ro;
  ro.check_pbh = false;
  RiccatiResult dare;
  try {
    dare = SolveDare(*d->A, *d->B, Q, MatrixXd::Constant(1, 1, d->r), ro);
  } catch (const std::exception&) {
    dare.status = RiccatiStatus::kNoStabilizingSolution;
  }
  if (!dare.Ok()) {
    if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
    return 1e3;
  }
  const MatrixXd E = dare.K - *d->K;
  const double J = E.squaredNorm() / d->knorm2;
  if (!grad.empty()) {
    const MatrixXd Acl = *d->A - *d->B * dare.K;
    const double W = d->r + (d->B->transpose() * dare.P * *d->B)(0, 0);
    MatrixXd G = (2.0 / (d->knorm2 * W)) * (*d->B) * E * Acl.transpose();
    G = 0.5 * (G + G.transpose()).eval();
    const MatrixXd Y = SolveStein(Acl, G);
    const MatrixXd dL = 2.0 * Y * L;
    for (int i = 0; i < d->v->size(); ++i) grad[i] = dL(d->v->lower[i].first, d->v->lower[i].second);
  }
  if (J < d->best) {
    d->best = J;
    d->best_x = x;
  }
  return J;
}

}  // namespace

const char* ToString(InverseLqrStatus status) {
  return status == InverseLqrStatus::kReachable ? "reachable" : "not_reachable";
}

void InverseLqrOptions::Validate() const {
  Require(r > 0.0 && std::isfinite(r), "InverseLqrOptions::r", r, "r > 0");
  Require(reach_tol > 0.0 && reach_tol < 1.0, "InverseLqrOptions::reach_tol", reach_tol, "0 < reach_tol < 1");
  Require(trace_weight >= 0.0 && std::isfinite(trace_weight), "InverseLqrOptions::trace_weight", trace_weight, "trace_weight >= 0");
  Require(ipopt_tol > 0.0 && ipopt_tol <= 1e-4, "InverseLqrOptions::ipopt_tol", ipopt_tol, "0 < ipopt_tol <= 1e-4");
  Require(ipopt_max_iterations >= 1, "InverseLqrOptions::ipopt_max_iterations", ipopt_max_iterations, "ipopt_max_iterations >= 1");
  Require(nlopt_max_evaluations >= 1, "InverseLqrOptions::nlopt_max_evaluations", nlopt_max_evaluations, "nlopt_max_evaluations >= 1");
  Require(nlopt_ftol_rel >= 0.0, "InverseLqrOptions::nlopt_ftol_rel", nlopt_ftol_rel, "nlopt_ftol_rel >= 0");
  Require(nlopt_xtol_rel >= 0.0, "InverseLqrOptions::nlopt_xtol_rel", nlopt_xtol_rel, "nlopt_xtol_rel >= 0");
  Require(print_level >= 0 && print_level <= 12, "InverseLqrOptions::print_level", print_level, "0 <= print_level <= 12");
}

MatrixXd SolveStein(const MatrixXd& F, const MatrixXd& G) {
  const auto n = F.rows();
  // vec(F X F^T) = (F kron F) vec(X).
  MatrixXd M = MatrixXd::Identity(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) M.block(i * n, j * n, n, n) -= F(i, j) * F;
  Eigen::PartialPivLU<MatrixXd> lu(M);
  if (!(lu.rcond() > 1e-14)) throw NumericalError("Stein equation singular", "SolveStein(F)", fmt::format("rcond {:.3e}", lu.rcond()));
  const VectorXd g = Eigen::Map<const VectorXd>(G.data(), n * n);
  const VectorXd x = lu.solve(g);
  MatrixXd X = Eigen::Map<const MatrixXd>(x.data(), n, n);
  return X;
}

namespace {

/// Sizes, finite entries, K_lqr != 0 and (A, B) stabilizable (throws InputError).
void ValidateInverseLqrInput(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K_lqr) {
  const auto n = A.rows();
  if (A.cols() != n || B.rows() != n || B.cols() != 1 || K_lqr.rows() != 1 || K_lqr.cols() != n || n == 0) {
    throw InputError("inconsistent sizes", "InverseLqr(A, B, K_lqr)",
                     fmt::format("A {}x{}, B {}x{}, K {}x{}", A.rows(), A.cols(), B.rows(), B.cols(), K_lqr.rows(), K_lqr.cols()));
  }
  if (!A.allFinite() || !B.allFinite() || !K_lqr.allFinite()) throw InputError("non-finite entry", "InverseLqr(A, B, K_lqr)", "NaN or Inf");
  Require(K_lqr.norm() > 0.0, "InverseLqr(K_lqr)", 0.0, "K_lqr != 0");
  if (!IsStabilizable(A, B, true)) throw InputError("(A, B) not stabilizable (PBH test)", "InverseLqr(A, B)", "");
}

/// What both formulations share.
struct InverseLqrSetup {
  MatrixXd Acl;    ///< A - B K_lqr
  Vech v;          ///< vech index maps of n
  MatrixXd KRK;    ///< K_lqr^T r K_lqr
  double s0;       ///< scale of L: sqrt(tr(K^T R K) / n)
};

/// Ipopt on (37)-(38) from L = s0 I and the P of the Lyapunov form (37) at that L.
InverseLqrPath RunIpoptPath(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K_lqr, const InverseLqrOptions& opt,
                            const InverseLqrSetup& su) {
  const auto n = A.rows();
  const Vech& v = su.v;
  InverseLqrPath p;
  p.ran = true;
  VectorXd x0(2 * v.size());
  const MatrixXd L0 = su.s0 * MatrixXd::Identity(n, n);
  const MatrixXd P0 = SolveStein(su.Acl.transpose(), L0 * L0.transpose() + su.KRK);
  for (int i = 0; i < v.size(); ++i) {
    x0(i) = L0(v.lower[i].first, v.lower[i].second);
    x0(v.size() + i) = P0(v.upper[i].first, v.upper[i].second);
  }
  const double w = opt.trace_weight / std::max(1e-300, su.KRK.trace());
  Ipopt::SmartPtr<InverseLqrTnlp> nlp = new InverseLqrTnlp(A, B, K_lqr, opt.r, w, x0);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", opt.print_level);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", opt.ipopt_tol);
  app->Options()->SetIntegerValue("max_iter", opt.ipopt_max_iterations);
  app->Initialize();
  const auto st = app->OptimizeTNLP(nlp);
  p.solver = detail::IpoptReport(static_cast<int>(st), detail::IpoptIterations(*app));
  if (nlp->x.size() == 2 * v.size()) {
    const MatrixXd L = v.LowerFrom(nlp->x.data());
    p.Q = L * L.transpose();
    p.riccati_residual = nlp->constraint_violation / std::max(1e-300, su.KRK.norm());
    p.solver.primal_residual = p.riccati_residual;
    EvaluatePath(p, A, B, K_lqr, opt.r);
  } else {
    p.k_residual_rel = std::numeric_limits<double>::infinity();
  }
  return p;
}

/// NLopt start: L = s0 I ("identity"), or the Cholesky factor of the Ipopt path's Q ("ipopt",
/// when that path ran and found a gain), as vech(L).
std::vector<double> NloptStart(const InverseLqrOptions& opt, const InverseLqrSetup& su, const InverseLqrPath& ipopt) {
  const Vech& v = su.v;
  const auto n = su.Acl.rows();
  std::vector<double> x(v.size(), 0.0);
  const bool from_ipopt = opt.nlopt_start == NloptStart::kIpopt && ipopt.ran && std::isfinite(ipopt.k_residual_rel);
  if (from_ipopt) {
    Eigen::LLT<MatrixXd> llt(ipopt.Q + 1e-12 * su.s0 * su.s0 * MatrixXd::Identity(n, n));
    const MatrixXd L = llt.matrixL();
    for (int i = 0; i < v.size(); ++i) x[i] = L(v.lower[i].first, v.lower[i].second);
  } else {
    for (int i = 0; i < v.size(); ++i) x[i] = v.lower[i].first == v.lower[i].second ? su.s0 : 0.0;
  }
  return x;
}

/// NLopt (LD_SLSQP, |L_ij| <= 1e3 s0: Q up to 1e6 tr(K^T R K) / n) on
/// min ||K(L L^T, r) - K_lqr||^2 / ||K_lqr||^2; the best point seen is the answer.
InverseLqrPath RunNloptPath(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K_lqr, const InverseLqrOptions& opt,
                            const InverseLqrSetup& su, const InverseLqrPath& ipopt) {
  const Vech& v = su.v;
  InverseLqrPath p;
  p.ran = true;
  NloptData d;
  d.A = &A;
  d.B = &B;
  d.K = &K_lqr;
  d.r = opt.r;
  d.knorm2 = K_lqr.squaredNorm();
  d.v = &v;
  std::vector<double> x = NloptStart(opt, su, ipopt);
  nlopt::opt o(nlopt::LD_SLSQP, static_cast<unsigned>(v.size()));
  const double bound = 1e3 * su.s0;
  o.set_lower_bounds(std::vector<double>(v.size(), -bound));
  o.set_upper_bounds(std::vector<double>(v.size(), bound));
  o.set_min_objective(NloptObjective, &d);
  o.set_maxeval(opt.nlopt_max_evaluations);
  o.set_ftol_rel(opt.nlopt_ftol_rel);
  o.set_xtol_rel(opt.nlopt_xtol_rel);
  o.set_stopval(0.01 * opt.reach_tol * opt.reach_tol);
  double fmin = 0.0;
  p.solver = sim::RunNlopt(o, x, fmin);
  p.solver.iterations = d.evaluations;
  if (!d.best_x.empty()) {
    const MatrixXd L = v.LowerFrom(d.best_x.data());
    p.Q = L * L.transpose();
    EvaluatePath(p, A, B, K_lqr, opt.r);
  } else {
    p.k_residual_rel = std::numeric_limits<double>::infinity();
  }
  return p;
}

/// The answer of the path with the smaller k_residual_rel (Ipopt on a tie).
void TakeBestPath(InverseLqrResult& res) {
  const bool ipopt_better = res.ipopt.ran && res.ipopt.k_residual_rel <= res.nlopt.k_residual_rel;
  const InverseLqrPath& best = ipopt_better ? res.ipopt : res.nlopt;
  res.best_path = ipopt_better ? "ipopt" : "nlopt";
  res.Q = best.Q;
  res.R = best.R;
  res.K = best.K;
  res.k_residual_rel = best.k_residual_rel;
  res.poles = best.poles;
}

/// kNotReachable with its reason when A - B K_lqr is not Schur stable (rho >= 1) or the best
/// residual exceeds reach_tol.
void SetReachability(InverseLqrResult& res, double rho, const InverseLqrOptions& opt) {
  if (rho >= 1.0) {
    res.status = InverseLqrStatus::kNotReachable;
    res.message = fmt::format("K_lqr not reachable by LQR: A - B K_lqr is not Schur stable (spectral radius {}); "
                              "closest achievable gain has relative residual {:.3e}", rho, res.k_residual_rel);
  } else if (!(res.k_residual_rel <= opt.reach_tol)) {
    res.status = InverseLqrStatus::kNotReachable;
    res.message = fmt::format("K_lqr not reachable by LQR: closest achievable gain ({} path) has relative residual "
                              "{:.3e} > reach_tol {:.1e} (Ipopt: {}, NLopt: {})", res.best_path, res.k_residual_rel,
                              opt.reach_tol, res.ipopt.solver.native_name, res.nlopt.solver.native_name);
  }
}

/// (39): certified for Schur-stable A; otherwise by detectability of (Q, A).
bool Lmi39Certified(const MatrixXd& A, const MatrixXd& Q) {
  double rho_a = 0.0;
  for (const auto& z : SortedEig(A)) rho_a = std::max(rho_a, std::abs(z));
  return rho_a < 1.0 || (Q.size() && IsDetectable(A, Q, true));
}

}  // namespace

InverseLqrResult InverseLqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K_lqr, const InverseLqrOptions& opt) {
  opt.Validate();
  ValidateInverseLqrInput(A, B, K_lqr);
  const auto n = A.rows();
  InverseLqrResult res;
  const MatrixXd Acl = A - B * K_lqr;
  res.requested_poles = SortedEig(Acl);
  double rho = 0.0;
  for (const auto& z : res.requested_poles) rho = std::max(rho, std::abs(z));
  const MatrixXd KRK = K_lqr.transpose() * opt.r * K_lqr;
  const InverseLqrSetup setup{Acl, Vech(static_cast<int>(n)), KRK, std::sqrt(std::max(1e-300, KRK.trace() / n))};
  // Ipopt only for a stabilizing K_lqr: otherwise (37) has no P >= 0.
  if (rho < 1.0) res.ipopt = RunIpoptPath(A, B, K_lqr, opt, setup);
  res.nlopt = RunNloptPath(A, B, K_lqr, opt, setup, res.ipopt);
  TakeBestPath(res);
  SetReachability(res, rho, opt);
  res.lmi39_certified = Lmi39Certified(A, res.Q);
  return res;
}

}  // namespace spm::design
