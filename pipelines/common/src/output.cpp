#include "spm/pipeline/output.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <fstream>
#include <thread>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string_view>

#include "spm/pipeline/environment.h"
#include "spm/pipeline/run_manifest.h"
#include "spm/sim/errors.h"

namespace spm::pipeline {

std::string FormatCsv(const CsvTable& table) {
  std::string out;
  for (size_t j = 0; j < table.header.size(); ++j) {
    if (j) out += ',';
    out += table.header[j];
  }
  out += '\n';
  size_t rows = table.columns.empty() ? 0 : table.columns[0].size();
  for (const auto& c : table.columns) {
    if (c.size() != rows) throw std::logic_error("CsvTable columns of unequal length");
  }
  if (table.columns.size() != table.header.size()) throw std::logic_error("CsvTable header/columns");
  // std::to_chars(general, 17) writes what fmt's "{:.17g}" (and printf's "%.17g") writes, byte
  // for byte (tests/pipelines/test_output_csv.cpp), without a std::string per value (issue 17:
  // the tens of MB of stm_preview's trajectories were a third of that stage).
  // The whole text once: "%.17g" is at most 24 characters, plus a separator; without it the
  // string's regrowth copied stm_preview's 32 MB tables several times over (issue 17).
  out.reserve(out.size() + rows * table.columns.size() * 25);
  char buf[64];
  for (size_t i = 0; i < rows; ++i) {
    for (size_t j = 0; j < table.columns.size(); ++j) {
      if (j) out += ',';
      const double x = table.columns[j][i];
      if (std::isnan(x)) {
        out += "nan";
        continue;
      }
      const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 17);
      out.append(buf, r.ptr);
    }
    out += '\n';
  }
  return out;
}

namespace {

namespace fs = std::filesystem;

std::atomic<double> g_lock_wait_s{0.0};

std::string TempName(const std::string& path) { return fmt::format("{}.tmp.{}", path, ::getpid()); }

// Writes content to a new file `tmp` (registered for removal on a signal) and fsyncs it.
void WriteTemp(const std::string& tmp, const std::string& content) {
  RegisterTempFile(tmp);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    UnregisterTempFile(tmp);
    ThrowFileError("cannot write output file", tmp, err);
  }
  size_t written = 0;
  int err = 0;
  while (written < content.size() && err == 0) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) err = errno;
    else written += static_cast<size_t>(n);
  }
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    UnregisterTempFile(tmp);
    ThrowFileError("cannot write output file", tmp, err);
  }
}

void RemoveTemps(const std::vector<std::string>& temps) {
  for (const auto& t : temps) {
    ::unlink(t.c_str());
    UnregisterTempFile(t);
  }
}

// A "<name>.tmp.<pid>" left by a run that no longer exists (killed by SIGKILL, say).
bool IsOrphanTemp(const std::string& name) {
  const auto pos = name.rfind(".tmp.");
  if (pos == std::string::npos || pos + 5 >= name.size()) return false;
  const std::string pid_text = name.substr(pos + 5);
  if (pid_text.find_first_not_of("0123456789") != std::string::npos || pid_text.size() > 9) return false;
  const pid_t pid = static_cast<pid_t>(std::stol(pid_text));
  if (pid == ::getpid()) return false;
  return ::kill(pid, 0) != 0 && errno == ESRCH;
}

void RemoveOrphanTemps(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec) && IsOrphanTemp(e.path().filename().string())) fs::remove(e.path(), ec);
  }
}

// Names the previous run's manifest lists ("" entries skipped); empty when unreadable.
std::vector<std::string> PreviousRunFiles(const std::string& dir) {
  std::vector<std::string> names;
  std::ifstream in(dir + "/results.json");
  if (!in) return names;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const auto& e : ManifestFromJson(j, dir)) names.push_back(e.name);
  } catch (const std::exception&) {
    // A previous results.json that does not parse names no files; it is replaced anyway.
  }
  return names;
}

// Creates DIR (and parents) when missing; returns true when this call created it.
bool EnsureDirectory(const std::string& dir) {
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return false;
  if (fs::exists(dir, ec)) throw InputError("cannot create output directory", "--out " + dir, "exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) ThrowFileError("cannot create output directory", "--out " + dir, ec.value());
  return true;
}

// Opens and flocks DIR/.spm-lock, waiting up to LockWaitSeconds(); writes our pid into it.
int LockFolder(const std::string& dir) {
  const std::string path = dir + "/" + kLockFileName;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) ThrowFileError("cannot open the output folder's lock file", path, errno);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(LockWaitSeconds());
  while (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK && errno != EINTR) {
      const int err = errno;
      ::close(fd);
      ThrowFileError("cannot lock the output folder", path, err);
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      char buf[32] = {0};
      const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
      ::close(fd);
      const std::string holder = n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string("unknown");
      throw EnvironmentError("output folder locked by another run (wait with --lock-wait-s)", "--out " + dir,
                             "pid " + holder.substr(0, holder.find('\n')));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
    // The pid is for the other run's message only; a lock file we cannot write still locks.
  }
  return fd;
}

}  // namespace

double LockWaitSeconds() { return g_lock_wait_s.load(); }
void SetLockWaitSeconds(double seconds) { g_lock_wait_s.store(seconds); }

void WriteFileAtomically(const std::string& path, const std::string& content) {
  const std::string tmp = TempName(path);
  WriteTemp(tmp, content);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    RemoveTemps({tmp});
    ThrowFileError("cannot rename output file into place", path, err);
  }
  UnregisterTempFile(tmp);
}

OutputDir::OutputDir(std::string dir) : dir_(std::move(dir)) {
  created_ = EnsureDirectory(dir_);
  if (created_) RegisterCreatedDir(dir_, dir_ + "/" + kLockFileName);
  try {
    lock_fd_ = LockFolder(dir_);
  } catch (...) {
    if (created_) {
      std::error_code ec;
      fs::remove(fs::path(dir_) / kLockFileName, ec);
      fs::remove(dir_, ec);
      RegisterCreatedDir("", "");
    }
    throw;
  }
}

OutputDir::~OutputDir() {
  if (created_ && !committed_) {
    // Nothing of this run landed: remove the folder it created (only if it holds nothing else).
    std::error_code ec;
    fs::remove(fs::path(dir_) / kLockFileName, ec);
    fs::remove(dir_, ec);
  }
  if (created_) RegisterCreatedDir("", "");
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void OutputDir::AddFile(const std::string& name, std::string content) {
  if (name.find('/') != std::string::npos || name.empty() || name == "results.json" || name == kLockFileName) {
    throw std::logic_error("OutputDir::AddFile: bad name " + name);
  }
  files_.emplace_back(name, std::move(content));
}

void OutputDir::Commit(const nlohmann::ordered_json& results) {
  if (committed_) throw std::logic_error("OutputDir::Commit called twice");
  RemoveOrphanTemps(dir_);
  std::vector<ManifestEntry> manifest;
  for (const auto& [name, content] : files_) manifest.push_back(MakeManifestEntry(name, content));
  nlohmann::ordered_json with_manifest = results;
  with_manifest["files"] = ManifestToJson(manifest);

  // Phase 1: everything to temporary names; any failure removes them all.
  std::vector<std::string> temps;
  try {
    for (const auto& [name, content] : files_) {
      temps.push_back(TempName(dir_ + "/" + name));
      WriteTemp(temps.back(), content);
    }
    temps.push_back(TempName(dir_ + "/results.json"));
    WriteTemp(temps.back(), with_manifest.dump(2) + "\n");
  } catch (...) {
    temps.pop_back();  // the failed one removed itself
    RemoveTemps(temps);
    throw;
  }
  // Phase 2: the previous run stops being a run, the new files land, results.json last.
  const std::vector<std::string> previous = PreviousRunFiles(dir_);
  const DeferSignals defer;  // no signal stops the swap half-way
  ::unlink((dir_ + "/results.json").c_str());
  for (size_t i = 0; i < temps.size(); ++i) {
    const std::string target = i + 1 < temps.size() ? dir_ + "/" + files_[i].first : dir_ + "/results.json";
    if (std::rename(temps[i].c_str(), target.c_str()) != 0) {
      const int err = errno;
      RemoveTemps(std::vector<std::string>(temps.begin() + static_cast<long>(i), temps.end()));
      ThrowFileError("cannot rename output file into place", target, err);
    }
    UnregisterTempFile(temps[i]);
  }
  for (const auto& name : previous) {
    const bool kept = std::any_of(files_.begin(), files_.end(), [&](const auto& f) { return f.first == name; });
    if (!kept && name.find('/') == std::string::npos) ::unlink((dir_ + "/" + name).c_str());
  }
  const int dfd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);  // the renames themselves reach the disk
    ::close(dfd);
  }
  committed_ = true;
}

namespace {

constexpr const char* kDirtySuffix = "-dirty";

// Runs `git -C <source dir> <args>` and returns its first output line ("" on any failure).
std::string GitLine(const std::string& args) {
  const std::string cmd = fmt::format("git -C '{}' {} 2>/dev/null", SPM_SOURCE_DIR, args);
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return "";
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  const int rc = ::pclose(pipe);
  if (rc != 0) return "";
  return out.substr(0, out.find('\n'));
}

}  // namespace

// The revision is read when a stage runs, not baked in at build time: a commit then relinks
// nothing, so a second `make reproduce` after a commit does no work (the results of the first
// carry the revision they were computed with). Outside a git checkout: "unknown".
std::string GitRevision() {
  static const std::string revision = [] {
    std::string rev = GitLine("rev-parse --short=12 HEAD");
    if (rev.empty()) return std::string("unknown");
    // Any output line of `git status --porcelain` (tracked files only) means uncommitted edits;
    // the generated reports are left out (regenerating them must not make the next run dirty).
    if (!GitLine("status --porcelain --untracked-files=no -- . ':(exclude)reports'").empty()) rev += kDirtySuffix;
    return rev;
  }();
  return revision;
}

bool IsDirtyRevision(const std::string& revision) {
  const std::string_view s(revision), suffix(kDirtySuffix);
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

nlohmann::ordered_json VersionJson() {
  return nlohmann::ordered_json{{"project", SPM_VERSION}, {"git", GitRevision()}};
}

nlohmann::ordered_json StartResults(const std::string& stage, const nlohmann::ordered_json& config) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  out["stage"] = stage;
  out["config"] = config;
  out["version"] = VersionJson();
  return out;
}

}  // namespace spm::pipeline
