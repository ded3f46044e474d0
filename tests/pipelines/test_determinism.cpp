// Determinism and atomic results (issue "Reliability", part 4; conventions "Results"): the fast
// studies rerun to the last digit with --threads 1 and to 1e-12 relative with 2 threads, and a
// stage killed at any moment of a run leaves the previous results.json intact.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <fcntl.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "run_command.h"

extern char** environ;

namespace spm::test {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// Conventions: "to 1e-12 relative with any thread count".
constexpr double kAcrossThreadsRelTol = 1e-12;

struct Study {
  std::string name;
  std::string command;  // stage and subcommand
  std::string config;   // relative to the source tree
};

const Study kFastStudies[] = {
    {"stm_model", "spm-preview model", "studies/stm_model/model.toml"},
    {"afm_z_frf", "spm-ident", "studies/afm_z_frf/ident.toml"},
    {"ident_synthetic", "spm-ident", "studies/ident_synthetic/ident.toml"},
};

CommandResult RunStudy(const Study& s, const fs::path& out, int threads, const fs::path& scratch) {
  return RunCommand(StageBinary(s.command) + " --config " + std::string(SPM_SOURCE_DIR) + "/" + s.config +
                        " --quiet --threads " + std::to_string(threads) + " --out " + out.string(),
                    scratch);
}

Json ResultsWithoutVersion(const fs::path& dir) {
  Json j = Json::parse(ReadText(dir / "results.json"));
  j.erase("version");
  return j;
}

// Walks two JSON values and records the first difference beyond `rel_tol` (numbers) or of kind.
void CompareJson(const Json& a, const Json& b, double rel_tol, const std::string& path, std::string& diff) {
  if (!diff.empty()) return;
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    if (!(std::abs(x - y) <= rel_tol * std::max(std::abs(x), std::abs(y))) && !(std::isnan(x) && std::isnan(y))) {
      diff = path + ": " + a.dump() + " vs " + b.dump();
    }
  } else if (a.type() != b.type() || a.size() != b.size()) {
    diff = path + ": kind or size differs";
  } else if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (!b.contains(it.key())) {
        diff = path + "/" + it.key() + ": missing";
        return;
      }
      CompareJson(it.value(), b[it.key()], rel_tol, path + "/" + it.key(), diff);
    }
  } else if (a.is_array()) {
    for (size_t i = 0; i < a.size(); ++i) CompareJson(a[i], b[i], rel_tol, path + "/" + std::to_string(i), diff);
  } else if (a != b) {
    diff = path + ": " + a.dump() + " vs " + b.dump();
  }
}

class Determinism : public ::testing::TestWithParam<Study> {};

TEST_P(Determinism, RerunsAgreeToTheLastDigitWithOneThreadAndTo1e12WithTwo) {
  const Study& s = GetParam();
  const auto dir = FreshTempDir("determinism_" + s.name);
  ASSERT_EQ(RunStudy(s, dir / "a", 1, dir).exit_code, 0);
  ASSERT_EQ(RunStudy(s, dir / "b", 1, dir).exit_code, 0);
  ASSERT_EQ(RunStudy(s, dir / "c", 2, dir).exit_code, 0);
  // One thread: every byte of results.json (version aside) and of every figure CSV.
  EXPECT_EQ(ResultsWithoutVersion(dir / "a").dump(), ResultsWithoutVersion(dir / "b").dump());
  for (const auto& entry : fs::directory_iterator(dir / "a")) {
    if (entry.path().extension() != ".csv") continue;
    EXPECT_EQ(ReadText(entry.path()), ReadText(dir / "b" / entry.path().filename())) << entry.path();
  }
  // Two threads: the config differs only in nothing (threads is a command-line option).
  std::string diff;
  CompareJson(ResultsWithoutVersion(dir / "a"), ResultsWithoutVersion(dir / "c"), kAcrossThreadsRelTol, "", diff);
  EXPECT_TRUE(diff.empty()) << diff;
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(FastStudies, Determinism, ::testing::ValuesIn(kFastStudies),
                         [](const ::testing::TestParamInfo<Study>& info) { return info.param.name; });

// Starts `argv` without a shell so that the signal reaches the stage itself.
pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

TEST(AtomicResults, AStageKilledAtAnyMomentLeavesThePreviousOrTheNewResultsWhole) {
  const auto dir = FreshTempDir("killed");
  const fs::path out = dir / "out";
  const std::string config = std::string(SPM_SOURCE_DIR) + "/studies/ident_synthetic/ident.toml";
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(RunCommand(StageBinary("spm-ident") + " --config " + config + " --quiet --out " + out.string(), dir)
                .exit_code,
            0);
  const double full_run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string previous = ReadText(out / "results.json");
  // A different seed: a run that completed would write different numbers.
  const std::vector<std::string> rerun = {StageBinary("spm-ident"), "--config", config, "--quiet",
                                          "--set", "experiment.sine.seed=8", "--out", out.string()};
  for (const double fraction : {0.05, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95, 0.99}) {
    const pid_t pid = Spawn(rerun);
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(fraction * full_run_s));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (!fs::exists(out / "results.json")) {
      // Killed inside the commit, after the previous results.json was removed and before the
      // new one was renamed into place (OutputDir::Commit, step 3): the folder then holds no
      // results, the documented "nothing" (SIGKILL cannot be caught; a reader finds no
      // results.json and refuses the folder), never a results.json over a mix of files.
      break;
    }
    const std::string now = ReadText(out / "results.json");
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      // The run finished before the signal: its results are complete JSON.
      Json finished;
      EXPECT_NO_THROW(finished = Json::parse(now)) << "fraction " << fraction;
      break;  // later fractions would only find finished runs as well
    }
    if (now != previous) {
      // Killed after its atomic commit but before it exited (the teardown window, wide under
      // ASan): then the new results are there whole, never a mix or a truncated file.
      Json j;
      ASSERT_NO_THROW(j = Json::parse(now)) << "killed at " << fraction << " of a run: partial results";
      EXPECT_EQ(j["config"]["experiment"]["sine"]["seed"], 8) << "killed at " << fraction << " of a run";
      break;
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace spm::test
