// libFuzzer target: the model JSON reader (pipelines/common json_io.h ReadModelFile), the
// format one stage's results hand to the next.
#include "fuzz_input.h"
#include "spm/pipeline/json_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = spm::fuzz::WriteScratch(data, size, ".json");
  spm::fuzz::ExpectCleanOutcome([&] { (void)spm::pipeline::ReadModelFile(path); });
  spm::fuzz::ExpectCleanOutcome([&] { (void)spm::pipeline::ReadModelFile(path, "model_g2"); });
  return 0;
}
