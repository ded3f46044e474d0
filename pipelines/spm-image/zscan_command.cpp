#include "zscan_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <opencv2/core/eigen.hpp>

#include "height_png.h"
#include "spm/design/repetitive/pid.h"
#include "spm/pipeline/controller_export.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"
#include "spm/sim/afm_image.h"
#include "spm/sim/afm_zscan.h"
#include "spm/sim/enum_names.h"

namespace spm::image_stage {

namespace {

using pipeline::Json;

// The name of the designed feedback controller (method feedback).
constexpr const char* kFeedback = "feedback";
// A controller's sample time must equal the model's to this relative tolerance (JSON keeps 17
// digits; 1e-12 also accepts 4e-5 against 1 / 25000).
constexpr double kSampleTimeRelTol = 1e-12;
// Raw pixels are signed 16-bit converter counts.
constexpr long kCountMin = -32768, kCountMax = 32767;

/// The raw image: `rows` lines of `cols` comma-separated integers in [-32768, 32767].
Eigen::MatrixXd ReadRawImage(const std::string& path, int rows, int cols) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read image file", path, "no such file or unreadable");
  Eigen::MatrixXd m(rows, cols);
  std::string line;
  int l = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (l >= rows) throw InputError("image has more lines than image_rows", fmt::format("{} line {}", path, l + 1), ErrorValue(rows));
    const char* p = line.data();
    const char* end = p + line.size();
    int j = 0;
    while (true) {
      const char* comma = std::find(p, end, ',');
      long v = 0;
      const auto [ptr, ec] = std::from_chars(p, comma, v);
      if (ec != std::errc() || ptr != comma || v < kCountMin || v > kCountMax) {
        throw InputError("pixel is not a 16-bit integer count", fmt::format("{} line {} value {}", path, l + 1, j + 1),
                         std::string(p, comma));
      }
      if (j >= cols) throw InputError("image line has more values than image_cols", fmt::format("{} line {}", path, l + 1), ErrorValue(cols));
      m(l, j++) = static_cast<double>(v);
      if (comma == end) break;
      p = comma + 1;
    }
    if (j != cols) {
      throw InputError("image line has fewer values than image_cols", fmt::format("{} line {}", path, l + 1),
                       fmt::format("{} of {}", j, cols));
    }
    ++l;
  }
  if (l != rows) throw InputError("image has fewer lines than image_rows", path, fmt::format("{} of {}", l, rows));
  return m;
}

/// The plant: a discrete SISO model; errors name the config key and the file.
sim::StateSpace ReadPlant(const pipeline::Config& config, const ZScanStageOptions& o, std::string& path) {
  const std::string key_where = config.Where("zscan.model_file");
  path = config.ResolvePath(o.model_file).string();
  sim::StateSpace g;
  try {
    g = pipeline::ReadModelFile(path, o.model_key);
  } catch (const InputError& e) {
    throw e.WithWhere(key_where + " (" + e.Where() + ")");
  }
  const std::string where = key_where + " (" + path + (o.model_key.empty() ? "" : ": " + o.model_key) + ")";
  Require(g.NumInputs() == 1 && g.NumOutputs() == 1, where,
          fmt::format("{} inputs, {} outputs", g.NumInputs(), g.NumOutputs()), "SISO model");
  Require(g.IsDiscrete(), where, g.ts_s, "discrete model (ts_s > 0)");
  return g;
}

/// The feedback law u = K [r; y] and what it is.
struct FeedbackLaw {
  sim::StateSpace law;
  Json info = Json::object();
  std::optional<pipeline::PidRcController> designed;  ///< exported when designed here
  std::optional<design::PidOptions> pid;              ///< the law as a PID (method feedback+rc needs one)
};

void RequireSampleTime(double ts_s, const sim::StateSpace& plant, const std::string& where) {
  Require(std::abs(ts_s - plant.ts_s) <= kSampleTimeRelTol * plant.ts_s, where, ts_s,
          fmt::format("the model's sample time {} s", plant.ts_s));
}

/// A controller file: pid_rc without RC (u = PID(r - y)) or state_space with inputs [r; y].
FeedbackLaw LawFromFile(const pipeline::Config& config, const ZScanStageOptions& o, const sim::StateSpace& plant) {
  const std::string path = config.ResolvePath(o.controller_file).string();
  const std::string key = config.Where("zscan.controller_file");
  pipeline::LoadedController c;
  try {
    c = pipeline::ReadControllerFile(path);
  } catch (const InputError& e) {
    throw e.WithWhere(key + " (" + e.Where() + ")");
  }
  FeedbackLaw f;
  f.info = Json{{"source", "file"}, {"controller_file", path}, {"kind", std::string(NameOf(c.kind))}};
  if (c.kind == pipeline::ControllerKind::kPidRc) {
    Require(c.content["rc"].is_null(), key + " (" + path + ": rc)", c.content["rc"].dump(),
            "a PID without RC for method feedback");
    design::PidOptions pid;
    pid.kp = c.content["kp"].get<double>();
    pid.ki_per_s = c.content["ki_per_s"].get<double>();
    pid.kd_s = c.content["kd_s"].get<double>();
    pid.sample_time_s = c.content["ts_s"].get<double>();
    RequireSampleTime(pid.sample_time_s, plant, key + " (" + path + ": ts_s)");
    f.law = sim::ErrorFeedbackLaw(design::PidToStateSpace(pid));
    f.pid = pid;
    f.info.update(Json{{"kp", pid.kp}, {"ki_per_s", pid.ki_per_s}, {"kd_s", pid.kd_s}});
    return f;
  }
  if (c.kind == pipeline::ControllerKind::kStateSpace) {
    f.law = pipeline::ModelFromJson(c.content, key + " (" + path + ")");
    Require(f.law.NumInputs() == 2 && f.law.NumOutputs() == 1, key + " (" + path + ": b, c)",
            fmt::format("{} inputs, {} outputs", f.law.NumInputs(), f.law.NumOutputs()), "inputs [r; y], output u");
    RequireSampleTime(f.law.ts_s, plant, key + " (" + path + ": ts_s)");
    return f;
  }
  throw InputError("controller kind not usable by method feedback (pid_rc or state_space)", key + " (" + path + ": kind)",
                   std::string(NameOf(c.kind)));
}

/// The integral controller of the gain-margin rule, as a law and as the exported pid_rc.
FeedbackLaw DesignedLaw(const ZScanStageOptions& o, const sim::StateSpace& plant) {
  const design::IntegralGainDesign d = design::DesignIntegralGain(plant, o.feedback);
  design::PidOptions pid;
  pid.kp = 0.0;
  pid.kd_s = 0.0;
  pid.ki_per_s = d.ki_per_s;
  pid.sample_time_s = plant.ts_s;
  FeedbackLaw f;
  f.law = sim::ErrorFeedbackLaw(design::PidToStateSpace(pid));
  f.pid = pid;
  auto opt = [](const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); };
  f.info = Json{{"source", "designed"}, {"rule", "K_i = K_max 10^(-gain_margin_db/20), K_max the closed-loop stability limit"},
                {"kp", 0.0}, {"ki_per_s", d.ki_per_s}, {"kd_s", 0.0}, {"ki_max_per_s", d.ki_max_per_s},
                {"gain_margin_db", d.gain_margin_db}, {"closed_loop_spectral_radius", d.spectral_radius},
                {"frf_gain_margin_db", opt(d.frf_gain_margin_db)}, {"frf_phase_crossover_hz", opt(d.frf_phase_crossover_hz)},
                {"iterations", d.iterations}};
  pipeline::PidRcController c;
  c.info.name = kFeedback;
  c.info.description = "integral controller u = K_i T_s z/(z - 1) e of the z loop, K_i by a gain margin of " +
                       fmt::format("{:g} dB on the model (spm-image zscan)", o.feedback.gain_margin_db);
  c.info.inputs = {"e_v"};
  c.info.output = "u_v";
  c.kp = 0.0;
  c.ki_per_s = d.ki_per_s;
  c.kd_s = 0.0;
  c.ts_s = plant.ts_s;
  f.designed = c;
  return f;
}

cv::Mat ToMat(const Eigen::MatrixXd& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

/// "1hz", "2.5hz": a line rate in file names.
std::string RateName(double f) { return fmt::format("{:g}hz", f); }

/// What the runs collect: per method, e_rms and e_max at each line rate (in the order tried).
struct ZScanRuns {
  Json runs = Json::array();
  Json table = Json::array();
  std::vector<std::pair<std::string, std::vector<std::pair<double, double>>>> errors;
};

/// What every method's scan needs.
struct ZScanSetup {
  sim::StateSpace plant;
  FeedbackLaw fb;
  sim::StateSpace loop;     ///< r -> y, the feedback loop
  sim::Topography topo;
  ZScanStageOptions stage;
};

/// A method's name in file names and CSV columns ("feedback+rc" -> "feedback_rc").
std::string FileName(ZScanMethod m) {
  std::string s(NameOf(m));
  std::replace(s.begin(), s.end(), '+', '_');
  return s;
}

/// The scan of one method at N samples per line.
sim::ZScanResult ScanByMethod(ZScanMethod method, const ZScanSetup& s, int n, Json& extra) {
  const sim::Topography& t = s.topo;
  if (method == ZScanMethod::kFeedbackRc) {
    return design::SimulateRcZScan(s.plant, *s.fb.pid, s.stage.rc, t.height_pct, t.missing, n);
  }
  if (method == ZScanMethod::kFeedbackPreview) {
    design::ZScanPreviewInverse info;
    const sim::ZScanFeedforward ff = design::PreviewFromPreviousLine(s.plant, s.stage.preview, t.height_pct, n, &info);
    extra = Json{{"preview_samples", s.stage.preview.preview_samples}, {"rho", s.stage.preview.rho},
                 {"inverse_unstable_poles", info.unstable_poles}, {"split_sylvester_residual", info.split_residual}};
    return sim::SimulateZScanWithFeedforward(sim::TrackingLoopWithFeedforward(s.plant, s.fb.law), t.height_pct,
                                             t.missing, n, ff);
  }
  return sim::SimulateZScan(s.loop, t.height_pct, t.missing, n);
}

/// One method at one line rate: the scan, its PNGs, its rows.
void RunOneRate(ZScanMethod method, double rate_hz, const ZScanSetup& s, pipeline::OutputDir& out, ZScanRuns& runs) {
  const int n = sim::LinePeriodSamples(rate_hz, s.plant.ts_s);  // checked before any work
  Json extra = Json::object();
  const sim::ZScanResult r = ScanByMethod(method, s, n, extra);
  const std::string name(NameOf(method));
  auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  Json run{{"label", fmt::format("{}, {:g} Hz", name, rate_hz)}, {"method", name}, {"line_rate_hz", rate_hz}, {"samples_per_line", n},
           {"stable", r.stable}, {"closed_loop_spectral_radius", r.spectral_radius},
           {"e_rms_pct", num(r.e_rms)}, {"e_max_pct", num(r.e_max)},
           {"e_rms_nm", num(r.e_rms / 100.0 * s.topo.peak_to_valley_nm)}};
  if (r.stable) {
    const sim::ImageDistortion d = sim::CompareImages(ToMat(s.topo.height_pct), ToMat(r.recorded.trace));
    const std::string base = fmt::format("zscan_{}_{}", FileName(method), RateName(rate_hz));
    const double w = s.stage.topography.scan_size_um;
    out.AddFile(base + "_trace.png", HeightPng(ToMat(r.recorded.trace), 0, w, 0, w, s.stage.png_scale));
    out.AddFile(base + "_error.png", HeightPng(ToMat(r.error.trace), 0, w, 0, w, s.stage.png_scale));
    run.update(Json{{"trace_rms_pct", d.rms_nm}, {"trace_ssim", d.ssim},
                    {"trace_png", base + "_trace.png"}, {"error_png", base + "_error.png"}});
  }
  if (!extra.empty()) run["method_details"] = extra;
  runs.runs.push_back(run);
  runs.table.push_back(Json{{"method", name}, {"line_rate_hz", rate_hz}, {"e_rms_pct", run["e_rms_pct"]},
                            {"e_max_pct", run["e_max_pct"]}, {"stable", r.stable}});
  if (runs.errors.empty() || runs.errors.back().first != name) runs.errors.push_back({name, {}});
  runs.errors.back().second.push_back({r.e_rms, r.e_max});
}

/// zscan_error_vs_line_rate.csv: line_rate_hz, then e_rms_pct_<m>, e_max_pct_<m> per method.
pipeline::CsvTable ErrorCsv(const ZScanRuns& runs, const std::vector<double>& rates) {
  pipeline::CsvTable csv{{"line_rate_hz"}, {rates}};
  for (const auto& [name, errors] : runs.errors) {
    const std::string col = FileName(*ParseEnum<ZScanMethod>(name));
    csv.header.push_back("e_rms_pct_" + col);
    csv.header.push_back("e_max_pct_" + col);
    csv.columns.push_back({});
    csv.columns.push_back({});
    for (const auto& [rms, max] : errors) {
      csv.columns[csv.columns.size() - 2].push_back(rms);
      csv.columns.back().push_back(max);
    }
  }
  return csv;
}

/// comparison: the table, the budget and, per method, the fastest rate within it (stable and
/// e_rms_pct <= budget); null where none is; the largest rate tried, flagged, where all are.
Json ComparisonJson(const ZScanRuns& runs, const ZScanBudgetOptions& budget) {
  Json c = Json::object();
  c["table"] = runs.table;
  c["error_budget_pct"] = budget.error_budget_pct;
  c["error_budget_reason"] = budget.error_budget_reason;
  c["budget_metric"] = "e_rms_pct (stable loops only)";
  c["max_line_rate_hz"] = Json::object();
  c["max_line_rate_flags"] = Json::object();
  for (const auto& [name, errors] : runs.errors) {
    std::optional<double> best;
    bool all = true;
    for (const auto& row : runs.table) {
      if (row["method"] != name) continue;
      const bool ok = row["stable"].get<bool>() && row["e_rms_pct"].get<double>() <= budget.error_budget_pct;
      all = all && ok;
      if (ok && (!best || row["line_rate_hz"].get<double>() > *best)) best = row["line_rate_hz"].get<double>();
    }
    c["max_line_rate_hz"][name] = best ? Json(*best) : Json(nullptr);
    c["max_line_rate_flags"][name] = all ? "within budget at every rate tried: the largest rate tried, the limit lies beyond it"
                                         : (best ? "fastest rate within budget" : "no rate within budget");
  }
  c["error_vs_line_rate_csv"] = "zscan_error_vs_line_rate.csv";
  return c;
}

/// results.zscan.image: the file, the preparation and the line-to-line change.
Json ImageJson(const std::string& path, const ZScanStageOptions& o, const sim::Topography& t) {
  const sim::LineChange lc = sim::LineToLineChange(t.height_pct, t.missing);
  return Json{{"file", path}, {"rows", t.height_pct.rows()}, {"cols", t.height_pct.cols()},
              {"crop", o.crop}, {"missing_pixels", t.missing_pixels},
              {"missing_rule", "saturated pixels (== saturated_count) left out of the plane fit, the percentiles "
                               "and the errors; filled for the simulation from the nearest valid pixel on their line"},
              {"levelling", "least-squares plane over the valid pixels (not line by line: see afm_topography.h)"},
              {"plane_offset_counts", t.plane.offset_counts}, {"plane_slope_col_counts", t.plane.slope_col_counts},
              {"plane_slope_row_counts", t.plane.slope_row_counts},
              {"plane_residual_rms_counts", t.plane.residual_rms_counts}, {"plane_condition", t.plane.condition},
              {"valley_counts", t.valley_counts}, {"peak_counts", t.peak_counts},
              {"low_percentile_pct", o.topography.low_percentile}, {"high_percentile_pct", o.topography.high_percentile},
              {"height_nm_per_count", o.topography.height_nm_per_count}, {"peak_to_valley_nm", t.peak_to_valley_nm},
              {"scan_size_um", o.topography.scan_size_um}, {"pixel_um", t.pixel_um},
              {"line_to_line_change_rms_pct", lc.rms}, {"line_to_line_change_mean_abs_pct", lc.mean_abs},
              {"line_to_line_pairs", lc.pairs}, {"png", "zscan_measured.png"}, {"missing_png", "zscan_missing.png"}};
}

sim::Topography PrepareImage(const Eigen::MatrixXd& raw, const ZScanStageOptions& o, const pipeline::Config& config,
                             const std::string& path) {
  const Eigen::MatrixXd crop = o.crop.empty() ? raw : Eigen::MatrixXd(raw.block(o.crop[0], o.crop[1], o.crop[2], o.crop[3]));
  try {
    return sim::PrepareTopography(crop, o.topography);
  } catch (const InputError& e) {
    throw e.WithWhere(path + ", " + e.Where() + " (" + config.Where("zscan.crop") + ")");
  }
}

/// Bad input before any work: every line period a whole number of samples; feedback+rc needs a
/// PID law and its leads within each period (m1 + m2 < N) and Q below Nyquist; feedback+preview
/// a preview no shorter than the model's input delay.
void CheckMethodsAndRates(const std::vector<ZScanMethod>& methods, const ZScanRatesOptions& rates,
                          const ZScanSetup& s, const pipeline::Config& config) {
  const bool rc = std::find(methods.begin(), methods.end(), ZScanMethod::kFeedbackRc) != methods.end();
  Require(!rc || s.fb.pid.has_value(), config.Where("zscan.controller_file"), s.stage.controller_file,
          "a pid_rc controller (method feedback+rc adds RC to a PID)");
  const bool preview = std::find(methods.begin(), methods.end(), ZScanMethod::kFeedbackPreview) != methods.end();
  Require(!preview || s.stage.preview.preview_samples >= s.plant.input_delay_samples,
          config.Where("zscan.preview.preview_samples"), s.stage.preview.preview_samples,
          fmt::format("preview_samples >= the model's input delay ({} samples)", s.plant.input_delay_samples));
  for (size_t k = 0; k < rates.line_rate_hz.size(); ++k) {
    try {
      const int n = sim::LinePeriodSamples(rates.line_rate_hz[k], s.plant.ts_s);
      if (rc) s.stage.rc.ValidateFor(n, s.plant.ts_s);
    } catch (const InputError& e) {
      throw InputError(e.What(), config.Where(fmt::format("scan.line_rate_hz[{}]", k)), e.Value());
    }
  }
}

}  // namespace

void RunZScan(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  config.AllowFreeform("paper");
  config.AllowFreeform("study");
  ZScanStageOptions stage;
  ZScanRatesOptions rates;
  ZScanBudgetOptions budget;
  config.Bind("zscan", stage);
  config.Bind("scan", rates);
  config.Bind("comparison", budget);
  config.CheckAllConsumed();

  std::string model_path;
  ZScanSetup setup;
  setup.stage = stage;
  setup.plant = ReadPlant(config, stage, model_path);
  if (stage.negate_plant) {  // -G: the output map negated, the delay kept
    setup.plant.C = -setup.plant.C;
    setup.plant.D = -setup.plant.D;
  }
  const sim::StateSpace& plant = setup.plant;
  const std::string image_path = config.ResolvePath(stage.image).string();
  setup.topo = PrepareImage(ReadRawImage(image_path, stage.image_rows, stage.image_cols), stage, config, image_path);
  setup.fb = stage.controller_file.empty() ? DesignedLaw(stage, plant) : LawFromFile(config, stage, plant);
  setup.loop = sim::TrackingLoop(plant, setup.fb.law);
  std::vector<ZScanMethod> methods;
  for (const auto& m : rates.methods) methods.push_back(*ParseEnum<ZScanMethod>(m));
  CheckMethodsAndRates(methods, rates, setup, config);

  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-image", config.Resolved());
  const double w = stage.topography.scan_size_um;
  const sim::Topography& topo = setup.topo;
  out.AddFile("zscan_measured.png", HeightPng(ToMat(topo.height_pct), 0, w, 0, w, stage.png_scale));
  out.AddFile("zscan_missing.png", HeightPng(ToMat(topo.missing.cast<double>()), 0, w, 0, w, stage.png_scale));
  ZScanRuns runs;
  pipeline::Progress progress("spm-image", "z scan line rates",
                              static_cast<long>(rates.line_rate_hz.size() * methods.size()), options.quiet);
  long done = 0;
  for (const ZScanMethod m : methods) {
    for (const double rate_hz : rates.line_rate_hz) {
      RunOneRate(m, rate_hz, setup, out, runs);
      progress.Update(++done);
    }
  }
  progress.Finish();
  out.AddCsv("zscan_error_vs_line_rate.csv", ErrorCsv(runs, rates.line_rate_hz));
  const FeedbackLaw& fb = setup.fb;
  Json z = Json::object();
  z["image"] = ImageJson(image_path, stage, topo);
  z["model"] = Json{{"file", model_path}, {"key", stage.model_key}, {"ts_s", plant.ts_s},
                    {"input_delay_samples", plant.input_delay_samples}, {"states", plant.NumStates()},
                    {"negated", stage.negate_plant}};
  z["feedback"] = fb.info;
  z["runs"] = runs.runs;
  results["zscan"] = z;
  results["comparison"] = ComparisonJson(runs, budget);
  if (fb.designed) {
    pipeline::ControllerSet set;
    set.stage = "image";
    set.run = pipeline::RunComment("spm-image zscan", options.config_path);
    set.plant = plant;
    set.pid_rc.push_back(*fb.designed);
    results["controllers"] = pipeline::WriteControllers(set, out);
  }
  out.Commit(results);
}

}  // namespace spm::image_stage
