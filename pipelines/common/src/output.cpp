#include "spm/pipeline/output.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string_view>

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
  for (size_t i = 0; i < rows; ++i) {
    for (size_t j = 0; j < table.columns.size(); ++j) {
      if (j) out += ',';
      const double x = table.columns[j][i];
      out += std::isnan(x) ? std::string("nan") : fmt::format("{:.17g}", x);
    }
    out += '\n';
  }
  return out;
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  const std::string tmp = fmt::format("{}.tmp.{}", path, ::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw InputError("cannot write output file", tmp, std::strerror(errno));
  size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw InputError("cannot write output file", tmp, err);
    }
    written += static_cast<size_t>(n);
  }
  ::fsync(fd);
  ::close(fd);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw InputError("cannot rename output file into place", path, err);
  }
}

void OutputDir::AddFile(const std::string& name, std::string content) {
  if (name.find('/') != std::string::npos || name.empty()) {
    throw std::logic_error("OutputDir::AddFile: bad name " + name);
  }
  files_.emplace_back(name, std::move(content));
}

void OutputDir::Commit(const nlohmann::ordered_json& results) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_)) {
    throw InputError("cannot create output directory", "--out " + dir_, ec ? ec.message() : "not a directory");
  }
  for (const auto& [name, content] : files_) WriteFileAtomically(dir_ + "/" + name, content);
  WriteFileAtomically(dir_ + "/results.json", results.dump(2) + "\n");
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
