// The one parser of "a,b,c" number lists on command lines (--q, --qd, --q0, ...): every element
// a finite number, surrounding blanks allowed, at least one element. Throws std::invalid_argument
// whose text names the flag, the whole text and the bad element.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace lvi::cli {

inline std::vector<double> ParseList(const std::string& text, const std::string& flag) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t b = item.find_first_not_of(" \t");
    const std::size_t e = item.find_last_not_of(" \t");
    const std::string trimmed = b == std::string::npos ? "" : item.substr(b, e - b + 1);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(trimmed.c_str(), &end);
    if (trimmed.empty() || end != trimmed.c_str() + trimmed.size() || errno == ERANGE ||
        !std::isfinite(v)) {
      throw std::invalid_argument(flag + ": expected a comma-separated list of finite numbers, got \"" +
                                  text + "\" (bad element \"" + trimmed + "\")");
    }
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return values;
}

}  // namespace lvi::cli
