#include "spm/sim/interconnect.h"

#include <fmt/format.h>

#include <cmath>

#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"

namespace spm::sim {

// Sample times must agree to this relative tolerance (the same ts_s written with different
// rounding, e.g. 1/25e3 vs 4e-5).
constexpr double kSampleTimeRelTol = 1e-12;

void RequireSameSampleTime(const StateSpace& g1, const StateSpace& g2, const char* where) {
  const double a = g1.ts_s, b = g2.ts_s;
  if (std::abs(a - b) > kSampleTimeRelTol * std::max(std::abs(a), std::abs(b))) {
    throw InputError("sample times differ", where, fmt::format("{} s vs {} s", a, b));
  }
}

namespace {

// Input delays as states, so that the interconnection formulas below are exact.
StateSpace WithoutDelay(const StateSpace& g) {
  return (g.IsDiscrete() && g.input_delay_samples > 0) ? AppendDelayStates(g) : g;
}

Eigen::MatrixXd BlockDiag(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(a.rows() + b.rows(), a.cols() + b.cols());
  out.topLeftCorner(a.rows(), a.cols()) = a;
  out.bottomRightCorner(b.rows(), b.cols()) = b;
  return out;
}

}  // namespace

StateSpace Series(const StateSpace& g1_in, const StateSpace& g2_in) {
  Validate(g1_in, "Series(g1)");
  Validate(g2_in, "Series(g2)");
  RequireSameSampleTime(g1_in, g2_in, "Series(g1, g2).ts_s");
  if (g2_in.NumInputs() != g1_in.NumOutputs()) {
    throw InputError("inputs of g2 differ from outputs of g1", "Series(g1, g2)",
                     fmt::format("g1 has {} outputs, g2 {} inputs", g1_in.NumOutputs(), g2_in.NumInputs()));
  }
  const StateSpace g1 = WithoutDelay(g1_in), g2 = WithoutDelay(g2_in);
  const int n1 = g1.NumStates(), n2 = g2.NumStates();
  StateSpace out;
  out.ts_s = g1.ts_s;
  out.A = BlockDiag(g1.A, g2.A);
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

StateSpace Parallel(const StateSpace& g1_in, const StateSpace& g2_in) {
  Validate(g1_in, "Parallel(g1)");
  Validate(g2_in, "Parallel(g2)");
  RequireSameSampleTime(g1_in, g2_in, "Parallel(g1, g2).ts_s");
  if (g1_in.NumInputs() != g2_in.NumInputs() || g1_in.NumOutputs() != g2_in.NumOutputs()) {
    throw InputError("g1 and g2 differ in size", "Parallel(g1, g2)",
                     fmt::format("{}x{} vs {}x{}", g1_in.NumOutputs(), g1_in.NumInputs(),
                                 g2_in.NumOutputs(), g2_in.NumInputs()));
  }
  const StateSpace g1 = WithoutDelay(g1_in), g2 = WithoutDelay(g2_in);
  const int n1 = g1.NumStates(), n2 = g2.NumStates();
  StateSpace out;
  out.ts_s = g1.ts_s;
  out.A = BlockDiag(g1.A, g2.A);
  out.B.resize(n1 + n2, g1.NumInputs());
  out.B.topRows(n1) = g1.B;
  out.B.bottomRows(n2) = g2.B;
  out.C.resize(g1.NumOutputs(), n1 + n2);
  out.C.leftCols(n1) = g1.C;
  out.C.rightCols(n2) = g2.C;
  out.D = g1.D + g2.D;
  return out;
}

StateSpace Feedback(const StateSpace& g_in, const StateSpace& h_in, double sign) {
  Validate(g_in, "Feedback(g)");
  Validate(h_in, "Feedback(h)");
  Require(sign == 1.0 || sign == -1.0, "Feedback(sign)", sign, "sign = +1 (negative feedback) or -1");
  RequireSameSampleTime(g_in, h_in, "Feedback(g, h).ts_s");
  if (h_in.NumInputs() != g_in.NumOutputs() || h_in.NumOutputs() != g_in.NumInputs()) {
    throw InputError("h must map the outputs of g to its inputs", "Feedback(g, h)",
                     fmt::format("g is {}x{}, h is {}x{}", g_in.NumOutputs(), g_in.NumInputs(),
                                 h_in.NumOutputs(), h_in.NumInputs()));
  }
  const StateSpace g = WithoutDelay(g_in), h = WithoutDelay(h_in);
  const int ng = g.NumStates(), nh = h.NumStates(), p = g.NumOutputs(), m = g.NumInputs();
  // y = Cg xg + Dg e, e = u - sign (Ch xh + Dh y)  =>  (I + sign Dg Dh) y = Cg xg - sign Dg Ch xh + Dg u.
  const Eigen::MatrixXd loop = Eigen::MatrixXd::Identity(p, p) + sign * g.D * h.D;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(loop);
  // Reciprocal condition of I + sign Dg Dh below this: algebraic loop without a solution.
  constexpr double kAlgebraicLoopRcond = 1e-12;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(loop);
  const auto& sv = svd.singularValues();
  if (p > 0 && !(sv(p - 1) > kAlgebraicLoopRcond * sv(0))) {
    throw InputError("algebraic loop: I + sign D_G D_H is singular", "Feedback(g, h).d",
                     fmt::format("smallest singular value {}", sv(p - 1)));
  }
  Eigen::MatrixXd Cyx(p, ng + nh);
  Cyx.leftCols(ng) = g.C;
  Cyx.rightCols(nh) = -sign * g.D * h.C;
  // Eigen 3.4's triangular solve binds a reference to the (null) data of a right-hand side with
  // no columns (UBSan), so a static loop (no states) skips the solve.
  const Eigen::MatrixXd Cy = Cyx.cols() > 0 ? Eigen::MatrixXd(lu.solve(Cyx)) : Eigen::MatrixXd(p, 0);  // y = Cy x + Dy u
  const Eigen::MatrixXd Dy = lu.solve(g.D);
  Eigen::MatrixXd Ce = -sign * h.D * Cy;      // e = Ce x + De u
  Ce.rightCols(nh) -= sign * h.C;
  const Eigen::MatrixXd De = Eigen::MatrixXd::Identity(m, m) - sign * h.D * Dy;
  StateSpace out;
  out.ts_s = g.ts_s;
  out.A = BlockDiag(g.A, h.A);
  out.A.topRows(ng) += g.B * Ce;
  out.A.bottomRows(nh) += h.B * Cy;
  out.B.resize(ng + nh, m);
  out.B.topRows(ng) = g.B * De;
  out.B.bottomRows(nh) = h.B * Dy;
  out.C = Cy;
  out.D = Dy;
  return out;
}

StateSpace StaticGain(const Eigen::MatrixXd& K, double ts_s) {
  Require(std::isfinite(ts_s) && ts_s >= 0.0, "StaticGain(ts_s)", ts_s, "ts_s >= 0 and finite");
  StateSpace out;
  out.A.resize(0, 0);
  out.B.resize(0, K.cols());
  out.C.resize(K.rows(), 0);
  out.D = K;
  out.ts_s = ts_s;
  Validate(out, "StaticGain(K)");
  return out;
}

}  // namespace spm::sim
