#pragma once
// The result builders of `spm-rc` (no subcommand): one per section of results.json, each
// arranging what libdesign / libplants computed into JSON and, where the section has a figure,
// adding its CSV to the output folder. RunMain (run_rc.cpp) only calls them in order.
#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "rc_stage.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/pipeline/output.h"
#include "spm/sim/loop_margins.h"
#include "spm/sim/resample.h"

namespace spm::rc_stage {

/// "5", "12.5": the label of a scan rate in file and row names (printf %g).
std::string HzLabel(double f);

/// The models every section uses: G_p(s), G_p(z), T of the PID loop and its Assumption 2 check.
struct RcModels {
  /// continuous truth plant for CVODE: the surrogate G_p(s) (RcPlantContinuous) or
  /// truth.model_file; empty (0 states, has_truth false) with plant.model_file and no truth file
  sim::StateSpace gc;
  /// discrete design model G_p(z) at T_s, delay-free (RcPlantDiscrete, or plant.model_file
  /// converted by sim::ResampleZoh with its delay appended as states)
  sim::StateSpace gp;
  sim::StateSpace T;   ///< PidLoopStateSpace(G_p, [pid])
  design::Assumption2Check assumption2;  ///< of T
  bool given = false;      ///< G_p from plant.model_file
  bool has_truth = true;   ///< gc is a truth plant (else the truth runs use the linear G_p)
  sim::ResampleResult conversion;  ///< of the given model (given only)
  int given_states = 0;    ///< states of the given model before its delay was appended
  /// pid.design = "phase_margin": the design (its gains are then those of StageInputs::pid) and
  /// the [pid] gains as written, which fix its shape
  std::optional<design::PidDesign> pid_design;
  design::PidOptions pid_given;
};
/// Builds them: the surrogate, or plant.model_file (sim::ResampleZoh to plant.sample_time_s,
/// AppendDelayStates) and truth.model_file (continuous, or discrete delay-free through D2cZoh);
/// with pid.design = "phase_margin" designs the PID on G_p (DesignRcPid) and replaces in.pid by
/// the designed gains. Throws InputError naming plant.model_file / truth.model_file (unreadable,
/// malformed, no such key, not SISO, not convertible) or `pid` when Assumption 2 fails (PID loop
/// not stable); NumericalError naming pid.target_phase_margin_deg when no gain reaches it.
RcModels MakeRcModels(StageInputs& in);

/// design::DesignPidForPhaseMargin of the [pid] gains on G_p over the margin grid (MarginGridHz).
/// Throws NumericalError (exit 1) naming pid.target_phase_margin_deg when the target is not
/// reachable, InputError naming the [pid] key of a refused option.
design::PidDesign DesignRcPid(const StageInputs& in, const sim::StateSpace& gp);
/// "design" of "pid" (pid.design = "phase_margin"): the rule, the given and designed gains, the
/// active constraint, the margins reached and NLopt's report.
pipeline::Json PidDesignResults(const StageInputs& in, const RcModels& m);
/// The log-spaced grid of [margins] (min_hz .. Nyquist, grid_points). Throws InputError naming
/// margins.min_hz when it is not below the Nyquist.
Eigen::VectorXd MarginGridHz(const StageInputs& in);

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
/// "plant" of a given model: the file, its conversion to T_s (FRF error, delay), order, DC gain.
pipeline::Json GivenPlantResults(const StageInputs& in, const RcModels& m);
/// "margins": gain, phase, delay margins and the peak of |S| of the PID and PID + RC ([rc] at
/// analysis.scan_hz, N = n_analysis) open loops on G_p and, with plant.frf_file, on the measured
/// points below Nyquist (flag measured_disagrees). Throws InputError (margins.min_hz, frf_file).
pipeline::Json MarginsResults(const StageInputs& in, const RcModels& m, int n_analysis);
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
/// "stability": Table 1 (small-gain and exact) from the facts of the design model; rows of the
/// surrogate are fitted where the calibration is (else derived), those of a given model derived.
pipeline::Json StabilityResults(const StageInputs& in, const plants::RcPlantFacts& facts, int n_analysis,
                                bool surrogate);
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
