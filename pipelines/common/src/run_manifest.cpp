#include "spm/pipeline/run_manifest.h"

#include <fmt/format.h>
#include <openssl/evp.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "spm/sim/errors.h"

namespace spm::pipeline {

namespace fs = std::filesystem;

namespace {

std::string ReadWhole(const fs::path& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(what, path.string(), "no such file or unreadable");
  // Read in one piece into a string of the file's size (a stringstream copied the tens of MB of a
  // trajectories.csv twice: issue 17); what the size does not cover (a file still growing) is
  // appended by the stream copy as before.
  std::string content;
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (!ec && size > 0) {
    content.resize(static_cast<size_t>(size));
    in.read(content.data(), static_cast<std::streamsize>(size));
    content.resize(static_cast<size_t>(in.gcount()));
  }
  if (in) {
    std::ostringstream rest;
    rest << in.rdbuf();
    content += rest.str();
  }
  return content;
}

// results.json of a run folder, parsed; nullopt-like empty object when there is none.
nlohmann::json ReadResultsBeside(const fs::path& dir, bool& found) {
  const fs::path results = dir / "results.json";
  std::error_code ec;
  found = fs::is_regular_file(results, ec);
  if (!found) return nlohmann::json::object();
  const std::string text = ReadWhole(results, "cannot read results file");
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("malformed JSON", results.string(), e.what());
  }
}

const ManifestEntry* FindEntry(const std::vector<ManifestEntry>& entries, const std::string& name) {
  for (const auto& e : entries) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

void CheckAgainst(const ManifestEntry& entry, const std::string& content, const std::string& path) {
  constexpr const char* kStale = "file is not part of the run that results.json records (stale or from another run)";
  if (content.size() != entry.bytes) {
    throw InputError(kStale, path, fmt::format("{} bytes, results.json lists {}", content.size(), entry.bytes));
  }
  const std::string sha = Sha256Hex(content);
  if (sha != entry.sha256) {
    throw InputError(kStale, path, fmt::format("sha256 {}, results.json lists {}", sha, entry.sha256));
  }
}

}  // namespace

std::string Sha256Hex(std::string_view data) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(data.data(), data.size(), digest, &length, EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("EVP_Digest(sha256) failed");
  }
  std::string hex;
  hex.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) hex += fmt::format("{:02x}", digest[i]);
  return hex;
}

ManifestEntry MakeManifestEntry(const std::string& name, std::string_view content) {
  return ManifestEntry{name, static_cast<std::uint64_t>(content.size()), Sha256Hex(content)};
}

nlohmann::ordered_json ManifestToJson(const std::vector<ManifestEntry>& entries) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const auto& e : entries) out.push_back({{"name", e.name}, {"bytes", e.bytes}, {"sha256", e.sha256}});
  return out;
}

std::vector<ManifestEntry> ManifestFromJson(const nlohmann::json& results, const std::string& where) {
  std::vector<ManifestEntry> out;
  if (!results.is_object() || !results.contains("files")) return out;
  const auto& files = results["files"];
  if (!files.is_array()) throw InputError("expected an array of {name, bytes, sha256}", where + ": files", files.dump());
  for (size_t i = 0; i < files.size(); ++i) {
    const auto& f = files[i];
    const std::string at = fmt::format("{}: files[{}]", where, i);
    if (!f.is_object() || !f.contains("name") || !f["name"].is_string() || !f.contains("bytes") ||
        !f["bytes"].is_number_unsigned() || !f.contains("sha256") || !f["sha256"].is_string()) {
      throw InputError("expected {name, bytes, sha256}", at, f.dump());
    }
    out.push_back(ManifestEntry{f["name"].get<std::string>(), f["bytes"].get<std::uint64_t>(), f["sha256"].get<std::string>()});
  }
  return out;
}

std::string ReadRunFile(const std::string& path) {
  const fs::path p(path);
  const std::string content = ReadWhole(p, "cannot read file");
  bool has_results = false;
  const nlohmann::json results = ReadResultsBeside(p.parent_path().empty() ? fs::path(".") : p.parent_path(), has_results);
  if (!has_results) return content;
  const auto entries = ManifestFromJson(results, (p.parent_path() / "results.json").string());
  if (entries.empty()) return content;
  const ManifestEntry* entry = FindEntry(entries, p.filename().string());
  if (!entry) {
    throw InputError("file is not part of the run that results.json records (stale or from another run)", path,
                     "not listed in results.json files");
  }
  CheckAgainst(*entry, content, path);
  return content;
}

void VerifyRunFolder(const std::string& dir) {
  bool has_results = false;
  const nlohmann::json results = ReadResultsBeside(fs::path(dir), has_results);
  if (!has_results) return;
  for (const auto& entry : ManifestFromJson(results, (fs::path(dir) / "results.json").string())) {
    const fs::path file = fs::path(dir) / entry.name;
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) {
      throw InputError("file of the run that results.json records is missing", file.string(), "listed in results.json files");
    }
    CheckAgainst(entry, ReadWhole(file, "cannot read file"), file.string());
  }
}

}  // namespace spm::pipeline
