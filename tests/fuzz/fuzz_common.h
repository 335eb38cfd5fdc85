#pragma once
// Helpers shared by the fuzz targets (header-only; each target is one translation unit).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace lvi::fuzz {

// Splits an input into 1..4 messages: the first byte picks the count (and, in its high bits,
// anything a target wants: `tag`); the rest is cut into equal parts. Lets one input exercise
// sequences (seq order, sessions) while staying reproducible: no state survives an input.
struct Messages {
  uint8_t tag = 0;
  std::vector<std::vector<uint8_t>> parts;
};

inline Messages Split(const uint8_t* data, std::size_t size) {
  Messages m;
  if (size == 0) {
    m.parts.emplace_back();
    return m;
  }
  m.tag = data[0];
  const std::size_t k = 1 + (data[0] & 3u);
  const std::size_t rest = size - 1;
  const std::size_t part = rest / k;
  for (std::size_t i = 0; i < k; ++i) {
    const std::size_t b = 1 + i * part;
    const std::size_t e = (i + 1 == k) ? size : b + part;
    m.parts.emplace_back(data + b, data + e);
  }
  return m;
}

}  // namespace lvi::fuzz
