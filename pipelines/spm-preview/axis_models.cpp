#include "preview_commands.h"

namespace spm::preview_stage {

std::vector<std::pair<std::string, pipeline::ZpkSpec>> BindAxisModels(pipeline::Config& config) {
  std::vector<std::pair<std::string, pipeline::ZpkSpec>> axes;
  for (const char* axis : {"x", "y"}) {
    const std::string section = std::string("model.") + axis;
    if (!config.HasSection(section)) continue;
    pipeline::ZpkSpec spec;
    config.Bind(section, spec);
    axes.emplace_back(axis, spec);
  }
  return axes;
}

}  // namespace spm::preview_stage
