#include "spm/pipeline/stage.h"

#include <fmt/format.h>

#include <cstdio>
#include <thread>

#include "spm/pipeline/environment.h"
#include "spm/pipeline/output.h"

namespace spm::pipeline {

Config CommonOptions::LoadConfig() const {
  return config_path.empty() ? Config::Empty(sets) : Config::Load(config_path, sets);
}

int CommonOptions::Threads() const {
  if (threads > 0) return threads;
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

void AddCommonOptions(CLI::App& app, CommonOptions& o, bool out_required) {
  app.add_option("--config", o.config_path, "study TOML file (studies/<study>/*.toml)");
  app.add_option("--set", o.sets, "override a config key by its dotted path: KEY=VALUE (repeatable)")
      ->take_all()->allow_extra_args(false);
  auto* out = app.add_option("--out", o.out_dir, "directory for results.json and figure CSVs (created if missing)");
  if (out_required) out->required();
  app.add_flag("--quiet", o.quiet, "no progress output on stderr");
  app.add_option("--lock-wait-s", o.lock_wait_s,
                 "seconds to wait when another run holds the output folder's lock (default 0: fail at once)")
      ->check(CLI::NonNegativeNumber)
      ->each([](const std::string& v) { SetLockWaitSeconds(std::stod(v)); });
  app.add_option("--threads", o.threads, "worker threads where work is parallel (default: all cores)")
      ->check(CLI::Validator(
          [](std::string& v) {
            try {
              return std::stoi(v) >= 1 ? std::string() : std::string("Violated constraint: threads >= 1, value ") + v;
            } catch (const std::exception&) {
              return std::string("not an integer, value ") + v;
            }
          },
          "N >= 1"));
}

void PrintError(const std::string& stage, const std::string& what, const std::string& where,
                const std::string& value) {
  // One line, whatever the parts contain.
  auto flat = [](std::string s) {
    for (auto& c : s) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    return s;
  };
  std::fprintf(stderr, "%s: error: %s, %s, %s\n", stage.c_str(), flat(what).c_str(),
               flat(where).c_str(), flat(value).c_str());
}

int RunStage(const std::string& stage, CLI::App& app, int argc, char** argv,
             const std::function<void()>& body) {
  InstallSignalCleanup(stage);
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
      std::fputs(app.help().c_str(), stdout);
      return 0;
    } catch (const CLI::CallForAllHelp&) {
      std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
      return 0;
    } catch (const CLI::CallForVersion&) {
      std::fputs((app.version() + "\n").c_str(), stdout);
      return 0;
    } catch (const CLI::ParseError& e) {
      PrintError(stage, "bad command line", "arguments", e.what());
      return 2;
    }
    body();
    return 0;
  } catch (const InputError& e) {
    PrintError(stage, e.What(), e.Where(), e.Value());
    return 2;
  } catch (const EnvironmentError& e) {
    PrintError(stage, e.What(), e.Where(), e.Value());
    return 3;
  } catch (const NumericalError& e) {
    PrintError(stage, e.What(), e.Where(), e.Value());
    return 1;
  } catch (const std::exception& e) {
    PrintError(stage, "internal error", "stage " + stage, e.what());
    return 1;
  }
}

}  // namespace spm::pipeline
