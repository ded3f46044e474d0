// libFuzzer target: the TOML config loader with --set overrides (pipelines/common config.h) and
// the option binding of spm-ident's sections. Input: leading lines "--set KEY=VALUE" become
// overrides, the rest is the TOML text.
#include <sstream>
#include <vector>

#include "../../pipelines/spm-ident/ident_specs.h"
#include "fuzz_input.h"
#include "spm/pipeline/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  size_t at = 0;
  while (text.compare(at, 6, "--set ") == 0) {
    const size_t end = text.find('\n', at);
    overrides.push_back(text.substr(at + 6, end == std::string::npos ? std::string::npos : end - at - 6));
    if (end == std::string::npos) {
      at = text.size();
      break;
    }
    at = end + 1;
  }
  const std::string toml = text.substr(at);
  const std::string path = spm::fuzz::WriteScratch(reinterpret_cast<const uint8_t*>(toml.data()), toml.size(),
                                                   ".toml");
  spm::fuzz::ExpectCleanOutcome([&] {
    auto config = spm::pipeline::Config::Load(path, overrides);
    config.AllowFreeform("paper");
    spm::ident_stage::FrfSourceSpec frf;
    config.Bind("frf", frf);
    spm::ident_stage::ExperimentSpec experiment;
    config.Bind("experiment", experiment);
    spm::pipeline::ZpkSpec truth;
    config.Bind("experiment.truth", truth);
    config.CheckAllConsumed();
    (void)config.Resolved().dump();
  });
  return 0;
}
