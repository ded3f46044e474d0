#pragma once
// Results writing (conventions.md "Results"): one run's files collected in memory and committed
// to the output folder as a whole, results.json (the manifest) last; see OutputDir.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "spm/sim/state_space.h"

namespace spm::pipeline {

/// A CSV figure: header names (with units in suffixes) and equally long columns.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;
};

/// CSV text with full round-trip precision ("%.17g"), NaN written as "nan".
std::string FormatCsv(const CsvTable& table);

/// One run's output folder DIR (conventions.md "Results", issue 16). Construction takes the
/// folder's advisory lock (flock on DIR/.spm-lock, not part of the run; DIR is created if
/// missing), waiting up to LockWaitSeconds(); another run holding it is an EnvironmentError
/// naming the folder and that run's pid. Files are collected in memory while the stage runs and
/// written by Commit():
///   1. temporary files a killed run left (`<name>.tmp.<pid>`, pid gone) are removed;
///   2. every file and results.json (with "files": [{name, bytes, sha256}] appended, the
///      manifest) is written to `<name>.tmp.<pid>` and fsynced; any failure removes them all
///      and leaves the folder as it was;
///   3. the previous results.json is removed, the files are renamed into place, results.json
///      last; files the previous manifest listed and this run did not write are removed.
/// A run that fails before Commit, or is stopped by SIGINT/SIGTERM/SIGHUP (InstallSignalCleanup),
/// leaves the folder as it was: the previous whole run or nothing (a folder it created is
/// removed again). Errors: EnvironmentError (disk full, file size limit, permission denied,
/// lock held; exit 3), InputError (DIR is not a folder; exit 2).
class OutputDir {
 public:
  explicit OutputDir(std::string dir);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  /// Queues a file (name relative to DIR, no path separators) with its content.
  void AddFile(const std::string& name, std::string content);
  void AddCsv(const std::string& name, const CsvTable& table) { AddFile(name, FormatCsv(table)); }
  /// Writes the queued files and results.json as described above; once per OutputDir.
  void Commit(const nlohmann::ordered_json& results);
  const std::string& Dir() const { return dir_; }

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::string>> files_;
  int lock_fd_ = -1;
  bool created_ = false;
  bool committed_ = false;
};

/// Name of the lock file in a run folder.
inline constexpr const char* kLockFileName = ".spm-lock";

/// How long a run waits for another run's lock on its folder (--lock-wait-s), s; >= 0.
double LockWaitSeconds();
void SetLockWaitSeconds(double seconds);

/// Writes `content` to `path` atomically: `path.tmp.<pid>` (registered for removal on a
/// signal), fsync, rename. Throws EnvironmentError / InputError as OutputDir.
void WriteFileAtomically(const std::string& path, const std::string& content);

/// The git revision of the source tree this binary was built from, read once per run with
/// `git -C <source dir>` (suffix "-dirty" for uncommitted edits of tracked files other than the
/// generated reports/; "unknown" outside git).
std::string GitRevision();

/// True when a revision text of GitRevision() names a tree with uncommitted changes.
bool IsDirtyRevision(const std::string& revision);

/// The results' "version" object: {"project": "0.1.0", "git": "<rev>"}.
nlohmann::ordered_json VersionJson();

/// Starts a results object with "stage", "config" and "version" in this order.
nlohmann::ordered_json StartResults(const std::string& stage, const nlohmann::ordered_json& config);

}  // namespace spm::pipeline
