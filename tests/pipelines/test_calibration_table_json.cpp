// Tests of the one results.json writer of the surrogates' calibration tables
// (spm/pipeline/calibration_table_json.h): kinds and fitted keys, NaN as null, the targets
// object, and the written-versus-calibrated check row.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "spm/pipeline/calibration_table_json.h"

namespace spm::pipeline {
namespace {

plants::CalibrationTable TwoRows() {
  return {{"gain", "static gain", "Sec. 1", 2.0, 2.5, "um/V", "targets.gain"},
          {"stable", "closed loop stable", "Fig. 3", 1.0, std::numeric_limits<double>::quiet_NaN(), "", ""}};
}

TEST(CalibrationTableJson, AFittedRowNamesItsWholeConfigKeyAndAnUnfittedRowIsDerived) {
  const Json j = CalibrationTableJson(TwoRows(), "calibration");
  ASSERT_EQ(j["table"].size(), 2u);
  const Json& fitted = j["table"][0];
  EXPECT_EQ(fitted["id"], "gain");
  EXPECT_EQ(fitted["fact"], "static gain");
  EXPECT_EQ(fitted["source"], "Sec. 1");
  EXPECT_EQ(fitted["unit"], "um/V");
  EXPECT_EQ(fitted["target"], 2.0);
  EXPECT_EQ(fitted["achieved"], 2.5);
  EXPECT_EQ(fitted["calibrated"], true);
  EXPECT_EQ(fitted["kind"], "fitted");
  EXPECT_EQ(fitted["fitted_key"], "calibration.targets.gain");
  const Json& derived = j["table"][1];
  EXPECT_EQ(derived["calibrated"], false);
  EXPECT_EQ(derived["kind"], "derived");
  EXPECT_FALSE(derived.contains("fitted_key"));
}

TEST(CalibrationTableJson, WritesAMissingAchievedValueAsNullAndKeysTheTargetsById) {
  const Json j = CalibrationTableJson(TwoRows(), "");
  EXPECT_TRUE(j["table"][1]["achieved"].is_null());
  EXPECT_EQ(j["table"][0]["fitted_key"], "targets.gain");  // no section: the field is the key
  EXPECT_EQ(j["targets"], Json({{"gain", 2.0}, {"stable", 1.0}}));
}

TEST(WrittenParameterCheck, IsACheckRowWithTheRelativeDifferenceToTheCalibratedValue) {
  const Json row = WrittenParameterCheck("plant.delay_s", 3.0e-4, 4.0e-4);
  EXPECT_EQ(row["parameter"], "plant.delay_s");
  EXPECT_EQ(row["kind"], "check");
  EXPECT_NEAR(row["rel_diff"].get<double>(), 0.25, 1e-15);  // |3 - 4| / 4
  EXPECT_EQ(WrittenParameterCheck("p", 1.0, 1.0)["rel_diff"], 0.0);
  EXPECT_TRUE(std::isfinite(WrittenParameterCheck("p", 1.0, 0.0)["rel_diff"].get<double>()));
}

}  // namespace
}  // namespace spm::pipeline
