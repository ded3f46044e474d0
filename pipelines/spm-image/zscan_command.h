#pragma once
// spm-image zscan: the z piezo of an AFM following a measured height image line by line (issue
// 15 part 7): the image prepared (sim::PrepareTopography), the z loop of a discrete plant model
// (a model file of spm-ident) and a feedback controller (an exported controller file, or an
// integral controller designed by a gain-margin rule, design::DesignIntegralGain), simulated
// over a list of line rates (sim::SimulateZScan); the error in % of the levelled peak-to-valley
// and the fastest line rate within an error budget.
#include <array>
#include <string>
#include <vector>

#include "spm/design/feedback/integral_gain.h"
#include "spm/design/feedback/zscan_methods.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/pipeline/stage.h"
#include "spm/sim/afm_topography.h"
#include "spm/sim/enum_names.h"
#include "spm/sim/errors.h"

namespace spm::image_stage {

/// The methods of the z scan (the keys of comparison.max_line_rate_hz).
enum class ZScanMethod { kFeedback, kFeedbackPreview, kFeedbackRc };
constexpr std::array<EnumName<ZScanMethod>, 3> EnumNames(ZScanMethod) {
  return {{{ZScanMethod::kFeedback, "feedback"},
           {ZScanMethod::kFeedbackPreview, "feedback+preview"},
           {ZScanMethod::kFeedbackRc, "feedback+rc"}}};
}

/// The [zscan] section (nested: [zscan.topography] = sim::TopographyOptions, [zscan.feedback] =
/// design::IntegralGainOptions). Paths are relative to the TOML file's folder.
///
/// Outputs in --out DIR: results.json with zscan (image, model, feedback, runs) and comparison
/// (table [{method, line_rate_hz, e_rms_pct, e_max_pct, stable}], error_budget_pct and its reason,
/// max_line_rate_hz, max_line_rate_flags), controllers (the designed integral controller, kind
/// pid_rc, when no controller file is given) with controllers.h; zscan_measured.png (the prepared
/// image), zscan_<method>_<rate>hz_trace.png and _error.png per run, zscan_missing.png (the
/// filled pixels), zscan_error_vs_line_rate.csv (line_rate_hz, e_rms_pct_<m>, e_max_pct_<m>).
/// <method> in file and column names has '+' spelled '_' (feedback_rc). Per run in zscan.runs:
/// label ("feedback+rc, 50 Hz"), method, line_rate_hz, samples_per_line, stable,
/// closed_loop_spectral_radius (feedback+rc: ExactStability of the whole RC loop), e_rms_pct,
/// e_max_pct, e_rms_nm, trace_rms_pct, trace_ssim, the PNGs, and for feedback+preview
/// method_details (preview_samples, rho, inverse_unstable_poles, split_sylvester_residual).
/// zscan.model.negated says whether the loop ran on -G (negate_plant).
struct ZScanStageOptions {
  /// Raw image: CSV without header, image_rows lines of image_cols integers (signed 16-bit counts).
  std::string image = "../../data/real/afm_grating_256.csv";
  /// Expected shape of the raw image; [2, 4096] each.
  int image_rows = 256;
  int image_cols = 256;
  /// Sub-image scanned: [first_row, first_col, rows, cols]; empty = the whole image. Rows and cols >= 11.
  std::vector<int> crop = {};
  /// Plant: a model object, or a results.json and model_key (spm-ident's model_g1 carries the delay).
  std::string model_file = "../../results/afm_z_frf/results.json";
  std::string model_key = "model_g1";
  /// Feedback controller file (kind pid_rc without RC, or state_space with inputs [r; y]); empty =
  /// design an integral controller by [zscan.feedback].
  std::string controller_file = "";
  /// Integer magnification of the PNGs (nearest neighbour), [1, 16].
  int png_scale = 2;
  /// true: the loop runs on -G (a model whose DC gain is negative, i.e. whose phase starts at
  /// 180 deg: the controller's output is applied with inverted sign, as the amplifier would).
  bool negate_plant = false;
  sim::TopographyOptions topography;
  design::IntegralGainOptions feedback;
  /// Method feedback+rc: the RC of rc_loop.h on the PID feedback, N = samples per line.
  design::RcOptions rc;
  /// Method feedback+preview: the preview inverse of the plant model.
  design::ZScanPreviewOptions preview;

  void Validate() const {
    Require(!image.empty(), "ZScanStageOptions::image", image, "a file path");
    Require(image_rows >= 2 && image_rows <= 4096, "ZScanStageOptions::image_rows", image_rows, "2 <= image_rows <= 4096");
    Require(image_cols >= 2 && image_cols <= 4096, "ZScanStageOptions::image_cols", image_cols, "2 <= image_cols <= 4096");
    Require(crop.empty() || crop.size() == 4, "ZScanStageOptions::crop", crop.size(), "empty or 4 numbers");
    Require(crop.empty() || (crop[0] >= 0 && crop[1] >= 0 && crop[2] >= 11 && crop[3] >= 11 &&
                             crop[0] + crop[2] <= image_rows && crop[1] + crop[3] <= image_cols),
            "ZScanStageOptions::crop", crop.empty() ? 0 : crop[2], "crop inside the image, at least 11 x 11");
    Require(!model_file.empty(), "ZScanStageOptions::model_file", model_file, "a file path");
    Require(png_scale >= 1 && png_scale <= 16, "ZScanStageOptions::png_scale", png_scale, "1 <= png_scale <= 16");
  }

  template <class V>
  void VisitFields(V&& v) {
    v("image", image, "", "raw height image CSV (no header, integer counts), relative to the TOML folder");
    v("image_rows", image_rows, "", "expected lines of the raw image, [2, 4096]");
    v("image_cols", image_cols, "", "expected pixels per line of the raw image, [2, 4096]");
    v("crop", crop, "", "[first_row, first_col, rows, cols] scanned; empty = whole image");
    v("model_file", model_file, "", "plant model file (model object or results.json), relative to the TOML folder");
    v("model_key", model_key, "", "key of the model in a results.json (empty: the file is a model object)");
    v("controller_file", controller_file, "", "feedback controller file (pid_rc or state_space); empty = designed");
    v("png_scale", png_scale, "", "integer magnification of the PNGs, [1, 16]");
    v("negate_plant", negate_plant, "", "true: the loop runs on -G (a model with negative DC gain)");
    v("topography", topography, "", "image preparation");
    v("feedback", feedback, "", "integral gain rule when no controller file is given");
    v("rc", rc, "", "repetitive control of method feedback+rc (N = samples per line)");
    v("preview", preview, "", "preview inverse of method feedback+preview");
  }
};

/// The [scan] section: the line rates simulated.
struct ZScanRatesOptions {
  /// Line rates (trace + retrace per line period), Hz; each > 0, distinct, 1 / (f T_s) a whole
  /// number of samples of the model (else bad input, not rounded).
  std::vector<double> line_rate_hz = {1.0, 5.0, 25.0};
  /// Methods simulated, each at every line rate: "feedback", "feedback+preview", "feedback+rc".
  std::vector<std::string> methods = {"feedback"};

  void Validate() const {
    Require(!methods.empty(), "ZScanRatesOptions::methods", 0, "at least one method");
    for (size_t k = 0; k < methods.size(); ++k) {
      Require(ParseEnum<ZScanMethod>(methods[k]).has_value(), "ZScanRatesOptions::methods", methods[k],
              "one of " + EnumNameList<ZScanMethod>());
      for (size_t i = 0; i < k; ++i) Require(methods[i] != methods[k], "ZScanRatesOptions::methods", methods[k], "distinct");
    }
    Require(!line_rate_hz.empty(), "ZScanRatesOptions::line_rate_hz", 0, "at least one line rate");
    for (size_t k = 0; k < line_rate_hz.size(); ++k) {
      Require(line_rate_hz[k] > 0.0, "ZScanRatesOptions::line_rate_hz", line_rate_hz[k], "line rates > 0");
      for (size_t i = 0; i < k; ++i) {
        Require(line_rate_hz[i] != line_rate_hz[k], "ZScanRatesOptions::line_rate_hz", line_rate_hz[k], "distinct");
      }
    }
  }

  template <class V>
  void VisitFields(V&& v) {
    v("line_rate_hz", line_rate_hz, "Hz", "line rates; each period a whole number of model samples");
    v("methods", methods, "", "methods simulated: feedback, feedback+preview, feedback+rc");
  }
};

/// The [comparison] section.
struct ZScanBudgetOptions {
  /// Largest e_rms_pct a method may have at a line rate to count as holding it, % of the
  /// levelled peak-to-valley; > 0.
  double error_budget_pct = 5.0;
  /// Why this budget (echoed in results).
  std::string error_budget_reason = "";

  void Validate() const {
    Require(error_budget_pct > 0.0, "ZScanBudgetOptions::error_budget_pct", error_budget_pct, "error_budget_pct > 0");
  }

  template <class V>
  void VisitFields(V&& v) {
    v("error_budget_pct", error_budget_pct, "%", "largest e_rms_pct within budget, > 0");
    v("error_budget_reason", error_budget_reason, "", "why this budget (echoed)");
  }
};

/// Reads the config, the image, the model and the controller, simulates every line rate and
/// writes results.json and the files listed above.
void RunZScan(const pipeline::CommonOptions& options);

}  // namespace spm::image_stage
