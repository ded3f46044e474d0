// libFuzzer target: the CSV FRF reader (libident/frf_csv.h) under every duplicates policy.
#include "fuzz_input.h"
#include "spm/ident/frf_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = spm::fuzz::WriteScratch(data, size, ".csv");
  for (const auto& [policy, name] : spm::ident::EnumNames(spm::ident::DuplicatePolicy{})) {
    spm::fuzz::ExpectCleanOutcome([&] {
      spm::ident::FrfReadOptions options;
      options.duplicates = policy;
      (void)spm::ident::ReadFrfCsv(path, options);
    });
  }
  return 0;
}
