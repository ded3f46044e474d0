#pragma once
// The PID gains of eq. (14) designed for a target phase margin on a given plant (issue 15 part
// 3, spm-rc `pid.design = "phase_margin"`). The stated rule:
//   the gains written in [pid] fix the shape of the controller (K_i / K_p and K_d / K_p, i.e.
//   the PID's zeros); the designed gains are s (K_p, K_i, K_d) with the largest common factor s
//   for which the loop L = s G_c G_p (negative unit feedback) is stable (Assumption 2: every pole
//   of the PID loop inside |z| < 1), its phase margin is >= the target and its gain margin is
//   >= the stated minimum (sim::LoopMarginsOfModel: the worst crossing of each kind).
// For the usual loop (gain crossover rising with s, phase falling with frequency) the largest s
// is the one of the fastest gain crossover the margins allow, and the phase-margin constraint is
// the active one there: PM = target. The search: a scan of log10 s over [scale_min, scale_max]
// brackets the largest feasible factor, NLopt's COBYLA (sim::RunNlopt) maximizes log10 s in that
// bracket subject to min(PM - target, GM - GM_min, 100 (1 - rho)) >= 0; the largest feasible
// factor it evaluated is returned (never an infeasible one).
#include <array>
#include <Eigen/Dense>
#include <string>

#include "spm/design/repetitive/pid.h"
#include "spm/sim/enum_names.h"
#include "spm/sim/loop_margins.h"
#include "spm/sim/solver_report.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// How spm-rc obtains its PID gains (`pid.design`).
enum class PidDesignMethod {
  kGiven,        ///< the gains of [pid] as written (today's behaviour)
  kPhaseMargin,  ///< [pid] scaled by the rule above for pid.target_phase_margin_deg
};
constexpr std::array<EnumName<PidDesignMethod>, 2> EnumNames(PidDesignMethod) {
  return {{{PidDesignMethod::kGiven, "given"}, {PidDesignMethod::kPhaseMargin, "phase_margin"}}};
}

/// Options of the PID design (keys of [pid] beside PidOptions).
struct PidDesignOptions {
  PidDesignMethod design = PidDesignMethod::kGiven;  ///< "given" or "phase_margin"
  double target_phase_margin_deg = 45.0;  ///< phase margin to reach (deg); (0, 90)
  double min_gain_margin_db = 6.0;        ///< gain margin to keep at least (dB); >= 0
  double design_scale_min = 1e-6;         ///< smallest factor s on the [pid] gains searched; > 0
  double design_scale_max = 1e6;          ///< largest factor s searched; > design_scale_min
  int design_scan_points = 121;           ///< log-spaced factors scanned for the bracket; >= 3
  int design_max_evaluations = 200;       ///< COBYLA evaluations in the bracket; >= 10
  double design_tol_deg = 1e-3;           ///< |PM - target| at which the target counts as reached (deg); > 0

  /// Throws InputError "Violated constraint: ..." naming PidDesignOptions::<field>.
  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("design", design, "", "PID gains: given (as written) or phase_margin (the [pid] gains scaled for the target)");
    v("target_phase_margin_deg", target_phase_margin_deg, "deg", "phase margin the design reaches; (0, 90)");
    v("min_gain_margin_db", min_gain_margin_db, "dB", "gain margin the design keeps at least; >= 0");
    v("design_scale_min", design_scale_min, "", "smallest common factor on the [pid] gains searched; > 0");
    v("design_scale_max", design_scale_max, "", "largest common factor searched; > design_scale_min");
    v("design_scan_points", design_scan_points, "", "log-spaced factors scanned to bracket the largest feasible; >= 3");
    v("design_max_evaluations", design_max_evaluations, "", "NLopt COBYLA evaluations in the bracket; >= 10");
    v("design_tol_deg", design_tol_deg, "deg", "|PM - target| within which the target is reached; > 0");
  }
};

/// Which constraint limits the designed factor.
enum class PidDesignLimit {
  kPhaseMargin,  ///< PM = target (the usual case)
  kGainMargin,   ///< GM = min_gain_margin_db
  kStability,    ///< the PID loop's spectral radius reaches 1
  kScaleMax,     ///< design_scale_max is feasible: the search range ends first
};
constexpr std::array<EnumName<PidDesignLimit>, 4> EnumNames(PidDesignLimit) {
  return {{{PidDesignLimit::kPhaseMargin, "phase_margin"},
           {PidDesignLimit::kGainMargin, "gain_margin"},
           {PidDesignLimit::kStability, "stability"},
           {PidDesignLimit::kScaleMax, "design_scale_max"}}};
}

/// The designed PID and how it was found.
struct PidDesign {
  bool feasible = false;       ///< some factor in the range meets every constraint
  PidOptions pid;              ///< the designed gains s (K_p, K_i, K_d) (the given ones when infeasible)
  double scale = 0.0;          ///< s (0 when infeasible)
  sim::LoopMargins margins;    ///< of L = G_c G_p at the designed gains (LoopMarginsOfModel on the grid)
  double spectral_radius = 0.0;  ///< of the PID loop at the designed gains (< 1 when feasible)
  PidDesignLimit limit = PidDesignLimit::kPhaseMargin;  ///< the active constraint
  /// limit is the phase margin and PM - target <= design_tol_deg (false where the margin jumps,
  /// e.g. a second gain crossover appearing at a resonance, or another constraint is active)
  bool target_reached = false;
  /// Largest phase margin seen over the scan (deg), for the message of an unreachable target.
  double best_phase_margin_deg = 0.0;
  sim::SolverReport solver;    ///< COBYLA's report (kInfeasible, not run, when no factor is feasible)
  int evaluations = 0;         ///< loop evaluations, scan and COBYLA
};

/// The rule of the file comment for the discrete SISO plant G_p (its delay appended as states,
/// ts_s = given.sample_time_s) and the shape `given` (K_p, K_i, K_d >= 0, not all 0); the margins
/// on grid_hz (increasing, > 0, at most the Nyquist; sim::LoopMarginsOfModel). A loop without a
/// gain crossover on the grid is not a design (PM counted 0 deg: its crossover is below the
/// grid, or |L| > 1 everywhere); a missing phase crossover counts as GM = +inf. Sizes: plant n
/// states, the loop n + 2. Returns feasible = false (solver.status kInfeasible, message naming the
/// target and the best phase margin seen) when no scanned factor meets the constraints.
/// Throws InputError (options, plant not discrete SISO or at another sample time, all gains 0).
PidDesign DesignPidForPhaseMargin(const sim::StateSpace& plant, const PidOptions& given,
                                  const PidDesignOptions& options, const Eigen::VectorXd& grid_hz);

}  // namespace spm::design
