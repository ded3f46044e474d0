// libFuzzer target: the CSV FRF reader (libident/frf_csv.h) under every duplicates policy.
#include "fuzz_input.h"
#include "spm/ident/frf_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = spm::fuzz::WriteScratch(data, size, ".csv");
  for (const auto& entry : spm::ident::EnumNames(spm::ident::DuplicatePolicy{})) {
    // A named copy, not a structured binding: clang 14 (C++17) cannot capture a binding in a lambda.
    const spm::ident::DuplicatePolicy policy = entry.value;
    spm::fuzz::ExpectCleanOutcome([&] {
      spm::ident::FrfReadOptions options;
      options.duplicates = policy;
      (void)spm::ident::ReadFrfCsv(path, options);
    });
  }
  return 0;
}
