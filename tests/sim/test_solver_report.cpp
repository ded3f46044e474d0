// The solver-report convention (sim::SolverReport) and the one NLopt runner (sim::RunNlopt):
// NLopt's outcomes on problems whose outcome is known beforehand, under NLopt's own names.
#include "spm/sim/nlopt_run.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "spm/sim/solver_report.h"

namespace spm::sim {
namespace {

// f(x) = (x0 - 1)^2 + 4 (x1 + 2)^2: the minimizer (1, -2) in closed form.
double Bowl(const std::vector<double>& x, std::vector<double>& grad, void*) {
  if (!grad.empty()) grad = {2.0 * (x[0] - 1.0), 8.0 * (x[1] + 2.0)};
  return (x[0] - 1.0) * (x[0] - 1.0) + 4.0 * (x[1] + 2.0) * (x[1] + 2.0);
}

double Throws(const std::vector<double>&, std::vector<double>&, void*) { throw std::runtime_error("objective failed"); }

nlopt::opt BowlOptimizer(int max_evaluations) {
  nlopt::opt o(nlopt::LN_BOBYQA, 2);
  o.set_lower_bounds({-5.0, -5.0});
  o.set_upper_bounds({5.0, 5.0});
  o.set_min_objective(Bowl, nullptr);
  o.set_xtol_rel(1e-10);
  o.set_maxeval(max_evaluations);
  return o;
}

constexpr double kMinimizerTol = 1e-6;  // BOBYQA to xtol_rel 1e-10 on a quadratic: far below this

TEST(RunNlopt, ConvergesOnAQuadraticBowlToItsClosedFormMinimizer) {
  nlopt::opt o = BowlOptimizer(1000);
  std::vector<double> x = {0.0, 0.0};
  double f = 0.0;
  const SolverReport r = RunNlopt(o, x, f);
  EXPECT_TRUE(r.Ok()) << r.native_name;
  EXPECT_EQ(r.status, SolverStatus::kConverged);
  EXPECT_GT(r.native_code, 0);
  EXPECT_EQ(r.native_name, nlopt_result_to_string(static_cast<nlopt_result>(r.native_code)));
  EXPECT_NEAR(x[0], 1.0, kMinimizerTol);
  EXPECT_NEAR(x[1], -2.0, kMinimizerTol);
}

TEST(RunNlopt, OneEvaluationAllowedIsReportedAsMaxIterationsUnderNloptsName) {
  nlopt::opt o = BowlOptimizer(1);
  std::vector<double> x = {0.0, 0.0};
  double f = 0.0;
  const SolverReport r = RunNlopt(o, x, f);
  EXPECT_FALSE(r.Ok());
  EXPECT_EQ(r.status, SolverStatus::kMaxIterations);
  EXPECT_EQ(r.native_code, static_cast<int>(nlopt::MAXEVAL_REACHED));
  EXPECT_EQ(r.native_name, "MAXEVAL_REACHED");
}

TEST(RunNlopt, AThrowingObjectiveBecomesAFailureInsteadOfAnException) {
  nlopt::opt o(nlopt::LN_BOBYQA, 2);
  o.set_min_objective(Throws, nullptr);
  o.set_maxeval(10);
  std::vector<double> x = {0.0, 0.0};
  double f = 0.0;
  SolverReport r;
  EXPECT_NO_THROW(r = RunNlopt(o, x, f));
  EXPECT_EQ(r.status, SolverStatus::kFailed);
  EXPECT_EQ(r.native_name, "FAILURE");
  EXPECT_FALSE(r.message.empty());
}

TEST(RunNlopt, AStartOfTheWrongDimensionIsReportedAsInvalidInput) {
  nlopt::opt o = BowlOptimizer(10);
  std::vector<double> x = {0.0, 0.0, 0.0};
  double f = 0.0;
  const SolverReport r = RunNlopt(o, x, f);
  EXPECT_EQ(r.status, SolverStatus::kInvalidInput);
  EXPECT_EQ(r.native_name, "INVALID_ARGS");
}

TEST(SolverReport, OnlyConvergedAndAcceptableAreOkAndEveryStatusHasItsOwnName) {
  std::set<std::string> names;
  for (SolverStatus s : {SolverStatus::kConverged, SolverStatus::kAcceptable, SolverStatus::kMaxIterations,
                         SolverStatus::kInfeasible, SolverStatus::kNumericalFailure, SolverStatus::kInvalidInput,
                         SolverStatus::kFailed, SolverStatus::kNotRun}) {
    SolverReport r;
    r.status = s;
    EXPECT_EQ(r.Ok(), s == SolverStatus::kConverged || s == SolverStatus::kAcceptable) << ToString(s);
    names.insert(ToString(s));
  }
  EXPECT_EQ(names.size(), 8u);
  EXPECT_FALSE(SolverReport{}.Ok()) << "a default report is not_run";
}

}  // namespace
}  // namespace spm::sim
