// The options contract (HACKING "Options structs", issue 14), checked on every struct with a
// VisitFields list (grep -rn "void VisitFields" libsim libident libdesign libplants pipelines):
// its defaults validate (a default that cannot, a paper value without one, is a field whose
// comment says "required"), every key is listed once, and a TOML table written by the project's
// own writer (OptionsToToml) binds back through the study config (Config::Bind, nested options
// from their sub-tables) to the same values, the same resolved JSON (results.json "config") and
// the same TOML text. An enum field given a word outside its name table is bad input at its key.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "spm/design/feedback/integral_gain.h"
#include "spm/design/inversion/optimal_inverse.h"
#include "spm/design/inversion/preview.h"
#include "spm/design/inversion/raster_reference.h"
#include "spm/design/inversion/root_locus.h"
#include "spm/design/lq/braker_pao_recipe.h"
#include "spm/design/lq/clqr.h"
#include "spm/design/lq/inverse_lqr.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/riccati.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/design/repetitive/pid.h"
#include "spm/design/repetitive/pid_design.h"
#include "spm/design/repetitive/rc_analysis.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/design/repetitive/rc_sweep.h"
#include "spm/ident/delay.h"
#include "spm/ident/era.h"
#include "spm/ident/frf.h"
#include "spm/ident/frf_estimate.h"
#include "spm/ident/frf_mat.h"
#include "spm/ident/refine.h"
#include "spm/ident/swept_sine_experiment.h"
#include "spm/ident/validate.h"
#include "spm/pipeline/config.h"
#include "spm/pipeline/fields.h"
#include "spm/pipeline/loop_margins_json.h"
#include "spm/pipeline/model_spec.h"
#include "spm/sim/resample.h"
#include "spm/plants/npxy100a_stage.h"
#include "spm/plants/picoplus_tube.h"
#include "spm/sim/actuators.h"
#include "spm/sim/afm_image.h"
#include "spm/sim/afm_topography.h"
#include "spm/sim/cvode_simulator.h"
#include "spm/sim/lattice_analysis.h"
#include "spm/sim/step_metrics.h"
#include "spm/sim/stm_image.h"
#include "spm/sim/swept_sine.h"
#include "spm-ident/ident_specs.h"
#include "spm-image/afm_command.h"
#include "spm-image/zscan_command.h"
#include "spm-image/image_command.h"
#include "spm-lqr/lqr_specs.h"
#include "spm-preview/analyze_specs.h"
#include "spm-preview/axis_models.h"
#include "spm-rc/rc_specs.h"
#include "spm-report/spec.h"

namespace spm::pipeline {
namespace {

namespace fs = std::filesystem;

// The section the round trip writes and binds (dotted, as the study sections of spm-lqr are).
const std::string kSection = "stage.options";

// The fields of T without its Validate(): the round trip binds values that need not be valid
// (the perturbed ones below); the validation of defaults is tested on T itself.
template <class T>
struct Unvalidated {
  T options;
  template <class V>
  void VisitFields(V&& v) {
    options.VisitFields(v);
  }
};

// A value of each top-level field different from the default (nested options keep theirs, so
// that their Validate(), which Bind always runs, passes): numbers + 0.5 (NaN, a required value
// without default, becomes 1.5: TOML has no valid NaN), integers + 1, booleans flipped, strings
// and lists one element longer, enums the last name of their table.
void Perturb(const FieldRef& f) {
  switch (f.kind) {
    case FieldKind::kDouble: {
      double& x = *static_cast<double*>(f.ptr);
      x = std::isnan(x) ? 1.5 : x + 0.5;
      break;
    }
    case FieldKind::kInt: *static_cast<int*>(f.ptr) += 1; break;
    case FieldKind::kBool: *static_cast<bool*>(f.ptr) = !*static_cast<bool*>(f.ptr); break;
    case FieldKind::kString: *static_cast<std::string*>(f.ptr) += "_x"; break;
    case FieldKind::kDoubleList: static_cast<std::vector<double>*>(f.ptr)->push_back(0.25); break;
    case FieldKind::kIntList: static_cast<std::vector<int>*>(f.ptr)->push_back(3); break;
    case FieldKind::kStringList: static_cast<std::vector<std::string>*>(f.ptr)->push_back("x"); break;
    case FieldKind::kComplexList:
      static_cast<std::vector<std::complex<double>>*>(f.ptr)->emplace_back(-1.0, 0.5);
      break;
    case FieldKind::kDoublePair: {
      auto& p = *static_cast<std::array<double, 2>*>(f.ptr);
      p = {p[0] + 0.5, p[1] + 0.75};
      break;
    }
    case FieldKind::kEnum: {
      const auto names = f.enum_access->names();
      ASSERT_TRUE(f.enum_access->set(f.ptr, names.back())) << f.name;
      break;
    }
    case FieldKind::kOptions: break;
  }
}

void CollectNames(const std::vector<FieldRef>& fields, const std::string& prefix,
                  std::vector<std::string>& names) {
  for (const auto& f : fields) {
    names.push_back(prefix + f.name);
    if (f.kind == FieldKind::kOptions) CollectNames(f.children, prefix + f.name + ".", names);
  }
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "spm_options_contract";
  fs::create_directories(dir);
  const fs::path path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

template <class T>
class OptionsContract : public ::testing::Test {};

using OptionsTypes = ::testing::Types<
    // libsim
    sim::SweptSineOptions, sim::StepMetricsOptions, sim::HopgSurfaceOptions, sim::ImageOptions,
    sim::SaturationOptions, sim::SlewRateLimitOptions, sim::BoucWenOptions, sim::PrandtlIshlinskiiOptions,
    sim::LogCreepOptions, sim::GratingOptions, sim::AfmScanOptions, sim::ContinuousSimulatorOptions,
    sim::AtomDetectionOptions, sim::LatticePairOptions, sim::PngOptions, sim::ResampleOptions,
    // libident
    ident::EraOptions, ident::FitOptions, ident::RefineOptions, ident::DelayOptions, ident::FrfReadOptions,
    ident::FrfEstimateOptions, ident::MatFields, ident::ExcitationGrid,
    // libdesign
    design::PoleRecipeOptions, design::ClqrOptions, design::TrackingSimOptions, design::InverseLqrOptions,
    design::ObserverOptions, design::RiccatiOptions, design::TrajectoryOptions, design::WeightOptions,
    design::OptimalInverseOptions, design::RootLocusOptions, design::PreviewOptions, design::RcOptions,
    design::RcSweepOptions, design::PidOptions, design::RcStabilityOptions,
    // libplants
    plants::StageSurrogateParams, plants::SurrogateCalibrationOptions, plants::RcPlantOptions,
    plants::RcPlantTargets, plants::RcPlantCalibrationOptions,
    // pipelines
    ZpkSpec, FrequencyGridSpec, lqr_stage::ActuatorSpec, lqr_stage::IdentSpec, lqr_stage::ClqrSpec,
    lqr_stage::SweepSpec, lqr_stage::OfflineFitSpec, lqr_stage::EstimatorCheckSpec, lqr_stage::TruthSpec,
    ident_stage::FrfSourceSpec,
    ident_stage::ExperimentSpec, ident_stage::FitSpec, ident_stage::RefineSwitch, preview_stage::PreviewCasesSpec,
    preview_stage::SplitCheckSpec, preview_stage::WeightClaimsSpec, preview_stage::PreviewExportSpec, pipeline::ModelFileSpec,
    rc_stage::TrackingSpec, rc_stage::AnalysisSpec, rc_stage::M1SweepSpec, rc_stage::Fig9Spec, rc_stage::SweepSpec,
    rc_stage::GivenPlantSpec, rc_stage::TruthModelSpec, image_stage::AfmImageStageOptions,
    image_stage::ImageStageOptions, report::ColumnSpec, report::TrendSpec, report::TableSpec, report::SeriesSpec,
    report::PanelSpec, report::FigureSpec, report::SettingsSpec, report::ReportSpec, sim::TopographyOptions,
    design::IntegralGainOptions, image_stage::ZScanStageOptions, image_stage::ZScanRatesOptions,
    image_stage::ZScanBudgetOptions, pipeline::LoopMarginsOptions, design::PidDesignOptions,
    design::ZScanPreviewOptions>;

class TypeNames {
 public:
  template <class T>
  static std::string GetName(int i) {
    T options;
    const auto fields = CollectFields(options);
    return std::to_string(i) + "_" + (fields.empty() ? std::string("none") : fields.front().name);
  }
};

TYPED_TEST_SUITE(OptionsContract, OptionsTypes, TypeNames);

TYPED_TEST(OptionsContract, DefaultsValidateUnlessAFieldIsRequired) {
  TypeParam options;
  if constexpr (requires { options.Validate(); }) {
    std::set<std::string> required;
    for (const auto& f : CollectFields(options)) {
      if (f.comment.find("required") != std::string::npos) required.insert(f.name);
    }
    if (required.empty()) {
      EXPECT_NO_THROW(options.Validate());
    } else {
      // The default is refused, and by a required field (a paper value without a default): the
      // where ends in its name ("Type::field", or spm-report's "path.field").
      try {
        options.Validate();
        ADD_FAILURE() << "defaults with required fields validated";
      } catch (const InputError& e) {
        const std::string& where = e.Where();
        const auto pos = where.find_last_of(":.");
        ASSERT_NE(pos, std::string::npos) << e.what();
        EXPECT_TRUE(required.count(where.substr(pos + 1))) << e.what();
      }
    }
  } else {
    GTEST_SKIP() << "no Validate()";
  }
}

TYPED_TEST(OptionsContract, EveryKeyIsListedOnceWithAComment) {
  TypeParam options;
  const auto fields = CollectFields(options);
  ASSERT_FALSE(fields.empty());
  std::vector<std::string> names;
  CollectNames(fields, "", names);
  std::set<std::string> seen;
  for (const auto& n : names) {
    EXPECT_FALSE(n.empty());
    EXPECT_TRUE(seen.insert(n).second) << "listed twice: " << n;
  }
  for (const auto& f : fields) EXPECT_FALSE(f.comment.empty()) << f.name;
}

TYPED_TEST(OptionsContract, TomlToJsonToTomlGivesTheSameValues) {
  for (const bool perturbed : {false, true}) {
    SCOPED_TRACE(perturbed ? "perturbed values" : "defaults");
    Unvalidated<TypeParam> written;
    for (auto& f : CollectFields(written)) {
      if (perturbed) {
        Perturb(f);
      } else if (f.kind == FieldKind::kDouble && std::isnan(*static_cast<double*>(f.ptr))) {
        *static_cast<double*>(f.ptr) = 1.5;  // a required value without default: TOML has no valid NaN
      }
    }
    const std::string toml = OptionsToToml(kSection, written);
    const std::string file = WriteFile("options.toml", toml);
    Config config = Config::Load(file, {});
    Unvalidated<TypeParam> read;
    config.Bind(kSection, read);
    EXPECT_NO_THROW(config.CheckAllConsumed()) << toml;
    // The resolved config (results.json) holds the written values, and writes the same TOML.
    EXPECT_EQ(config.Resolved()["stage"]["options"], OptionsToJson(written)) << toml;
    EXPECT_EQ(OptionsToJson(read), OptionsToJson(written)) << toml;
    EXPECT_EQ(OptionsToToml(kSection, read), toml);
  }
}

TYPED_TEST(OptionsContract, AnEnumFieldRefusesAWordOutsideItsNameTable) {
  TypeParam options;
  bool any = false;
  for (const auto& f : CollectFields(options)) {
    if (f.kind != FieldKind::kEnum) continue;
    any = true;
    const std::string key = kSection + "." + f.name;
    Config config = Config::Empty({key + "=no_such_word"});
    Unvalidated<TypeParam> read;
    try {
      config.Bind(kSection, read);
      ADD_FAILURE() << key << " accepted no_such_word";
    } catch (const InputError& e) {
      EXPECT_EQ(e.Where(), "--set " + key);
      EXPECT_EQ(e.Value(), "no_such_word");
      EXPECT_EQ(e.What().rfind("unknown value, expected ", 0), 0u) << e.what();
      for (const auto name : f.enum_access->names()) {
        EXPECT_NE(e.What().find(std::string(name)), std::string::npos) << name << " not listed: " << e.what();
      }
    }
  }
  if (!any) GTEST_SKIP() << "no enum field";
}

// The spellings of one enum, written out here (not taken from its table): what the study TOML
// files and results.json have always said, and the message listing them.
TEST(OptionsContractEnums, TheClqrFormulationKeepsItsTomlSpellingAndListsItInTheMessage) {
  for (const auto& [word, value] : std::vector<std::pair<std::string, design::ClqrFormulation>>{
           {"sparse", design::ClqrFormulation::kSparse},
           {"dense", design::ClqrFormulation::kDense},
           {"riccati", design::ClqrFormulation::kRiccati}}) {
    Config config = Config::Empty({"clqr.formulation=" + word});
    design::ClqrOptions options;
    config.Bind("clqr", options);
    EXPECT_EQ(options.formulation, value) << word;
    EXPECT_EQ(config.Resolved()["clqr"]["formulation"], word);
  }
  Config config = Config::Empty({"clqr.formulation=qp"});
  design::ClqrOptions options;
  try {
    config.Bind("clqr", options);
    ADD_FAILURE() << "qp accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "unknown value, expected sparse, dense or riccati, --set clqr.formulation, qp");
  }
}

// Nested options: ObserverOptions::riccati is the sub-table [observer.riccati], written as one,
// and its violated constraint names the key observer.riccati.<field>.
TEST(OptionsContractNested, TheObserverRiccatiOptionsAreTheSubTableObserverRiccati) {
  const std::string file = WriteFile("observer.toml", "[observer]\nq_scale = 2.0\n[observer.riccati]\nsda_tol = 1e-13\n");
  Config config = Config::Load(file, {});
  design::ObserverOptions options;
  config.Bind("observer", options);
  config.CheckAllConsumed();
  EXPECT_EQ(options.q_scale, 2.0);
  EXPECT_EQ(options.riccati.sda_tol, 1e-13);
  EXPECT_EQ(config.Resolved()["observer"]["riccati"]["sda_tol"], 1e-13);
  EXPECT_EQ(config.Resolved()["observer"]["riccati"]["check_pbh"], true);  // the default, written
  EXPECT_NE(OptionsToToml("observer", options).find("[observer.riccati]\npbh_tol = "), std::string::npos);

  Config bad = Config::Load(file, {"observer.riccati.sda_tol=0.5"});
  design::ObserverOptions refused;
  try {
    bad.Bind("observer", refused);
    ADD_FAILURE() << "sda_tol = 0.5 accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.Where(), "--set observer.riccati.sda_tol");
    EXPECT_EQ(e.What().rfind("Violated constraint: ", 0), 0u) << e.what();
  }
  Config typo = Config::Load(file, {"observer.riccati.sda_toll=1e-13"});
  design::ObserverOptions bound;
  typo.Bind("observer", bound);
  EXPECT_THROW(typo.CheckAllConsumed(), InputError);
}

}  // namespace
}  // namespace spm::pipeline
