// Config loading, --set overrides and option binding (conventions.md "Executables").
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "spm/pipeline/config.h"
#include "spm/pipeline/fields.h"

namespace spm::pipeline {
namespace {

struct ExampleOptions {
  double scan_rate_hz = 250.0;       // > 0
  int horizon = 400;                 // > 0
  bool enabled = true;
  std::string name = "default";
  std::vector<double> tp_ms = {1.0, 2.0};
  std::array<double, 2> band_hz = {10.0, 5000.0};
  std::vector<std::complex<double>> poles;

  template <class V>
  void VisitFields(V&& v) {
    v("scan_rate_hz", scan_rate_hz, "Hz", "scan rate, > 0");
    v("horizon", horizon, "samples", "horizon, > 0");
    v("enabled", enabled);
    v("name", name);
    v("tp_ms", tp_ms, "ms");
    v("band_hz", band_hz, "Hz");
    v("poles", poles);
  }
  void Validate() const {
    Require(scan_rate_hz > 0, "ExampleOptions::scan_rate_hz", scan_rate_hz, "scan_rate_hz > 0");
    Require(horizon > 0, "ExampleOptions::horizon", horizon, "horizon > 0");
  }
};

class ConfigTest : public ::testing::Test {
 protected:
  std::string WriteToml(const std::string& text) {
    const auto dir = std::filesystem::temp_directory_path() / ("spm_config_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const auto path = dir / (std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + ".toml");
    std::ofstream(path) << text;
    return path.string();
  }
};

TEST_F(ConfigTest, BindsEveryFieldKindFromTheFile) {
  const auto path = WriteToml(
      "[trajectory]\nscan_rate_hz = 100\nhorizon = 12\nenabled = false\nname = \"x\"\n"
      "tp_ms = [0.5, 4]\nband_hz = [1, 2]\npoles = [[-1, 2], [-1, -2]]\n");
  auto config = Config::Load(path, {});
  ExampleOptions o;
  config.Bind("trajectory", o);
  config.CheckAllConsumed();
  EXPECT_EQ(o.scan_rate_hz, 100.0);
  EXPECT_EQ(o.horizon, 12);
  EXPECT_FALSE(o.enabled);
  EXPECT_EQ(o.name, "x");
  EXPECT_EQ(o.tp_ms, (std::vector<double>{0.5, 4.0}));
  EXPECT_EQ(o.band_hz[1], 2.0);
  ASSERT_EQ(o.poles.size(), 2u);
  EXPECT_EQ(o.poles[1], std::complex<double>(-1, -2));
}

TEST_F(ConfigTest, OptionsWrittenAsTomlReadBackToTheSameValues) {
  ExampleOptions written;
  written.scan_rate_hz = 0.1 + 0.2;  // not a short decimal: the text must still read back exactly
  written.horizon = 7;
  written.enabled = false;
  written.name = "a \"quoted\" name";
  written.tp_ms = {1.0 / 3.0, 4e-5, 2200.0};
  written.band_hz = {1e-9, 1e9};
  written.poles = {{-1.5, 2.25}, {-1.5, -2.25}};
  const std::string toml = OptionsToToml("trajectory", written);
  auto config = Config::Load(WriteToml(toml), {});
  ExampleOptions read;
  config.Bind("trajectory", read);
  config.CheckAllConsumed();
  EXPECT_EQ(read.scan_rate_hz, written.scan_rate_hz) << toml;
  EXPECT_EQ(read.horizon, written.horizon);
  EXPECT_EQ(read.enabled, written.enabled);
  EXPECT_EQ(read.name, written.name);
  EXPECT_EQ(read.tp_ms, written.tp_ms);
  EXPECT_EQ(read.band_hz, written.band_hz);
  EXPECT_EQ(read.poles, written.poles);
}

TEST_F(ConfigTest, AbsentKeysKeepTheirDefaultsAndAppearInTheResolvedConfig) {
  auto config = Config::Load(WriteToml("[trajectory]\nhorizon = 5\n"), {});
  ExampleOptions o;
  config.Bind("trajectory", o);
  EXPECT_EQ(o.scan_rate_hz, 250.0);
  EXPECT_EQ(config.Resolved()["trajectory"]["scan_rate_hz"], 250.0);
  EXPECT_EQ(config.Resolved()["trajectory"]["horizon"], 5);
}

TEST_F(ConfigTest, SetOverridesAFileValueAndIsNamedInErrors) {
  auto config = Config::Load(WriteToml("[trajectory]\nscan_rate_hz = 100\n"),
                             {"trajectory.scan_rate_hz=200", "trajectory.tp_ms=[1,2,3]",
                              "trajectory.name=plain_string"});
  ExampleOptions o;
  config.Bind("trajectory", o);
  EXPECT_EQ(o.scan_rate_hz, 200.0);
  EXPECT_EQ(o.tp_ms.size(), 3u);
  EXPECT_EQ(o.name, "plain_string");
  EXPECT_EQ(config.Where("trajectory.scan_rate_hz"), "--set trajectory.scan_rate_hz");
}

// Found by the config fuzz target (tests/fuzz/corpus/config/regression-crash-554c0f...): a --set
// string that is not UTF-8 (a shell passes bytes) used to end as an internal error when the
// resolved config was serialized; it is bad input, with a printable value.
TEST_F(ConfigTest, ASetValueThatIsNotUtf8IsBadInput) {
  try {
    (void)Config::Load(WriteToml("[trajectory]\n"), {"trajectory.name=a\x84z"});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.What(), "override is not valid UTF-8");
    EXPECT_EQ(e.Where(), "--set");
    EXPECT_NO_THROW((void)nlohmann::json(e.Value()).dump());
  }
  EXPECT_NO_THROW((void)Config::Load(WriteToml("[trajectory]\n"), {"trajectory.name=\u00b5m"}).Resolved().dump());
}

TEST_F(ConfigTest, AnUnknownSetKeyIsAnError) {
  auto config = Config::Load(WriteToml("[trajectory]\n"), {"trajectory.scan_rat_hz=200"});
  ExampleOptions o;
  config.Bind("trajectory", o);
  try {
    config.CheckAllConsumed();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.What(), "unknown key");
    EXPECT_EQ(e.Where(), "--set trajectory.scan_rat_hz");
    EXPECT_EQ(e.Value(), "200");
  }
}

TEST_F(ConfigTest, AnUnknownFileKeyIsNamedWithItsLine) {
  auto config = Config::Load(WriteToml("[trajectory]\nhorizon = 5\nhorizonn = 6\n"), {});
  ExampleOptions o;
  config.Bind("trajectory", o);
  try {
    config.CheckAllConsumed();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(e.Where().find("line 3, trajectory.horizonn"), std::string::npos) << e.Where();
  }
}

TEST_F(ConfigTest, AValidationFailureNamesTheConfigKeyNotTheStructField) {
  auto config = Config::Load(WriteToml("[clqr]\nhorizon = 0\n"), {});
  ExampleOptions o;
  try {
    config.Bind("clqr", o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.What(), "Violated constraint: horizon > 0");
    EXPECT_NE(e.Where().find("line 2, clqr.horizon"), std::string::npos) << e.Where();
    EXPECT_EQ(e.Value(), "0");
  }
}

TEST_F(ConfigTest, AWrongTypeIsAnErrorWithTheValue) {
  auto config = Config::Load(WriteToml("[t]\nscan_rate_hz = \"fast\"\n"), {});
  ExampleOptions o;
  try {
    config.Bind("t", o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.What(), "wrong type, expected a number");
    EXPECT_EQ(e.Value(), "fast");
  }
}

TEST_F(ConfigTest, NanIsRejected) {
  auto config = Config::Load(WriteToml("[t]\nscan_rate_hz = nan\n"), {});
  ExampleOptions o;
  EXPECT_THROW(config.Bind("t", o), InputError);
}

TEST_F(ConfigTest, MalformedTomlReportsTheLine) {
  const auto path = WriteToml("[t]\nscan_rate_hz = = 3\n");
  try {
    Config::Load(path, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.What().find("malformed TOML"), std::string::npos);
    EXPECT_NE(e.Where().find("line 2"), std::string::npos) << e.Where();
  }
}

TEST_F(ConfigTest, AMissingFileIsAnInputError) {
  EXPECT_THROW(Config::Load("/nonexistent/study.toml", {}), InputError);
}

TEST_F(ConfigTest, AMalformedOverrideIsAnInputError) {
  EXPECT_THROW(Config::Load(WriteToml(""), {"no_equals_sign"}), InputError);
  EXPECT_THROW(Config::Load(WriteToml("[t]\nx = 1\n"), {"t.x.y=2"}), InputError);
}

TEST_F(ConfigTest, FreeformSectionsPassThroughUnbound) {
  auto config = Config::Load(WriteToml("[paper]\ntp_ms = 4.0\nsource = \"Table I\"\n"), {});
  config.AllowFreeform("paper");
  EXPECT_NO_THROW(config.CheckAllConsumed());
  EXPECT_EQ(config.Resolved()["paper"]["source"], "Table I");
}

TEST_F(ConfigTest, OptionsToJsonWritesTheSameFieldListThatLoads) {
  ExampleOptions o;
  const auto j = OptionsToJson(o);
  EXPECT_EQ(j.size(), 7u);
  EXPECT_EQ(j["band_hz"][1], 5000.0);
}

}  // namespace
}  // namespace spm::pipeline
