// FRF readers: the real AFM data as CSV and as MATLAB file give the same numbers; every bad input
// throws spm::InputError naming the file, line/field and the offending value.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "compare_matrices.h"
#include "spm/ident/frf.h"
#include "spm/ident/frf_csv.h"
#include "spm/ident/frf_mat.h"
#include "spm/sim/errors.h"

namespace {

using spm::InputError;
using spm::ident::FrfData;

const std::string kCsv = std::string(SPM_DATA_DIR) + "/real/afm_z_axis_frf_long.csv";
const std::string kMat = std::string(SPM_DATA_DIR) + "/real/afm_z_axis_frf_long.mat";

// Half a unit in the last printed digit of a decimal number as written in the CSV
// ("-3.08901843988" -> 5e-12): the precision the CSV was printed to.
double HalfUlpOfText(const std::string& text) {
  const auto e = text.find_first_of("eE");
  const std::string mant = text.substr(0, e);
  const int exp10 = e == std::string::npos ? 0 : std::stoi(text.substr(e + 1));
  const auto dot = mant.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mant.size() - dot - 1);
  return 0.5 * std::pow(10.0, exp10 - decimals);
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(testing::TempDir()) / "spm_ident_readers";
  std::filesystem::create_directories(dir);
  const auto path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

// Runs f, expects InputError whose where/value contain the given fragments.
template <class F>
void ExpectInputError(F&& f, const std::string& where_part, const std::string& value_part) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected where ~ " << where_part << ")";
  } catch (const InputError& e) {
    EXPECT_NE(e.Where().find(where_part), std::string::npos) << "where = " << e.Where() << "; " << e.what();
    EXPECT_NE(e.Value().find(value_part), std::string::npos) << "value = " << e.Value() << "; " << e.what();
  }
}

const std::string kHeader = "freq_hz,re,im,coherence\n";

spm::ident::FrfReadOptions Policy(spm::ident::DuplicatePolicy p) {
  spm::ident::FrfReadOptions o;
  o.duplicates = p;
  return o;
}

TEST(FrfReaders, RealDataRepeats230HzSoTheStrictDefaultNamesTheLine) {
  // 274 rows, but lines 65 and 66 both measure 230 Hz (two different sweeps).
  ExpectInputError([&] { spm::ident::ReadFrfCsv(kCsv); }, "line 66 column freq_hz", "230");
  ExpectInputError([&] { spm::ident::ReadFrfMat(kMat); }, "modelFit.frf index 61", "230");
}

TEST(FrfReaders, CsvOfRealDataHas273DistinctFrequenciesFrom10HzTo10kHz) {
  const FrfData d = spm::ident::ReadFrfCsv(kCsv, Policy(spm::ident::DuplicatePolicy::kAverage));
  ASSERT_EQ(d.freq_hz.size(), 273);  // data/real/PROVENANCE.md: 274 rows, 10 Hz .. 10 kHz, one repeat
  EXPECT_EQ(d.freq_hz(0), 10.0);
  EXPECT_EQ(d.freq_hz(272), 10000.0);
  EXPECT_EQ(d.coherence.size(), 273);
  // The two 230 Hz lines averaged (values copied from the file).
  EXPECT_DOUBLE_EQ(d.freq_hz(60), 230.0);
  EXPECT_NEAR(d.response(60).real(), 0.5 * (-2.19261328591 + -2.19303333221), 1e-15);
  EXPECT_NEAR(d.response(60).imag(), 0.5 * (1.08836752474 + 1.09718455549), 1e-15);
  EXPECT_NEAR(d.coherence(60), 0.5 * (0.999806137 + 0.995599847), 1e-15);
  EXPECT_DOUBLE_EQ(d.response(0).real(), -3.08901843988);  // first data line of the file
  EXPECT_DOUBLE_EQ(d.response(0).imag(), 0.120908254405);
}

TEST(FrfReaders, MatAndCsvOfRealDataAgreeToTheCsvPrintedPrecision) {
  const FrfData c = spm::ident::ReadFrfCsv(kCsv, Policy(spm::ident::DuplicatePolicy::kFirst));
  const FrfData m = spm::ident::ReadFrfMat(kMat, {}, Policy(spm::ident::DuplicatePolicy::kFirst));
  ASSERT_EQ(m.freq_hz.size(), c.freq_hz.size());
  ASSERT_EQ(m.coherence.size(), c.coherence.size());
  // Independent parse of the CSV text: the tolerance of each number is half a unit of its last digit.
  std::ifstream in(kCsv);
  std::string line;
  int row = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header_seen) { header_seen = true; continue; }
    std::stringstream ss(line);
    std::vector<std::string> f;
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    ASSERT_EQ(f.size(), 4u);
    if (row > 0 && std::stod(f[0]) == c.freq_hz(row - 1)) continue;  // the repeated 230 Hz line
    const double rel_slack = 1e-15;  // the double nearest to the printed text
    auto check = [&](double mat_value, const std::string& text, const char* what) {
      const double tol = HalfUlpOfText(text) + rel_slack * std::abs(std::stod(text));
      EXPECT_LE(std::abs(mat_value - std::stod(text)), tol) << what << " row " << row << " text " << text;
    };
    check(m.freq_hz(row), f[0], "freq_hz");
    check(m.response(row).real(), f[1], "re");
    check(m.response(row).imag(), f[2], "im");
    check(m.coherence(row), f[3], "coherence");
    EXPECT_EQ(c.freq_hz(row), std::stod(f[0]));
    ++row;
  }
  EXPECT_EQ(row, 273);
}

TEST(FrfReaders, MatReaderSkipsClassObjectFieldsButRefusesToReadOne) {
  // modelFit.frf holds MCOS fields (Gx_ux_OL_frf, G_mimo_frf, Dz): reading G_frf next to them works
  // (previous test); asking for one of them is a named error.
  spm::ident::MatFields f;
  f.frf_field = "Dz";
  ExpectInputError([&] { spm::ident::ReadFrfMat(kMat, f); }, "modelFit.frf.Dz", "opaque");
}

TEST(FrfReaders, MatReaderNamesAMissingField) {
  spm::ident::MatFields f;
  f.frf_field = "G_nope";
  ExpectInputError([&] { spm::ident::ReadFrfMat(kMat, f); }, "modelFit.frf.G_nope", "G_frf");
  spm::ident::MatFields g;
  g.struct_path = "modelFit.nope";
  ExpectInputError([&] { spm::ident::ReadFrfMat(kMat, g); }, "modelFit.nope", "frf");
  spm::ident::MatFields h;
  h.struct_path = "noSuchVariable.frf";
  ExpectInputError([&] { spm::ident::ReadFrfMat(kMat, h); }, "noSuchVariable", "noSuchVariable");
  spm::ident::MatFields k;
  k.coherence_field = "S_nope";
  ExpectInputError([&] { spm::ident::ReadFrfMat(kMat, k); }, "modelFit.frf.S_nope", "S_coherence");
}

TEST(FrfReaders, MatReaderWithoutCoherenceFieldReturnsEmptyCoherence) {
  spm::ident::MatFields f;
  f.coherence_field.clear();
  const FrfData m = spm::ident::ReadFrfMat(kMat, f, Policy(spm::ident::DuplicatePolicy::kFirst));
  EXPECT_EQ(m.coherence.size(), 0);
  EXPECT_EQ(m.freq_hz.size(), 273);
}

TEST(FrfReaders, MatReaderRejectsAFileThatIsNotMat) {
  ExpectInputError([&] { spm::ident::ReadFrfMat(kCsv); }, kCsv, "");
  ExpectInputError([&] { spm::ident::ReadFrfMat("/nonexistent/x.mat"); }, "/nonexistent/x.mat", "");
}

TEST(FrfReaders, CsvBeyondMaxPointsIsRefusedAtTheFirstRowTooMany) {
  std::string text = kHeader;
  for (int k = 1; k <= 6; ++k) text += std::to_string(k) + ",1,0,0.9\n";
  spm::ident::FrfReadOptions o;
  o.max_points = 6;
  EXPECT_EQ(spm::ident::ReadFrfCsv(WriteTemp("six.csv", text), o).freq_hz.size(), 6);
  o.max_points = 5;
  // Row 6 is line 7 (the header is line 1): refused there, before the rest is read.
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("six.csv", text), o); }, "line 7", "limit 5 rows");
}

TEST(FrfReaders, FilesLargerThanMaxFileMibAreRefusedBeforeReading) {
  spm::ident::FrfReadOptions o;
  o.duplicates = spm::ident::DuplicatePolicy::kAverage;
  o.max_file_mib = 1e-3;  // 1048 bytes: both real files are larger
  ExpectInputError([&] { spm::ident::ReadFrfCsv(kCsv, o); }, "afm_z_axis_frf_long.csv", "MiB >");
  ExpectInputError([&] { spm::ident::ReadFrfMat(kMat, {}, o); }, "afm_z_axis_frf_long.mat", "MiB >");
}

TEST(FrfReaders, CsvAcceptsCommentsAnyColumnOrderAndNoCoherence) {
  const auto p = WriteTemp("ok.csv", "# comment\n\nim, freq_hz ,re  # trailing comment\n0.5,1,2\n-1e-3,2.5,+3\n");
  const FrfData d = spm::ident::ReadFrfCsv(p);
  ASSERT_EQ(d.freq_hz.size(), 2);
  EXPECT_EQ(d.freq_hz(1), 2.5);
  EXPECT_EQ(d.response(1), std::complex<double>(3.0, -1e-3));
  EXPECT_EQ(d.coherence.size(), 0);
}

TEST(FrfReaders, CsvNaNInfAndGarbledNumbersNameLineColumnAndText) {
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("nan.csv", kHeader + "1,2,3,0.9\n2,nan,3,0.9\n")); },
                   "nan.csv line 3 column re", "nan");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("inf.csv", kHeader + "1,2,3,0.9\n2,1,-inf,0.9\n")); },
                   "inf.csv line 3 column im", "-inf");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("garbled.csv", kHeader + "1,2,3,0.9\n2,1.2.3,3,0.9\n")); },
                   "garbled.csv line 3 column re", "1.2.3");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("blank.csv", kHeader + "1,,3,0.9\n")); },
                   "blank.csv line 2 column re", "\"\"");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("coh.csv", kHeader + "1,2,3,1.5\n")); },
                   "coh.csv line 2 column coherence", "1.5");
}

TEST(FrfReaders, CsvNonIncreasingAndDuplicateFrequenciesNameTheLine) {
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("dec.csv", kHeader + "1,2,3,0.9\n3,2,3,0.9\n2,2,3,0.9\n")); },
                   "dec.csv line 4 column freq_hz", "2 after 3");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("dup.csv", kHeader + "1,2,3,0.9\n1,2,3,0.9\n")); },
                   "dup.csv line 3 column freq_hz", "1");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("neg.csv", kHeader + "-1,2,3,0.9\n")); },
                   "neg.csv line 2 column freq_hz", "-1");
}

TEST(FrfReaders, CsvMissingColumnWrongFieldCountAndEmptyFileAreNamed) {
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("nocol.csv", "freq_hz,re,coherence\n1,2,0.9\n")); },
                   "nocol.csv line 1", "freq_hz,re,coherence");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("count.csv", kHeader + "1,2,3\n")); },
                   "count.csv line 2", "3 fields");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("empty.csv", "# nothing\n")); }, "empty.csv", "empty");
  ExpectInputError([&] { spm::ident::ReadFrfCsv(WriteTemp("norows.csv", kHeader)); }, "norows.csv", "lines");
  ExpectInputError([&] { spm::ident::ReadFrfCsv("/nonexistent/frf.csv"); }, "/nonexistent/frf.csv", "unreadable");
}

TEST(FrfReaders, ValidateNamesTheIndexOfABadPoint) {
  FrfData d;
  d.source = "mem";
  d.freq_hz = Eigen::Vector3d(1, 2, 2);
  d.response = Eigen::Vector3cd(1, 1, 1);
  ExpectInputError([&] { spm::ident::Validate(d); }, "mem index 2", "2");
  d.freq_hz = Eigen::Vector3d(1, 2, 3);
  d.response(1) = {std::nan(""), 0.0};
  ExpectInputError([&] { spm::ident::Validate(d); }, "mem index 1", "nan");
  d.response(1) = {1.0, 0.0};
  d.freq_hz(0) = INFINITY;
  ExpectInputError([&] { spm::ident::Validate(d); }, "mem index 0", "inf");
}

}  // namespace
