#pragma once
// The frame of every stage executable: common options (conventions.md), error -> exit code
// mapping with the one-line message "spm-<stage>: error: <what>, <where>, <value>".
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "spm/pipeline/config.h"

namespace spm::pipeline {

/// Options every stage (and subcommand) takes, spelled identically everywhere.
struct CommonOptions {
  std::string config_path;         ///< --config FILE (TOML)
  std::vector<std::string> sets;   ///< --set KEY=VALUE, repeatable
  std::string out_dir;             ///< --out DIR
  bool quiet = false;              ///< --quiet
  int threads = 0;                 ///< --threads N (0 = all cores)
  double lock_wait_s = 0.0;        ///< --lock-wait-s S: wait for another run's lock on --out (OutputDir)

  /// Loads the config file (or an empty config when none is given) with the overrides.
  Config LoadConfig() const;
  /// Threads to use: `threads` or the number of cores.
  int Threads() const;
};

/// Adds --config, --set, --out, --quiet, --threads, --lock-wait-s to `app`. `out_required` makes --out mandatory.
void AddCommonOptions(CLI::App& app, CommonOptions& options, bool out_required = true);

/// Runs `body` inside the stage frame: installs the signal cleanup (InstallSignalCleanup), parses
/// argv with `app`, maps CLI11 errors to exit 2 (help/version to 0), InputError to exit 2,
/// EnvironmentError to exit 3, NumericalError to exit 1, any other exception to exit 1
/// ("internal error"), always with one line on stderr. Returns the exit code.
int RunStage(const std::string& stage, CLI::App& app, int argc, char** argv,
             const std::function<void()>& body);

/// Prints the one-line error of the conventions.
void PrintError(const std::string& stage, const std::string& what, const std::string& where,
                const std::string& value);

}  // namespace spm::pipeline
