#pragma once
// Pieces of `spm-preview analyze` shared by the continuous path (analyze_command.cpp) and the
// discrete path (discrete_analyze.cpp): the bound options, the signals trajectories.csv takes from
// each axis, and small formatting helpers.
#include <cstdio>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "analyze_specs.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/design/inversion/optimal_inverse.h"
#include "spm/design/inversion/preview.h"
#include "spm/design/inversion/raster_reference.h"
#include "spm/design/inversion/root_locus.h"
#include "spm/sim/resample.h"

namespace spm::preview_stage {

// s is in rad/ms: f (Hz) = 1000 w / (2 pi).
inline constexpr double kHzPerRadPerMs = 1000.0 / (2.0 * std::numbers::pi);

/// "4", "0.26", "0.24": the T_p label of a case (method preview_<label>ms).
inline std::string CaseLabel(double tp_ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", tp_ms);
  return buf;
}

/// The values of an Eigen vector as a CSV column.
inline std::vector<double> ToStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

/// The config sections of `spm-preview analyze`: the libraries' options and the stage's specs.
struct AnalyzeOptions {
  design::WeightOptions weights;
  design::TrajectoryOptions trajectory;
  design::PreviewOptions preview;
  PreviewCasesSpec cases;
  design::RootLocusOptions locus;
  design::OptimalInverseOptions inverse;
  SplitCheckSpec split;
  std::optional<WeightClaimsSpec> claims;  // only with a [weight_claims] section
  sim::ResampleOptions resample;           // [resample], read when an axis is discrete
  PreviewExportSpec exported;              // [export], read when an axis is discrete
};

/// What trajectories.csv takes from one axis (either path): y_d, the outputs of the optimal
/// inverse, of the DC-gain input and of each [preview] case (same order as cases_ms), one period.
struct AxisSignals {
  std::string axis;
  design::SampledSignal y_d;
  Eigen::VectorXd y_opt;
  Eigen::VectorXd y_dc;
  std::vector<Eigen::VectorXd> y_cases;
};

/// One axis's signals of inputs_<axis>.csv (Figs. 5, 7), either path, over one period of y_d.
struct AxisInputs {
  const design::SampledSignal& y_d;
  const Eigen::VectorXd& u_opt;
  const Eigen::VectorXd& y_opt;
  const std::vector<design::PreviewCase>& cases;  ///< same order as cases_ms
  const design::DcGainInverse& dc;
};

/// inputs_<axis>.csv (Figs. 5, 7): u_opt, the case inputs, y_d, y_opt and its error, the case
/// outputs and the DC-gain input and output over one period of y_d.
pipeline::CsvTable InputsCsv(const AxisInputs& run, const std::vector<double>& cases_ms);

/// Fig. 4: root_locus_<axis>.csv (the finite branch points: rho, branch, re_<unit>, im_<unit>)
/// and results.root_locus.<axis> (grid sizes and the Lemma 4 checks, points as expected_<unit>,
/// matched_<unit>). unit: "rad_per_ms" (s-plane) or "z" (z-plane).
pipeline::Json RootLocusResults(const design::RootLocus& locus, const std::string& axis, pipeline::OutputDir& out,
                                const std::string& unit);

/// results.preview.<axis>.cases: the Fig. 7 cases by label ("4ms", "0.26ms", ...).
pipeline::Json CasesJson(const std::vector<design::PreviewCase>& cases, const std::vector<double>& cases_ms);

}  // namespace spm::preview_stage
