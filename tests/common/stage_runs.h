#pragma once
// The run folders of a staged study's test suite (test_spm_lqr_stages, test_spm_rc_stages): one
// fresh temporary folder per test process, a subfolder per stage run, each run made on first use
// (ctest runs every test in a process of its own, so a test makes only the runs it reads).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "run_command.h"

namespace spm::test {

class StageRuns {
 public:
  /// A fresh temporary folder named after `tag` (FreshTempDir), removed by the destructor.
  explicit StageRuns(const std::string& tag) : dir_(FreshTempDir(tag)) {}
  ~StageRuns() { std::filesystem::remove_all(dir_); }
  StageRuns(const StageRuns&) = delete;
  StageRuns& operator=(const StageRuns&) = delete;

  /// The folder of run `name` (made or not).
  std::filesystem::path Folder(const std::string& name) const { return dir_ / name; }
  /// True when run `name` has committed its results.json.
  bool Done(const std::string& name) const { return std::filesystem::exists(Folder(name) / "results.json"); }
  /// Runs `command` + " --out <Folder(name)>" in the suite folder, expects exit 0 (the stage's
  /// stderr in the failure message), returns Folder(name).
  std::filesystem::path Make(const std::string& name, const std::string& command) const {
    const CommandResult r = RunCommand(command + " --out " + Folder(name).string(), dir_);
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
    return Folder(name);
  }

 private:
  std::filesystem::path dir_;
};

}  // namespace spm::test
