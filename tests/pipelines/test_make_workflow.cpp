// The Makefile front door (issue "Reports and the batch workflow", part 1): a second run with
// nothing changed does no work, changing one TOML reruns only what depends on it, `make -j` is
// safe. Runs the two fastest studies into a temporary results folder with this build's binaries.
#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace spm::test
