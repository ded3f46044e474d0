#pragma once
// spm-rc: plug-in repetitive control with phase leads on the AFM piezotube surrogate
// (Aridogan, Shan & Leang, ASME JDSMC 2009). Subcommands: (none) the analysis, tracking and the
// sweep; `calibrate` the NLopt calibration of the surrogate; `merge` joins sweep shards.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rc_specs.h"
#include "spm/ident/frf_estimate.h"
#include "spm/ident/swept_sine_experiment.h"
#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/pid_design.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/plants/picoplus_tube.h"
#include "spm/plants/truth_loop.h"
#include "spm/pipeline/config.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/stage.h"
#include "spm/sim/actuators.h"
#include "spm/sim/cvode_simulator.h"

namespace spm::rc_stage {

/// [experiment], [experiment.sine], [experiment.estimate]: the swept-sine experiment of `spm-rc
/// experiment` on the surrogate G_p(z) (the library's options, as spm-ident's [experiment]).
struct ExperimentInputs {
  ident::ExcitationGrid grid;         ///< [experiment]: freq_min_hz, freq_max_hz, points, even_grid
  sim::SweptSineOptions sine;         ///< [experiment.sine]: amplitude, settling, periods, snr_db, seed
  ident::FrfEstimateOptions estimate; ///< [experiment.estimate]: settle_time_s, num_blocks (>= 2 for frf.csv)
};

/// Every bound section of an spm-rc config (one Bind per section, shared by the subcommands).
struct StageInputs {
  explicit StageInputs(pipeline::Config c) : config(std::move(c)) {}
  pipeline::Config config;
  plants::RcPlantOptions plant;
  GivenPlantSpec given;  ///< [plant] model_file, model_key, frf_file, [plant.resample]
  TruthModelSpec truth_model;  ///< [truth] model_file, model_key
  MarginsSpec margins;
  design::PidOptions pid;  ///< the gains of [pid]; with pid.design = "phase_margin" the designed ones (MakeRcModels)
  design::PidDesignOptions pid_design;  ///< [pid] design, target_phase_margin_deg, ... (the PID design rule)
  design::RcOptions rc;
  design::RcStabilityOptions stability;
  plants::RcPlantTargets targets;
  plants::RcPlantCalibrationOptions calibration;
  /// [calibration.start]: where `spm-rc calibrate` starts (absent: from [plant]); with it, a
  /// calibrate run checks that [plant] is what the calibration returns (results plant_check).
  std::optional<plants::RcPlantOptions> calibration_start;
  std::optional<ExperimentInputs> experiment;  ///< [experiment] when the config has it
  TrackingSpec tracking;
  AnalysisSpec analysis;
  M1SweepSpec m1_sweep;
  Fig9Spec fig9;
  SweepSpec sweep;
  sim::PrandtlIshlinskiiOptions hysteresis;
  sim::LogCreepOptions creep;
  sim::ContinuousSimulatorOptions cvode;
};

/// Loads and binds the config (CheckAllConsumed included); checks T_s agreement.
StageInputs LoadInputs(const pipeline::CommonOptions& options);

/// The truth actuator chain: hysteresis then creep (actuators.h ordering).
std::unique_ptr<sim::Actuator> MakeTruthActuator(const StageInputs& in);

/// One slice of the sweep: shard index (0-based) of count.
struct ShardSpec {
  int index = 0;
  int count = 1;
};
/// Parses "i/n" (0 <= i < n, n >= 1). Throws InputError naming --shard.
ShardSpec ParseShard(const std::string& text);

/// The sweep part of results.json and its CSV, for the points [begin, end) of the grid.
struct SweepOutput {
  pipeline::Json json;
  std::string csv;
};
/// Validates every grid point (exit-2 errors name sweep.<key>) before any simulation.
void ValidateSweep(const StageInputs& in);
/// Runs the grid points of `shard` (contiguous block) and formats rows; `threads` workers.
/// gp: the discrete design model (delay-free).
std::string RunSweepRows(const StageInputs& in, const sim::StateSpace& gp, const ShardSpec& shard, int threads,
                         bool quiet);
/// The sweep object of results from the CSV text of all points (so that merge gives the same).
pipeline::Json SweepSummary(const std::string& csv);
/// Header line of sweep.csv.
std::string SweepCsvHeader();

void RunMain(const pipeline::CommonOptions& options, const std::string& shard_text);
void RunCalibrate(const pipeline::CommonOptions& options);
/// `spm-rc experiment`: the swept-sine experiment ([experiment]) on the surrogate G_p(z) of
/// [plant] (RcPlantDiscrete, the Pade delay inside: input delay 0); writes frf.csv (spm-ident's
/// CSV format, full precision, coherence), truth_model.json (that G_p(z)) and results.json
/// (truth_model, experiment, plant). Throws InputError naming the key: no [experiment] table,
/// experiment.freq_max_hz at or above Nyquist, experiment.estimate.num_blocks < 2,
/// plant.model_file or truth.model_file given (the experiment measures the surrogate).
void RunExperiment(const pipeline::CommonOptions& options);
void RunMerge(const pipeline::CommonOptions& options, const std::vector<std::string>& shard_dirs);

}  // namespace spm::rc_stage
