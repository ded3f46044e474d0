#pragma once
// Compiling and running a small C program against a stage-written controllers.h (issue 15 part 6:
// tests/pipelines/c_loop/*.c, run by test_controllers_c_loop.cpp and test_spm_preview_model_file.cpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.h"

namespace spm::test {

/// The first of `names` found on PATH, or "".
inline std::string FindProgram(const std::vector<std::string>& names, const std::filesystem::path& scratch) {
  for (const auto& n : names) {
    if (RunCommand("command -v " + n, scratch).exit_code == 0) return n;
  }
  return "";
}

/// Compiles `source` with `compiler` and `flags` plus -Wall -Werror against the controllers.h in
/// `include_dir`, feeds it `input` on stdin and returns what it printed; "" (and a failed
/// expectation) when the build or the run fails. `tag` names the executable and input files in
/// `scratch`.
inline std::string CompileAndRunC(const std::string& source, const std::filesystem::path& include_dir,
                                  const std::filesystem::path& scratch, const std::string& compiler,
                                  const std::string& flags, const std::string& input, const std::string& tag) {
  const std::filesystem::path exe = scratch / ("loop_" + tag);
  const std::filesystem::path in = scratch / ("input_" + tag + ".txt");
  std::ofstream(in) << input;
  const CommandResult build = RunCommand(compiler + " " + flags + " -Wall -Werror -I" + include_dir.string() + " " +
                                             source + " -o " + exe.string(),
                                         scratch);
  EXPECT_EQ(build.exit_code, 0) << compiler << " " << flags << ":\n" << build.err;
  if (build.exit_code != 0) return "";
  // A subshell: RunCommand appends </dev/null, which the inner redirection overrides.
  const CommandResult run = RunCommand("(" + exe.string() + " < " + in.string() + ")", scratch);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  return run.exit_code == 0 ? run.out : "";
}

}  // namespace spm::test
