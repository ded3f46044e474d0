// FormatCsv (spm/pipeline/output.h) writes every value as printf's "%.17g" and fmt's "{:.17g}"
// do (the formatting the CSV files of every stage had before issue 17's std::to_chars), NaN as
// "nan": checked byte for byte on values over the whole double range and the special ones.
#include <gtest/gtest.h>
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "spm/pipeline/output.h"

namespace spm::pipeline {
namespace {

// Values: zeros, subnormals, the extremes, integers beyond 2^53, round decimals, and random
// mantissas at random binary exponents (seeded).
std::vector<double> Values() {
  std::vector<double> v = {0.0, -0.0, 1.0, -1.0, 0.1, 1e-5, 1e21, 123456789012345678.0, 5e-324, -5e-324,
                           std::numeric_limits<double>::min(), std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::lowest(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(), 0.30000000000000004, 2.5, 1e16, 1e17};
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-1070, 1020);
  for (int i = 0; i < 20000; ++i) v.push_back(std::ldexp(mantissa(rng), exponent(rng)));
  for (int i = 0; i < 20000; ++i) v.push_back(std::round(mantissa(rng) * 1e6) / 1e3);
  return v;
}

TEST(FormatCsv, WritesEachValueAsPrintfAndFmtPercent17g) {
  const std::vector<double> v = Values();
  CsvTable t{{"a", "b"}, {v, v}};
  t.columns[1].back() = std::numeric_limits<double>::quiet_NaN();
  std::string by_printf = "a,b\n", by_fmt = "a,b\n";
  char buf[64];
  for (size_t i = 0; i < v.size(); ++i) {
    const double b = i + 1 == v.size() ? std::numeric_limits<double>::quiet_NaN() : v[i];
    std::snprintf(buf, sizeof buf, "%.17g", v[i]);
    by_printf += buf;
    by_fmt += fmt::format("{:.17g}", v[i]);
    if (std::isnan(b)) {
      by_printf += ",nan\n";
      by_fmt += ",nan\n";
    } else {
      std::snprintf(buf, sizeof buf, "%.17g", b);
      by_printf += std::string(",") + buf + "\n";
      by_fmt += fmt::format(",{:.17g}\n", b);
    }
  }
  const std::string csv = FormatCsv(t);
  EXPECT_EQ(csv, by_printf);
  EXPECT_EQ(csv, by_fmt);
}

}  // namespace
}  // namespace spm::pipeline
