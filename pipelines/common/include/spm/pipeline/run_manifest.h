#pragma once
// The manifest of a run folder (issue 16): results.json lists every other file the run wrote as
// {"name", "bytes", "sha256"}, and is the arbiter of which files belong to the run. A reader of
// a results folder checks a file against it, so that a CSV left by another run (or half a
// failed swap) is named as bad input instead of being read silently.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace spm::pipeline {

/// One file of a run.
struct ManifestEntry {
  std::string name;     ///< relative to the run folder, no path separators
  std::uint64_t bytes = 0;
  std::string sha256;   ///< lower-case hex, 64 characters
};

/// SHA-256 of `data` as 64 lower-case hex digits (OpenSSL's EVP interface).
std::string Sha256Hex(std::string_view data);

/// The entry of a file's content.
ManifestEntry MakeManifestEntry(const std::string& name, std::string_view content);

/// The "files" array of results.json.
nlohmann::ordered_json ManifestToJson(const std::vector<ManifestEntry>& entries);

/// The entries of a results.json's "files" array; an empty list when it has none (results
/// written before manifests existed). Throws InputError naming `where` when "files" is malformed.
std::vector<ManifestEntry> ManifestFromJson(const nlohmann::json& results, const std::string& where);

/// Reads a file that may belong to a run folder. When a results.json beside it lists files, the
/// file must be among them with the same size and SHA-256; otherwise InputError ("file is not
/// part of the run that results.json records (stale or from another run)", path, the
/// difference). A file with no results.json beside it, or beside one without a manifest, is read
/// as it is. Throws InputError when the file cannot be read.
std::string ReadRunFile(const std::string& path);

/// Checks that every file results.json in `dir` lists is there with its size and SHA-256.
/// Throws InputError naming the first missing or stale file; does nothing when `dir` has no
/// results.json or it has no manifest.
void VerifyRunFolder(const std::string& dir);

}  // namespace spm::pipeline
