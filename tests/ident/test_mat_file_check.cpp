// CheckMatFile (libident/mat_file_check.h): the Level-5 structure check that runs before matio.
// Files are built byte by byte from the MAT-file Level 5 format description (The MathWorks,
// "MAT-File Format", sections "Data Element Format" and "miMATRIX"), little-endian.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "run_command.h"
#include "spm/ident/mat_file_check.h"
#include "spm/sim/errors.h"

namespace spm::test {
namespace {

using Bytes = std::vector<uint8_t>;

void PutU32(Bytes& b, uint32_t v) {
  for (int k = 0; k < 4; ++k) b.push_back(static_cast<uint8_t>(v >> (8 * k)));
}
// A full data element: type, byte count, data padded to 8 bytes.
void PutElement(Bytes& b, uint32_t type, const Bytes& data) {
  PutU32(b, type);
  PutU32(b, static_cast<uint32_t>(data.size()));
  b.insert(b.end(), data.begin(), data.end());
  while (b.size() % 8) b.push_back(0);
}
Bytes U32s(std::initializer_list<uint32_t> values) {
  Bytes b;
  for (uint32_t v : values) PutU32(b, v);
  return b;
}
Bytes Header() {
  Bytes b(128, ' ');
  const std::string text = "MATLAB 5.0 MAT-file, written by test_mat_file_check";
  std::copy(text.begin(), text.end(), b.begin());
  b[124] = 0x00, b[125] = 0x01, b[126] = 'I', b[127] = 'M';  // version 0x0100, byte order mark
  return b;
}
constexpr uint32_t kMiInt8 = 1, kMiInt32 = 5, kMiUint32 = 6, kMiDouble = 9, kMiMatrix = 14;
constexpr uint32_t kClassStruct = 2, kClassDouble = 6;

// A miMATRIX body: flags, dims, name "a", then `rest`.
Bytes MatrixBody(uint32_t cls, std::initializer_list<uint32_t> dims, const Bytes& rest) {
  Bytes m;
  PutElement(m, kMiUint32, U32s({cls, 0}));
  PutElement(m, kMiInt32, U32s(dims));
  PutElement(m, kMiInt8, Bytes{'a'});
  m.insert(m.end(), rest.begin(), rest.end());
  return m;
}
std::string WriteMat(const std::string& name, const Bytes& body) {
  Bytes file = Header();
  PutElement(file, kMiMatrix, body);
  const auto path = std::filesystem::temp_directory_path() / ("spm_matcheck_" + name + ".mat");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(file.data()), file.size());
  return path.string();
}
Bytes Doubles(int n) {
  Bytes data(8 * n, 0);
  Bytes e;
  PutElement(e, kMiDouble, data);
  return e;
}
void ExpectRejected(const std::string& path, const std::string& needle) {
  try {
    (void)ident::CheckMatFile(path);
    ADD_FAILURE() << "accepted " << path;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(MatFileCheck, AcceptsTheRealMeasuredFile) {
  const auto check = ident::CheckMatFile(std::string(SPM_DATA_DIR) + "/real/afm_z_axis_frf_long.mat");
  EXPECT_EQ(check.version, 5);
  EXPECT_GE(check.variables, 1);
  EXPECT_GT(check.inflated_bytes, 0);  // its variables are compressed
}

TEST(MatFileCheck, AcceptsAHandBuiltOneByTwoDoubleArray) {
  EXPECT_EQ(ident::CheckMatFile(WriteMat("ok", MatrixBody(kClassDouble, {1, 2}, Doubles(2)))).variables, 1);
}

TEST(MatFileCheck, RejectsDimensionsThatTheDataCannotHold) {
  // 1e5 x 1e5 doubles declared, 16 bytes present: matio would allocate 80 GB.
  ExpectRejected(WriteMat("dims", MatrixBody(kClassDouble, {100000, 100000}, Doubles(2))), "more values than data");
}

TEST(MatFileCheck, RejectsAStructArrayWithMoreFieldsThanData) {
  Bytes rest;
  PutU32(rest, (4u << 16) | kMiInt32);  // small element: field name length 8
  PutU32(rest, 8);
  PutElement(rest, kMiInt8, Bytes{'f', 0, 0, 0, 0, 0, 0, 0});
  ExpectRejected(WriteMat("struct", MatrixBody(kClassStruct, {1 << 20, 1 << 10}, rest)), "more struct fields than data");
}

TEST(MatFileCheck, RejectsATruncatedCopyOfTheRealFile) {
  std::ifstream in(std::string(SPM_DATA_DIR) + "/real/afm_z_axis_frf_long.mat", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto path = std::filesystem::temp_directory_path() / "spm_matcheck_cut.mat";
  std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  ExpectRejected(path.string(), "truncated .mat file");
}

TEST(MatFileCheck, RejectsATextFile) {
  const auto path = std::filesystem::temp_directory_path() / "spm_matcheck_text.mat";
  std::ofstream(path) << std::string(200, 'x');
  ExpectRejected(path.string(), "not a MAT-file");
}

}  // namespace
}  // namespace spm::test
