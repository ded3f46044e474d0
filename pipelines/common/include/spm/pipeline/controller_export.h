#pragma once
// Controllers exported ready to run (issue 15, part 6; the formats are docs/CONTROLLERS.md):
// typed structs per kind, their files in a run folder (through OutputDir, so listed in the
// manifest), the results.json "controllers" array ({name, kind, file}, files relative to --out),
// one C header controllers.h per run, and the reader that validates a controller file.
#include <array>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "spm/pipeline/output.h"
#include "spm/sim/enum_names.h"
#include "spm/sim/state_space.h"

namespace spm::pipeline {

/// The four kinds of docs/CONTROLLERS.md.
enum class ControllerKind { kStateSpace, kPidRc, kPreviewInverse, kFeedforward };
/// The spelling of each kind in controller files and results.json.
constexpr std::array<EnumName<ControllerKind>, 4> EnumNames(ControllerKind) {
  return {{{ControllerKind::kStateSpace, "state_space"},
           {ControllerKind::kPidRc, "pid_rc"},
           {ControllerKind::kPreviewInverse, "preview_inverse"},
           {ControllerKind::kFeedforward, "feedforward"}}};
}

/// Output limits an implementation applies after the law, and what the law does about them.
struct ControllerLimits {
  double u_min = -std::numeric_limits<double>::infinity();  ///< saturation, output unit (-inf: none)
  double u_max = std::numeric_limits<double>::infinity();   ///< saturation, output unit (+inf: none)
  double slew_max_per_sample = std::numeric_limits<double>::infinity();  ///< |u(k) - u(k-1)|, output unit
  std::string anti_windup = "none";  ///< what the law does when the limits act (docs/CONTROLLERS.md)
};

/// What every kind carries besides its numbers.
struct ControllerInfo {
  std::string name;          ///< [a-z0-9_]+, unique in a run; file <name>.json / .csv
  std::string description;   ///< one sentence: what it is, the paper's equation
  std::vector<std::string> inputs;  ///< signal names with unit suffixes, e.g. {"r_um", "y_um"}
  std::string output;        ///< e.g. "u_v"
  ControllerLimits limits;
};

/// kind state_space: the model object of the conventions from `inputs` to `output`, started
/// from initial_state (empty: zero).
struct StateSpaceController {
  ControllerInfo info;
  sim::StateSpace law;
  Eigen::VectorXd initial_state;
};

/// kind pid_rc: the PID of Aridogan et al. eq. (14) (T_s made explicit, pid.h) with the plug-in
/// RC of Fig. 2(a) (rc_loop.h): leads m1, m2, gain k_rc, Q(z) = q_a / (z + q_b), period N samples.
/// has_rc false: the PID alone (the RC fields are then written as null).
struct PidRcController {
  ControllerInfo info;
  double kp = 0.0, ki_per_s = 0.0, kd_s = 0.0, ts_s = 0.0;
  bool has_rc = false;
  int samples_per_period = 0, m1 = 0, m2 = 0;
  double k_rc = 0.0, q_a = 0.0, q_b = 0.0;
};

/// kind preview_inverse: u(k) = sum_{i=0}^{n_p} taps[i] r(k + i) (the anticausal part, preview
/// length n_p = taps.size() - 1 samples) plus the causal part's output driven by r(k).
struct PreviewInverseController {
  ControllerInfo info;
  std::vector<double> fir_taps;
  sim::StateSpace causal;  ///< discrete, SISO, at the model's sample time
};

/// kind feedforward: one constrained-LQR move, per sample k the reference y_star(k) and the
/// feedforward u_ff(k) fed to a state_space law with inputs [r; y; u_ff] (`law`).
struct FeedforwardController {
  ControllerInfo info;
  double ts_s = 0.0;
  std::string law;  ///< name of the state_space controller that takes (y_star, u_ff)
  std::vector<double> y_star, u_ff;
};

/// The controllers of one stage run, and the plant they were designed on.
struct ControllerSet {
  std::string stage;  ///< identifier prefix of controllers.h, e.g. "lqr" for spm-lqr
  std::string run;    ///< the comment naming the run: stage, config, version (RunComment)
  std::optional<sim::StateSpace> plant;  ///< written as <stage>_plant_* (the design model)
  std::vector<StateSpaceController> state_space;
  std::vector<PidRcController> pid_rc;
  std::vector<PreviewInverseController> preview_inverse;
  std::vector<FeedforwardController> feedforward;
};

/// The header's file name in a run folder.
inline constexpr const char* kControllersHeaderName = "controllers.h";

/// "spm-lqr run, config studies/afm_clqr/lqr.toml, spmtrack 0.1.0 (git <rev>)".
std::string RunComment(const std::string& command, const std::string& config_path);

/// `text` as a C identifier: lower case, every character outside [a-z0-9_] replaced by '_', a
/// leading digit prefixed with '_'; "" becomes "_".
std::string CIdentifier(const std::string& text);

/// The file text of each kind (docs/CONTROLLERS.md): JSON objects with "kind" first, the
/// feedforward CSV "k,y_star,u_ff" at full precision (%.17g).
std::string ControllerFileText(const StateSpaceController& c);
std::string ControllerFileText(const PidRcController& c);
std::string ControllerFileText(const PreviewInverseController& c);
std::string ControllerFileText(const FeedforwardController& c);

/// controllers.h of a set: C99 and C++17, double by default, float with SPM_CONTROLLERS_FLOAT
/// defined before including it (the type spm_real_t); identifiers <stage>_<controller>_<field>
/// (CIdentifier), matrices row-major, sizes as enum constants, coefficients printed %.17g.
std::string ControllersHeader(const ControllerSet& set);

/// Queues every controller file and controllers.h (kControllersHeaderName) into `out` and
/// returns the results.json "controllers" array [{name, kind, file}] (files relative to --out;
/// the header is in the manifest, not in the array: it is no controller). Throws InputError for
/// a duplicate name or one outside [a-z0-9_]+ (an internal error of the stage).
nlohmann::ordered_json WriteControllers(const ControllerSet& set, OutputDir& out);

/// A controller file read back: its kind and content (JSON object; feedforward: columns).
struct LoadedController {
  ControllerKind kind = ControllerKind::kStateSpace;
  nlohmann::json content;  ///< the JSON object, or {"k": [...], "y_star": [...], "u_ff": [...]}
};

/// Reads and validates a controller file: a .csv is a feedforward table (header exactly
/// k,y_star,u_ff, k = 0, 1, ..., finite values); otherwise a JSON object whose "kind" is one of
/// the four (anything else: InputError "unknown controller kind", "<path>: kind", the value),
/// with the fields of its kind (a state_space law a valid model object; pid_rc gains finite and
/// T_s > 0, leads m1 + m2 < N when it has an RC; preview_inverse taps and a discrete causal part).
/// Throws InputError naming the file and field.
LoadedController ReadControllerFile(const std::string& path);

}  // namespace spm::pipeline
