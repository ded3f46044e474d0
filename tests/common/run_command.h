#pragma once
// Runs a stage executable as a user would (shell command line) and captures exit code, stdout
// and stderr, for the conventions and bad-input tests.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace spm::test {

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
  /// stderr split into lines (without the newline).
  std::vector<std::string> ErrLines() const {
    std::vector<std::string> lines;
    std::istringstream is(err);
    for (std::string line; std::getline(is, line);) lines.push_back(line);
    return lines;
  }
};

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A fresh empty temporary directory for one test.
inline std::filesystem::path FreshTempDir(const std::string& tag) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("spm_test_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Runs `command_line` through /bin/sh with stdout/stderr captured to files in `scratch`.
inline CommandResult RunCommand(const std::string& command_line, const std::filesystem::path& scratch) {
  const auto out = scratch / "cmd.stdout";
  const auto err = scratch / "cmd.stderr";
  const std::string full = command_line + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const int status = std::system(full.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

/// The conventions' error contract for a failed run: exit code `exit_code` (2 bad input, 1
/// numerical failure, 3 the environment), exactly ONE stderr line `<stage>: error: <what>, <where>,
/// <value>` that contains `needle`, nothing on stdout, and no file in `out` (absent, empty, or
/// holding only the folder's lock file, which is no part of a run).
inline void ExpectStageError(const CommandResult& r, const std::string& stage, int exit_code,
                             const std::string& needle, const std::filesystem::path& out) {
  EXPECT_EQ(r.exit_code, exit_code) << r.err;
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  const std::regex line("^" + stage + R"(: error: .+, .+, .*$)");
  EXPECT_TRUE(std::regex_match(r.ErrLines()[0], line)) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(out, ec)) {
    EXPECT_EQ(e.path().filename(), ".spm-lock") << "files were written to " << out;
  }
}

/// Path of a stage executable in the build tree.
inline std::string StageBinary(const std::string& name) { return std::string(SPM_BIN_DIR) + "/" + name; }

}  // namespace spm::test
