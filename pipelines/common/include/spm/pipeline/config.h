#pragma once
// Study configuration: a TOML file plus `--set KEY=VALUE` overrides (conventions.md), bound to
// library options structs through their `VisitFields` list. Every key of the file must be bound
// (or belong to a declared free-form section such as [paper]); an unknown key is an InputError.
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "spm/pipeline/fields.h"
#include "spm/sim/errors.h"

namespace spm::pipeline {

class Config {
 public:
  /// Reads `path` (TOML) and applies overrides "dotted.key=VALUE" (VALUE parsed as a TOML value,
  /// else taken as a string). Throws InputError for an unreadable or malformed file (with its
  /// line), a malformed override, or an override that descends into a non-table.
  static Config Load(const std::string& path, const std::vector<std::string>& overrides);

  /// An empty config (all defaults), for stages run without --config.
  static Config Empty(const std::vector<std::string>& overrides);

  Config(Config&&) noexcept;
  Config& operator=(Config&&) noexcept;
  ~Config();

  /// Loads the fields of `options` from table `section` (dotted, "" = root), keeping defaults for
  /// absent keys (a nested options field from the sub-table `section.field`), then calls the
  /// nested options' Validate() (innermost first) and options.Validate() if they exist. A
  /// Validate() error whose `where` is "<Type>::<field>" is re-thrown naming the config key
  /// ("section.field", "section.nested.field") and its file line.
  template <class Options>
  void Bind(const std::string& section, Options& options) {
    auto fields = CollectFields(options);
    BindFields(section, fields);
    ValidateNested(section, fields);
    if constexpr (requires { options.Validate(); }) {
      try {
        options.Validate();
      } catch (const InputError& e) {
        throw RenameWhere(section, e);
      }
    }
  }

  /// Declares a section that is kept as is (results "config" and the report read it), not bound.
  void AllowFreeform(const std::string& section);

  /// Free-form section as JSON (empty object when absent).
  nlohmann::ordered_json Freeform(const std::string& section) const;

  /// True when the dotted table exists in the file or overrides.
  bool HasSection(const std::string& section) const;

  /// True when the dotted key (a value or a table) is written in the file or overrides (a
  /// default that Bind filled in does not count).
  bool HasKey(const std::string& dotted_key) const;

  /// Throws InputError("unknown key", "<file> line N, <key>", value) for the first key that no
  /// Bind consumed and that is not inside a free-form section.
  void CheckAllConsumed() const;

  /// The fully resolved config: every bound field (defaults included) and free-form sections.
  const nlohmann::ordered_json& Resolved() const { return resolved_; }

  /// Folder of the TOML file (relative paths in a config are taken from it); cwd when Empty.
  const std::filesystem::path& Dir() const { return dir_; }

  /// "<file> line N, <key>" or "--set <key>" for error messages.
  std::string Where(const std::string& dotted_key) const;

  /// Resolves a path given in the config relative to Dir() (absolute paths are kept).
  std::filesystem::path ResolvePath(const std::string& value) const;

 private:
  Config();
  void BindFields(const std::string& section, std::vector<FieldRef>& fields);
  void ValidateNested(const std::string& section, const std::vector<FieldRef>& fields) const;
  InputError RenameWhere(const std::string& section, const InputError& e) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
  nlohmann::ordered_json resolved_ = nlohmann::ordered_json::object();
  std::filesystem::path dir_;
};

}  // namespace spm::pipeline
