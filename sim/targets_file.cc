#include "sim/targets_file.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace lvi::tools {

std::vector<TimedTarget> ParseTargets(const std::string& text, const std::string& label) {
  std::vector<TimedTarget> out;
  std::istringstream in(text);
  std::string line;
  for (int no = 1; std::getline(in, line); ++no) {
    const auto fail = [&](const std::string& what) {
      throw std::runtime_error(label + ":" + std::to_string(no) + ": " + what);
    };
    size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    if (no == 1 && std::isalpha(static_cast<unsigned char>(line[first]))) continue;  // header
    std::vector<double> v;
    std::istringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) {
      size_t used = 0;
      double x = 0.0;
      try {
        x = std::stod(cell, &used);
      } catch (const std::exception&) {
        fail("expected a number, got '" + cell + "'");
      }
      if (cell.find_first_not_of(" \t\r", used) != std::string::npos) {
        fail("expected a number, got '" + cell + "'");
      }
      if (!std::isfinite(x)) fail("expected a finite number, got '" + cell + "'");
      v.push_back(x);
    }
    if (v.size() != 4 && v.size() != 6 && v.size() != 9) {
      fail("expected 4, 6 or 9 numbers, got " + std::to_string(v.size()));
    }
    TimedTarget t{};
    t.t = v[0];
    if (!out.empty() && t.t < out.back().t) fail("times must not decrease");
    t.target.seq = static_cast<int64_t>(out.size()) + 1;
    t.target.position = Eigen::Vector3d(v[1], v[2], v[3]);
    if (v.size() >= 6) {
      if (v[4] < 0.0 || v[5] < 0.0) fail("max_speed and max_acceleration must be >= 0");
      t.target.max_speed = v[4];
      t.target.max_acceleration = v[5];
    }
    if (v.size() == 9) {
      t.target.has_rotation = true;
      t.target.rotation = Eigen::Vector3d(v[6], v[7], v[8]);
    }
    out.push_back(t);
  }
  return out;
}

std::vector<TimedTarget> ReadTargetsFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open file");
  std::ostringstream os;
  os << in.rdbuf();
  return ParseTargets(os.str(), path);
}

}  // namespace lvi::tools
