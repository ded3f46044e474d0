#pragma once
// The columns of a numeric CSV figure file (header row, then numbers), for tests that read a
// stage's CSV output back.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace spm::test {

/// Columns of a numeric CSV with a header row, by header name (cells parsed by std::stod).
inline std::map<std::string, std::vector<double>> ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    for (std::string h; std::getline(ss, h, ',');) header.push_back(h);
  }
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    size_t i = 0;
    for (std::string cell; std::getline(ss, cell, ','); ++i) cols[header.at(i)].push_back(std::stod(cell));
  }
  return cols;
}

}  // namespace spm::test
