// The command-line, results and exit-code interface of ../shared/conventions.md, checked on the
// smoke study (spm-preview model on studies/stm_model/model.toml).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>

#include "run_command.h"

namespace spm::test {
namespace {

const std::string kStudyToml = std::string(SPM_SOURCE_DIR) + "/studies/stm_model/model.toml";
// The one-line error form of conventions.md: "spm-<stage>: error: <what>, <where>, <value>".
const std::regex kErrorLine(R"(^spm-[a-z]+: error: [^,]+, .+, .*$)");

class StageConventions : public ::testing::Test {
 protected:
  void SetUp() override { scratch_ = FreshTempDir(::testing::UnitTest::GetInstance()->current_test_info()->name()); }
  CommandResult Run(const std::string& args) {
    return RunCommand(StageBinary("spm-preview") + " " + args, scratch_);
  }
  std::filesystem::path scratch_;
};

TEST_F(StageConventions, HelpExitsZeroOnEveryCommand) {
  const auto top = Run("--help");
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("model"), std::string::npos) << top.out;  // lists the subcommands
  const auto sub = Run("model --help");
  EXPECT_EQ(sub.exit_code, 0);
  for (const char* option : {"--config", "--set", "--out", "--quiet", "--threads"}) {
    EXPECT_NE(sub.out.find(option), std::string::npos) << option;
  }
}

TEST_F(StageConventions, ASmokeRunWritesResultsWithStageConfigVersionFirst) {
  const auto out = scratch_ / "out";
  const auto r = Run("model --config " + kStudyToml + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto j = nlohmann::ordered_json::parse(ReadText(out / "results.json"));
  auto it = j.begin();
  EXPECT_EQ(it.key(), "stage");
  EXPECT_EQ((++it).key(), "config");
  EXPECT_EQ((++it).key(), "version");
  EXPECT_EQ(j["model"]["x"]["poles_rad_per_ms"].size(), 6u);
  EXPECT_EQ(j["model"]["x"]["zeros_rad_per_ms"].size(), 4u);
  EXPECT_EQ(j["config"]["bode"]["points"], 2000);
  const std::string csv = ReadText(out / "bode_x.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "omega_rad_per_ms,freq_hz,mag_db,phase_deg");
}

TEST_F(StageConventions, SetOverridesAKeyAndTheResolvedConfigShowsIt) {
  const auto out = scratch_ / "out";
  const auto r = Run("model --config " + kStudyToml + " --set bode.points=11 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(ReadText(out / "results.json"));
  EXPECT_EQ(j["config"]["bode"]["points"], 11);
  const std::string csv = ReadText(out / "bode_x.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 12);  // header + 11 rows
}

TEST_F(StageConventions, AnUnknownKeyExitsTwoWithOneLineAndWritesNothing) {
  const auto out = scratch_ / "out";
  const auto r = Run("model --config " + kStudyToml + " --set bode.pointz=10 --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_EQ(r.ErrLines()[0], "spm-preview: error: unknown key, --set bode.pointz, 10");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(StageConventions, AnOutOfRangeValueExitsTwoNamingTheKey) {
  const auto out = scratch_ / "out";
  const auto r = Run("model --config " + kStudyToml + " --set bode.points=1 --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_TRUE(std::regex_match(r.ErrLines()[0], kErrorLine)) << r.err;
  EXPECT_NE(r.err.find("--set bode.points"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(StageConventions, AMalformedTomlExitsTwoWithItsLine) {
  const auto toml = scratch_ / "bad.toml";
  std::ofstream(toml) << "[bode]\npoints = = 3\n";
  const auto r = Run("model --config " + toml.string() + " --out " + (scratch_ / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find("line 2"), std::string::npos) << r.err;
}

TEST_F(StageConventions, AMissingConfigFileExitsTwo) {
  const auto r = Run("model --config /nonexistent.toml --out " + (scratch_ / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.ErrLines().size(), 1u) << r.err;
}

TEST_F(StageConventions, AnUnknownOptionIsAUsageErrorWithExitTwo) {
  const auto r = Run("model --bogus");
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_TRUE(std::regex_match(r.ErrLines()[0], kErrorLine)) << r.err;
}

TEST_F(StageConventions, AFailedRunLeavesThePreviousResultsIntact) {
  const auto out = scratch_ / "out";
  ASSERT_EQ(Run("model --config " + kStudyToml + " --out " + out.string()).exit_code, 0);
  const std::string before = ReadText(out / "results.json");
  const auto r = Run("model --config " + kStudyToml + " --set bode.w_min=-1 --out " + out.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(ReadText(out / "results.json"), before);
  for (const auto& e : std::filesystem::directory_iterator(out)) {
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
  }
}

TEST_F(StageConventions, RerunsGiveIdenticalResults) {
  const auto a = scratch_ / "a";
  const auto b = scratch_ / "b";
  ASSERT_EQ(Run("model --config " + kStudyToml + " --out " + a.string() + " --threads 1").exit_code, 0);
  ASSERT_EQ(Run("model --config " + kStudyToml + " --out " + b.string() + " --threads 1").exit_code, 0);
  EXPECT_EQ(ReadText(a / "results.json"), ReadText(b / "results.json"));
  EXPECT_EQ(ReadText(a / "bode_y.csv"), ReadText(b / "bode_y.csv"));
}

}  // namespace
}  // namespace spm::test
