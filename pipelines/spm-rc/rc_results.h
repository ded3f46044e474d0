#pragma once
// The result builders of `spm-rc` (no subcommand): one per section of results.json, each
// arranging what libdesign / libplants computed into JSON and, where the section has a figure,
// adding its CSV to the output folder. RunMain (run_rc.cpp) only calls them in order.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "rc_stage.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/pipeline/output.h"

namespace spm::rc_stage {

/// "5", "12.5": the label of a scan rate in file and row names (printf %g).
std::string HzLabel(double f);

/// The models every section uses: G_p(s), G_p(z), T of the PID loop and its Assumption 2 check.
struct RcModels {
  sim::StateSpace gc;  ///< continuous surrogate G_p(s) (RcPlantContinuous)
  sim::StateSpace gp;  ///< discrete G_p(z) at T_s (RcPlantDiscrete)
  sim::StateSpace T;   ///< PidLoopStateSpace(G_p, [pid])
  design::Assumption2Check assumption2;  ///< of T
};
/// Builds them. Throws InputError naming `pid` when Assumption 2 fails (PID loop not stable).
RcModels MakeRcModels(const StageInputs& in);

/// Samples per period N of every scan rate of the config (checked whole numbers).
struct SampleCounts {
  int analysis = 0;          ///< analysis.scan_hz (stability table, k_rc bounds)
  std::vector<int> tracking;  ///< one per tracking.scan_hz
  int trajectory = 0;        ///< tracking.trajectory_scan_hz
  int m1_sweep = 0;          ///< m1_sweep.scan_hz
  int fig9 = 0;              ///< fig9.scan_hz (0 when [fig9] has no cases)
};

/// The RC settings of the [fig9] cases (the other RcOptions fields from [rc]). Throws nothing.
std::vector<design::RcOptions> Fig9Points(const StageInputs& in);

/// "plant": order, DC gain, sensor gain, the continuous poles and model.
pipeline::Json PlantResults(const StageInputs& in, const RcModels& m);
/// "pid": the gains of eq. (14), its formula and the spectral radius of the PID loop.
pipeline::Json PidResults(const StageInputs& in, const RcModels& m);
/// "crossover_hz" (Fig. 8 inset, rows with kinds) and the CSVs crossover_vs_m2.csv and
/// phase_theta_t.csv (theta_T + theta_2 for m2 = 0, step, ...). omega: the 0..Nyquist grid.
pipeline::Json CrossoverResults(const StageInputs& in, const RcModels& m, const Eigen::VectorXd& omega,
                                pipeline::OutputDir& out);
/// "krc_bound": eqs. (9), (12) over the pass band of [rc], the small-gain bound with Q and
/// small_gain_margin.csv. Throws as design::MakeRcParameters.
pipeline::Json KrcBoundResults(const StageInputs& in, const RcModels& m, const Eigen::VectorXd& omega, int n_analysis,
                               pipeline::OutputDir& out);
/// "stability": Table 1 (small-gain and exact) from the calibration facts.
pipeline::Json StabilityResults(const StageInputs& in, const plants::RcPlantFacts& facts, int n_analysis);
/// The calibration's target-versus-achieved table ("table") and the targets by fact ("targets").
pipeline::Json CalibrationTable(const plants::RcPlantFacts& f, const plants::RcPlantTargets& t,
                                const plants::RcPlantCalibrationOptions& calibration);
/// Adds "m1_sweep", "m1_best", "m1_optimum" (Fig. 10) to results and m1_sweep.csv to out.
void AddM1SweepResults(const StageInputs& in, const RcModels& m, int n_m1, int threads, pipeline::Json& results,
                       pipeline::OutputDir& out);
/// "fig9": e_max / e_rms of each [fig9] case on the linear surrogate with its eq. (9) bound.
pipeline::Json Fig9Table(const StageInputs& in, const RcModels& m, const Eigen::VectorXd& omega,
                         const std::vector<design::RcOptions>& points, int n, int threads);

/// Adds "tracking" (Table 2, the Sec. 5 reductions; tracking_error_per_cycle.csv and the Fig. 12
/// tracking_errors_<f>hz.csv), "offset_scan" (Fig. 13) and "trajectories" (for spm-image,
/// Fig. 14) to results, after running every tracking simulation (`threads` workers). Throws
/// NumericalError when CVODE fails on the truth plant.
void AddTrackingResults(const StageInputs& in, const RcModels& m, const SampleCounts& n, int threads, bool quiet,
                        pipeline::Json& results, pipeline::OutputDir& out);

}  // namespace spm::rc_stage
