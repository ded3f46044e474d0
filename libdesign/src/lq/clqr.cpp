#include "spm/design/lq/clqr.h"

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include <Eigen/Sparse>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>

#include "clqr_riccati_ipm.h"
#include "ipopt_report.h"
#include "spm/design/lq/riccati.h"
#include "spm/sim/errors.h"

namespace spm::design {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Triplets = std::vector<Eigen::Triplet<double>>;

// Convex QP  min 1/2 z^T H z + g^T z  s.t.  zl <= z <= zu,  cl <= J z <= cu  (H, J constant).
struct QpData {
  int n = 0, m = 0;
  Triplets H;  // lower triangle (row >= col)
  Triplets J;
  VectorXd g, zl, zu, cl, cu, z0;
};

struct QpResult {
  VectorXd z, z_L, z_U, lambda;
  double obj = 0.0;
  int return_code = 0;
  int iterations = 0;
  double time_ms = 0.0;
};

class QpTnlp : public Ipopt::TNLP {
 public:
  QpTnlp(const QpData& d, QpResult& r) : d_(d), r_(r) {
    Hs_.resize(d.n, d.n);
    Hs_.setFromTriplets(d.H.begin(), d.H.end());
    Js_.resize(d.m, d.n);
    Js_.setFromTriplets(d.J.begin(), d.J.end());
    Hs_.makeCompressed();
    Js_.makeCompressed();
    Hfull_ = Eigen::SparseMatrix<double>(Hs_.selfadjointView<Eigen::Lower>());
  }
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = d_.n;
    m = d_.m;
    nnz_jac_g = static_cast<Ipopt::Index>(Js_.nonZeros());
    nnz_h_lag = static_cast<Ipopt::Index>(Hs_.nonZeros());
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    for (int i = 0; i < n; ++i) { x_l[i] = d_.zl(i); x_u[i] = d_.zu(i); }
    for (int i = 0; i < m; ++i) { g_l[i] = d_.cl(i); g_u[i] = d_.cu(i); }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    if (init_x) for (int i = 0; i < n; ++i) x[i] = d_.z0(i);
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& obj) override {
    Eigen::Map<const VectorXd> z(x, n);
    obj = 0.5 * z.dot(Hfull_ * z) + d_.g.dot(z);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    Eigen::Map<const VectorXd> z(x, n);
    Eigen::Map<VectorXd>(grad, n) = Hfull_ * z + d_.g;
    return true;
  }
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
    Eigen::Map<const VectorXd> z(x, n);
    Eigen::Map<VectorXd>(g, m) = Js_ * z;
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    int k = 0;
    for (int c = 0; c < Js_.outerSize(); ++c) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(Js_, c); it; ++it, ++k) {
        if (values) values[k] = it.value();
        else { iRow[k] = static_cast<Ipopt::Index>(it.row()); jCol[k] = static_cast<Ipopt::Index>(it.col()); }
      }
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index, const Ipopt::Number*,
              bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    int k = 0;
    for (int c = 0; c < Hs_.outerSize(); ++c) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(Hs_, c); it; ++it, ++k) {
        if (values) values[k] = obj_factor * it.value();
        else { iRow[k] = static_cast<Ipopt::Index>(it.row()); jCol[k] = static_cast<Ipopt::Index>(it.col()); }
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number* z_L,
                         const Ipopt::Number* z_U, Ipopt::Index m, const Ipopt::Number*, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    r_.z = Eigen::Map<const VectorXd>(x, n);
    r_.z_L = Eigen::Map<const VectorXd>(z_L, n);
    r_.z_U = Eigen::Map<const VectorXd>(z_U, n);
    r_.lambda = Eigen::Map<const VectorXd>(lambda, m);
    r_.obj = obj_value;
  }
  const Eigen::SparseMatrix<double>& Hfull() const { return Hfull_; }
  const Eigen::SparseMatrix<double>& J() const { return Js_; }

 private:
  const QpData& d_;
  QpResult& r_;
  Eigen::SparseMatrix<double> Hs_, Js_, Hfull_;
};

constexpr double kInf = 1e20;  // Ipopt's default nlp_upper_bound_inf is 1e19

QpResult SolveQp(const QpData& d, const ClqrOptions& opt, double* kkt, double* compl_out) {
  QpResult r;
  Ipopt::SmartPtr<QpTnlp> nlp = new QpTnlp(d, r);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", opt.print_level);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", opt.tol);
  app->Options()->SetNumericValue("constr_viol_tol", 0.1 * opt.feasibility_tol);
  app->Options()->SetNumericValue("dual_inf_tol", 0.1 * opt.kkt_tol);
  app->Options()->SetNumericValue("compl_inf_tol", 0.1 * opt.feasibility_tol);
  app->Options()->SetIntegerValue("max_iter", opt.max_iterations);
  app->Options()->SetStringValue("hessian_constant", "yes");
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetStringValue("jac_d_constant", "yes");
  app->Options()->SetStringValue("mehrotra_algorithm", "yes");
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  // No bound relaxation: the returned inputs satisfy (28d)-(28e) up to rounding.
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetNumericValue("nlp_lower_bound_inf", -0.5 * kInf);
  app->Options()->SetNumericValue("nlp_upper_bound_inf", 0.5 * kInf);
  Ipopt::ApplicationReturnStatus st = app->Initialize();
  if (st != Ipopt::Solve_Succeeded) {
    r.return_code = static_cast<int>(st);
    return r;
  }
  const auto t0 = std::chrono::steady_clock::now();
  st = app->OptimizeTNLP(nlp);
  r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.return_code = static_cast<int>(st);
  r.iterations = detail::IpoptIterations(*app);
  if (r.z.size() == d.n) {
    // Stationarity of the Lagrangian (Ipopt's sign convention): H z + g + J^T lambda - z_L + z_U = 0.
    const VectorXd grad = nlp->Hfull() * r.z + d.g;
    const VectorXd res = grad + nlp->J().transpose() * r.lambda - r.z_L + r.z_U;
    *kkt = res.lpNorm<Eigen::Infinity>() / std::max(1.0, grad.lpNorm<Eigen::Infinity>());
    // Complementarity of the finite bounds and of the constraint multipliers.
    double c = 0.0;
    for (int i = 0; i < d.n; ++i) {
      if (d.zl(i) > -0.5 * kInf) c = std::max(c, std::abs(r.z_L(i) * (r.z(i) - d.zl(i))));
      if (d.zu(i) < 0.5 * kInf) c = std::max(c, std::abs(r.z_U(i) * (d.zu(i) - r.z(i))));
    }
    const VectorXd Jz = nlp->J() * r.z;
    for (int i = 0; i < d.m; ++i) {
      if (d.cl(i) == d.cu(i)) continue;
      const double l = r.lambda(i);  // l < 0: lower side active, l > 0: upper side
      const double slack = l < 0 ? Jz(i) - d.cl(i) : d.cu(i) - Jz(i);
      c = std::max(c, std::abs(l * slack));
    }
    *compl_out = c;
  }
  return r;
}

void CheckSquare(const MatrixXd& M, Eigen::Index n, const char* where) {
  if (M.rows() != n || M.cols() != n) throw InputError("wrong size", where, fmt::format("{}x{}, expected {}x{}", M.rows(), M.cols(), n, n));
  if (!M.allFinite()) throw InputError("non-finite entry", where, "NaN or Inf");
  if ((M - M.transpose()).norm() > 1e-10 * std::max(1e-300, M.norm())) throw InputError("matrix not symmetric", where, "asymmetric");
}

}  // namespace

const char* ToString(ClqrStatus status) {
  switch (status) {
    case ClqrStatus::kSuccess: return "success";
    case ClqrStatus::kInfeasibleSetpoint: return "infeasible_setpoint";
    case ClqrStatus::kSolverFailed: return "solver_failed";
    case ClqrStatus::kCheckFailed: return "check_failed";
    case ClqrStatus::kInfeasibleFirstStep: return "infeasible_first_step";
  }
  return "unknown";
}

void ClqrOptions::Validate() const {
  Require(horizon > 0, "ClqrOptions::horizon", horizon, "horizon > 0");
  Require(u_max_v > 0.0 && std::isfinite(u_max_v), "ClqrOptions::u_max_v", u_max_v, "u_max_v > 0");
  Require(slew_max_v_per_sample > 0.0 && std::isfinite(slew_max_v_per_sample), "ClqrOptions::slew_max_v_per_sample",
          slew_max_v_per_sample, "slew_max_v_per_sample > 0");
  Require(tol > 0.0 && tol <= 1e-4, "ClqrOptions::tol", tol, "0 < tol <= 1e-4");
  Require(max_iterations >= 1, "ClqrOptions::max_iterations", max_iterations, "max_iterations >= 1");
  Require(kkt_tol > 0.0, "ClqrOptions::kkt_tol", kkt_tol, "kkt_tol > 0");
  Require(feasibility_tol > 0.0, "ClqrOptions::feasibility_tol", feasibility_tol, "feasibility_tol > 0");
  Require(print_level >= 0 && print_level <= 12, "ClqrOptions::print_level", print_level, "0 <= print_level <= 12");
}

double FiniteHorizonLqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, const MatrixXd& Q_p,
                        const VectorXd& x_e0, int horizon, VectorXd* u_bar, MatrixXd* x_e) {
  Require(horizon > 0, "FiniteHorizonLqr(horizon)", horizon, "horizon > 0");
  const auto n = A.rows(), m = B.cols();
  std::vector<MatrixXd> K(horizon);
  MatrixXd P = Q_p;
  for (int k = horizon - 1; k >= 0; --k) {
    const MatrixXd BtP = B.transpose() * P;
    K[k] = (R + BtP * B).ldlt().solve(BtP * A);
    P = Q + A.transpose() * P * (A - B * K[k]);
    P = 0.5 * (P + P.transpose()).eval();
  }
  VectorXd x = x_e0;
  if (u_bar) u_bar->resize(horizon * m);
  if (x_e) x_e->resize(horizon + 1, n);
  for (int k = 0; k < horizon; ++k) {
    const VectorXd u = -K[k] * x;
    if (u_bar) u_bar->segment(k * m, m) = u;
    if (x_e) x_e->row(k) = x.transpose();
    x = A * x + B * u;
  }
  if (x_e) x_e->row(horizon) = x.transpose();
  return x_e0.dot(P * x_e0);
}

CondensedQp CondenseClqr(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, const MatrixXd& Q_p,
                         const VectorXd& x_e0, int horizon) {
  Require(B.cols() == 1, "CondenseClqr(B)", B.cols(), "single input");
  const int N = horizon;
  const auto n = A.rows();
  CondensedQp qp;
  qp.H = MatrixXd::Zero(N, N);
  qp.g = VectorXd::Zero(N);
  // Adjoint sweep: for a state sequence X_k (k = 1..N), (Gamma^T Qbar X)_i = B^T mu_{i+1} with
  // mu_k = Q_k X_k + A^T mu_{k+1}, mu_{N+1} = 0 (Q_N = Q_p).
  MatrixXd X(n, N + 1), mu(n, N + 2);
  auto adjoint = [&](int first) {
    mu.col(N + 1).setZero();
    for (int k = N; k >= first; --k) {
      mu.col(k) = (k == N ? Q_p : Q) * X.col(k) + A.transpose() * mu.col(k + 1);
    }
  };
  const double r = R(0, 0);
  for (int j = 0; j < N; ++j) {
    // Impulse at time j: X_k = A^{k-1-j} B for k > j, 0 before.
    X.col(j + 1) = B.col(0);
    for (int k = j + 2; k <= N; ++k) X.col(k) = A * X.col(k - 1);
    adjoint(j + 1);
    for (int i = j; i < N; ++i) qp.H(i, j) = 2.0 * B.col(0).dot(mu.col(i + 1));
    qp.H(j, j) += 2.0 * r;
  }
  qp.H = qp.H.selfadjointView<Eigen::Lower>();
  // Free response X_k = A^k x_e0.
  X.col(0) = x_e0;
  for (int k = 1; k <= N; ++k) X.col(k) = A * X.col(k - 1);
  adjoint(1);
  for (int i = 0; i < N; ++i) qp.g(i) = 2.0 * B.col(0).dot(mu.col(i + 1));
  qp.constant = x_e0.dot(Q * x_e0);
  for (int k = 1; k <= N; ++k) qp.constant += X.col(k).dot((k == N ? Q_p : Q) * X.col(k));
  return qp;
}

namespace {

using detail::SlewPairs;

/// The constraints (28d)-(28e) in the error coordinates.
struct ClqrBounds {
  double lo = 0.0, hi = 0.0;  ///< box of u_bar (28d): -u_max - u_ss, u_max - u_ss (V)
  double du = 0.0;            ///< slew limit (28e) (V per sample)
  SlewPairs slew;             ///< the pairs of (28e); u_bar(-1) = u_prev - u_ss
};

/// Sizes and finiteness of the problem data (throws InputError).
void ValidateClqrProblem(const ClqrProblem& pb) {
  const auto n = pb.A.rows();
  if (pb.A.cols() != n || pb.B.rows() != n || pb.B.cols() != 1 || pb.C.rows() != 1 || pb.C.cols() != n || n == 0) {
    throw InputError("inconsistent sizes of G_1", "ClqrProblem(A, B, C)",
                     fmt::format("A {}x{}, B {}x{}, C {}x{}", pb.A.rows(), pb.A.cols(), pb.B.rows(), pb.B.cols(), pb.C.rows(), pb.C.cols()));
  }
  if (!pb.A.allFinite() || !pb.B.allFinite() || !pb.C.allFinite()) throw InputError("non-finite entry", "ClqrProblem(A, B, C)", "NaN or Inf");
  CheckSquare(pb.Q, n, "ClqrProblem::Q");
  CheckSquare(pb.R, 1, "ClqrProblem::R");
  Require(pb.R(0, 0) > 0.0, "ClqrProblem::R", pb.R(0, 0), "R > 0");
  Require(pb.x0.size() == n && pb.x0.allFinite(), "ClqrProblem::x0", pb.x0.size(), "x0 finite with n_s entries");
  Require(std::isfinite(pb.y_ref), "ClqrProblem::y_ref", pb.y_ref, "finite setpoint");
  Require(std::isfinite(pb.u_prev_v), "ClqrProblem::u_prev_v", pb.u_prev_v, "finite previous input");
}

/// Steady state of the setpoint: x_ss = (I - A)^-1 B u_ss, y_ref = C x_ss (into s.u_ss, s.x_ss).
/// Throws InputError for a pole at z = 1 or a zero DC gain.
void SetSteadyState(const ClqrProblem& pb, ClqrSolution& s) {
  const auto n = pb.A.rows();
  Eigen::PartialPivLU<MatrixXd> lu(MatrixXd::Identity(n, n) - pb.A);
  Require(lu.rcond() > 1e-13, "ClqrProblem::A", lu.rcond(), "no pole at z = 1 (rcond(I - A) > 1e-13)");
  const VectorXd xb = lu.solve(pb.B.col(0));
  const double dc = pb.C.row(0).dot(xb);
  // Zero when |dc| is at rounding level of the sum's terms.
  const double dc_terms = pb.C.row(0).cwiseAbs().dot(xb.cwiseAbs());
  Require(std::abs(dc) > 1e-13 * dc_terms, "ClqrProblem(C (I - A)^-1 B)", dc, "nonzero DC gain");
  s.u_ss = pb.y_ref / dc;
  s.x_ss = xb * s.u_ss;
}

/// Report of a CLQR found infeasible before any solve (the solver not run).
sim::SolverReport NotRunInfeasible(const std::string& message) {
  sim::SolverReport r;
  r.status = sim::SolverStatus::kInfeasible;
  r.native_name = "not_run";
  r.message = message;
  return r;
}

/// The infeasibilities seen before solving (status, message and solver of s; true when found):
/// |u_ss| >= u_max leaves no interior to (28d) around the steady state (the interior point needs
/// lo < 0 < hi); with slew_from_previous_input the k = 0 slew pair needs an admissible u(0)
/// strictly within du_max of u_prev, |u_prev| < u_max + du_max (the later pairs add nothing
/// infeasible: hold u(0)).
bool MarkInfeasible(const ClqrProblem& pb, const ClqrOptions& opt, ClqrSolution& s) {
  if (std::abs(s.u_ss) >= opt.u_max_v) {
    s.status = ClqrStatus::kInfeasibleSetpoint;
    s.message = fmt::format("setpoint y_ref = {} needs steady-state input u_ss = {} V at or beyond the limit u_max_v = {} V",
                            pb.y_ref, s.u_ss, opt.u_max_v);
  } else if (opt.slew_from_previous_input && !(std::abs(pb.u_prev_v) < opt.u_max_v + opt.slew_max_v_per_sample)) {
    s.status = ClqrStatus::kInfeasibleFirstStep;
    s.message = fmt::format("previous input u_prev = {} V is not strictly within the slew limit {} V of the input range "
                            "+-{} V (slew_from_previous_input: |u(0) - u_prev| <= slew limit)",
                            pb.u_prev_v, opt.slew_max_v_per_sample, opt.u_max_v);
  } else {
    return false;
  }
  s.solver = NotRunInfeasible(s.message);
  return true;
}

/// Q_p of (28a): the problem's, or the stabilizing DARE solution of (A, B, Q, R) when empty.
/// Throws InputError (Q_p's size / symmetry), NumericalError (the DARE failed).
MatrixXd TerminalWeight(const ClqrProblem& pb) {
  if (pb.Q_p.size() == 0) {
    const auto dare = SolveDare(pb.A, pb.B, pb.Q, pb.R);
    if (!dare.Ok()) throw NumericalError("terminal weight DARE failed: " + dare.message, "SolveClqr(Q_p)", ToString(dare.status));
    return dare.P;
  }
  CheckSquare(pb.Q_p, pb.A.rows(), "ClqrProblem::Q_p");
  return pb.Q_p;
}

/// The slew rows (28e) of the Ipopt formulations (u_bar(k) is z(k) in both): row first_row + i
/// for the i-th pair k of `slew`, -du <= u_bar(k) - u_bar(k-1) <= du; at k = 0 u_bar(-1) is data,
/// u_bar(-1) - du <= u_bar(0) <= u_bar(-1) + du. d.cl, d.cu already sized.
void AddSlewRows(const SlewPairs& slew, int N, double du, int first_row, QpData& d) {
  for (int k = slew.first; k < N; ++k) {
    const int row = first_row + (k - slew.first);
    const double before = k > 0 ? 0.0 : slew.u_bar_before;
    d.J.emplace_back(row, k, 1.0);
    if (k > 0) d.J.emplace_back(row, k - 1, -1.0);
    d.cl(row) = before - du;
    d.cu(row) = before + du;
  }
}

/// Sparse formulation: z = [u(0..N-1); x(1..N)] (x(k) at N + (k-1) n), the dynamics as equality
/// rows x(k+1) - A x(k) - B u(k) = [A x0; 0...], then the slew rows; Hessian 2 diag(R.., Q.., Q_p).
/// Start: u = 0 (feasible for the inequalities but a k = 0 slew row, which Ipopt's infeasible
/// start handles), states of the free response.
QpData BuildSparseQp(const ClqrProblem& pb, const MatrixXd& Q_p, const VectorXd& xe0, const ClqrBounds& b, int N) {
  const auto n = pb.A.rows();
  QpData d;
  d.n = N + N * static_cast<int>(n);
  d.m = N * static_cast<int>(n) + b.slew.Count(N);
  d.g = VectorXd::Zero(d.n);
  d.zl = VectorXd::Constant(d.n, -kInf);
  d.zu = VectorXd::Constant(d.n, kInf);
  d.zl.head(N).setConstant(b.lo);
  d.zu.head(N).setConstant(b.hi);
  d.cl.resize(d.m);
  d.cu.resize(d.m);
  auto xi = [&](int k) { return N + (k - 1) * static_cast<int>(n); };  // k = 1..N
  for (int k = 1; k <= N; ++k) {
    const MatrixXd& W = (k == N) ? Q_p : pb.Q;
    for (int a = 0; a < n; ++a)
      for (int c = 0; c <= a; ++c)
        if (W(a, c) != 0.0) d.H.emplace_back(xi(k) + a, xi(k) + c, 2.0 * W(a, c));
  }
  for (int k = 0; k < N; ++k) d.H.emplace_back(k, k, 2.0 * pb.R(0, 0));
  const VectorXd Ax0 = pb.A * xe0;
  for (int k = 0; k < N; ++k) {
    const int row = k * static_cast<int>(n);
    for (int a = 0; a < n; ++a) {
      d.J.emplace_back(row + a, xi(k + 1) + a, 1.0);
      if (pb.B(a, 0) != 0.0) d.J.emplace_back(row + a, k, -pb.B(a, 0));
      if (k > 0) {
        for (int c = 0; c < n; ++c)
          if (pb.A(a, c) != 0.0) d.J.emplace_back(row + a, xi(k) + c, -pb.A(a, c));
      }
      const double rhs = (k == 0) ? Ax0(a) : 0.0;
      d.cl(row + a) = rhs;
      d.cu(row + a) = rhs;
    }
  }
  AddSlewRows(b.slew, N, b.du, N * static_cast<int>(n), d);
  d.z0 = VectorXd::Zero(d.n);
  VectorXd x = xe0;
  for (int k = 1; k <= N; ++k) {
    x = pb.A * x;
    d.z0.segment(xi(k), n) = x;
  }
  return d;
}

/// Dense formulation: the condensed QP (29)-(30) in z = u_bar (CondenseClqr), box bounds and the
/// slew rows; start u = 0.
QpData BuildDenseQp(const ClqrProblem& pb, const MatrixXd& Q_p, const VectorXd& xe0, const ClqrBounds& b, int N) {
  const CondensedQp c = CondenseClqr(pb.A, pb.B, pb.Q, pb.R, Q_p, xe0, N);
  QpData d;
  d.n = N;
  d.m = b.slew.Count(N);
  for (int j = 0; j < N; ++j)
    for (int i = j; i < N; ++i) d.H.emplace_back(i, j, c.H(i, j));
  d.g = c.g;
  d.zl = VectorXd::Constant(N, b.lo);
  d.zu = VectorXd::Constant(N, b.hi);
  d.cl.resize(d.m);
  d.cu.resize(d.m);
  AddSlewRows(b.slew, N, b.du, 0, d);
  d.z0 = VectorXd::Zero(N);
  return d;
}

/// The checks of every formulation on (u_bar, x_e): dynamics residual, cost, box and slew
/// violations (the pairs of `slew`) and active counts, the solver report's residuals, and the
/// status from the tolerances.
void FinishClqrSolution(const ClqrProblem& pb, const ClqrOptions& opt, const VectorXd& xe0, const ClqrBounds& b,
                        double objective, ClqrSolution& s) {
  const int N = opt.horizon;
  for (int k = 0; k < N; ++k) {
    const VectorXd res = s.x_e.row(k + 1).transpose() - pb.A * s.x_e.row(k).transpose() - pb.B * s.u_bar(k);
    s.dynamics_residual = std::max(s.dynamics_residual, res.lpNorm<Eigen::Infinity>());
  }
  s.cost = 0.0;
  for (int k = 0; k < N; ++k) {
    const VectorXd x = s.x_e.row(k).transpose();
    s.cost += x.dot(pb.Q * x) + pb.R(0, 0) * s.u_bar(k) * s.u_bar(k);
  }
  const VectorXd xN = s.x_e.row(N).transpose();
  s.cost += xN.dot(s.Q_p * xN);
  constexpr double kActive = 1e-6;  // V: an input / slew this close to its limit counts as active
  for (int k = 0; k < N; ++k) {
    s.max_box_violation = std::max({s.max_box_violation, b.lo - s.u_bar(k), s.u_bar(k) - b.hi});
    if (s.u_bar(k) - b.lo < kActive || b.hi - s.u_bar(k) < kActive) ++s.num_box_active;
    if (k >= b.slew.first) {
      const double step = std::abs(b.slew.Slew(s.u_bar, k));
      s.max_slew_violation = std::max(s.max_slew_violation, step - b.du);
      if (b.du - step < kActive) ++s.num_slew_active;
    }
  }
  s.solver.primal_residual = std::max({s.max_box_violation, s.max_slew_violation, s.dynamics_residual});
  s.solver.dual_residual = s.kkt_residual;
  if (s.status == ClqrStatus::kSuccess) {
    const double scale = std::max(1.0, xe0.lpNorm<Eigen::Infinity>());
    if (!(s.kkt_residual <= opt.kkt_tol) || !(s.max_box_violation <= opt.feasibility_tol) ||
        !(s.max_slew_violation <= opt.feasibility_tol) || !(s.dynamics_residual <= opt.feasibility_tol * scale) ||
        !(s.complementarity <= opt.feasibility_tol * std::max(1.0, std::abs(objective)))) {
      s.status = ClqrStatus::kCheckFailed;
      s.message = fmt::format("KKT residual {:.3e}, box violation {:.3e} V, slew violation {:.3e} V, dynamics residual {:.3e}, complementarity {:.3e}",
                              s.kkt_residual, s.max_box_violation, s.max_slew_violation, s.dynamics_residual, s.complementarity);
    }
  }
}

/// The "riccati" formulation: the structured interior point (clqr_riccati_ipm.h), then the checks.
void SolveByRiccatiIpm(const ClqrProblem& pb, const ClqrOptions& opt, const VectorXd& xe0, const ClqrBounds& b,
                       ClqrSolution& s) {
  const detail::RiccatiIpmProblem problem{pb.A, pb.B.col(0), pb.Q, pb.R(0, 0), s.Q_p, xe0, opt.horizon,
                                          b.lo, b.hi, b.du, b.slew};
  const detail::RiccatiIpmSettings settings{0.1 * opt.kkt_tol, 0.01 * opt.feasibility_tol, opt.max_iterations};
  const detail::RiccatiIpmResult ipm = detail::SolveClqrRiccatiIpm(problem, settings);
  s.solver = detail::RiccatiIpmReport(ipm.status, ipm.iterations);
  s.solve_time_ms = ipm.time_ms;
  s.mflop_per_iteration = 1e-6 * ipm.flops_per_iteration;
  s.kkt_residual = ipm.kkt;
  s.complementarity = ipm.complementarity;
  s.multipliers_polished = ipm.polished;
  // Status 3 (stalled at the rounding level, the best iterate returned) is the analogue of
  // Ipopt's Solved_To_Acceptable_Level: accepted when that iterate passes the checks below.
  if (!s.solver.Ok()) {
    s.status = ClqrStatus::kSolverFailed;
    s.message = fmt::format("Riccati interior-point method returned {} after {} iterations", ipm.status, ipm.iterations);
  }
  s.u_bar = ipm.u;
  s.u = s.u_bar.array() + s.u_ss;
  s.x_e = ipm.x;
  FinishClqrSolution(pb, opt, xe0, b, ipm.objective, s);
}

/// The "sparse" and "dense" formulations: Ipopt on the QP, the states (the sparse ones from the
/// solution, checked; the dense ones simulated), then the checks.
void SolveByIpopt(const ClqrProblem& pb, const ClqrOptions& opt, const VectorXd& xe0, const ClqrBounds& b,
                  ClqrSolution& s) {
  const int N = opt.horizon;
  const auto n = pb.A.rows();
  const bool sparse = opt.formulation == ClqrFormulation::kSparse;
  const QpData d = sparse ? BuildSparseQp(pb, s.Q_p, xe0, b, N) : BuildDenseQp(pb, s.Q_p, xe0, b, N);
  double kkt = 0.0, compl_ = 0.0;
  const QpResult r = SolveQp(d, opt, &kkt, &compl_);
  s.solver = detail::IpoptReport(r.return_code, r.iterations);
  s.solve_time_ms = r.time_ms;
  s.kkt_residual = kkt;
  s.complementarity = compl_;
  if (r.z.size() != d.n || !s.solver.Ok()) {
    s.status = ClqrStatus::kSolverFailed;
    s.message = fmt::format("Ipopt returned {} after {} iterations", r.return_code, r.iterations);
    if (r.z.size() != d.n) return;
  }
  s.u_bar = r.z.head(N);
  s.u = s.u_bar.array() + s.u_ss;
  s.x_e.resize(N + 1, n);
  s.x_e.row(0) = xe0.transpose();
  for (int k = 0; k < N; ++k) {
    if (sparse) {
      s.x_e.row(k + 1) = r.z.segment(N + k * n, n).transpose();
    } else {
      s.x_e.row(k + 1) = (pb.A * s.x_e.row(k).transpose() + pb.B * s.u_bar(k)).transpose();
    }
  }
  FinishClqrSolution(pb, opt, xe0, b, r.obj, s);
}

}  // namespace

ClqrSolution SolveClqr(const ClqrProblem& pb, const ClqrOptions& opt) {
  opt.Validate();
  ValidateClqrProblem(pb);
  ClqrSolution s;
  s.formulation = std::string(NameOf(opt.formulation));
  s.y_ref = pb.y_ref;
  SetSteadyState(pb, s);
  if (MarkInfeasible(pb, opt, s)) return s;
  s.Q_p = TerminalWeight(pb);
  const VectorXd xe0 = pb.x0 - s.x_ss;
  // u_bar(-1) = u_prev - u_ss in the error coordinates.
  const ClqrBounds bounds{-opt.u_max_v - s.u_ss, opt.u_max_v - s.u_ss, opt.slew_max_v_per_sample,
                          SlewPairs{opt.slew_from_previous_input ? 0 : 1, pb.u_prev_v - s.u_ss}};
  if (opt.formulation == ClqrFormulation::kRiccati) {
    SolveByRiccatiIpm(pb, opt, xe0, bounds, s);
  } else {
    SolveByIpopt(pb, opt, xe0, bounds, s);
  }
  return s;
}

SetpointTrajectory BuildSetpointTrajectory(const sim::StateSpace& g1, const ClqrSolution& sol, const VectorXd& x0,
                                           double u_before_v, const MatrixXd& K) {
  sim::Validate(g1, "BuildSetpointTrajectory(G_1)");
  Require(g1.IsDiscrete(), "BuildSetpointTrajectory(G_1)", g1.ts_s, "discrete model");
  Require(g1.NumInputs() == 1 && g1.NumOutputs() == 1, "BuildSetpointTrajectory(G_1)", g1.NumInputs(), "SISO model");
  const int ns = g1.NumStates(), nd = g1.input_delay_samples, n = ns + nd;
  Require(x0.size() == ns, "BuildSetpointTrajectory(x0)", x0.size(), "x0 has n_s entries");
  Require(sol.u.size() > 0, "BuildSetpointTrajectory(solution)", sol.u.size(), "a solved CLQR (inputs present)");
  Require(K.size() == 0 || (K.rows() == 1 && K.cols() == n), "BuildSetpointTrajectory(K)", K.cols(), "K is 1 x (n_s + n_d)");
  const auto N = sol.u.size();
  SetpointTrajectory t;
  t.Xi.resize(N, n);
  t.Y.resize(N);
  t.U = sol.u;
  // xi = [x; x_d], x_d = [u(k - n_d); ...; u(k - 1)] (sim::AppendDelayStates order).
  VectorXd x = x0;
  std::vector<double> line(nd, u_before_v);
  for (Eigen::Index k = 0; k < N; ++k) {
    t.Xi.row(k).head(ns) = x.transpose();
    for (int i = 0; i < nd; ++i) t.Xi(k, ns + i) = line[i];
    t.Y(k) = g1.C.row(0).dot(x) + g1.D(0, 0) * (nd ? line[0] : t.U(k));
    const double u_plant = nd ? line[0] : t.U(k);
    x = g1.A * x + g1.B.col(0) * u_plant;
    if (nd) {
      line.erase(line.begin());
      line.push_back(t.U(k));
    }
  }
  t.xi_ss = VectorXd::Constant(n, sol.u_ss);
  t.xi_ss.head(ns) = sol.x_ss;
  t.y_ss = sol.y_ref;
  t.u_ff_ss = sol.u_ss;
  if (K.size()) {
    t.U_ff = t.U + t.Xi * K.row(0).transpose();
    t.u_ff_ss += K.row(0).dot(t.xi_ss);
  }
  return t;
}

}  // namespace spm::design
