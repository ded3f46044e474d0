// The Makefile front door (issue "Reports and the batch workflow", part 1): a second run with
// nothing changed does no work, changing one TOML reruns only what depends on it, `make -j` is
// safe. Runs the two fastest studies into a temporary results folder with this build's binaries.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "run_command.h"

namespace spm::test {
namespace {

namespace fs = std::filesystem;

// make -C <source> BUILD_DIR=<this build> RESULTS=<dir> <args>. The stage executables are
// marked old (-o): the test must never rebuild them while other tests run them (the build is
// ctest's prerequisite, not this test's).
std::string Make(const fs::path& results, const std::string& args) {
  const fs::path build = fs::path(SPM_BIN_DIR).parent_path();
  std::string old_files;
  for (const auto& entry : fs::directory_iterator(SPM_BIN_DIR)) {
    if (entry.path().filename().string().rfind("spm-", 0) == 0) old_files += " -o " + entry.path().string();
  }
  return "make --no-print-directory -C " + std::string(SPM_SOURCE_DIR) + " BUILD_DIR=" + build.string() +
         " RESULTS=" + results.string() + old_files + " " + args;
}

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(MakeWorkflow, ASecondRunWithNothingChangedRunsNoStage) {
  const auto dir = FreshTempDir("make_noop");
  const auto results = dir / "results";
  const std::string targets = "study-stm_model study-afm_z_frf";
  const auto first = RunCommand(Make(results, "-j2 " + targets), dir);
  ASSERT_EQ(first.exit_code, 0) << first.out << first.err;
  EXPECT_TRUE(Contains(first.out, "study stm_model: spm-preview model")) << first.out;
  EXPECT_TRUE(Contains(first.out, "study afm_z_frf: spm-ident")) << first.out;
  EXPECT_TRUE(fs::exists(results / "stm_model" / "results.json"));
  EXPECT_TRUE(fs::exists(results / "afm_z_frf" / "results.json"));

  // Real runs, not `make -n`: an executable whose sources are newer but whose build changes
  // nothing keeps its mtime, which only a real run observes (GNU make re-stats after a recipe).
  const auto second = RunCommand(Make(results, targets), dir);
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_FALSE(Contains(second.out, "study stm_model:")) << second.out;
  EXPECT_FALSE(Contains(second.out, "study afm_z_frf:")) << second.out;

  // -W: as if studies/stm_model/model.toml had just been edited; only its stage reruns.
  const auto edited = RunCommand(Make(results, "-W studies/stm_model/model.toml " + targets), dir);
  ASSERT_EQ(edited.exit_code, 0) << edited.err;
  EXPECT_TRUE(Contains(edited.out, "study stm_model: spm-preview model")) << edited.out;
  EXPECT_FALSE(Contains(edited.out, "study afm_z_frf:")) << edited.out;
  fs::remove_all(dir);
}

// Every library folder (lib*, found in the source tree, so a new library is covered without
// editing this test) and pipelines/ feed the stage executables: an edited source in any of them
// makes `make` rebuild the stages before a study runs (the Makefile's SOURCES once left libplants
// out, and a changed truth loop did not rerun the studies).
TEST(MakeWorkflow, AnEditedSourceInAnyLibraryRebuildsTheStageExecutables) {
  const auto dir = FreshTempDir("make_sources");
  const fs::path stamp = fs::path(SPM_BIN_DIR).parent_path() / "stages.stamp";
  std::vector<fs::path> folders = {fs::path(SPM_SOURCE_DIR) / "pipelines"};
  for (const auto& entry : fs::directory_iterator(SPM_SOURCE_DIR)) {
    if (entry.is_directory() && entry.path().filename().string().rfind("lib", 0) == 0) folders.push_back(entry.path());
  }
  ASSERT_GE(folders.size(), 5u) << "expected libsim, libident, libdesign, libplants and pipelines";
  for (const auto& folder : folders) {
    fs::path source;
    for (const auto& entry : fs::recursive_directory_iterator(folder)) {
      if (entry.path().extension() == ".cpp") {
        source = entry.path();
        break;
      }
    }
    ASSERT_FALSE(source.empty()) << "no .cpp in " << folder;
    // The Makefile names its sources relative to the source folder; -W must use the same name.
    const std::string name = fs::relative(source, SPM_SOURCE_DIR).string();
    const auto plan = RunCommand(Make(dir / "results", "-n -W " + name + " " + stamp.string()), dir);
    ASSERT_EQ(plan.exit_code, 0) << plan.err;
    EXPECT_TRUE(Contains(plan.out, "cmake --build")) << name << " edited, yet make would not rebuild:\n" << plan.out;
  }
  fs::remove_all(dir);
}

// Each recipe of `make -n`'s plan is there, and each after the one before it (make -n prints the
// recipes in the order make would run them).
void ExpectRecipesInOrder(const std::string& plan, const std::vector<std::string>& recipes) {
  size_t previous = 0;
  for (size_t i = 0; i < recipes.size(); ++i) {
    const size_t at = plan.find(recipes[i]);
    ASSERT_NE(at, std::string::npos) << recipes[i] << " missing in:\n" << plan;
    if (i > 0) {
      EXPECT_LT(previous, at) << recipes[i - 1] << " should come before " << recipes[i];
    }
    previous = at;
  }
}

TEST(MakeWorkflow, TheAfmClqrStudyRunsExperimentThenIdentThenDesignEachOnThePreviousResults) {
  // make -n prints the recipes in the order make would run them, without running any.
  const auto dir = FreshTempDir("make_afm_clqr");
  const auto results = dir / "results";
  const auto plan = RunCommand(Make(results, "-n study-afm_clqr"), dir);
  ASSERT_EQ(plan.exit_code, 0) << plan.out << plan.err;
  const std::string& out = plan.out;
  ExpectRecipesInOrder(out, {"spm-lqr experiment", "spm-ident --config studies/afm_clqr/ident.toml", "spm-lqr design"});
  // Each stage reads the one before: the FRF of the experiment, the model of spm-ident, the truth
  // of the experiment; the shortcut `spm-lqr run` is not part of the study.
  const std::string abs = fs::absolute(results).string() + "/afm_clqr";
  EXPECT_TRUE(Contains(out, "frf.file=" + abs + "/experiment/frf.csv")) << out;
  EXPECT_TRUE(Contains(out, "ident.model_file=" + abs + "/ident/results.json")) << out;
  EXPECT_TRUE(Contains(out, "truth.model_file=" + abs + "/experiment/results.json")) << out;
  EXPECT_TRUE(Contains(out, "--out " + results.string() + "/afm_clqr/first_step_bounded")) << out;
  EXPECT_FALSE(Contains(out, "spm-lqr run")) << out;
  fs::remove_all(dir);
}

TEST(MakeWorkflow, TheAfmRcStudyRunsExperimentThenIdentThenTheRcDesignOnTheIdentifiedModel) {
  const auto dir = FreshTempDir("make_afm_rc");
  const auto results = dir / "results";
  const auto plan = RunCommand(Make(results, "-n study-afm_rc"), dir);
  ASSERT_EQ(plan.exit_code, 0) << plan.out << plan.err;
  const std::string& out = plan.out;
  ExpectRecipesInOrder(out, {"spm-rc experiment --config studies/afm_rc/rc.toml",
                             "spm-ident --config studies/afm_rc/ident.toml", "spm-rc --config studies/afm_rc/rc.toml",
                             "spm-image afm --config studies/afm_rc/image.toml"});
  // spm-ident reads the experiment's FRF; the rc stage designs on spm-ident's model, with the
  // truth on the surrogate and the margins on the measured points; the images read its trajectories.
  const std::string abs = fs::absolute(results).string() + "/afm_rc";
  EXPECT_TRUE(Contains(out, "frf.file=" + abs + "/experiment/frf.csv")) << out;
  EXPECT_TRUE(Contains(out, "plant.model_file=" + abs + "/ident/results.json")) << out;
  EXPECT_TRUE(Contains(out, "truth.surrogate=true")) << out;
  EXPECT_TRUE(Contains(out, "plant.frf_file=" + abs + "/experiment/frf.csv")) << out;
  EXPECT_TRUE(Contains(out, "afm_image.trajectories=" + abs + "/rc/tracking_trajectories_25hz.csv")) << out;
  EXPECT_TRUE(Contains(out, "spm-rc calibrate --config studies/afm_rc/rc.toml")) << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace spm::test
