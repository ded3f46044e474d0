#pragma once
// Reading option fields (FieldRef of an options struct's VisitFields list) from toml++ nodes,
// shared by the study config (config.cpp) and other TOML readers (spm-report's report.toml).
#include <nlohmann/json.hpp>
#include <string>
#include <toml++/toml.h>

#include "spm/pipeline/fields.h"

namespace spm::pipeline {

/// The node as JSON (tables as objects, arrays as arrays, scalars as values).
nlohmann::ordered_json TomlToJson(const toml::node& node);

/// The node's value as text for error messages: strings unquoted, one line, at most 80 chars.
std::string TomlNodeText(const toml::node& node);

/// Reads `node` into the field by its kind (integers accepted for numbers; [re, im] pairs for
/// complex lists). Throws InputError("wrong type, expected ...", where, value) on a type mismatch
/// and for NaN; +-inf is kept for the options' Validate() to judge.
void ReadTomlField(const toml::node& node, const FieldRef& field, const std::string& where);

}  // namespace spm::pipeline
