#include "spm/pipeline/environment.h"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>

#include "spm/sim/errors.h"

namespace spm::pipeline {

namespace {

constexpr size_t kMaxPath = 4096;

// The registry a signal handler reads: a slot's path is written first, then its flag is set
// (sequentially consistent atomics, lock-free and so async-signal-safe); the handler only reads
// slots whose flag is set. Written by the thread that commits the output, read by whichever
// thread the signal is delivered to.
char g_temp_paths[kMaxTempFiles][kMaxPath];
std::atomic<int> g_temp_used[kMaxTempFiles];
char g_created_dir[kMaxPath];
char g_lock_file[kMaxPath];
std::atomic<int> g_created_dir_set{0};
char g_signal_prefix[256];  // "<stage>: error: stopped by a signal, the run, "
std::atomic<int> g_installed{0};
std::atomic<int> g_deferring{0};

static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");

const char* SignalName(int sig) {
  switch (sig) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
    default: return "signal";
  }
}

void WriteAll(const char* s) {
  size_t n = std::strlen(s);
  while (n > 0) {
    const ssize_t w = ::write(STDERR_FILENO, s, n);
    if (w <= 0) return;
    s += w;
    n -= static_cast<size_t>(w);
  }
}

// Async-signal-safe only: unlink, rmdir, write, _exit.
extern "C" void CleanupOnSignal(int sig) {
  if (g_deferring.load()) return;  // a commit is renaming its files: let it finish
  for (int i = 0; i < kMaxTempFiles; ++i) {
    if (g_temp_used[i].load()) ::unlink(g_temp_paths[i]);
  }
  if (g_created_dir_set.load()) {
    ::unlink(g_lock_file);
    ::rmdir(g_created_dir);  // fails (and keeps the folder) when anything else is in it
  }
  WriteAll(g_signal_prefix);
  WriteAll(SignalName(sig));
  WriteAll("\n");
  ::_exit(3);
}

void CopyPath(char* dst, const std::string& src) {
  if (src.size() >= kMaxPath) throw InputError("path too long for an output file", src.substr(0, 80) + "...", std::to_string(src.size()));
  std::memcpy(dst, src.c_str(), src.size() + 1);
}

}  // namespace

bool IsEnvironmentErrno(int err) {
  switch (err) {
    case ENOSPC:
    case EDQUOT:
    case EFBIG:
    case EACCES:
    case EPERM:
    case EROFS:
    case EIO:
    case EMFILE:
    case ENFILE:
    case ENOMEM:
    case EINTR:
      return true;
    default:
      return false;
  }
}

void ThrowFileError(const std::string& what, const std::string& path, int err) {
  const std::string reason = std::strerror(err);
  if (IsEnvironmentErrno(err)) throw EnvironmentError(what, path, reason);
  throw InputError(what, path, reason);
}

void InstallSignalCleanup(const std::string& stage) {
  if (g_installed.exchange(1)) return;
  const std::string prefix = fmt::format("{}: error: stopped by a signal, the run, ", stage);
  std::snprintf(g_signal_prefix, sizeof g_signal_prefix, "%s", prefix.c_str());
  struct sigaction sa {};
  sa.sa_handler = CleanupOnSignal;
  sigemptyset(&sa.sa_mask);
  sigaddset(&sa.sa_mask, SIGINT);
  sigaddset(&sa.sa_mask, SIGTERM);
  sigaddset(&sa.sa_mask, SIGHUP);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
  std::signal(SIGXFSZ, SIG_IGN);
}

DeferSignals::DeferSignals() { g_deferring.store(1); }
DeferSignals::~DeferSignals() { g_deferring.store(0); }

void RegisterTempFile(const std::string& path) {
  for (int i = 0; i < kMaxTempFiles; ++i) {
    if (g_temp_used[i].load()) continue;
    CopyPath(g_temp_paths[i], path);
    g_temp_used[i].store(1);
    return;
  }
  throw std::logic_error("RegisterTempFile: more than kMaxTempFiles temporary files at once");
}

void UnregisterTempFile(const std::string& path) {
  for (int i = 0; i < kMaxTempFiles; ++i) {
    if (g_temp_used[i].load() && path == g_temp_paths[i]) {
      g_temp_used[i].store(0);
      return;
    }
  }
}

void RegisterCreatedDir(const std::string& dir, const std::string& lock_file) {
  g_created_dir_set.store(0);
  if (dir.empty()) return;
  CopyPath(g_created_dir, dir);
  CopyPath(g_lock_file, lock_file);
  g_created_dir_set.store(1);
}

}  // namespace spm::pipeline
