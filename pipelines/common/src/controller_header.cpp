// controllers.h of a run (controller_export.h, docs/CONTROLLERS.md "C header").
#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

#include "spm/pipeline/controller_export.h"

namespace spm::pipeline {

namespace {

/// A coefficient as a C literal: %.17g (exact in double), cast to spm_real_t by SPM_REAL so that
/// the float variant converts explicitly (no narrowing error in C++ brace initializers).
std::string Literal(double v) {
  if (std::isinf(v)) return v > 0 ? "SPM_REAL(HUGE_VAL)" : "SPM_REAL(-HUGE_VAL)";
  return fmt::format("SPM_REAL({:.17g})", v);
}

/// Emits C declarations for one controller (or the plant) with the prefix <stage>_<name>_.
class HeaderWriter {
 public:
  explicit HeaderWriter(std::string& text) : text_(text) {}

  void Comment(const std::string& line) { text_ += "/* " + line + " */\n"; }

  /// enum { <p>name = value, ... };
  void Ints(const std::string& p, const std::vector<std::pair<std::string, long>>& values) {
    text_ += "enum {";
    for (size_t i = 0; i < values.size(); ++i) {
      text_ += fmt::format("{} {}{} = {}", i ? "," : "", p, values[i].first, values[i].second);
    }
    text_ += " };\n";
  }

  /// static const double <p>name = v; (sample times and the like stay double in both variants)
  void Double(const std::string& p, const std::string& name, double v) {
    text_ += fmt::format("static const double {}{} = {:.17g};\n", p, name, v);
  }

  /// static const spm_real_t <p>name = v;
  void Real(const std::string& p, const std::string& name, double v) {
    text_ += fmt::format("static const spm_real_t {}{} = {};\n", p, name, Literal(v));
  }

  /// static const spm_real_t <p>name[n] = {...}; (one zero entry when empty: C has no empty arrays)
  void Array(const std::string& p, const std::string& name, const std::vector<double>& values) {
    text_ += fmt::format("static const spm_real_t {}{}[{}] = {{", p, name, std::max<size_t>(values.size(), 1));
    if (values.empty()) text_ += "SPM_REAL(0)";
    for (size_t i = 0; i < values.size(); ++i) {
      text_ += (i ? "," : "") + std::string(i % 4 == 0 ? "\n  " : " ") + Literal(values[i]);
    }
    text_ += "};\n";
  }

  /// A row-major matrix as Array.
  void Matrix(const std::string& p, const std::string& name, const Eigen::MatrixXd& M) {
    std::vector<double> values;
    for (Eigen::Index r = 0; r < M.rows(); ++r)
      for (Eigen::Index c = 0; c < M.cols(); ++c) values.push_back(M(r, c));
    Array(p, name, values);
  }

  /// nx, nu, ny, input_delay_samples, ts_s, a, b, c, d of a model.
  void Model(const std::string& p, const sim::StateSpace& m) {
    Ints(p, {{"nx", m.NumStates()}, {"nu", m.NumInputs()}, {"ny", m.NumOutputs()},
             {"input_delay_samples", m.input_delay_samples}});
    Double(p, "ts_s", m.ts_s);
    Matrix(p, "a", m.A);
    Matrix(p, "b", m.B);
    Matrix(p, "c", m.C);
    Matrix(p, "d", m.D);
  }

  /// Name, description, signals and the output limits of a controller.
  void Info(const std::string& p, const std::string& kind, const ControllerInfo& info) {
    text_ += "\n";
    Comment(fmt::format("{} ({}): {}", info.name, kind, info.description));
    std::string inputs;
    for (const auto& s : info.inputs) inputs += (inputs.empty() ? "" : ", ") + s;
    Comment(fmt::format("inputs [{}], output {}; anti-windup: {}", inputs, info.output, info.limits.anti_windup));
    Real(p, "u_min", info.limits.u_min);
    Real(p, "u_max", info.limits.u_max);
    Real(p, "slew_max_per_sample", info.limits.slew_max_per_sample);
  }

 private:
  std::string& text_;
};

void WriteStateSpace(HeaderWriter& w, const std::string& p, const StateSpaceController& c) {
  w.Info(p, "state_space", c.info);
  w.Model(p, c.law);
  const Eigen::VectorXd x0 = c.initial_state.size() ? c.initial_state : Eigen::VectorXd::Zero(c.law.NumStates());
  w.Array(p, "x0", std::vector<double>(x0.data(), x0.data() + x0.size()));
}

void WritePidRc(HeaderWriter& w, const std::string& p, const PidRcController& c) {
  w.Info(p, "pid_rc", c.info);
  w.Ints(p, {{"has_rc", c.has_rc ? 1 : 0}, {"n", c.samples_per_period}, {"m1", c.m1}, {"m2", c.m2}});
  w.Double(p, "ts_s", c.ts_s);
  w.Real(p, "kp", c.kp);
  w.Real(p, "ki_per_s", c.ki_per_s);
  w.Real(p, "kd_s", c.kd_s);
  w.Real(p, "k_rc", c.k_rc);
  w.Real(p, "q_a", c.q_a);
  w.Real(p, "q_b", c.q_b);
}

void WritePreviewInverse(HeaderWriter& w, const std::string& p, const PreviewInverseController& c) {
  w.Info(p, "preview_inverse", c.info);
  w.Ints(p, {{"n_taps", static_cast<long>(c.fir_taps.size())},
             {"preview_samples", static_cast<long>(c.fir_taps.size()) - 1}});
  w.Array(p, "fir_taps", c.fir_taps);
  w.Model(p + "causal_", c.causal);
}

void WriteFeedforward(HeaderWriter& w, const std::string& p, const FeedforwardController& c) {
  w.Info(p, "feedforward", c.info);
  w.Comment("per sample k: r = y_star[k], u_ff = u_ff[k] into the state_space law " + c.law);
  w.Ints(p, {{"len", static_cast<long>(c.y_star.size())}});
  w.Double(p, "ts_s", c.ts_s);
  w.Array(p, "y_star", c.y_star);
  w.Array(p, "u_ff", c.u_ff);
}

}  // namespace

std::string ControllersHeader(const ControllerSet& set) {
  const std::string stage = CIdentifier(set.stage);
  std::string guard = "SPM_" + stage + "_CONTROLLERS_H";
  for (char& ch : guard) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  std::string text;
  text += "/* controllers.h: the controllers of one run, " + set.run + ".\n";
  text += " * Generated by spmtrack; do not edit. Formats and difference equations: docs/CONTROLLERS.md.\n";
  text += " * C99 and C++17. Coefficients in double (printed %.17g, exact); define SPM_CONTROLLERS_FLOAT\n";
  text += " * before the first include for float (spm_real_t). Matrices are row-major. */\n";
  text += "#ifndef " + guard + "\n#define " + guard + "\n\n#include <math.h>\n\n";
  text += "#ifndef SPM_REAL_T_DEFINED\n#define SPM_REAL_T_DEFINED\n#ifdef SPM_CONTROLLERS_FLOAT\n"
          "typedef float spm_real_t;\n#else\ntypedef double spm_real_t;\n#endif\n"
          "#define SPM_REAL(x) ((spm_real_t)(x))\n#endif\n";
  HeaderWriter w(text);
  if (set.plant) {
    text += "\n";
    w.Comment("plant: the model the design used (input u, output y; input delay in samples)");
    w.Model(stage + "_plant_", *set.plant);
  }
  const auto prefix = [&](const ControllerInfo& info) { return stage + "_" + CIdentifier(info.name) + "_"; };
  for (const auto& c : set.state_space) WriteStateSpace(w, prefix(c.info), c);
  for (const auto& c : set.pid_rc) WritePidRc(w, prefix(c.info), c);
  for (const auto& c : set.preview_inverse) WritePreviewInverse(w, prefix(c.info), c);
  for (const auto& c : set.feedforward) WriteFeedforward(w, prefix(c.info), c);
  text += "\n#endif /* " + guard + " */\n";
  return text;
}

}  // namespace spm::pipeline
