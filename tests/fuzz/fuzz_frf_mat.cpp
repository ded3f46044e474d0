// libFuzzer target: the MATLAB .mat FRF reader (libident/frf_mat.h, matio) with the field names
// of the real data file; seed the corpus with data/real/afm_z_axis_frf_long.mat.
#include "fuzz_input.h"
#include "spm/ident/frf_mat.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = spm::fuzz::WriteScratch(data, size, ".mat");
  spm::fuzz::ExpectCleanOutcome([&] { (void)spm::ident::ReadFrfMat(path); });
  return 0;
}
