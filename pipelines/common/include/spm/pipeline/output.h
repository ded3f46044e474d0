#pragma once
// Results writing (conventions.md "Results"): files are collected in memory while a stage runs
// and written by Commit() at the end, each to a temporary name in DIR and renamed into place,
// results.json last. A run that fails before Commit writes nothing (DIR is not even created).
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

class OutputDir {
 public:
  explicit OutputDir(std::string dir) : dir_(std::move(dir)) {}
  /// Queues a file (name relative to DIR, no path separators) with its content.
  void AddFile(const std::string& name, std::string content);
  void AddCsv(const std::string& name, const CsvTable& table) { AddFile(name, FormatCsv(table)); }
  /// Creates DIR if missing, writes every queued file atomically (temp + rename), then
  /// results.json = `results` pretty-printed. Throws InputError when DIR cannot be created or
  /// written.
  void Commit(const nlohmann::ordered_json& results);
  const std::string& Dir() const { return dir_; }

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::string>> files_;
};

/// Writes `content` to `path` atomically: `path.tmp.<pid>`, fsync, rename.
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
