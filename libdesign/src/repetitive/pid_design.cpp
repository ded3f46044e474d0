#include "spm/design/repetitive/pid_design.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <vector>

#include "spm/design/repetitive/rc_analysis.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/sim/errors.h"
#include "spm/sim/nlopt_run.h"

namespace spm::design {

void PidDesignOptions::Validate() const {
  Require(std::isfinite(target_phase_margin_deg) && target_phase_margin_deg > 0.0 && target_phase_margin_deg < 90.0,
          "PidDesignOptions::target_phase_margin_deg", target_phase_margin_deg, "0 < target_phase_margin_deg < 90");
  Require(std::isfinite(min_gain_margin_db) && min_gain_margin_db >= 0.0, "PidDesignOptions::min_gain_margin_db",
          min_gain_margin_db, "min_gain_margin_db >= 0");
  Require(std::isfinite(design_scale_min) && design_scale_min > 0.0, "PidDesignOptions::design_scale_min",
          design_scale_min, "design_scale_min > 0");
  Require(std::isfinite(design_scale_max) && design_scale_max > design_scale_min, "PidDesignOptions::design_scale_max",
          design_scale_max, "design_scale_max > design_scale_min");
  Require(design_scan_points >= 3, "PidDesignOptions::design_scan_points", design_scan_points,
          "design_scan_points >= 3");
  Require(design_max_evaluations >= 10, "PidDesignOptions::design_max_evaluations", design_max_evaluations,
          "design_max_evaluations >= 10");
  Require(std::isfinite(design_tol_deg) && design_tol_deg > 0.0, "PidDesignOptions::design_tol_deg", design_tol_deg,
          "design_tol_deg > 0");
}

namespace {

/// Stand-ins of a missing crossing: no gain crossover on the grid = PM 0 deg (not a design: the
/// crossover is below the grid or |L| > 1 everywhere), no phase crossover = GM 1000 dB
/// (effectively infinite, finite for COBYLA).
constexpr double kNoGainCrossoverPmDeg = 0.0;
constexpr double kNoPhaseCrossoverGmDb = 1000.0;
/// Weight of the stability constraint 100 (1 - rho): 0.01 in rho is worth 1 deg of margin.
constexpr double kStabilityWeight = 100.0;

/// One evaluation of the loop at the factor 10^x.
struct LoopAt {
  PidOptions pid;
  sim::LoopMargins margins;
  double spectral_radius = 0.0;
  double pm_slack_deg = 0.0;      ///< PM - target
  double gm_slack_db = 0.0;       ///< GM - min
  double stability_slack = 0.0;   ///< kStabilityWeight (1 - rho)
  double Slack() const { return std::min({pm_slack_deg, gm_slack_db, stability_slack}); }
  bool Feasible() const { return Slack() >= 0.0; }
};

PidOptions Scaled(const PidOptions& given, double s) {
  PidOptions p = given;
  p.kp *= s;
  p.ki_per_s *= s;
  p.kd_s *= s;
  return p;
}

/// The problem shared by the scan and COBYLA: the loop at 10^x, the evaluations counted and the
/// largest feasible x seen.
struct Problem {
  const sim::StateSpace* plant = nullptr;
  const PidOptions* given = nullptr;
  const PidDesignOptions* options = nullptr;
  const Eigen::VectorXd* grid_hz = nullptr;
  int evaluations = 0;
  double best_x = -std::numeric_limits<double>::infinity();
  LoopAt best;
  double best_pm_deg = -std::numeric_limits<double>::infinity();

  LoopAt Evaluate(double x) {
    ++evaluations;
    LoopAt e;
    e.pid = Scaled(*given, std::pow(10.0, x));
    e.spectral_radius = CheckAssumption2(PidLoopStateSpace(*plant, e.pid)).spectral_radius;
    e.margins = sim::LoopMarginsOfSeries(PidToStateSpace(e.pid), *plant, *grid_hz);
    const double pm = e.margins.phase_margin_deg.value_or(kNoGainCrossoverPmDeg);
    e.pm_slack_deg = pm - options->target_phase_margin_deg;
    e.gm_slack_db = e.margins.gain_margin_db.value_or(kNoPhaseCrossoverGmDb) - options->min_gain_margin_db;
    e.stability_slack = kStabilityWeight * (1.0 - e.spectral_radius);
    if (e.spectral_radius < 1.0) best_pm_deg = std::max(best_pm_deg, pm);
    if (e.Feasible() && x > best_x) {
      best_x = x;
      best = e;
    }
    return e;
  }
};

double NegativeX(unsigned, const double* x, double* grad, void*) {
  if (grad) grad[0] = -1.0;
  return -x[0];
}

/// COBYLA's constraint fc(x) <= 0: the negated slack.
double NegativeSlack(unsigned, const double* x, double* grad, void* data) {
  if (grad) grad[0] = 0.0;
  return -static_cast<Problem*>(data)->Evaluate(x[0]).Slack();
}

PidDesignLimit ActiveLimit(const LoopAt& e) {
  const double s = e.Slack();
  if (s == e.pm_slack_deg) return PidDesignLimit::kPhaseMargin;
  if (s == e.gm_slack_db) return PidDesignLimit::kGainMargin;
  return PidDesignLimit::kStability;
}

/// COBYLA on [lo, hi] from lo (feasible): maximize x subject to the slack >= 0.
sim::SolverReport RefineInBracket(Problem& p, double lo, double hi) {
  nlopt::opt o(nlopt::LN_COBYLA, 1);
  o.set_lower_bounds(std::vector<double>{lo});
  o.set_upper_bounds(std::vector<double>{hi});
  o.set_min_objective(NegativeX, nullptr);
  o.add_inequality_constraint(NegativeSlack, &p, 0.0);
  o.set_initial_step(std::vector<double>{0.25 * (hi - lo)});
  o.set_xtol_abs(1e-13);
  o.set_maxeval(p.options->design_max_evaluations);
  std::vector<double> x{lo};
  double f_min = 0.0;
  const int before = p.evaluations;
  sim::SolverReport r = sim::RunNlopt(o, x, f_min);
  r.iterations = p.evaluations - before;
  return r;
}

}  // namespace

PidDesign DesignPidForPhaseMargin(const sim::StateSpace& plant, const PidOptions& given,
                                  const PidDesignOptions& options, const Eigen::VectorXd& grid_hz) {
  options.Validate();
  given.Validate();
  Require(given.kp >= 0.0 && given.kp + given.ki_per_s + given.kd_s > 0.0, "PidOptions::kp", given.kp,
          "kp >= 0 and some gain > 0 (the designed gains scale them)");
  Problem p;
  p.plant = &plant;
  p.given = &given;
  p.options = &options;
  p.grid_hz = &grid_hz;
  const double x_lo = std::log10(options.design_scale_min);
  const double x_hi = std::log10(options.design_scale_max);
  const int n = options.design_scan_points;
  int last_feasible = -1;
  for (int k = 0; k < n; ++k) {
    const double x = x_lo + (x_hi - x_lo) * k / (n - 1);
    if (p.Evaluate(x).Feasible()) last_feasible = k;
  }
  PidDesign d;
  d.best_phase_margin_deg = p.best_pm_deg;
  if (last_feasible < 0) {
    d.pid = given;
    d.solver.status = sim::SolverStatus::kInfeasible;
    d.solver.message = fmt::format(
        "no factor in [{}, {}] on the [pid] gains gives a stable loop with phase margin >= {} deg and gain margin >= "
        "{} dB (largest stable phase margin seen: {} deg)",
        options.design_scale_min, options.design_scale_max, options.target_phase_margin_deg,
        options.min_gain_margin_db, p.best_pm_deg);
    d.evaluations = p.evaluations;
    return d;
  }
  const double x_k = x_lo + (x_hi - x_lo) * last_feasible / (n - 1);
  if (last_feasible == n - 1) {
    d.limit = PidDesignLimit::kScaleMax;
    d.solver.status = sim::SolverStatus::kNotRun;
    d.solver.message = "design_scale_max is feasible: no bracket to refine";
  } else {
    const double x_next = x_lo + (x_hi - x_lo) * (last_feasible + 1) / (n - 1);
    d.solver = RefineInBracket(p, x_k, x_next);
  }
  d.feasible = true;
  d.scale = std::pow(10.0, p.best_x);
  d.pid = p.best.pid;
  d.margins = p.best.margins;
  d.spectral_radius = p.best.spectral_radius;
  if (d.limit != PidDesignLimit::kScaleMax) d.limit = ActiveLimit(p.best);
  d.target_reached = d.limit == PidDesignLimit::kPhaseMargin && p.best.pm_slack_deg <= options.design_tol_deg;
  d.evaluations = p.evaluations;
  return d;
}

}  // namespace spm::design
