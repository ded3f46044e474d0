// The controller export library (controller_export.h, docs/CONTROLLERS.md) on hand-made
// controllers of every kind: files through OutputDir (in the manifest), the "controllers" array,
// the files read back exactly by ReadControllerFile, bad controller files refused, and the
// header compiled as C99 with a program that checks its numbers bit for bit.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "run_command.h"
#include "spm/pipeline/controller_export.h"
#include "spm/sim/errors.h"

namespace spm::pipeline {
namespace {

namespace fs = std::filesystem;

/// One controller of each kind, with numbers chosen so that %.17g matters (0.1 is not a binary
/// fraction) and a preview inverse of three taps over a one-state causal part.
ControllerSet HandMadeSet() {
  ControllerSet set;
  set.stage = "demo";
  set.run = "hand-made set of test_controller_export";
  sim::StateSpace law;
  law.A = (Eigen::MatrixXd(2, 2) << 0.1, 0.2, 0.0, 0.3).finished();
  law.B = (Eigen::MatrixXd(2, 2) << 1.0, -1.0, 0.0, 0.5).finished();
  law.C = (Eigen::MatrixXd(1, 2) << -0.7, 1e-300).finished();
  law.D = (Eigen::MatrixXd(1, 2) << 2.0, 0.0).finished();
  law.ts_s = 1e-4;
  ControllerInfo info{"law", "a 2-state law", {"r_um", "y_um"}, "u_v", {}};
  info.limits.u_min = -10.0;
  info.limits.u_max = 10.0;
  set.state_space.push_back({info, law, {}});
  PidRcController pid;
  pid.info = {"pid_RC+leads 5.5Hz", "", {"r_v", "y_v"}, "u_v", {}};
  pid.kp = 1.0;
  pid.ki_per_s = 1450.0;
  pid.kd_s = 0.0002;
  pid.ts_s = 1e-4;
  pid.has_rc = true;
  pid.samples_per_period = 400;
  pid.m1 = 6;
  pid.m2 = 7;
  pid.k_rc = 0.4;
  pid.q_a = 0.14509;
  pid.q_b = -0.85491;
  set.pid_rc.push_back(pid);
  PreviewInverseController preview;
  preview.info = {"inverse", "hand-made FIR + state space", {"r_um"}, "u_v", {}};
  preview.fir_taps = {0.5, 0.25, 0.1};
  preview.causal.A = Eigen::MatrixXd::Constant(1, 1, 0.9);
  preview.causal.B = Eigen::MatrixXd::Constant(1, 1, 1.0);
  preview.causal.C = Eigen::MatrixXd::Constant(1, 1, 0.1);
  preview.causal.D = Eigen::MatrixXd::Zero(1, 1);
  preview.causal.ts_s = 1e-4;
  set.preview_inverse.push_back(preview);
  FeedforwardController ff;
  ff.info = {"move_1", "", {}, "y_star_um, u_ff_v", {}};
  ff.ts_s = 1e-4;
  ff.law = "law";
  ff.y_star = {0.0, 0.1, 0.2};
  ff.u_ff = {0.3, 0.1, -0.1};
  set.feedforward.push_back(ff);
  return set;
}

TEST(ControllerExport, CIdentifiersAreLowerCaseWithOtherCharactersReplaced) {
  EXPECT_EQ(CIdentifier("RC+leads 5.5Hz"), "rc_leads_5_5hz");
  EXPECT_EQ(CIdentifier("5hz"), "_5hz");
  EXPECT_EQ(CIdentifier(""), "_");
}

TEST(ControllerExport, EveryControllerFileIsInTheManifestAndReadsBackWithItsKindAndExactNumbers) {
  const fs::path dir = test::FreshTempDir("controller_export");
  ControllerSet set = HandMadeSet();
  set.pid_rc[0].info.name = "pid_rc_leads";
  nlohmann::ordered_json results = {{"stage", "demo"}};
  {
    OutputDir out((dir / "out").string());
    results["controllers"] = WriteControllers(set, out);
    out.Commit(results);
  }
  std::ifstream in(dir / "out" / "results.json");
  const nlohmann::json written = nlohmann::json::parse(in);
  ASSERT_EQ(written["controllers"].size(), 4u);
  std::set<std::string> manifest;
  for (const auto& f : written["files"]) manifest.insert(f["name"].get<std::string>());
  EXPECT_TRUE(manifest.count("controllers.h"));
  const std::vector<std::string> kinds = {"state_space", "pid_rc", "preview_inverse", "feedforward"};
  for (size_t i = 0; i < kinds.size(); ++i) {
    const auto& entry = written["controllers"][i];
    EXPECT_EQ(entry["kind"], kinds[i]);
    ASSERT_TRUE(manifest.count(entry["file"].get<std::string>())) << entry.dump();
    const LoadedController c = ReadControllerFile((dir / "out" / entry["file"].get<std::string>()).string());
    EXPECT_EQ(NameOf(c.kind), kinds[i]);
  }
  const LoadedController law = ReadControllerFile((dir / "out" / "law.json").string());
  EXPECT_EQ(law.content["a"][0][0].get<double>(), 0.1);
  EXPECT_EQ(law.content["c"][0][1].get<double>(), 1e-300);
  EXPECT_EQ(law.content["saturation"]["u_max"].get<double>(), 10.0);
  EXPECT_TRUE(law.content["saturation"]["slew_max_per_sample"].is_null());
  const LoadedController inv = ReadControllerFile((dir / "out" / "inverse.json").string());
  EXPECT_EQ(inv.content["preview_samples"], 2);
  EXPECT_EQ(inv.content["fir_taps"][2].get<double>(), 0.1);
  const LoadedController ff = ReadControllerFile((dir / "out" / "move_1.csv").string());
  EXPECT_EQ(ff.content["u_ff"][1].get<double>(), 0.1);
  fs::remove_all(dir);
}

TEST(ControllerExport, TheHeaderCompilesAsC99AndCxx17AndHoldsTheNumbersBitForBit) {
  const fs::path dir = test::FreshTempDir("controller_header");
  std::ofstream(dir / "controllers.h") << ControllersHeader(HandMadeSet());
  // The preview inverse applied by hand: u(0) = 0.5 r(0) + 0.25 r(1) + 0.1 r(2) + C z(0), z(0) = 0.
  std::ofstream(dir / "check.c") << "#include \"controllers.h\"\n"
                                    "int main(void) {\n"
                                    "  const double r[3] = {1.0, 2.0, 4.0};\n"
                                    "  double u = 0.0; int i;\n"
                                    "  for (i = 0; i < demo_inverse_n_taps; ++i) u += demo_inverse_fir_taps[i] * r[i];\n"
                                    "  if (u != 0.5 + 0.5 + 0.4) return 1;\n"
                                    "  if (demo_law_a[0] != 0.1 || demo_law_c[1] != 1e-300 || demo_law_nx != 2) return 2;\n"
                                    "  if (demo_pid_rc_leads_5_5hz_q_b != -0.85491 || demo_pid_rc_leads_5_5hz_n != 400) return 3;\n"
                                    "  if (demo_move_1_u_ff[2] != -0.1 || demo_move_1_len != 3) return 4;\n"
                                    "  if (demo_inverse_causal_a[0] != 0.9 || demo_law_ts_s != 1e-4) return 5;\n"
                                    "  if (!(demo_law_slew_max_per_sample > 1e308) || demo_law_u_min != -10.0) return 6;\n"
                                    "  return 0;\n}\n";
  bool compiled = false;
  for (const auto& [compiler, flags] : std::vector<std::pair<std::string, std::string>>{
           {"cc", "-std=c99"}, {"c++", "-x c++ -std=c++17"}, {"cc", "-std=c99 -DSPM_CONTROLLERS_FLOAT"}}) {
    if (test::RunCommand("command -v " + compiler, dir).exit_code != 0) continue;
    const auto build = test::RunCommand(compiler + " " + flags + " -Wall -Werror -pedantic " + (dir / "check.c").string() +
                                            " -o " + (dir / "check").string(), dir);
    ASSERT_EQ(build.exit_code, 0) << flags << "\n" << build.err;
    const bool is_float = flags.find("FLOAT") != std::string::npos;
    if (!is_float) {
      EXPECT_EQ(test::RunCommand((dir / "check").string(), dir).exit_code, 0) << flags;
    }
    compiled = true;
  }
  if (!compiled) GTEST_SKIP() << "no C compiler (cc, c++) on PATH";
  fs::remove_all(dir);
}

TEST(ControllerExport, AControllerFileOfAnUnknownKindIsBadInputNamingTheKind) {
  const fs::path dir = test::FreshTempDir("controller_kind");
  std::ofstream(dir / "c.json") << R"({"kind": "fuzzy_logic", "a": [[1.0]]})";
  try {
    ReadControllerFile((dir / "c.json").string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.What().rfind("unknown controller kind", 0), 0u) << e.what();
    EXPECT_NE(e.Where().find("kind"), std::string::npos);
    EXPECT_EQ(e.Value(), "fuzzy_logic");
  }
  std::ofstream(dir / "m.json") << R"({"a": [[1.0]]})";
  EXPECT_THROW(ReadControllerFile((dir / "m.json").string()), InputError);
  std::ofstream(dir / "f.csv") << "k,y,u\n0,1,2\n";
  EXPECT_THROW(ReadControllerFile((dir / "f.csv").string()), InputError);
  std::ofstream(dir / "p.json") << R"({"kind": "pid_rc", "ts_s": 1e-4, "kp": 1, "ki_per_s": 0, "kd_s": 0,
                                       "rc": {"samples_per_period": 10, "m1": 6, "m2": 4, "k_rc": 0.4, "q_a": 1, "q_b": 0}})";
  EXPECT_THROW(ReadControllerFile((dir / "p.json").string()), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace spm::pipeline
