#pragma once
// The environment a stage runs in (conventions.md, exit code 3): errors that are neither bad
// input nor a numerical failure (disk full, permission denied, the output folder locked by
// another run, a signal), the mapping of a system call's errno onto them, and the cleanup of
// temporary files when a signal stops the run.
#include <stdexcept>
#include <string>

namespace spm::pipeline {

/// The environment stopped the run: exit 3 with the one-line message "<what>, <where>, <value>".
class EnvironmentError : public std::runtime_error {
 public:
  EnvironmentError(std::string what, std::string where, std::string value)
      : std::runtime_error(what + ", " + where + ", " + value),
        what_(std::move(what)),
        where_(std::move(where)),
        value_(std::move(value)) {}
  const std::string& What() const { return what_; }
  const std::string& Where() const { return where_; }
  const std::string& Value() const { return value_; }

 private:
  std::string what_, where_, value_;
};

/// True when errno `err` of a file operation is the environment's doing (no space or quota,
/// file size limit, permission denied, read-only file system, I/O error, no file descriptors)
/// rather than a bad path the user gave (not a directory, name too long, ...).
bool IsEnvironmentErrno(int err);

/// Throws EnvironmentError(what, path, strerror(err)) when IsEnvironmentErrno(err), otherwise
/// InputError with the same parts.
[[noreturn]] void ThrowFileError(const std::string& what, const std::string& path, int err);

/// Installs the stage's signal handling, once per process: SIGINT, SIGTERM and SIGHUP remove
/// every registered temporary file (and a folder this run created, when it holds nothing else
/// than the lock file), print "<stage>: error: stopped by a signal, the run, <SIGNAME>" and exit
/// 3; SIGXFSZ is ignored, so that a write beyond `ulimit -f` fails with EFBIG and is reported as
/// an EnvironmentError instead of killing the process with a half file.
void InstallSignalCleanup(const std::string& stage);

/// Registers a file to remove if a signal stops the run (a temporary output file while it is
/// written and renamed). At most kMaxTempFiles at a time; paths up to 4095 bytes.
void RegisterTempFile(const std::string& path);
/// Unregisters a file (renamed into place or removed).
void UnregisterTempFile(const std::string& path);
/// Registers the output folder this run created (removed on a signal when it holds only the lock
/// file); "" clears it.
void RegisterCreatedDir(const std::string& dir, const std::string& lock_file);

/// While a guard lives, SIGINT/SIGTERM/SIGHUP are held back (the renames of a commit are not
/// interrupted half-way, so the folder holds the previous run or the new one); a signal that
/// arrived meanwhile is dropped once the commit is whole (the run then ends normally).
class DeferSignals {
 public:
  DeferSignals();
  ~DeferSignals();
  DeferSignals(const DeferSignals&) = delete;
  DeferSignals& operator=(const DeferSignals&) = delete;
};

inline constexpr int kMaxTempFiles = 256;

}  // namespace spm::pipeline
